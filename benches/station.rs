//! The station's replans on the default panel (M = 100): after the operator makes a hole 20 deep
//! in the order the next one, the selection alone (what the page shows first) and the whole
//! tour (every motion planned and validated), with the segments of the tour before kept; and
//! the selection after λ changes.

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion};
use rivet::pipeline::OptimizeRequest;
use rivet::station::{Action, Station};
use rivet::Cell;

fn benches(c: &mut Criterion) {
    let cell = Cell::embedded();
    let mut request = OptimizeRequest::of_task(&cell.task);
    request.configs_per_hole = 100;
    let library = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let station = Station::new(cell, library, 70.0).unwrap();
    station.warm();
    let p0 = station.initial();
    let plan0 = station.plan(&p0, None).unwrap();
    let p1 = Action::Next { hole: p0.order[20].clone() }.apply(&p0, Some(&plan0)).unwrap();
    let p2 = Action::Settings { selector: None, lambda: Some(2.0) }.apply(&p0, None).unwrap();
    let mut group = c.benchmark_group("station");
    group.sample_size(20);
    group.bench_function("selection_after_next", |b| b.iter(|| station.preview(&p1).unwrap()));
    group.bench_function("selection_after_lambda", |b| b.iter(|| station.preview(&p2).unwrap()));
    // Once planned, a tour's segments are kept: this is the replan of a tour whose new segments
    // were planned by the first iteration (the steady state after an action is the first one).
    group.bench_function("plan_after_next_kept_segments", |b| b.iter(|| station.plan(&p1, None).unwrap()));
    group.finish();
    let started = std::time::Instant::now();
    let cold = Station::new(Cell::embedded(), station.library.clone(), 70.0).unwrap();
    cold.warm();
    let warm_s = started.elapsed().as_secs_f64();
    let _ = cold.plan(&p0, None).unwrap();
    let started = std::time::Instant::now();
    let _ = cold.plan(&p1, None).unwrap();
    eprintln!("standoff lines of 6400 configurations: {warm_s:.2} s; whole tour after `next` (new segments planned): {:.3} s", started.elapsed().as_secs_f64());
}

criterion_group!(station, benches);
criterion_main!(station);

// The same allocator as the `rivet` binary.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
