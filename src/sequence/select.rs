//! Configuration selection: one configuration per hole, in a given hole order, minimising the
//! sum of edge weights of the layered graph (one layer per hole, one node per configuration, an
//! optional start configuration as layer 0), exactly, by dynamic programming over the layers.

use rayon::prelude::*;

/// The edge weight between consecutive configurations (d in millimetres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeCost {
    /// `‖q_i − q_j‖² + λ/2 (d_i + d_j)` (SPEC §4).
    Paper { lambda: f64 },
    /// `‖q_i − q_j‖ + λ d_i` (the authors' code).
    Authors { lambda: f64 },
}

impl EdgeCost {
    pub fn weight(&self, qi: &[f64], di_mm: f64, qj: &[f64], dj_mm: f64) -> f64 {
        let squared: f64 = qi.iter().zip(qj).map(|(a, b)| (a - b) * (a - b)).sum();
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
                // The previous layer by joint (one column per joint), so that the sweep over its
                // nodes is a run of independent multiply-adds.
                let n = prev.first().map_or(0, |p| p.0.len());
                let columns: Vec<Vec<f64>> = (0..n).map(|k| prev.iter().map(|(q, _)| -2.0 * q[k]).collect()).collect();
                next.par_iter()
                    .map(|(qj, dj)| {
                        let mut c = folded.clone();
                        for (column, &x) in columns.iter().zip(qj) {
                            for (ci, v) in c.iter_mut().zip(column) {
                                *ci += v * x;
                            }
                        }
                        let arg = c.iter().enumerate().fold((f64::INFINITY, 0), |acc, (i, &v)| if v < acc.0 { (v, i) } else { acc });
                        (arg.0 + qj.iter().map(|x| x * x).sum::<f64>() + 0.5 * lambda * dj, arg.1)
                    })
                    .collect()
            }
            EdgeCost::Authors { .. } => next
                .par_iter()
                .map(|(qj, dj)| {
                    let mut arg = (f64::INFINITY, 0);
                    for (i, ((qi, di), b)) in prev.iter().zip(&best).enumerate() {
                        let c = b + cost.weight(qi, *di, qj, *dj);
                        if c < arg.0 {
                            arg = (c, i);
                        }
                    }
                    arg
                })
                .collect(),
        };
        best = chosen.iter().map(|c| c.0).collect();
        parents.push(chosen.iter().map(|c| c.1).collect());
    }
    let (mut j, total) = best.iter().enumerate().fold((0, f64::INFINITY), |acc, (j, &c)| if c < acc.1 { (j, c) } else { acc });
    let mut indices = vec![0; layers.len()];
    for l in (0..layers.len()).rev() {
        indices[l] = j;
        if l > 0 {
            j = parents[l][j];
        }
    }
    Selection { indices, cost: total }
}

/// The paper's baseline: the minimum-`d` configuration of each layer.
pub fn select_min_displacement(layers: &[Vec<(Vec<f64>, f64)>]) -> Vec<usize> {
    layers.iter().map(|l| l.iter().enumerate().fold((0, f64::INFINITY), |acc, (i, (_, d))| if *d < acc.1 { (i, *d) } else { acc }).0).collect()
}
