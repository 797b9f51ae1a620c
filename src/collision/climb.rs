//! The support function of a convex hull by hill climbing over its vertex graph: from the best
//! of six axis-extreme vertices, move to a neighbour while it lies further along the direction.
//! On a convex polytope a vertex no neighbour improves on is the maximum, so the result is the
//! hull's exact support point, found in a few dozen dot products instead of one per vertex
//! (the Panda's link hulls have 100–150 vertices, and GJK asks for many support points).

use parry3d_f64::math::Vector;
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};

#[derive(Clone)]
pub struct ClimbingHull {
    points: Vec<Vector>,
    /// Vertices sharing a face triangle with each vertex.
    neighbours: Vec<Vec<u32>>,
    /// The vertices furthest along ±x, ±y, ±z.
    starts: [u32; 6],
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
        let axes = [Vector::X, -Vector::X, Vector::Y, -Vector::Y, Vector::Z, -Vector::Z];
        let starts = axes.map(|axis| brute_force(&points, axis) as u32);
        ClimbingHull { points, neighbours, starts }
    }

    /// The index of the support vertex along `dir`.
    fn climb(&self, dir: Vector) -> usize {
        let mut best = self.starts.iter().map(|&i| i as usize).max_by(|&a, &b| self.points[a].dot(dir).total_cmp(&self.points[b].dot(dir))).unwrap_or(0);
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
}
