//! A second scan of a hole's solution curve, independent of `scan.rs` and of `rivet::ik`: the
//! curve in joints 1–6 is cut in slices of one joint at a time (joint 1, then joint 3, every
//! [`SLICE_STEP`] over its range) and every slice is solved for the other five joints by
//! Gauss–Newton on six residuals (the tip's position and the tool axis minus the target axis),
//! from the previous slice's solutions and from fresh random starts. No arc length, no
//! continuation, no tangent: a branch where one joint turns back is still cut by the other's
//! slices.

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rivet::collision::CollisionWorld;
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, forward_kinematics_from, tip_jacobian};
use rivet::vibration::{impact, VibrationModel};
use rivet::math::Pose;
use rivet::model::Robot;
use rivet::task::Hole;

/// rad between slices.
pub const SLICE_STEP: f64 = 0.006;
/// Random starts per slice, besides the previous slice's solutions.
const STARTS: usize = 6;
/// The joints (indices) whose slices are taken.
const SLICED: [usize; 2] = [0, 2];
/// rad between rolls (joint 7), from half a step inside its lower limit.
pub const ROLL_STEP: f64 = 0.03;
/// The distinctness distance (rad).
pub const DISTINCT: f64 = 0.1;

/// Points of the hole's solution curve in joints 1–6 (joint 7 at 0, inside the limits): the
/// solutions of every slice of joint 1 and of joint 3.
pub fn slices(robot: &Robot, world_from_base: &Pose, hole: &Hole, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(seed);
    let mut points = Vec::new();
    for &p in &SLICED {
        let (lo, hi) = (robot.joints[p].lower, robot.joints[p].upper);
        let mut previous: Vec<Vec<f64>> = Vec::new();
        for k in 0.. {
            let v = lo + SLICE_STEP * k as f64;
            if v > hi {
                break;
            }
            let mut starts: Vec<Vec<f64>> = previous.drain(..).collect();
            for _ in 0..STARTS {
                starts.push((0..7).map(|j| if j == 6 { 0.0 } else { rng.random_range(robot.joints[j].lower..=robot.joints[j].upper) }).collect());
            }
            let mut found: Vec<Vec<f64>> = Vec::new();
            for mut q in starts {
                q[p] = v;
                if let Some(q) = settle(robot, world_from_base, hole, q, p)
                    && !found.iter().any(|f| gap(f, &q) < 1e-6)
                {
                    found.push(q);
                }
            }
            for q in &found {
                if robot.within_limits(q) {
                    points.push(q.clone());
                }
            }
            previous = found;
        }
    }
    points
}

/// `(d at each of omegas, q)` of every valid configuration (limits, collision) of the curve's
/// points crossed with joint 7 every [`ROLL_STEP`].
pub fn cut(robot: &Robot, world: &CollisionWorld, model: &VibrationModel, curve: &[Vec<f64>], omegas: &[f64]) -> Vec<(Vec<f64>, Vec<f64>)> {
    let (lo7, hi7) = (robot.joints[6].lower, robot.joints[6].upper);
    let rolls: Vec<f64> = (0..).map(|k| lo7 + 0.5 * ROLL_STEP + ROLL_STEP * k as f64).take_while(|&v| v <= hi7).collect();
    let mut points = Vec::new();
    for base in curve {
        for &roll in &rolls {
            let mut q = base.clone();
            q[6] = roll;
            if !world.is_valid(robot, &q) {
                continue;
            }
            let kin = forward_kinematics(robot, &q);
            let (jac, mass) = (tip_jacobian(&kin), mass_matrix(robot, &kin));
            points.push((omegas.iter().map(|&w| impact(model, &kin, &jac, &mass, w).unwrap().0).collect(), q));
        }
    }
    points
}

/// The `d`'s (at the `w`-th ω) of the points taken, lowest `d` first, each more than
/// [`DISTINCT`] from every one taken, until `m` are taken: a set the distinctness rule allows.
/// The ones taken are hashed in cells of [`DISTINCT`] in joints 1, 2 and 7, so a candidate is
/// compared with the taken points of the 27 cells around it only.
pub fn pack(points: &[(Vec<f64>, Vec<f64>)], w: usize, m: usize) -> Vec<f64> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].0[w].total_cmp(&points[b].0[w]));
    let cell = |q: &[f64]| [q[0], q[1], q[6]].map(|v| (v / DISTINCT).floor() as i64);
    let mut taken: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut d = Vec::with_capacity(m);
    for i in order {
        if d.len() == m {
            break;
        }
        let c = cell(&points[i].1);
        let mut free = true;
        'around: for a in -1..=1 {
            for b in -1..=1 {
                for e in -1..=1 {
                    if let Some(list) = taken.get(&[c[0] + a, c[1] + b, c[2] + e])
                        && list.iter().any(|&t| gap(&points[t].1, &points[i].1) <= DISTINCT)
                    {
                        free = false;
                        break 'around;
                    }
                }
            }
        }
        if free {
            taken.entry(c).or_default().push(i);
            d.push(points[i].0[w]);
        }
    }
    d
}

/// Joint-space distance.
pub fn gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Gauss–Newton in the five joints of 1–6 other than `held`: the tip at the hole (1e-10 m) and
/// the tool axis on the target (1e-10), or nothing. Solutions outside the limits are kept (a
/// branch may leave the limits and come back); each joint stays within ±2π.
fn settle(robot: &Robot, world_from_base: &Pose, hole: &Hole, mut q: Vec<f64>, held: usize) -> Option<Vec<f64>> {
    let free: Vec<usize> = (0..6).filter(|&j| j != held).collect();
    let target = -hole.normal;
    for _ in 0..30 {
        let kin = forward_kinematics_from(robot, &q, world_from_base);
        let (dp, dz) = (kin.tip_position() - hole.position, kin.tool_axis() - target);
        if dp.norm() < 1e-10 && dz.norm() < 1e-10 {
            return Some(q);
        }
        let jac = tip_jacobian(&kin);
        let z = kin.tool_axis();
        let a = DMatrix::from_fn(6, 5, |row, c| {
            let j = free[c];
            if row < 3 {
                jac[(row, j)]
            } else {
                let w = nalgebra::Vector3::new(jac[(3, j)], jac[(4, j)], jac[(5, j)]);
                w.cross(&z)[row - 3]
            }
        });
        let r = DVector::from_vec(vec![dp.x, dp.y, dp.z, dz.x, dz.y, dz.z]);
        let step = a.svd(true, true).solve(&r, 1e-12).ok()?;
        let scale = (0.2 / step.norm()).min(1.0);
        for (c, &j) in free.iter().enumerate() {
            q[j] -= scale * step[c];
        }
        if q.iter().any(|v| !v.is_finite() || v.abs() > std::f64::consts::TAU) {
            return None;
        }
    }
    None
}
