//! Fast mode's After: cover the hole's self-motion manifold, descend in the task's null space
//! from the best basins, and keep the M lowest-`d` configurations that are pairwise distinct.
//!
//! With the authors' light damping `d` along the (2-D, for a 7-axis arm) manifold has sharp
//! resonance spikes and many basins, so descent from each random start stays in its basin. The
//! cover (the Before population and as many extra projected starts) finds the low basins;
//! projected-gradient descent (`Δq = −N ∇d`, re-projected onto the task, accepted only when
//! valid and lower) reaches their floors; the M lowest distinct points of everything visited
//! are the After set.

use super::library::{Dropped, Origin, OriginKind};
use super::near::NearSet;
use super::problem::HoleProblem;

/// Seeds descended per hole and ω.
const DESCENT_SEEDS: usize = 12;
/// Minimum joint-space distance between descent seeds (rad).
const SEED_SPACING: f64 = 0.5;
const DESCENT_ITERATIONS: usize = 40;
/// The best After points descended to their basin's floor at the end.
const POLISHED: usize = 12;

/// The joint-space Euclidean distance (see [`crate::model::Wrap::distance`] for joints that wrap).
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Projected-gradient descent of `d` in the task's null space from `q0`; the accepted iterates.
pub fn descend(hp: &HoleProblem, q0: &[f64], d0: f64, omega: f64) -> Vec<(Vec<f64>, f64)> {
    let mut path = Vec::new();
    let (mut q, mut d) = (q0.to_vec(), d0);
    let mut step = 0.05;
    for _ in 0..DESCENT_ITERATIONS {
        let Some((_, g)) = hp.d_gradient(&q, omega) else { break };
        let dir = -(hp.null_space(&q) * g);
        let norm = dir.norm();
        if norm.is_nan() || norm <= 1e-12 {
            break;
        }
        let mut accepted = false;
        for _ in 0..8 {
            let trial: Vec<f64> = q.iter().zip(dir.iter()).map(|(qi, di)| qi + di * (step / norm)).collect();
            if let Ok(qn) = hp.accept(&trial) {
                let dn = hp.d(&qn, omega);
                if dn < d {
                    q = qn;
                    d = dn;
                    path.push((q.clone(), d));
                    step = (step * 1.5).min(0.3);
                    accepted = true;
                    break;
                }
            }
            step *= 0.5;
        }
        if !accepted || step < 1e-4 {
            break;
        }
    }
    path
}

/// A candidate in the best-first expansion, ordered by `d` (lowest first), with the origin of
/// the chain that reached it.
struct Candidate {
    d: f64,
    q: Vec<f64>,
    origin: Origin,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.d.total_cmp(&other.d).is_eq()
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.d.total_cmp(&self.d)
    }
}

/// Orthonormal vectors spanning the task's null space at `q` (2 for a 7-axis arm on the 5-DoF
/// task). When the last joint moves in the null space (the roll about the normal, for a tip on
/// its axis) the first vector is that joint's direction projected, so that neighbouring points
/// orient their hexagons alike and the expansion packs like one lattice.
fn null_basis(hp: &HoleProblem, q: &[f64]) -> Vec<nalgebra::DVector<f64>> {
    let projector = hp.null_space(q);
    let eigen = nalgebra::SymmetricEigen::new(projector.clone());
    let mut basis: Vec<nalgebra::DVector<f64>> =
        (0..eigen.eigenvalues.len()).filter(|&i| eigen.eigenvalues[i] > 0.5).map(|i| eigen.eigenvectors.column(i).into_owned()).collect();
    let n = q.len();
    if basis.len() == 2 && n > 0 {
        let roll = projector.column(n - 1).into_owned();
        if roll.norm() > 0.5 {
            let first = roll.normalize();
            let second = basis.iter().map(|b| b - &first * first.dot(b)).max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap();
            basis = vec![first, second.normalize()];
        }
    }
    basis
}

/// A point of the search: configuration, `d`, and where its chain started.
type Point = (Vec<f64>, f64, Origin);

