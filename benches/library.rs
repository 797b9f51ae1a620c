//! Reading and writing a fuselage-sized library (10 000 holes × 100 After and 100 Before
//! configurations of a 7-joint arm at one ω): Arrow IPC against JSON; and the JSON text of a
//! library of the default run's size.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rivet::ik::{After, Dropped, HoleResult, HoleStatus, OmegaSolutions, Origin, OriginKind, Solution};
use rivet::pipeline::LibrarySettings;
use rivet::Library;

/// A library of `holes` × `m` seeded configurations (the format's cost does not depend on the
/// values, only on their number).
fn library(holes: usize, m: usize) -> Library {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut q = || (0..7).map(|_| rng.random_range(-2.8..2.8)).collect::<Vec<f64>>();
    let results: Vec<HoleResult> = (0..holes)
        .map(|h| {
            let before: Vec<Solution> = (0..m).map(|_| Solution { q: q(), d: 1e-3 }).collect();
            let after: Vec<After> = (0..m)
                .map(|i| After {
                    q: q(),
                    d: 4e-4 + 1e-9 * i as f64,
                    before_index: Some(i),
                    origin: Some(Origin { kind: OriginKind::Before, index: i, d: 1e-3, chain: 12 }),
                    position_error: 1e-5,
                    axis_error: 1e-5,
                    clearance: 3e-3,
                    sensitivity: Some(2.5),
                    worst_omega: Some(71.3),
                    resonance_margin: Some(0.04),
                })
                .collect();
            HoleResult {
                id: format!("F-{h:05}"),
                group: "skin".into(),
                cluster: format!("bay{}", h / 500),
                status: HoleStatus::Ok,
                reason: String::new(),
                solutions: vec![OmegaSolutions { omega: 70.0, before, after }],
                dropped: Dropped::default(),
                evaluations: 5000,
                seconds: 0.1,
            }
        })
        .collect();
    let mut settings = LibrarySettings::default();
    settings.hole_ids = results.iter().map(|h| h.id.clone()).collect();
    settings.optimize.configs_per_hole = m;
    settings.optimize.omegas = vec![70.0];
    settings.vibration.stiffness = vec![1e5; 7];
    Library::new(settings, results, 300.0, 2)
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("rivet-bench-library");
    std::fs::create_dir_all(&dir).unwrap();
    let lib = library(10_000, 100);
    let (arrow, json): (PathBuf, PathBuf) = (dir.join("fuselage.arrow"), dir.join("fuselage.json"));
    lib.save(&arrow).unwrap();
    lib.save(&json).unwrap();
    eprintln!("10 000 × 100: Arrow {} MB, JSON {} MB", std::fs::metadata(&arrow).unwrap().len() / 1_000_000, std::fs::metadata(&json).unwrap().len() / 1_000_000);
    let mut g = c.benchmark_group("library_10000x100");
    g.sample_size(10);
    g.bench_function("read_arrow", |b| b.iter(|| Library::load(&arrow).unwrap()));
    g.bench_function("read_arrow_for_planning", |b| b.iter(|| Library::load_for_planning(&arrow, Some(100), 7).unwrap()));
    g.bench_function("read_json", |b| b.iter(|| Library::load(&json).unwrap()));
    g.bench_function("read_json_for_planning", |b| b.iter(|| Library::load_for_planning(&json, Some(100), 7).unwrap()));
    g.bench_function("write_arrow", |b| b.iter(|| lib.save(&arrow).unwrap()));
    g.finish();
    // The default run's shape (64 holes × 500): the JSON text in memory, written hole by hole in
    // parallel (the pool's threads) against the general layout of the whole document's value.
    let lib = library(64, 500);
    let mut g = c.benchmark_group("library_64x500");
    g.sample_size(20);
    g.bench_function("json_text", |b| b.iter(|| lib.to_json_text()));
    g.bench_function("json_text_general_layout", |b| b.iter(|| rivet::output::to_json_lines(&lib.to_json())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
