//! Configuration selection: one configuration per hole, in a given hole order, minimising the
//! sum of edge weights of the layered graph (one layer per hole, one node per configuration, an
//! optional start configuration as layer 0), exactly, by dynamic programming over the layers.

use rayon::prelude::*;

use crate::model::Wrap;

/// Which edge weight the selection uses (the task's `[plan] edge_cost`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeCostKind {
    /// `‖q_i − q_j‖² + λ/2 (d_i + d_j)`.
    Paper,
    /// `‖q_i − q_j‖ + λ d_i` (the authors' code).
    Authors,
}

impl EdgeCostKind {
    pub fn name(self) -> &'static str {
        match self {
            EdgeCostKind::Paper => "paper",
            EdgeCostKind::Authors => "authors",
        }
    }

    pub fn with_lambda(self, lambda: f64) -> EdgeCost {
        match self {
            EdgeCostKind::Paper => EdgeCost::Paper { lambda },
            EdgeCostKind::Authors => EdgeCost::Authors { lambda },
        }
    }
}

impl std::str::FromStr for EdgeCostKind {
    type Err = String;
    fn from_str(s: &str) -> Result<EdgeCostKind, String> {
        match s {
            "paper" => Ok(EdgeCostKind::Paper),
            "authors" => Ok(EdgeCostKind::Authors),
            other => Err(format!("expected \"paper\" or \"authors\", found \"{other}\"")),
        }
    }
}

/// The edge weight between consecutive configurations (d in millimetres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeCost {
    /// `‖q_i − q_j‖² + λ/2 (d_i + d_j)`.
    Paper { lambda: f64 },
    /// `‖q_i − q_j‖ + λ d_i` (the authors' code).
    Authors { lambda: f64 },
}

impl EdgeCost {
    pub fn weight(&self, qi: &[f64], di_mm: f64, qj: &[f64], dj_mm: f64) -> f64 {
        self.weight_of(qi.iter().zip(qj).map(|(a, b)| (a - b) * (a - b)).sum(), di_mm, dj_mm)
    }

    /// The weight of an edge whose squared joint distance is `squared`.
    pub fn weight_of(&self, squared: f64, di_mm: f64, dj_mm: f64) -> f64 {
        match *self {
            EdgeCost::Paper { lambda } => squared + 0.5 * lambda * (di_mm + dj_mm),
            EdgeCost::Authors { lambda } => squared.sqrt() + lambda * di_mm,
        }
    }
}

/// The chosen index in each layer and the total weight.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    pub indices: Vec<usize>,
    pub cost: f64,
}

/// Minimum-weight path through `layers` (each a list of `(q, d_mm)`), starting at `start`
/// (its `d` is 0) when given. Ties go to the lowest index. Every layer must be non-empty.
pub fn select(layers: &[Vec<(Vec<f64>, f64)>], start: Option<&[f64]>, cost: EdgeCost) -> Selection {
    if layers.is_empty() {
        return Selection { indices: Vec::new(), cost: 0.0 };
    }
    // best[j]: the cheapest path ending at node j of the current layer; parent per layer.
    let mut best: Vec<f64> = match start {
        Some(s) => layers[0].iter().map(|(q, d)| cost.weight(s, 0.0, q, *d)).collect(),
        None => vec![0.0; layers[0].len()],
    };
    let mut parents: Vec<Vec<usize>> = Vec::with_capacity(layers.len());
    parents.push(Vec::new());
    for l in 1..layers.len() {
        let (prev, next) = (&layers[l - 1], &layers[l]);
        let chosen: Vec<(f64, usize)> = match cost {
            // ‖q_i − q_j‖² = |q_i|² − 2 q_i·q_j + |q_j|²: the terms of i are folded into one
            // number, leaving a dot product per edge.
            EdgeCost::Paper { lambda } => {
                let folded: Vec<f64> = prev.iter().zip(&best).map(|((qi, di), b)| b + 0.5 * lambda * di + qi.iter().map(|x| x * x).sum::<f64>()).collect();
                let blocks = Blocks::new(prev, &folded);
                next.par_iter()
                    .map(|(qj, dj)| {
                        let (value, i) = blocks.argmin(qj);
                        (value + qj.iter().map(|x| x * x).sum::<f64>() + 0.5 * lambda * dj, i)
                    })
                    .collect()
            }
            EdgeCost::Authors { .. } => plain_layer(prev, &best, next, &|qi, di, qj, dj| cost.weight(qi, di, qj, dj)),
        };
        best = chosen.iter().map(|c| c.0).collect();
        parents.push(chosen.iter().map(|c| c.1).collect());
    }
    backtrack(&best, &parents)
}

