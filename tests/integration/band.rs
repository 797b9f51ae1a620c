//! The band metric (`[vibration] omega_band`) against brute force over ω' with a slow twin of
//! the model (nalgebra's complex LU, nothing shared with the fast path beyond J and M), and its
//! gradient against finite differences.

use crate::common;

use common::{libfranka_six_rows, random_configurations, twin_phasors, twin_x};
use rivet::model::panda;
use rivet::vibration::{band_gradient, band_value, Gains, Metric, VibrationSettings};

/// `‖x(0)‖` at fundamental ω, by the slow twin.
fn twin_impact(settings: &VibrationSettings, q: &[f64], omega: f64) -> f64 {
    twin_x(&twin_phasors(settings, q, omega), 0.0).norm()
}

/// The brute force: 2 000 uniform samples of the band, then around the best few a dense local
/// scan (the needles are 1e-4 wide).
fn brute_force(settings: &VibrationSettings, q: &[f64], omega: f64, band: f64) -> (f64, f64) {
    let (lo, hi) = (omega * (1.0 - band), omega * (1.0 + band));
    let samples = 2000;
    let grid: Vec<(f64, f64)> = (0..=samples).map(|i| lo + (hi - lo) * i as f64 / samples as f64).map(|w| (twin_impact(settings, q, w), w)).collect();
    let coarse = grid.iter().copied().fold((0.0, lo), |a, b| if b.0 > a.0 { b } else { a });
    let mut sorted = grid.clone();
    sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut best = coarse;
    for &(_, w) in sorted.iter().take(6) {
        let step = (hi - lo) / samples as f64;
        for i in 0..=1500 {
            let x = (w - step + 2.0 * step * i as f64 / 1500.0).clamp(lo, hi);
            let v = twin_impact(settings, q, x);
            if v > best.0 {
                best = (v, x);
            }
        }
    }
    (coarse.0, best.0)
}

fn check(settings: VibrationSettings, seed: u64, count: usize) {
    let robot = panda("bar_tip").unwrap();
    let model = settings.resolve(7).unwrap();
    let mut above_nominal = 0;
    for q in random_configurations(&robot, count, seed) {
        for omega in [70.0, 100.0, 150.0] {
            let band = band_value(&robot, &model, &q, omega, 0.05, Metric::Impact).unwrap();
            let (coarse, dense) = brute_force(&settings, &q, omega, 0.05);
            let nominal = twin_impact(&settings, &q, omega);
            assert!((band.nominal - nominal).abs() <= 1e-10 * nominal, "nominal {} vs twin {nominal}", band.nominal);
            // Never below what the brute force finds, and what it reports is attained.
            assert!(band.value >= coarse * (1.0 - 1e-10), "band {} below 2 000 samples' {coarse}", band.value);
            assert!(band.value >= dense * (1.0 - 1e-9), "band {} below the dense scan's {dense} (q {q:?}, ω {omega})", band.value);
            let at = twin_impact(&settings, &q, band.worst_omega);
            assert!((at - band.value).abs() <= 1e-10 * band.value, "d at the worst ω' {} is {at}, band says {}", band.worst_omega, band.value);
            assert!(band.worst_omega >= omega * 0.95 - 1e-12 && band.worst_omega <= omega * 1.05 + 1e-12);
            assert!(band.sensitivity() >= 1.0);
            above_nominal += (band.value > 1.001 * nominal) as usize;
        }
    }
    // The band must matter somewhere, or the test proves nothing.
    assert!(above_nominal > 0);
}

#[test]
fn the_band_metric_is_the_maximum_over_the_band_proportional_damping() {
    check(VibrationSettings::default(), 11, 6);
}

#[test]
fn the_band_metric_is_the_maximum_over_the_band_other_damping() {
    let light = VibrationSettings { damping: Gains::PerJoint(vec![0.06, 0.05, 0.07, 0.06, 0.04, 0.06, 0.08]), ..Default::default() };
    check(light, 12, 3);
    check(VibrationSettings { rows: 6, ..libfranka_six_rows() }, 13, 2);
}

#[test]
fn band_zero_is_the_plain_metric() {
    let robot = panda("bar_tip").unwrap();
    let model = VibrationSettings::default().resolve(7).unwrap();
    for q in random_configurations(&robot, 5, 14) {
        let b = band_value(&robot, &model, &q, 70.0, 0.0, Metric::Impact).unwrap();
        let plain = rivet::vibration::displacement_gradient(&robot, &model, &q, 70.0, Metric::Impact).unwrap();
        assert_eq!(b.value.to_bits(), plain.value.to_bits());
        let (g, w) = band_gradient(&robot, &model, &q, 70.0, 0.0, Metric::Impact).unwrap();
        assert_eq!((g.value.to_bits(), w), (plain.value.to_bits(), 70.0));
    }
}

/// The gradient at the maximiser against central differences of the band value (where the
/// worst ω' does not jump to another needle within the step).
#[test]
fn the_band_gradient_matches_finite_differences() {
    let robot = panda("bar_tip").unwrap();
    for settings in [VibrationSettings::default(), libfranka_six_rows()] {
        let model = settings.resolve(7).unwrap();
        for metric in [Metric::Impact, Metric::Peak] {
            let mut checked = 0;
            for q in random_configurations(&robot, 12, 15) {
                let omega = 100.0;
                let (g, w) = band_gradient(&robot, &model, &q, omega, 0.05, metric).unwrap();
                let value = |x: &[f64]| band_value(&robot, &model, x, omega, 0.05, metric).unwrap();
                assert_eq!(value(&q).value.to_bits(), g.value.to_bits(), "value and gradient paths agree");
                let h = 1e-7;
                let mut fd = Vec::new();
                let mut stable = true;
                for m in 0..7 {
                    let (mut plus, mut minus) = (q.clone(), q.clone());
                    plus[m] += h;
                    minus[m] -= h;
                    let (p, n) = (value(&plus), value(&minus));
                    stable &= (p.worst_omega - w).abs() < 1e-3 * w && (n.worst_omega - w).abs() < 1e-3 * w;
                    fd.push((p.value - n.value) / (2.0 * h));
                }
                if !stable {
                    continue;
                }
                checked += 1;
                let scale = fd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let worst = g.gradient.iter().zip(&fd).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                // The peak metric's value is a maximum over the period too: where two instants
                // of the period tie, the band's maximiser sits on a kink, and differences see
                // a mix of the two sides.
                let tol = if metric == Metric::Impact { 2e-5 } else { 1e-4 };
                assert!(worst <= tol * scale, "{metric:?}: gradient {:?} vs differences {fd:?} (worst ω' {w})", g.gradient.as_slice());
            }
            assert!(checked >= 6, "{metric:?}: only {checked} configurations with a stable maximiser");
        }
    }
}

