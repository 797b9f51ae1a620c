//! Helpers shared by the integration tests.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rivet::model::Robot;

/// `count` seeded configurations uniform within the limits (continuous joints in ±π).
pub fn random_configurations(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            robot
                .joints
                .iter()
                .map(|j| {
                    let (lo, hi) = if j.lower.is_finite() { (j.lower, j.upper) } else { (-std::f64::consts::PI, std::f64::consts::PI) };
                    rng.random_range(lo..=hi)
                })
                .collect()
        })
        .collect()
}

/// Central difference of a vector-valued `f` along joint `m`.
pub fn central_difference(f: &dyn Fn(&[f64]) -> Vec<f64>, q: &[f64], m: usize, h: f64) -> Vec<f64> {
    let mut plus = q.to_vec();
    let mut minus = q.to_vec();
    plus[m] += h;
    minus[m] -= h;
    f(&plus).iter().zip(f(&minus)).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

/// Asserts `|a − b|_∞ ≤ tol · max(|b|_∞, floor)`.
pub fn assert_close(what: &str, ours: &[f64], reference: &[f64], tol: f64, floor: f64) {
    assert_eq!(ours.len(), reference.len(), "{what}: length");
    let scale = reference.iter().fold(floor, |m, v| m.max(v.abs()));
    let worst = ours.iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst <= tol * scale, "{what}: max error {worst:e} > {tol:e} × {scale:e}\nours {ours:?}\nref  {reference:?}");
}
