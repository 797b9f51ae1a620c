//! A lower bound on the time of one scalar evaluation of `d` and its gradient by the fixed-size
//! kernel: its operations, counted by running it on counting numbers (the same operations as the
//! `f64` kernel, checked to give its bits), divided by what the core can issue.
//!
//! `cargo run --release --example kernel_bound`
//!
//! The issue model depends on the core, read from CPUID:
//! - Intel Golden Cove / Sapphire Rapids issues scalar double additions, multiplications and FMAs
//!   on three ports (0, 1, 5): `a` additions and `m` multiplications take at least
//!   `(a + m + v) / 3` cycles with `v` divisions and square roots.
//! - AMD Zen 3, 4 and 5 (families 19h and 1Ah) issue additions on two pipes (FP2, FP3) and
//!   multiplications on two others (FP0, FP1): at least `max(a, m) / 2` cycles.
//! - On both, the divider takes `divsd`/`sqrtsd` one per 4 cycles at best: at least `4 v`.
//!
//! The scalar kernel runs the harmonics' systems (their set-up, factorisation and solves) with 4
//! harmonics to an AVX2 register: `⌈h/4⌉` instructions for the operations of `h` harmonics. The
//! second pair of bounds counts them so.
//!
//! The clock is measured with a loop of dependent decrements (one per cycle).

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
    let mut least: Option<(OperationCounts, OperationCounts)> = None;
    for q in &qs {
        let (counts, evaluation) = kernel.operation_counts(q, 70.0);
        assert_eq!(evaluation, kernel.evaluate(q, 70.0), "the counting run gives the kernel's bits");
        let total = |c: &OperationCounts| c.add + c.mul + c.div + c.sqrt;
        if least.is_none_or(|l| total(&counts) < total(&l.0)) {
            least = Some((counts, kernel.harmonic_system_counts(q, 70.0)));
        }
    }
    let (c, systems) = least.unwrap();
    let (add, mul, divider) = (c.add as f64, c.mul as f64, (c.div + c.sqrt) as f64);
    let clock = cycles_per_second();
    println!("operations of one evaluation (the fewest over {} configurations): {c:?}", qs.len());
    println!("clock (dependent decrements): {:.3} GHz", clock / 1e9);
    let core = core();
    // Each core model's bound, in cycles, for `a` additions, `m` multiplications and `v` divider operations.
    let bounds = |a: f64, m: f64, v: f64| [("Intel Golden Cove", ": max((a + m + v) / 3, 4 v)", ((a + m + v) / 3.0).max(4.0 * v)), ("AMD Zen 3–5", ": max(a / 2, m / 2, 4 v)", (a / 2.0).max(m / 2.0).max(4.0 * v))];
    let print = |rows: [(&str, &str, f64); 2], what: &str| {
        for (name, formula, cycles) in rows {
            let here = if name.starts_with(core) { "  <- this processor" } else { "" };
            let formula = if what.is_empty() { formula } else { "" };
            println!("{name}{what}{formula}: {cycles:.0} cycles, {:.3} µs at this clock{here}", cycles / clock * 1e6);
        }
    };
    print(bounds(add, mul, divider), "");
    // The harmonics' systems run with 4 harmonics to an AVX2 register: ⌈h/4⌉ instructions for
    // the h harmonics' operations.
    let h = model.coefficients.len() as f64;
    let share = (h / 4.0).ceil() / h;
    let lanes = |all: u64, of_systems: u64| (all - of_systems) as f64 + of_systems as f64 * share;
    println!("of these, the harmonics' systems (in 4 lanes in the scalar kernel): {systems:?}");
    print(bounds(lanes(c.add, systems.add), lanes(c.mul, systems.mul), lanes(c.div + c.sqrt, systems.div + systems.sqrt)), ", the systems in 4 lanes");
    println!("(sin_cos calls, loads and stores not counted)");
}

/// The first word of the matching bound's name for this processor, from CPUID.
#[cfg(target_arch = "x86_64")]
fn core() -> &'static str {
    // SAFETY: CPUID leaves 0 and 1 exist on every x86-64 processor (newer toolchains call the
    // intrinsic safe, older ones do not).
    #[allow(unused_unsafe)]
    let (vendor, signature) = unsafe { (std::arch::x86_64::__cpuid(0), std::arch::x86_64::__cpuid(1).eax) };
    let family = ((signature >> 8) & 0xf) + if (signature >> 8) & 0xf == 0xf { (signature >> 20) & 0xff } else { 0 };
    match (vendor.ebx, family) {
        (0x6874_7541, 0x19 | 0x1a) => "AMD",   // "Auth": AuthenticAMD
        (0x756e_6547, _) => "Intel",           // "Genu": GenuineIntel
        _ => "unknown",
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn core() -> &'static str {
    "unknown"
}
