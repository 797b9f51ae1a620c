//! Writes the default tour's motions for an outside reference: per motion between standoffs,
//! the blended path sampled every 0.002 rad of its parameter (s, q), the limits, and rivet's
//! time-optimal duration under velocity and acceleration alone (no jerk window, no stretch).
//! `examples/toppra_compare.py` times the same paths with TOPP-RA.
//!
//!     cargo run --release --example timing_paths -- PLAN.json OUT.json

use rivet::timing::{blended, time_path, Limits};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        eprintln!("usage: timing_paths PLAN.json OUT.json");
        std::process::exit(2);
    }
    let cell = rivet::Cell::embedded();
    let plan = rivet::Plan::load(std::path::Path::new(&args[1])).expect("a plan");
    let limits = cell.limits().expect("limits");
    let no_jerk = Limits { jerk: vec![f64::INFINITY; limits.jerk.len()], ..limits.clone() };
    let options = cell.timing_options();
    let mut motions = Vec::new();
    let started = std::time::Instant::now();
    for seg in &plan.segments {
        for path in blended(&seg.motion, options.blend_deviation, 2.9, &|_| 1.0) {
            let timed = time_path(path.clone(), &no_jerk, f64::INFINITY, &options).expect("timed");
            let len = path.length();
            let n = ((len / 0.002).ceil() as usize).max(2);
            let samples: Vec<(f64, Vec<f64>)> = (0..=n).map(|k| {
                let s = len * k as f64 / n as f64;
                (s, path.eval(s).0)
            }).collect();
            motions.push(serde_json::json!({
                "from": seg.from, "to": seg.to, "length": len,
                "s": samples.iter().map(|x| x.0).collect::<Vec<_>>(),
                "q": samples.iter().map(|x| x.1.clone()).collect::<Vec<_>>(),
                "rivet_s": timed.optimal_duration(),
            }));
        }
    }
    eprintln!("{} motions timed in {:.1} ms", motions.len(), started.elapsed().as_secs_f64() * 1e3);
    let doc = serde_json::json!({"velocity": limits.velocity, "acceleration": limits.acceleration, "motions": motions});
    std::fs::write(&args[2], serde_json::to_string(&doc).unwrap()).expect("write");
}
