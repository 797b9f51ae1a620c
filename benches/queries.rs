//! Planning on the 50 fixed queries of `benches/data/panel64_pairs.json` (pairs of Panda
//! configurations at two holes of the default panel), each configuration first re-projected
//! onto its hole under the task's contact rule from the one given.
//!
//! Printed: how many queries stay valid; RRT-Connect and shortcut per query (median, mean,
//! worst over 5 seeds of each query); the motion check alone on the final paths' edges
//! (configurations per second); every final edge validated continuously.
//! Criterion: the 50 queries planned once (per-query mean = time / valid queries).

use criterion::{criterion_group, criterion_main, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;

use rivet::collision::validate_motion;
use rivet::ik::{project_to_hole, ProjectSettings};
use rivet::pipeline::Cell;
use rivet::plan::{plan_segment, SegmentOutcome};

#[derive(serde::Deserialize)]
struct Pair {
    start_hole: String,
    goal_hole: String,
    start: Vec<f64>,
    goal: Vec<f64>,
}

#[derive(serde::Deserialize)]
struct Queries {
    pairs: Vec<Pair>,
}

fn quantiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let median = if v.len() % 2 == 1 { v[v.len() / 2] } else { 0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2]) };
    (median, v.iter().sum::<f64>() / v.len() as f64, *v.last().unwrap())
}

fn benches(c: &mut Criterion) {
    let cell = Cell::embedded();
    let (robot, world, task) = (&cell.task.robot, &cell.world, &cell.task);
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/benches/data/panel64_pairs.json")).unwrap();
    let queries: Queries = serde_json::from_str(&text).unwrap();
    let reproject = |hole_id: &str, q: &[f64]| -> Option<Vec<f64>> {
        let hole = task.scene.holes.iter().find(|h| h.id == hole_id)?.contact(task.collision.rivet_tail);
        project_to_hole(robot, &task.scene.world_from_base, &hole, q, &ProjectSettings::default()).filter(|q| robot.within_limits(q) && world.is_valid(robot, q))
    };
    let valid: Vec<(Vec<f64>, Vec<f64>)> =
        queries.pairs.iter().filter_map(|p| Some((reproject(&p.start_hole, &p.start)?, reproject(&p.goal_hole, &p.goal)?))).collect();
    eprintln!("{} of {} queries valid after re-projection onto the contact point", valid.len(), queries.pairs.len());
    let settings = cell.planner(None);
    let (mut planning, mut shortcut, mut total) = (Vec::new(), Vec::new(), Vec::new());
    let mut paths = Vec::new();
    let mut failed = 0;
    for seed in 0..5u64 {
        for (k, (q0, q1)) in valid.iter().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(k as u64);
            let started = Instant::now();
            let outcome = plan_segment(robot, world, q0, q1, &settings, &mut rng);
            let wall = started.elapsed().as_secs_f64();
            match outcome {
                SegmentOutcome::Solved { path, planning_s, shortcut_s } => {
                    planning.push(planning_s * 1e3);
                    shortcut.push(shortcut_s * 1e3);
                    total.push(wall * 1e3);
                    if seed == 0 {
                        paths.push(path);
                    }
                }
                SegmentOutcome::Failed { .. } => failed += 1,
            }
        }
    }
    for (name, v) in [("planning", planning), ("shortcut", shortcut), ("planning + shortcut", total)] {
        let (median, mean, worst) = quantiles(v);
        eprintln!("{name}: median {median:.3} ms, mean {mean:.3} ms, worst {worst:.3} ms");
    }
    eprintln!("{failed} of {} runs failed", 5 * valid.len());
    // The motion check alone: every edge of the seed-0 paths, at the motion resolution.
    let edges: Vec<(&[f64], &[f64])> = paths.iter().flat_map(|p| p.windows(2).map(|w| (w[0].as_slice(), w[1].as_slice()))).collect();
    let configurations: usize = edges.iter().map(|(a, b)| world.motion_steps(robot, a, b) + 1).sum();
    let started = Instant::now();
    let rounds = 20;
    for _ in 0..rounds {
        for (a, b) in &edges {
            assert!(world.motion_valid(robot, a, b));
        }
    }
    let seconds = started.elapsed().as_secs_f64() / rounds as f64;
    eprintln!("motion check: {} edges, {configurations} configurations in {:.3} ms: {:.0} configurations/s", edges.len(), seconds * 1e3, configurations as f64 / seconds);
    let invalid = edges.iter().filter(|(a, b)| !validate_motion(world, robot, a, b).valid).count();
    eprintln!("continuous validation: {invalid} of {} edges invalid", edges.len());

    let mut group = c.benchmark_group("queries");
    group.sample_size(10);
    group.bench_function("rrt_connect_and_shortcut_all", |b| {
        b.iter(|| {
            valid
                .iter()
                .enumerate()
                .map(|(k, (q0, q1))| {
                    let mut rng = ChaCha8Rng::seed_from_u64(0);
                    rng.set_stream(k as u64);
                    matches!(plan_segment(robot, world, black_box(q0), q1, &settings, &mut rng), SegmentOutcome::Solved { .. })
                })
                .filter(|&solved| solved)
                .count()
        })
    });
    group.bench_function("motion_check_final_edges", |b| b.iter(|| edges.iter().filter(|(a, b)| world.motion_valid(robot, black_box(a), b)).count()));
    group.bench_function("validate_final_edges", |b| b.iter(|| edges.iter().filter(|(a, b)| validate_motion(world, robot, black_box(a), b).valid).count()));
    group.finish();
}

criterion_group!(queries, benches);
criterion_main!(queries);

// The same allocator as the `rivet` binary.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
