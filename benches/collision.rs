//! One configuration check of the Panda in `panel64`.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use std::hint::black_box;

use rivet::collision::CollisionWorld;
use rivet::ik::{project_to_hole, ProjectSettings};
use rivet::task::default_task;

fn benches(c: &mut Criterion) {
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut random = |n: usize| -> Vec<Vec<f64>> { (0..n).map(|_| robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect()).collect() };
    // Valid configurations on holes: the planner's common case, a full check without early exit.
    let mut at_holes = Vec::new();
    for (i, hole) in task.scene.holes.iter().enumerate().step_by(4) {
        for q0 in random(40) {
            if let Some(q) = project_to_hole(robot, &task.scene.world_from_base, hole, &q0, &ProjectSettings::default()) {
                if world.is_valid(robot, &q) {
                    at_holes.push(q);
                    break;
                }
            }
        }
        let _ = i;
    }
    let uniform = random(64);
    let mut k = 0;
    c.bench_function("collision/is_valid_at_holes", |b| {
        b.iter(|| {
            k = (k + 1) % at_holes.len();
            world.is_valid(robot, black_box(&at_holes[k]))
        })
    });
    let mut k = 0;
    c.bench_function("collision/is_valid_uniform_random", |b| {
        b.iter(|| {
            k = (k + 1) % uniform.len();
            world.is_valid(robot, black_box(&uniform[k]))
        })
    });
    let mut k = 0;
    c.bench_function("collision/clearance_at_holes", |b| {
        b.iter(|| {
            k = (k + 1) % at_holes.len();
            world.clearance(robot, black_box(&at_holes[k]))
        })
    });
    eprintln!("{} valid hole configurations; {} of 64 uniform random configurations valid", at_holes.len(), uniform.iter().filter(|q| world.is_valid(robot, q)).count());
}

criterion_group!(collision, benches);
criterion_main!(collision);

// The same allocator as the `rivet` binary.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
