//! The support function of a convex hull by hill climbing over its vertex graph: from the
//! support vertex of a nearby direction (a table over the cells of a cube's faces), move to a
//! neighbour while it lies further along the direction. On a convex polytope a vertex no
//! neighbour improves on is the maximum, so the result is the hull's exact support point, found
//! in about ten dot products instead of one per vertex (the Panda's link hulls have 100–150
//! vertices, and GJK asks for many support points).

use parry3d_f64::math::Vector;
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};

#[derive(Clone)]
pub struct ClimbingHull {
    points: Vec<Vector>,
    /// Vertices sharing a face triangle with each vertex.
    neighbours: Vec<Vec<u32>>,
    /// Per cell of the cube's faces ([`cell`]), the vertex furthest along the cell's centre.
    starts: Vec<u32>,
}

/// Cells along each edge of a face of the start table's cube.
const CELLS: usize = 4;

/// The cell of the cube's faces that `dir` points through: its face (the axis of its largest
/// component and that component's sign), then its two other components over that one's
/// magnitude, each in [−1, 1], cut into [`CELLS`] rows.
fn cell(dir: Vector) -> usize {
    let a = dir.abs();
    let axis = if a.x >= a.y && a.x >= a.z { 0 } else if a.y >= a.z { 1 } else { 2 };
    let (u, v) = match axis {
        0 => (dir.y, dir.z),
        1 => (dir.z, dir.x),
        _ => (dir.x, dir.y),
    };
    let major = a[axis];
    // A zero or NaN direction lands in cell 0 (`as` saturates, NaN to 0).
    let row = |w: f64| (((w / major + 1.0) * 0.5 * CELLS as f64) as usize).min(CELLS - 1);
    let face = 2 * axis + usize::from(dir[axis] < 0.0);
    (face * CELLS + row(u)) * CELLS + row(v)
}

/// The direction through the centre of a cell of [`cell`].
fn cell_centre(index: usize) -> Vector {
    let (face, rest) = (index / (CELLS * CELLS), index % (CELLS * CELLS));
    let centre = |row: usize| (row as f64 + 0.5) / CELLS as f64 * 2.0 - 1.0;
    let (u, v) = (centre(rest / CELLS), centre(rest % CELLS));
    let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
    match face / 2 {
        0 => Vector::new(sign, u, v),
        1 => Vector::new(v, sign, u),
        _ => Vector::new(u, v, sign),
    }
}

impl ClimbingHull {
    pub fn new(hull: &ConvexPolyhedron) -> ClimbingHull {
        let (points, triangles) = hull.to_trimesh();
        let points: Vec<Vector> = points.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
        let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); points.len()];
        for t in &triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                for (from, to) in [(a, b), (b, a)] {
                    let list = &mut neighbours[from as usize];
                    if !list.contains(&to) {
                        list.push(to);
                    }
                }
            }
        }
        let starts = (0..6 * CELLS * CELLS).map(|c| brute_force(&points, cell_centre(c)) as u32).collect();
        ClimbingHull { points, neighbours, starts }
    }

    /// The index of the support vertex along `dir`.
    fn climb(&self, dir: Vector) -> usize {
        let mut best = self.starts[cell(dir)] as usize;
        let mut value = self.points[best].dot(dir);
        loop {
            let mut moved = false;
            for &n in &self.neighbours[best] {
                let v = self.points[n as usize].dot(dir);
                if v > value {
                    (best, value, moved) = (n as usize, v, true);
                }
            }
            if !moved {
                return best;
            }
        }
    }
}

/// The index of the point furthest along `dir`, by looking at every one.
fn brute_force(points: &[Vector], dir: Vector) -> usize {
    (0..points.len()).max_by(|&a, &b| points[a].dot(dir).total_cmp(&points[b].dot(dir))).unwrap_or(0)
}

impl SupportMap for ClimbingHull {
    fn local_support_point(&self, dir: Vector) -> Vector {
        self.points[self.climb(dir)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn climbing_finds_the_support_value_of_every_panda_hull() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut hulls = 0;
        for s in crate::collision::robot_shapes(&robot).unwrap() {
            let Some(c) = s.shape.as_convex_polyhedron() else { continue };
            hulls += 1;
            let climbing = ClimbingHull::new(c);
            for _ in 0..20_000 {
                let dir = Vector::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let exact = c.points()[brute_force(c.points(), dir)].dot(dir);
                let climbed = climbing.local_support_point(dir).dot(dir);
                assert!(climbed >= exact - 1e-12 * (1.0 + exact.abs()), "{climbed} < {exact} along {dir:?}");
            }
        }
        assert_eq!(hulls, 8, "the eight link hulls of the Panda");
    }

    /// Each cell's centre direction falls in that cell, and every direction in a cell whose
    /// face and rows its components say.
    #[test]
    fn cells_and_their_centres_agree() {
        for c in 0..6 * CELLS * CELLS {
            assert_eq!(cell(cell_centre(c)), c);
            assert_eq!(cell(cell_centre(c) * 3.5), c, "the scale of a direction does not matter");
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut seen = vec![false; 6 * CELLS * CELLS];
        for _ in 0..20_000 {
            let dir = Vector::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let c = cell(dir);
            let centre = cell_centre(c);
            // Same face: the centre's largest component is along the direction's, with its sign.
            let largest = |d: Vector| (0..3).max_by(|&x, &y| d[x].abs().total_cmp(&d[y].abs())).unwrap();
            let axis = largest(dir);
            assert_eq!(largest(centre), axis);
            assert_eq!(centre[axis].signum(), dir[axis].signum());
            seen[c] = true;
        }
        assert!(seen.iter().all(|&s| s), "every cell is met");
        assert!(cell(Vector::ZERO) < 6 * CELLS * CELLS);
        assert!(cell(Vector::new(f64::NAN, 0.0, 1.0)) < 6 * CELLS * CELLS);
    }
}
