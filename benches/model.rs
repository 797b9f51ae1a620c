//! The model's hot paths on the Panda with bar, at Franka's ready pose.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use rivet::dynamics::{mass_matrix, mass_matrix_derivatives};
use rivet::kinematics::{forward_kinematics, tip_jacobian, tip_jacobian_derivatives};
use rivet::model::panda;
use rivet::vibration::{band_gradient, band_value, displacement, displacement_gradient, Metric, VibrationSettings};

const Q: [f64; 7] = [0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.8];

fn benches(c: &mut Criterion) {
    let robot = panda("bar_tip").unwrap();
    let model = VibrationSettings::default().resolve(7).unwrap();
    let kin = forward_kinematics(&robot, &Q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(&robot, &kin);

    c.bench_function("kinematics/fk_and_jacobian", |b| {
        b.iter(|| tip_jacobian(&forward_kinematics(&robot, black_box(&Q))))
    });
    c.bench_function("kinematics/jacobian_derivatives", |b| b.iter(|| tip_jacobian_derivatives(black_box(&kin))));
    c.bench_function("dynamics/mass_matrix", |b| b.iter(|| mass_matrix(&robot, black_box(&kin))));
    c.bench_function("dynamics/fk_and_mass_matrix", |b| {
        b.iter(|| mass_matrix(&robot, &forward_kinematics(&robot, black_box(&Q))))
    });
    c.bench_function("dynamics/mass_matrix_derivatives", |b| b.iter(|| mass_matrix_derivatives(&robot, black_box(&kin))));
    c.bench_function("vibration/impact_value_from_q", |b| {
        b.iter(|| displacement_gradient_free_impact(&robot, &model, black_box(&Q)))
    });
    c.bench_function("vibration/impact_from_jacobian_and_mass", |b| {
        b.iter(|| rivet::vibration::impact(&model, &kin, &jac, black_box(&mass), 70.0).unwrap())
    });
    c.bench_function("vibration/impact_and_gradient_from_q", |b| {
        b.iter(|| displacement_gradient(&robot, &model, black_box(&Q), 70.0, Metric::Impact).unwrap())
    });
    c.bench_function("vibration/general_impact_and_gradient_from_q", |b| {
        b.iter(|| rivet::vibration::displacement_gradient_general(&robot, &model, black_box(&Q), 70.0, Metric::Impact).unwrap())
    });
    c.bench_function("vibration/peak_and_gradient_from_q", |b| {
        b.iter(|| displacement_gradient(&robot, &model, black_box(&Q), 70.0, Metric::Peak).unwrap())
    });
    // The band metric (b = 0.05): at the ready pose, and over 64 seeded configurations (the
    // figure per configuration is the time / 64).
    c.bench_function("vibration/band_impact_and_gradient_from_q", |b| {
        b.iter(|| band_gradient(&robot, &model, black_box(&Q), 70.0, 0.05, Metric::Impact).unwrap())
    });
    c.bench_function("vibration/band_impact_value_from_q", |b| {
        b.iter(|| band_value(&robot, &model, black_box(&Q), 70.0, 0.05, Metric::Impact).unwrap())
    });
    let random: Vec<Vec<f64>> = {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        (0..64).map(|_| rivet::ik::random_configuration(&robot, &mut rng)).collect()
    };
    c.bench_function("vibration/band_impact_and_gradient_64_configurations", |b| {
        b.iter(|| random.iter().map(|q| band_gradient(&robot, &model, black_box(q), 70.0, 0.05, Metric::Impact).unwrap().0.value).sum::<f64>())
    });
    c.bench_function("vibration/impact_and_gradient_64_configurations", |b| {
        b.iter(|| random.iter().map(|q| displacement_gradient(&robot, &model, black_box(q), 70.0, Metric::Impact).unwrap().value).sum::<f64>())
    });
    // The fixed-size kernel: one configuration, and 64 in SIMD lanes (per configuration: / 64).
    let kernel = rivet::vibration::ImpactKernel::new(&robot, &model).unwrap();
    c.bench_function("vibration/kernel_impact_and_gradient_from_q", |b| b.iter(|| kernel.evaluate(black_box(&Q), 70.0).unwrap()));
    // The same with the harmonics in 2 and 8 lanes (the one above takes 4 where it can).
    for simd in [rivet::vibration::Simd::Baseline, rivet::vibration::Simd::Avx512] {
        c.bench_function(&format!("vibration/kernel_impact_and_gradient_from_q_harmonics_in_{}_lanes", simd.lanes()), |b| {
            b.iter(|| kernel.evaluate_with(simd, black_box(&Q), 70.0).unwrap())
        });
    }
    c.bench_function("vibration/kernel_impact_and_gradient_64_configurations", |b| {
        b.iter(|| random.iter().map(|q| kernel.evaluate(black_box(q), 70.0).unwrap().value).sum::<f64>())
    });
    let flat: Vec<f64> = random.concat();
    let mut out = Vec::with_capacity(64);
    let mut values = Vec::with_capacity(64);
    for simd in [rivet::vibration::Simd::Baseline, rivet::vibration::Simd::Avx2, rivet::vibration::Simd::Avx512] {
        c.bench_function(&format!("vibration/kernel_batch_{}_lanes_64_configurations", simd.lanes()), |b| {
            b.iter(|| {
                kernel.evaluate_batch_with(simd, black_box(&flat), 70.0, &mut out);
                out.len()
            })
        });
        c.bench_function(&format!("vibration/kernel_value_batch_{}_lanes_64_configurations", simd.lanes()), |b| {
            b.iter(|| {
                kernel.value_batch_with(simd, black_box(&flat), 70.0, &mut values);
                values.len()
            })
        });
    }
    // The projection of 64 random starts onto a hole of the panel, one by one and in lanes.
    let task = rivet::task::default_task();
    let (base, settings) = (task.scene.world_from_base, rivet::ik::ProjectSettings::default());
    let hole = task.scene.holes[27].contact(task.collision.rivet_tail);
    c.bench_function("ik/project_64_random_starts", |b| {
        b.iter(|| random.iter().filter(|q| rivet::ik::project_to_hole(&robot, &base, &hole, black_box(q), &settings).is_some()).count())
    });
    let projection = rivet::ik::ProjectionKernel::new(&robot, &base).unwrap();
    for simd in [rivet::vibration::Simd::Baseline, rivet::vibration::Simd::Avx2, rivet::vibration::Simd::Avx512] {
        c.bench_function(&format!("ik/project_64_random_starts_{}_lanes", simd.lanes()), |b| {
            b.iter(|| projection.project_all_with(simd, &robot, &hole, black_box(&random), &settings).iter().filter(|q| q.is_some()).count())
        });
    }
    // Fast mode's descents: 24 valid configurations of that hole, 40 steepest steps each (the
    // scouts' and seeds' descents), one after the other and advanced together.
    let cell = rivet::pipeline::Cell::new(rivet::task::default_task()).unwrap();
    let t = &cell.task;
    let problem = rivet::ik::Problem::new(&t.robot, &cell.world, t.scene.world_from_base, &cell.model, Metric::Impact, 0.0, t.collision.rivet_tail);
    let hp = rivet::ik::HoleProblem::new(&problem, t.scene.holes[27].contact(t.collision.rivet_tail));
    let starts: Vec<(Vec<f64>, f64)> = {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut starts = Vec::new();
        while starts.len() < 24 {
            if let Ok(q) = hp.accept(&rivet::ik::random_configuration(&robot, &mut rng)) {
                let d = hp.d(&q, 70.0);
                starts.push((q, d));
            }
        }
        starts
    };
    c.bench_function("ik/descend_24_one_after_the_other", |b| {
        b.iter(|| starts.iter().map(|(q, d)| rivet::ik::descend_with(&hp, black_box(q), *d, 70.0, 40, false).len()).sum::<usize>())
    });
    let refs: Vec<(&[f64], f64)> = starts.iter().map(|(q, d)| (q.as_slice(), *d)).collect();
    c.bench_function("ik/descend_24_together", |b| {
        b.iter(|| rivet::ik::descend_all(&hp, black_box(&refs), 70.0, 40, false).iter().map(Vec::len).sum::<usize>())
    });
    c.bench_function("vibration/general_impact_value_64_configurations", |b| {
        b.iter(|| random.iter().map(|q| displacement_gradient_free_impact(&robot, &model, black_box(q))).sum::<f64>())
    });
    c.bench_function("vibration/response_impact_and_peak", |b| {
        b.iter(|| displacement(&model, &kin, &jac, black_box(&mass), 70.0).unwrap())
    });
}

fn displacement_gradient_free_impact(robot: &rivet::model::Robot, model: &rivet::vibration::VibrationModel, q: &[f64]) -> f64 {
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    rivet::vibration::impact(model, &kin, &jac, &mass, 70.0).unwrap().0
}

criterion_group!(model, benches);
criterion_main!(model);


// The same allocator as the `rivet` binary.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
