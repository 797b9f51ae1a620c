//! Fast mode's After: cover the hole's self-motion manifold, descend in the task's null space
//! from the best basins, and keep the M lowest-`d` configurations that are pairwise distinct.
//!
//! With the authors' light damping `d` along the (2-D, for a 7-axis arm) manifold has sharp
//! resonance spikes and many basins, so descent from each random start stays in its basin. The
//! cover (the Before population and as many extra projected starts) finds the low basins;
//! projected-gradient descent (`Δq = −N ∇d`, re-projected onto the task, accepted only when
//! valid and lower) reaches their floors; the M lowest distinct points of everything visited
//! are the After set.

use super::library::Dropped;
use super::problem::HoleProblem;

/// Seeds descended per hole and ω.
const DESCENT_SEEDS: usize = 12;
/// Minimum joint-space distance between descent seeds (rad).
const SEED_SPACING: f64 = 0.5;
const DESCENT_ITERATIONS: usize = 40;
/// The best After points descended to their basin's floor at the end.
const POLISHED: usize = 12;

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

/// A candidate in the best-first expansion, ordered by `d` (lowest first).
struct Candidate {
    d: f64,
    q: Vec<f64>,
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

/// The After set: `(q, d, before_index)` for up to `m` distinct configurations, each paired
/// with a Before entry whose `d` is at least its own.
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
) -> Vec<(Vec<f64>, f64, usize)> {
    let mut pool: Vec<(Vec<f64>, f64)> = before.to_vec();
    pool.extend(cover.iter().map(|q| (q.clone(), hp.d(q, omega))));
    pool.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut seeds: Vec<(Vec<f64>, f64)> = Vec::new();
    for (q, d) in &pool {
        if seeds.len() == DESCENT_SEEDS {
            break;
        }
        if seeds.iter().all(|(s, _)| distance(s, q) >= SEED_SPACING) {
            seeds.push((q.clone(), *d));
        }
    }
    for (q, d) in &seeds {
        pool.extend(descend(hp, q, *d, omega));
    }
    let mut generated: Vec<Vec<f64>> = pool.iter().map(|(q, _)| q.clone()).collect();
    let mut queue: std::collections::BinaryHeap<Candidate> = pool.into_iter().map(|(q, d)| Candidate { d, q }).collect();
    let step = 1.02 * distinct.max(1e-3);
    let mut chosen: Vec<(Vec<f64>, f64)> = Vec::with_capacity(m);
    while chosen.len() < m {
        let Some(Candidate { d, q }) = queue.pop() else { break };
        if chosen.iter().any(|(c, _)| distance(c, &q) <= distinct) {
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
        for direction in directions {
            {
                let trial: Vec<f64> = q.iter().zip(direction.iter()).map(|(qi, di)| qi + step * di).collect();
                if let Ok(qn) = hp.accept(&trial)
                    && generated.iter().all(|g| distance(g, &qn) > 0.5 * distinct) {
                        let dn = hp.d(&qn, omega);
                        generated.push(qn.clone());
                        queue.push(Candidate { d: dn, q: qn });
                    }
            }
        }
        chosen.push((q, d));
    }
    // The lattice samples a basin's floor only to within its spacing: the best points descend
    // to the floor where that keeps them distinct from the rest.
    for k in 0..chosen.len().min(POLISHED) {
        let Some((q, d)) = descend(hp, &chosen[k].0, chosen[k].1, omega).pop() else { continue };
        if chosen.iter().enumerate().all(|(j, (c, _))| j == k || distance(c, &q) > distinct) {
            chosen[k] = (q, d);
        }
    }
    // Pair the k-th best After with the k-th of the worst `chosen.len()` Befores.
    let mut order: Vec<usize> = (0..before.len()).collect();
    order.sort_by(|&a, &b| before[a].1.total_cmp(&before[b].1));
    let offset = before.len().saturating_sub(chosen.len());
    let mut out: Vec<(Vec<f64>, f64, usize)> = Vec::with_capacity(chosen.len());
    for (k, (q, d)) in chosen.into_iter().enumerate() {
        let Some(&b) = order.get(offset + k) else { break };
        if d <= before[b].1 {
            out.push((q, d, b));
        } else if out.iter().all(|(c, _, _)| distance(c, &before[b].0) > distinct) {
            out.push((before[b].0.clone(), before[b].1, b));
        } else {
            dropped.duplicate += 1;
        }
    }
    out
}
