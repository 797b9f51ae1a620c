//! A lower bound on the time of one scalar evaluation of `d` and its gradient by the fixed-size
//! kernel: its operations, counted by running it on counting numbers (the same operations as the
//! `f64` kernel, checked to give its bits), divided by what the core can issue.
//!
//! `cargo run --release --example kernel_bound`
//!
//! A core of this kind (Intel Golden Cove / Sapphire Rapids) issues scalar double-precision
//! additions, multiplications and FMAs on three ports (0, 1, 5) and divides on one divider
//! (`divsd`/`sqrtsd` one per 4 cycles at best), so that a run of `a` additions and multiplications
//! and `v` divisions and square roots takes at least `max((a + v) / 3, 4 v)` cycles whatever the
//! schedule. The clock is measured with a loop of dependent decrements (one per cycle).

use std::time::Instant;

use rand::SeedableRng;
use rivet::model::panda;
use rivet::vibration::{ImpactKernel, OperationCounts, VibrationSettings};

#[cfg(target_arch = "x86_64")]
fn cycles_per_second() -> f64 {
    let n: u64 = 1_000_000_000;
    let best = (0..5)
        .map(|_| {
            let t = Instant::now();
            // SAFETY: a register-only loop that touches no memory.
            unsafe { std::arch::asm!("2:", "dec {0}", "jnz 2b", inout(reg) n => _, options(nomem, nostack)) };
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    n as f64 / best
}

#[cfg(not(target_arch = "x86_64"))]
fn cycles_per_second() -> f64 {
    panic!("the clock loop is written for x86-64")
}

fn main() {
    let robot = panda("bar_tip").unwrap();
    let model = VibrationSettings::default().resolve(7).unwrap();
    let kernel = ImpactKernel::new(&robot, &model).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut qs: Vec<Vec<f64>> = vec![vec![0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.8]];
    qs.extend((0..64).map(|_| rivet::ik::random_configuration(&robot, &mut rng)));
    let mut least: Option<OperationCounts> = None;
    for q in &qs {
        let (counts, evaluation) = kernel.operation_counts(q, 70.0);
        assert_eq!(evaluation, kernel.evaluate(q, 70.0), "the counting run gives the kernel's bits");
        let total = |c: &OperationCounts| c.add + c.mul + c.div + c.sqrt;
        if least.is_none_or(|l| total(&counts) < total(&l)) {
            least = Some(counts);
        }
    }
    let c = least.unwrap();
    let arithmetic = (c.add + c.mul) as f64;
    let divider = (c.div + c.sqrt) as f64;
    let cycles = ((arithmetic + divider) / 3.0).max(4.0 * divider);
    let clock = cycles_per_second();
    println!("operations of one evaluation (the fewest over {} configurations): {c:?}", qs.len());
    println!("issue bound: max(({arithmetic} + {divider}) / 3, 4 × {divider}) = {cycles:.0} cycles");
    println!("clock (dependent decrements): {:.3} GHz", clock / 1e9);
    println!("lower bound per scalar evaluation: {:.3} µs (sin_cos calls and loads not counted)", cycles / clock * 1e6);
}
