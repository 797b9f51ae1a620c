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
            let by_distance = |a: &usize, b: &usize| (points[*a] - points[i]).norm_squared().total_cmp(&(points[*b] - points[i]).norm_squared()).then(a.cmp(b));
            // The k nearest in linear time, then sorted (ties by index: the same list as a
            // full sort's).
            if k < others.len() {
                others.select_nth_unstable_by(k, by_distance);
                others.truncate(k);
            }
            others.sort_by(by_distance);
            others
        })
        .collect()
}

/// The working state of the local search: the order, each point's position in it, and a
/// queue of points whose neighbourhood may hold an improving move ("don't-look bits").
struct Search<'a> {
    points: &'a [Vector3<f64>],
    near: &'a [Vec<usize>],
    order: Vec<usize>,
    position: Vec<usize>,
    fixed_first: bool,
    queue: std::collections::VecDeque<usize>,
    queued: Vec<bool>,
}

impl Search<'_> {
    fn dist(&self, a: usize, b: usize) -> f64 {
        (self.points[a] - self.points[b]).norm()
    }

    fn at(&self, p: isize) -> Option<usize> {
        (p >= 0 && (p as usize) < self.order.len()).then(|| self.order[p as usize])
    }

    fn push(&mut self, c: usize) {
        if !self.queued[c] {
            self.queued[c] = true;
            self.queue.push_back(c);
        }
    }

    /// Reverses `order[i..=j]` and wakes the points at the changed edges.
    fn reverse(&mut self, i: usize, j: usize) {
        self.order[i..=j].reverse();
        for p in i..=j {
            self.position[self.order[p]] = p;
        }
        for p in [i as isize - 1, i as isize, j as isize, j as isize + 1] {
            if let Some(c) = self.at(p) {
                self.push(c);
            }
        }
    }

    fn edge(&self, a: Option<usize>, b: Option<usize>) -> f64 {
        match (a, b) {
            (Some(a), Some(b)) => self.dist(a, b),
            _ => 0.0,
        }
    }

    /// 2-opt moves that make `c`–`t` an edge, `t` a near point of `c`.
    fn two_opt(&mut self, c: usize) -> bool {
        let n = self.order.len() as isize;
        for k in 0..self.near[c].len() {
            let t = self.near[c][k];
            let (pc, pt) = (self.position[c] as isize, self.position[t] as isize);
            // Successor form: reverse (min+1 ..= max) joins c–t and their successors.
            let (lo, hi) = (pc.min(pt), pc.max(pt));
            if lo + 1 < n {
                let (a, b) = (self.order[lo as usize], self.order[hi as usize]);
                let (sa, sb) = (self.at(lo + 1), self.at(hi + 1));
                let delta = self.dist(a, b) + self.edge(sa, sb) - self.edge(Some(a), sa) - self.edge(Some(b), sb);
                if delta < -1e-12 && lo < hi {
                    self.reverse((lo + 1) as usize, hi as usize);
                    return true;
                }
            }
            // Predecessor form: reverse (min ..= max−1) joins c–t and their predecessors.
            if hi >= 1 && !(self.fixed_first && lo == 0) {
                let (a, b) = (self.order[lo as usize], self.order[hi as usize]);
                let (pa, pb) = (self.at(lo - 1), self.at(hi - 1));
                let delta = self.dist(a, b) + self.edge(pa, pb) - self.edge(pa, Some(a)) - self.edge(pb, Some(b));
                if delta < -1e-12 && lo < hi {
                    self.reverse(lo as usize, (hi - 1) as usize);
                    return true;
                }
            }
        }
        false
    }

    /// Or-opt: move the segment of 1–3 points starting at `c` (either way round) next to a near
    /// point of one of its ends.
    fn or_opt(&mut self, c: usize) -> bool {
        let n = self.order.len();
        for len in 1..=3usize {
            let i = self.position[c];
            if i + len > n || (self.fixed_first && i == 0) {
                continue;
            }
            let j = i + len - 1;
            let (before, after) = (self.at(i as isize - 1), self.at(j as isize + 1));
            let (first, last) = (self.order[i], self.order[j]);
            let gain = self.edge(before, Some(first)) + self.edge(Some(last), after) - self.edge(before, after);
            let ends = [first, last];
            for &end in &ends {
                for k in 0..self.near[end].len() {
                    let t = self.near[end][k];
                    let pt = self.position[t];
                    if pt >= i && pt <= j {
                        continue;
                    }
                    // Insert between t and its neighbour on either side.
                    for side in [-1isize, 1] {
                        let other = self.at(pt as isize + side);
                        if other.is_some_and(|o| self.position[o] >= i && self.position[o] <= j) {
                            continue;
                        }
                        let (left, right) = if side == 1 { (Some(t), other) } else { (other, Some(t)) };
                        if self.fixed_first && left.is_none() {
                            continue;
                        }
                        let base = self.edge(left, right);
                        for reversed in [false, true] {
                            let (x, y) = if reversed { (last, first) } else { (first, last) };
                            let added = self.edge(left, Some(x)) + self.edge(Some(y), right) - base;
                            if added < gain - 1e-12 {
                                let mut segment: Vec<usize> = self.order[i..=j].to_vec();
                                if reversed {
                                    segment.reverse();
                                }
                                let mut rest: Vec<usize> = self.order[..i].iter().chain(&self.order[j + 1..]).copied().collect();
                                let at = match (left, right) {
                                    (Some(l), _) => rest.iter().position(|&r| r == l).unwrap() + 1,
                                    (None, _) => 0,
                                };
                                let tail = rest.split_off(at);
                                rest.extend(segment);
                                rest.extend(tail);
                                self.order = rest;
                                for (p, &q) in self.order.iter().enumerate() {
                                    self.position[q] = p;
                                }
                                for w in [before, after, left, right, Some(first), Some(last)].into_iter().flatten() {
                                    self.push(w);
                                }
                                return true;
                            }
                        }
                    }
                }
            }
        }
        false
    }
}

/// 2-opt and Or-opt on an open path until no move improves it; `fixed_first` keeps the first
/// point in place. `wake` lists the points to look at first (all when empty).
fn local_search(points: &[Vector3<f64>], order: &mut Vec<usize>, near: &[Vec<usize>], fixed_first: bool, wake: &[usize]) {
    let mut position = vec![0; points.len()];
    for (p, &c) in order.iter().enumerate() {
        position[c] = p;
    }
    let mut search = Search {
        points,
        near,
        order: std::mem::take(order),
        position,
        fixed_first,
        queue: std::collections::VecDeque::new(),
        queued: vec![false; points.len()],
    };
    let initial: Vec<usize> = if wake.is_empty() { search.order.clone() } else { wake.to_vec() };
    for c in initial {
        search.push(c);
    }
    while let Some(c) = search.queue.pop_front() {
        search.queued[c] = false;
        if search.two_opt(c) || search.or_opt(c) {
            search.push(c);
        }
    }
    *order = search.order;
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
    local_search(points, &mut order, &near, fixed, &[]);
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
        let wake: Vec<usize> = [a - 1, a, b - 1, b, c - 1, c].iter().filter_map(|&p| candidate.get(p).copied()).collect();
        local_search(points, &mut candidate, &near, fixed, &wake);
        let length = tour_length(points, &candidate);
        if length < best_length - 1e-12 {
            best_length = length;
            order = candidate;
        }
    }
    order
}
