//! "Is any point of this set within `r` of `q`?" for the optimiser's distinctness tests,
//! answered from a grid instead of a scan of every point.
//!
//! The grid's cells are `r` wide along up to three joints that do not wrap. A point within `r`
//! of `q` (the distance taken modulo whole turns on wrapping joints) is within `r` of it along
//! each of those joints, so it lies in one of the 3^k cells around `q`'s: only their points are
//! measured, with the same distance as a scan. The answer is the scan's.

use rustc_hash::FxHashMap;

use crate::model::Wrap;

/// Grid joints at most.
const GRID_JOINTS: usize = 3;

pub struct NearSet<'a> {
    wrap: &'a Wrap,
    r: f64,
    /// The joints the grid is laid over.
    joints: Vec<usize>,
    /// Keyed by Fx hashing: lookups only (no answer depends on the map's order), 27 per query.
    cells: FxHashMap<[i64; GRID_JOINTS], Vec<usize>>,
    points: Vec<Vec<f64>>,
}

impl<'a> NearSet<'a> {
    /// An empty set for queries at radius `r` (≥ 0) in an `n`-joint space.
    pub fn new(wrap: &'a Wrap, n: usize, r: f64) -> NearSet<'a> {
        let joints = (0..n).filter(|&i| !wrap.wraps(i)).take(GRID_JOINTS).collect();
        NearSet { wrap, r, joints, cells: FxHashMap::default(), points: Vec::new() }
    }

    fn cell(&self, q: &[f64]) -> [i64; GRID_JOINTS] {
        let width = self.r.max(1e-9);
        let mut key = [0; GRID_JOINTS];
        for (k, &j) in self.joints.iter().enumerate() {
            key[k] = (q[j] / width).floor() as i64;
        }
        key
    }

    pub fn insert(&mut self, q: &[f64]) {
        let key = self.cell(q);
        self.cells.entry(key).or_default().push(self.points.len());
        self.points.push(q.to_vec());
    }

    /// Whether `p` is within `r` of `q`, as [`NearSet::any_within`] measures it.
    pub fn is_within(&self, p: &[f64], q: &[f64]) -> bool {
        self.wrap.distance(p, q) <= self.r
    }

    /// Whether a point of the set is within `r` of `q` (distance ≤ r).
    pub fn any_within(&self, q: &[f64]) -> bool {
        let centre = self.cell(q);
        let k = self.joints.len();
        (0..3usize.pow(k as u32)).any(|code| {
            let mut key = centre;
            let mut rest = code;
            for slot in key.iter_mut().take(k) {
                *slot += (rest % 3) as i64 - 1;
                rest /= 3;
            }
            self.cells.get(&key).is_some_and(|members| members.iter().any(|&i| self.wrap.distance(&self.points[i], q) <= self.r))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_grid_answers_as_a_scan_of_every_point() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let wrap = Wrap::of(&robot);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for r in [0.0, 0.05, 0.1, 0.3] {
            let mut set = NearSet::new(&wrap, 7, r);
            let mut points: Vec<Vec<f64>> = Vec::new();
            let (mut near, mut far) = (0, 0);
            for step in 0..3000 {
                // Points clustered along a curve, so that many queries fall near the limit.
                let t = rng.random_range(0.0..1.0f64);
                let mut q: Vec<f64> = (0..7).map(|j| (t * (j + 1) as f64).sin() + rng.random_range(-0.15..0.15)).collect();
                // Now and then a point of the set again, or one `r` from it along a grid joint
                // (across a cell's face): the answers at the edge of the radius.
                if step % 7 == 3 && !points.is_empty() {
                    q = points[rng.random_range(0..points.len())].clone();
                    if step % 2 == 1 {
                        let j = set.joints[rng.random_range(0..set.joints.len())];
                        q[j] += if rng.random_bool(0.5) { r } else { -r };
                    }
                }
                let scan = points.iter().any(|p| wrap.distance(p, &q) <= r);
                assert_eq!(set.any_within(&q), scan, "r = {r}, step {step}");
                if scan { near += 1 } else { far += 1 }
                if step % 2 == 0 {
                    set.insert(&q);
                    points.push(q);
                }
            }
            assert!(far > 0 && near > 100, "r = {r}: {near} near, {far} far");
        }
    }
}
