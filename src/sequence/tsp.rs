//! The shortest open path through points (free ends, or a fixed first point): a greedy
//! nearest-neighbour start, then 2-opt and Or-opt moves with neighbour lists to a local
//! optimum, then seeded double-bridge kicks that are kept when they shorten the path
//! (iterated local search) for a fixed number of rounds, so the result is deterministic.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn tour_length(points: &[Vector3<f64>], order: &[usize]) -> f64 {
    order.windows(2).map(|w| (points[w[0]] - points[w[1]]).norm()).sum()
}

fn neighbours(points: &[Vector3<f64>], k: usize) -> Vec<Vec<usize>> {
    (0..points.len())
        .map(|i| {
            let mut others: Vec<usize> = (0..points.len()).filter(|&j| j != i).collect();
            others.sort_by(|&a, &b| (points[a] - points[i]).norm_squared().total_cmp(&(points[b] - points[i]).norm_squared()));
            others.truncate(k);
            others
        })
        .collect()
}

/// 2-opt and Or-opt on an open path until no move improves it; `fixed_first` keeps the first
/// point in place.
fn local_search(points: &[Vector3<f64>], order: &mut Vec<usize>, near: &[Vec<usize>], fixed_first: bool) {
    let n = order.len();
    let dist = |a: usize, b: usize| (points[a] - points[b]).norm();
    let mut position = vec![0; points.len()];
    let mut improved = true;
    while improved {
        improved = false;
        for (p, &c) in order.iter().enumerate() {
            position[c] = p;
        }
        // 2-opt: reverse order[i..=j]; edges (i−1, i) and (j, j+1) become (i−1, j), (i, j+1).
        'two_opt: for i in 0..n {
            if fixed_first && i == 0 {
                continue;
            }
            for &c in &near[order[i]] {
                let j = position[c];
                if j <= i {
                    continue;
                }
                let before = if i > 0 { dist(order[i - 1], order[i]) } else { 0.0 } + if j + 1 < n { dist(order[j], order[j + 1]) } else { 0.0 };
                let after = if i > 0 { dist(order[i - 1], order[j]) } else { 0.0 } + if j + 1 < n { dist(order[i], order[j + 1]) } else { 0.0 };
                if after < before - 1e-12 {
                    order[i..=j].reverse();
                    improved = true;
                    break 'two_opt;
                }
            }
            // Reversing the tail (free end) toward a near point: i..n−1.
            if i > 0 && dist(order[i - 1], order[n - 1]) < dist(order[i - 1], order[i]) - 1e-12 {
                order[i..].reverse();
                improved = true;
                break 'two_opt;
            }
        }
        if improved {
            continue;
        }
        // Or-opt: move a segment of 1–3 points (maybe reversed) next to a near point.
        'or_opt: for len in 1..=3usize {
            for i in 0..n.saturating_sub(len - 1) {
                if fixed_first && i == 0 {
                    continue;
                }
                let j = i + len - 1;
                let removed_gain = if i > 0 { dist(order[i - 1], order[i]) } else { 0.0 } + if j + 1 < n { dist(order[j], order[j + 1]) } else { 0.0 }
                    - if i > 0 && j + 1 < n { dist(order[i - 1], order[j + 1]) } else { 0.0 };
                let segment: Vec<usize> = order[i..=j].to_vec();
                let rest: Vec<usize> = order[..i].iter().chain(&order[j + 1..]).copied().collect();
                for &c in near[segment[0]].iter().chain(&near[segment[len - 1]]) {
                    let Some(k) = rest.iter().position(|&r| r == c) else { continue };
                    // Insert between rest[k] and rest[k + 1] (or at an end), either way round.
                    for insert_at in [k, k + 1] {
                        if fixed_first && insert_at == 0 {
                            continue;
                        }
                        let left = insert_at.checked_sub(1).map(|x| rest[x]);
                        let right = rest.get(insert_at).copied();
                        let base = match (left, right) {
                            (Some(a), Some(b)) => dist(a, b),
                            _ => 0.0,
                        };
                        for reversed in [false, true] {
                            let (first, last) = if reversed { (segment[len - 1], segment[0]) } else { (segment[0], segment[len - 1]) };
                            let added = left.map_or(0.0, |a| dist(a, first)) + right.map_or(0.0, |b| dist(last, b)) - base;
                            if added < removed_gain - 1e-12 {
                                let mut seg = segment.clone();
                                if reversed {
                                    seg.reverse();
                                }
                                let mut next = rest[..insert_at].to_vec();
                                next.extend(seg);
                                next.extend(&rest[insert_at..]);
                                *order = next;
                                improved = true;
                                break 'or_opt;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// An open path through `points`; with `first`, it starts there. `kicks` rounds of iterated
/// local search (seeded).
pub fn open_tour(points: &[Vector3<f64>], first: Option<usize>, kicks: usize, seed: u64) -> Vec<usize> {
    let n = points.len();
    if n <= 1 {
        return (0..n).collect();
    }
    let near = neighbours(points, 10.min(n - 1));
    // Greedy nearest neighbour from the given start, or from each end candidate 0.
    let mut order = Vec::with_capacity(n);
    let mut used = vec![false; n];
    let mut current = first.unwrap_or(0);
    used[current] = true;
    order.push(current);
    for _ in 1..n {
        let next = (0..n).filter(|&j| !used[j]).min_by(|&a, &b| (points[a] - points[current]).norm().total_cmp(&(points[b] - points[current]).norm())).unwrap();
        used[next] = true;
        order.push(next);
        current = next;
    }
    let fixed = first.is_some();
    local_search(points, &mut order, &near, fixed);
    let mut best_length = tour_length(points, &order);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..kicks {
        if n < 8 {
            break;
        }
        // Double bridge on the open path: A B C D → A C B D.
        let lo = if fixed { 1 } else { 0 };
        let mut cuts: Vec<usize> = (0..3).map(|_| rng.random_range(lo + 1..n)).collect();
        cuts.sort();
        cuts.dedup();
        if cuts.len() < 3 {
            continue;
        }
        let (a, b, c) = (cuts[0], cuts[1], cuts[2]);
        let mut candidate: Vec<usize> = order[..a].to_vec();
        candidate.extend(&order[b..c]);
        candidate.extend(&order[a..b]);
        candidate.extend(&order[c..]);
        local_search(points, &mut candidate, &near, fixed);
        let length = tour_length(points, &candidate);
        if length < best_length - 1e-12 {
            best_length = length;
            order = candidate;
        }
    }
    order
}
