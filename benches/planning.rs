//! Selection over 64 holes × 500 configurations, and the TSP on 2000 random points.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use std::hint::black_box;

use rivet::sequence::{open_tour, select, tour_length, EdgeCost};

fn benches(c: &mut Criterion) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let layers: Vec<Vec<(Vec<f64>, f64)>> =
        (0..64).map(|_| (0..500).map(|_| ((0..7).map(|_| rng.random_range(-2.8..2.8)).collect(), rng.random_range(0.1..5.0))).collect()).collect();
    c.bench_function("sequence/select_64x500", |b| b.iter(|| select(black_box(&layers), None, EdgeCost::Paper { lambda: 10.0 })));
    let points: Vec<Vector3<f64>> = (0..2000).map(|_| Vector3::new(rng.random(), rng.random(), rng.random())).collect();
    let mut group = c.benchmark_group("sequence");
    group.sample_size(10);
    group.bench_function("tsp_2000_random_points", |b| b.iter(|| open_tour(black_box(&points), None, 2000, 1)));
    group.finish();
    let order = open_tour(&points, None, 2000, 1);
    let long = open_tour(&points, None, 100_000, 2);
    eprintln!("tsp 2000 with 100 000 kicks: {:.4}", tour_length(&points, &long));
    eprintln!("tsp 2000: length {:.4} (BHH estimate 0.7124·n^(2/3) = {:.4})", tour_length(&points, &order), 0.7124 * 2000f64.powf(2.0 / 3.0));
}

criterion_group!(planning, benches);
criterion_main!(planning);

// The same allocator as the `rivet` binary.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