/// The After set: up to `m` distinct configurations with `d` and the origin of each: the
/// Before or cover point where the chain of descent and expansion steps that reached it began,
/// and the chain's length. Points whose `d` is not finite are never candidates.
///
/// Best-first expansion over the manifold: every point of the cover and every basin floor is
/// a candidate; the lowest candidate not within `distinct` of a chosen one is chosen, and its
/// neighbours one step (1.02 × `distinct`) away in six directions of the null space's plane, projected and
/// valid, become candidates. The chosen set is the M lowest distinct points reachable from the
/// basins, which fills the low-`d` regions before it climbs out of them; its best points then
/// descend to their floor where they stay distinct.
pub fn after_set(
    hp: &HoleProblem,
    before: &[(Vec<f64>, f64)],
    cover: &[Vec<f64>],
    omega: f64,
    m: usize,
    distinct: f64,
    dropped: &mut Dropped,
) -> Vec<(Vec<f64>, f64, Origin)> {
    let wrap = &hp.problem.wrap;
    let origin = |kind, index, d| Origin { kind, index, d, chain: 0 };
    let mut pool: Vec<Point> = before.iter().enumerate().map(|(i, (q, d))| (q.clone(), *d, origin(OriginKind::Before, i, *d))).collect();
    for (j, (q, d)) in cover.iter().zip(hp.d_all(cover, omega)).enumerate() {
        if d.is_finite() {
            pool.push((q.clone(), d, origin(OriginKind::Cover, j, d)));
        } else {
            dropped.no_displacement += 1;
        }
    }
    pool.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut seeds: Vec<Point> = Vec::new();
    for p in &pool {
        if seeds.len() == DESCENT_SEEDS {
            break;
        }
        if seeds.iter().all(|(s, _, _)| wrap.distance(s, &p.0) >= SEED_SPACING) {
            seeds.push(p.clone());
        }
    }
    for (q, d, o) in &seeds {
        pool.extend(descend(hp, q, *d, omega).into_iter().enumerate().map(|(k, (q, d))| (q, d, Origin { chain: o.chain + k + 1, ..*o })));
    }
    let n = hp.problem.robot.dof();
    let mut generated = NearSet::new(wrap, n, 0.5 * distinct);
    for (q, _, _) in &pool {
        generated.insert(q);
    }
    let mut chosen_near = NearSet::new(wrap, n, distinct);
    let mut queue: std::collections::BinaryHeap<Candidate> = pool.into_iter().map(|(q, d, origin)| Candidate { d, q, origin }).collect();
    let step = 1.02 * distinct.max(1e-3);
    let mut chosen: Vec<Point> = Vec::with_capacity(m);
    while chosen.len() < m {
        let Some(Candidate { d, q, origin }) = queue.pop() else { break };
        if chosen_near.any_within(&q) {
            continue;
        }
        let basis = null_basis(hp, &q);
        // Six neighbours at 60° in the null space's plane (hexagonal packing), or ± each basis
        // vector when the null space is not two-dimensional.
        let directions: Vec<nalgebra::DVector<f64>> = if basis.len() == 2 {
            (0..6).map(|k| {
                let a = std::f64::consts::FRAC_PI_3 * k as f64;
                &basis[0] * a.cos() + &basis[1] * a.sin()
            }).collect()
        } else {
            basis.iter().flat_map(|b| [b.clone(), -b]).collect()
        };
        let mut fresh: Vec<Vec<f64>> = Vec::with_capacity(directions.len());
        for direction in directions {
            let trial: Vec<f64> = q.iter().zip(direction.iter()).map(|(qi, di)| qi + step * di).collect();
            // Near a point already generated, a neighbour is dropped whether it collides or
            // not: the collision check comes last.
            if let Ok(qn) = hp.project(&trial)
                && !generated.any_within(&qn)
                && hp.is_free(&qn) {
                    generated.insert(&qn);
                    fresh.push(qn);
                }
        }
        // The new neighbours' d together (the kernel's lanes), queued in the order found.
        let values = hp.d_all(&fresh, omega);
        for (qn, dn) in fresh.into_iter().zip(values) {
            if dn.is_finite() {
                queue.push(Candidate { d: dn, q: qn, origin: Origin { chain: origin.chain + 1, ..origin } });
            } else {
                dropped.no_displacement += 1;
            }
        }
        chosen_near.insert(&q);
        chosen.push((q, d, origin));
    }
    // The lattice samples a basin's floor only to within its spacing: the best points descend
    // to the floor where that keeps them distinct from the rest.
    for k in 0..chosen.len().min(POLISHED) {
        let steps = descend(hp, &chosen[k].0, chosen[k].1, omega);
        let chain = steps.len();
        let Some((q, d)) = steps.into_iter().last() else { continue };
        if chosen.iter().enumerate().all(|(j, (c, _, _))| j == k || wrap.distance(c, &q) > distinct) {
            let origin = Origin { chain: chosen[k].2.chain + chain, ..chosen[k].2 };
            chosen[k] = (q, d, origin);
        }
    }
    chosen
}
