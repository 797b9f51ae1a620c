//! Timing the default tour: the whole `Cell::time_plan` (blends certified by the final
//! validation, time-optimal parametrisation of every motion, approach and retreat lines, the
//! 1 kHz check), and the parametrisation alone. Setup: the default cell's library at M = 50,
//! ω = 70, planned with the task's settings (a few seconds before the measurements).

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion};
use rivet::pipeline::{OptimizeRequest, PlanRequest};
use rivet::timing::{blended, line_path, time_path};

fn benches(c: &mut Criterion) {
    let cell = rivet::Cell::embedded();
    let request = OptimizeRequest { configs_per_hole: 50, omegas: vec![70.0], ..OptimizeRequest::of_task(&cell.task) };
    let library = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let plan = cell.plan(&library, &PlanRequest::of_task(&cell.task), None, None).unwrap();
    let limits = cell.limits().unwrap();
    let options = cell.timing_options();
    let (trajectory, timing) = cell.time_plan(&plan).unwrap();
    eprintln!(
        "default tour: {} steps, {:.3} s (moves {:.3} s, approach {:.3} s, dwell {:.3} s, retreat {:.3} s), jerk bound and stretches {:.3} s; worst ratio to a limit {:.6}",
        trajectory.steps.len(), timing.total_s, timing.move_s, timing.approach_s, timing.dwell_s, timing.retreat_s, timing.jerk_cost_s, timing.check.worst()
    );
    let mut group = c.benchmark_group("timing");
    group.sample_size(10);
    group.bench_function("time_plan_default_tour", |b| b.iter(|| cell.time_plan(black_box(&plan)).unwrap()));
    // The parametrisation alone: every motion blended (unchecked) and every line, timed.
    group.bench_function("parametrize_default_tour", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for seg in &plan.segments {
                for line in [&seg.retreat, &seg.approach] {
                    if let Some(p) = line_path(&cell.task.robot, line) {
                        total += time_path(p, &limits, options.approach_speed, &options).unwrap().duration();
                    }
                }
                for p in blended(&seg.motion, options.blend_deviation, 2.9, &|_| 1.0) {
                    total += time_path(p, &limits, f64::INFINITY, &options).unwrap().duration();
                }
            }
            black_box(total)
        })
    });
    group.finish();
}

criterion_group!(timing, benches);
criterion_main!(timing);

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