/// For each node of `next`, the cheapest way into it from `prev` (`best`: the cheapest path
/// ending at each node of `prev`) under `weight`, edge by edge; ties go to the lowest index.
fn plain_layer(prev: &[(Vec<f64>, f64)], best: &[f64], next: &[(Vec<f64>, f64)], weight: &(dyn Fn(&[f64], f64, &[f64], f64) -> f64 + Sync)) -> Vec<(f64, usize)> {
    next.par_iter()
        .map(|(qj, dj)| {
            let mut arg = (f64::INFINITY, 0);
            for (i, ((qi, di), b)) in prev.iter().zip(best).enumerate() {
                let c = b + weight(qi, *di, qj, *dj);
                if c < arg.0 {
                    arg = (c, i);
                }
            }
            arg
        })
        .collect()
}

/// The chosen index per layer, from the last layer's cheapest node back through `parents`.
fn backtrack(best: &[f64], parents: &[Vec<usize>]) -> Selection {
    let (mut j, total) = best.iter().enumerate().fold((0, f64::INFINITY), |acc, (j, &c)| if c < acc.1 { (j, c) } else { acc });
    let mut indices = vec![0; parents.len()];
    for l in (0..parents.len()).rev() {
        indices[l] = j;
        if l > 0 {
            j = parents[l][j];
        }
    }
    Selection { indices, cost: total }
}

/// [`select`] for a robot whose joints wrap: each edge's joint distance is taken to the
/// nearest representative of its configurations ([`Wrap::distance_squared`]), by the plain
/// dynamic programme (no dot-product folding). Without wrapping joints it is [`select`].
pub fn select_wrapped(layers: &[Vec<(Vec<f64>, f64)>], start: Option<&[f64]>, cost: EdgeCost, wrap: &Wrap) -> Selection {
    if wrap.is_none() || layers.is_empty() {
        return select(layers, start, cost);
    }
    let weight = |qi: &[f64], di: f64, qj: &[f64], dj: f64| cost.weight_of(wrap.distance_squared(qi, qj), di, dj);
    let mut best: Vec<f64> = match start {
        Some(s) => layers[0].iter().map(|(q, d)| weight(s, 0.0, q, *d)).collect(),
        None => vec![0.0; layers[0].len()],
    };
    let mut parents: Vec<Vec<usize>> = vec![Vec::new()];
    for l in 1..layers.len() {
        let chosen = plain_layer(&layers[l - 1], &best, &layers[l], &weight);
        best = chosen.iter().map(|c| c.0).collect();
        parents.push(chosen.iter().map(|c| c.1).collect());
    }
    backtrack(&best, &parents)
}

/// Lanes of one block of the previous layer.
const LANES: usize = 8;

/// The previous layer for the paper's edge cost, in blocks of `LANES` nodes: per block the
/// folded terms of its nodes (`best_i + λ/2 d_i + ‖q_i‖²`, +∞ for padding) and, joint by joint,
/// `−2 q_i`. For a node `j` of the next layer the sweep over the previous layer is then a run of
/// independent lane-wise multiply-adds and compares, and the memory it reads is contiguous.
struct Blocks {
    dof: usize,
    folded: Vec<[f64; LANES]>,
    coordinates: Vec<[f64; LANES]>,
}

impl Blocks {
    fn new(prev: &[(Vec<f64>, f64)], folded: &[f64]) -> Blocks {
        let dof = prev.first().map_or(0, |p| p.0.len());
        let count = prev.len().div_ceil(LANES);
        let mut blocks = Blocks { dof, folded: vec![[f64::INFINITY; LANES]; count], coordinates: vec![[0.0; LANES]; count * dof] };
        for (i, ((q, _), f)) in prev.iter().zip(folded).enumerate() {
            let (b, lane) = (i / LANES, i % LANES);
            blocks.folded[b][lane] = *f;
            for (k, x) in q.iter().enumerate() {
                blocks.coordinates[b * dof + k][lane] = -2.0 * x;
            }
        }
        blocks
    }

