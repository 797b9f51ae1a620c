//! What timing costs on a plan: per motion its time-optimal duration (velocity and
//! acceleration), the jerk window, the stretch the 1 kHz check asked for, and which limit
//! asked for it; and the whole tour's largest ratio to each limit per joint.
//!
//!     cargo run --release --example timing_report -- PLAN.json

use rivet::timing::{check_positions, StepKind};

fn main() {
    let path = std::env::args().nth(1).expect("usage: timing_report PLAN.json");
    let cell = rivet::Cell::embedded();
    let plan = rivet::Plan::load(std::path::Path::new(&path)).expect("a plan");
    let started = std::time::Instant::now();
    let (trajectory, timing) = cell.time_plan(&plan).expect("timed");
    let seconds = started.elapsed().as_secs_f64();
    let (mut optimal, mut windows, mut stretched) = (0.0, 0.0, 0.0);
    let mut by_kind = std::collections::BTreeMap::new();
    for step in &trajectory.steps {
        let Some(m) = &step.motion else { continue };
        let o = m.optimal_duration();
        optimal += o;
        windows += m.window;
        stretched += m.duration() - (o + m.window);
        let e = by_kind.entry(format!("{:?}", step.kind)).or_insert((0usize, 0.0f64, 0.0f64));
        e.0 += 1;
        e.1 += o;
        e.2 += m.duration() - (o + m.window);
        if step.kind == StepKind::Move && m.scale > 1.01 {
            // Which limit: the check at the unstretched timing.
            let mut unstretched = m.clone();
            unstretched.scale = 1.0;
            let q: Vec<Vec<f64>> = (0..=(unstretched.duration() / 1e-3) as usize).map(|k| unstretched.sample(k as f64 * 1e-3).0).collect();
            let c = check_positions(&q, &trajectory.limits, None);
            let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
            eprintln!("{:?} {}: scale {:.3}; before the stretch velocity {:.3}, acceleration {:.3}, jerk {:.3}", step.kind, step.hole.as_deref().unwrap_or("-"), m.scale, max(&c.velocity), max(&c.acceleration), max(&c.jerk));
        }
    }
    println!("timed in {:.1} ms: tour {:.3} s; motions: optimal {optimal:.3} s, jerk windows {windows:.3} s, stretches {stretched:.3} s", seconds * 1e3, timing.total_s);
    for (k, (n, o, s)) in by_kind {
        println!("  {k}: {n} steps, optimal {o:.3} s, stretched {s:.3} s");
    }
    let max = |v: &[f64]| v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(" ");
    println!("largest ratio per joint at 1 kHz: velocity {}; acceleration {}; jerk {}", max(&timing.check.velocity), max(&timing.check.acceleration), max(&timing.check.jerk));
}