    /// `min_i (folded_i − 2 q_i·q)` and the lowest `i` that attains it.
    fn argmin(&self, q: &[f64]) -> (f64, usize) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked just above.
            return unsafe { self.argmin_avx512(q) };
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.argmin_avx2(q) };
        }
        self.argmin_portable(q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn argmin_avx2(&self, q: &[f64]) -> (f64, usize) {
        self.argmin_portable(q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn argmin_avx512(&self, q: &[f64]) -> (f64, usize) {
        self.argmin_portable(q)
    }

    /// Separate multiplies and adds (never fused), so every instruction set gives the same bits.
    #[inline(always)]
    fn argmin_portable(&self, q: &[f64]) -> (f64, usize) {
        let mut best = [f64::INFINITY; LANES];
        let mut block_of = [0usize; LANES];
        for (b, (folded, coordinates)) in self.folded.iter().zip(self.coordinates.chunks_exact(self.dof.max(1))).enumerate() {
            let mut c = *folded;
            for (column, &x) in coordinates.iter().zip(q) {
                for lane in 0..LANES {
                    c[lane] += column[lane] * x;
                }
            }
            for lane in 0..LANES {
                if c[lane] < best[lane] {
                    best[lane] = c[lane];
                    block_of[lane] = b;
                }
            }
        }
        // Each lane kept its first minimum; the lowest node index among the lanes' minima wins ties.
        let (value, i) = (0..LANES).fold((f64::INFINITY, usize::MAX), |acc, lane| {
            let i = block_of[lane] * LANES + lane;
            if best[lane] < acc.0 || (best[lane] == acc.0 && i < acc.1) { (best[lane], i) } else { acc }
        });
        (value, if value < f64::INFINITY { i } else { 0 })
    }
}

/// The paper's baseline: the minimum-`d` configuration of each layer.
pub fn select_min_displacement(layers: &[Vec<(Vec<f64>, f64)>]) -> Vec<usize> {
    layers.iter().map(|l| l.iter().enumerate().fold((0, f64::INFINITY), |acc, (i, (_, d))| if *d < acc.1 { (i, *d) } else { acc }).0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn layer(rng: &mut rand_chacha::ChaCha8Rng, width: usize) -> Vec<(Vec<f64>, f64)> {
        (0..width).map(|_| ((0..7).map(|_| rng.random_range(-2.8..2.8)).collect(), rng.random_range(0.1..5.0))).collect()
    }

    #[test]
    fn the_vector_sweep_gives_the_bits_of_the_portable_one_and_of_a_plain_loop() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for width in [1, 7, 8, 9, 61, 500] {
            let prev = layer(&mut rng, width);
            let folded: Vec<f64> = (0..width).map(|_| rng.random_range(0.0..50.0)).collect();
            let blocks = Blocks::new(&prev, &folded);
            for (q, _) in layer(&mut rng, 20) {
                let plain = prev.iter().zip(&folded).enumerate().fold((f64::INFINITY, 0), |acc, (i, ((p, _), f))| {
                    let mut c = *f;
                    for (x, y) in p.iter().zip(&q) {
                        c += -2.0 * x * y;
                    }
                    if c < acc.0 { (c, i) } else { acc }
                });
                assert_eq!(blocks.argmin(&q), blocks.argmin_portable(&q));
                assert_eq!(blocks.argmin(&q).1, plain.1);
                assert!((blocks.argmin(&q).0 - plain.0).abs() <= 1e-12 * plain.0.abs().max(1.0));
            }
        }
    }

    #[test]
    fn ties_go_to_the_lowest_index() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        let node = layer(&mut rng, 1).remove(0);
        // Every layer holds the same node 19 times: every path costs the same.
        let layers: Vec<Vec<(Vec<f64>, f64)>> = (0..5).map(|_| vec![node.clone(); 19]).collect();
        let s = select(&layers, Some(&node.0), EdgeCost::Paper { lambda: 10.0 });
        assert_eq!(s.indices, vec![0; 5]);
        // Two copies, lane 3 of the second block and lane 1 of the third, are cheaper by their
        // d: the lower index wins.
        let mut layers = layers;
        layers[2][11].1 -= 0.5;
        layers[2][17].1 -= 0.5;
        assert_eq!(select(&layers, None, EdgeCost::Paper { lambda: 10.0 }).indices, vec![0, 0, 11, 0, 0]);
    }
}
