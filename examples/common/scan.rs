//! The slow twins' own task solver (no code shared with `rivet::ik`): Newton on joints 1, 2, 4,
//! 5, 6 for the tip position and the tool axis with joints 3 and 7 held, and the continuation of
//! a solution along the hole's solution curve in joints 1–6.

use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};
use rivet::collision::CollisionWorld;
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, forward_kinematics_from, tip_jacobian};
use rivet::vibration::{impact, VibrationModel};
use rivet::math::Pose;
use rivet::model::Robot;
use rivet::task::Hole;

const FREE: [usize; 5] = [0, 1, 3, 4, 5];
/// rad of arc length along a branch in joints 1–6, and of joint 7, between grid points.
pub const CURVE_STEP: f64 = 0.01;
pub const ROLL_STEP: f64 = 0.04;
/// Seeded branch starts per hole.
const SEEDS: usize = 200;

/// A hole's scan: the points of every branch of its solution curve that [`trace`] reaches from
/// 200 seeded starts, crossed with joint 7 every [`ROLL_STEP`] over its range.
pub struct Grid {
    /// In tracing order (neighbours along a branch are neighbours here), joint 7 at 0.
    pub curve: Vec<Vec<f64>>,
    pub rolls: Vec<f64>,
    /// `d[i][k]`: the impact metric at each ω asked, at curve point `i` and roll `k`; `None`
    /// where the configuration is outside the limits or in collision.
    pub d: Vec<Vec<Option<Vec<f64>>>>,
}

impl Grid {
    pub fn configuration(&self, i: usize, k: usize) -> Vec<f64> {
        let mut q = self.curve[i].clone();
        q[6] = self.rolls[k];
        q
    }

    /// `d` at the `w`-th ω asked, per curve point and roll; +∞ where the configuration is
    /// invalid.
    #[allow(dead_code)]
    pub fn values(&self, w: usize) -> Vec<Vec<f64>> {
        self.d.iter().map(|row| row.iter().map(|d| d.as_ref().map_or(f64::INFINITY, |d| d[w])).collect()).collect()
    }
}

/// The hole's solution curve in joints 1–6 as the scan takes it: every branch that 200 seeded
/// starts reach, a point every [`CURVE_STEP`] rad.
pub fn curve(robot: &Robot, world_from_base: &Pose, hole: &Hole) -> Vec<Vec<f64>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let seeds: Vec<Vec<f64>> = (0..SEEDS).map(|_| robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect()).collect();
    trace(robot, world_from_base, hole, &seeds, CURVE_STEP, 20_000)
}

pub fn scan(robot: &Robot, world: &CollisionWorld, model: &VibrationModel, hole: &Hole, omegas: &[f64]) -> Grid {
    let (lo7, hi7) = (robot.joints[6].lower, robot.joints[6].upper);
    let rolls: Vec<f64> = (0..).map(|k| lo7 + ROLL_STEP * k as f64).take_while(|&q7| q7 <= hi7).collect();
    let curve = curve(robot, world.world_from_base(), hole);
    let mut grid = Grid { curve, rolls, d: Vec::new() };
    grid.d = (0..grid.curve.len())
        .map(|i| {
            (0..grid.rolls.len())
                .map(|k| {
                    let q = grid.configuration(i, k);
                    world.is_valid(robot, &q).then(|| {
                        let kin = forward_kinematics(robot, &q);
                        let (jac, mass) = (tip_jacobian(&kin), mass_matrix(robot, &kin));
                        omegas.iter().map(|&w| impact(model, &kin, &jac, &mass, w).unwrap().0).collect()
                    })
                })
                .collect()
        })
        .collect();
    grid
}

/// Five equations: the position, and the axis' two components perpendicular to the target.
/// Within 0.01 mm and 0.01°, or nothing (the joint limits are not looked at).
fn solve(robot: &Robot, world_from_base: &Pose, hole: &Hole, mut q: Vec<f64>) -> Option<Vec<f64>> {
    for _ in 0..40 {
        let (r, jac, along) = residual(robot, world_from_base, hole, &q);
        if r.fixed_rows::<3>(0).norm() < 1e-5 && along > (0.01f64).to_radians().cos() {
            return Some(q);
        }
        let a = DMatrix::from_fn(5, 5, |row, c| jac[(row, FREE[c])]);
        let step = a.lu().solve(&r)?;
        let scale = (0.3 / step.norm()).min(1.0);
        for (c, &j) in FREE.iter().enumerate() {
            q[j] -= scale * step[c];
        }
        if q.iter().any(|v| !v.is_finite()) {
            return None;
        }
    }
    None
}

/// The lowest floor point of a scanned grid of one ω's `d` (+∞ where invalid): `(d, curve
/// index, roll index)` of a point whose grid neighbours (the adjacent curve points, the adjacent
/// rolls; at least three) are all valid and within `needle` × its `d`. That leaves out the
/// needles the light damping puts where `d` drops for a hundredth of a radian.
#[allow(dead_code)]
pub fn best_floor(curve: &[Vec<f64>], grid: &[Vec<f64>], needle: f64) -> Option<(f64, usize, usize)> {
    let adjacent = |i: usize, j: usize| j < curve.len() && distance(&curve[i], &curve[j]) < 1.5 * CURVE_STEP;
    let mut floor: Option<(f64, usize, usize)> = None;
    for i in 0..curve.len() {
        for k in 0..grid[i].len() {
            let v = grid[i][k];
            if !(v < floor.map_or(f64::INFINITY, |f| f.0)) {
                continue;
            }
            let mut neighbours: Vec<f64> = Vec::new();
            for j in [i.wrapping_sub(1), i + 1] {
                if adjacent(i, j) {
                    neighbours.push(grid[j][k]);
                }
            }
            for l in [k.wrapping_sub(1), k + 1] {
                if l < grid[i].len() {
                    neighbours.push(grid[i][l]);
                }
            }
            if neighbours.len() >= 3 && neighbours.iter().all(|&n| n <= needle * v) {
                floor = Some((v, i, k));
            }
        }
    }
    floor
}

pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// The five task residuals at `q` (position; the axis' two components perpendicular to the
/// target), their 5×6 Jacobian in joints 1–6 (joint 7 moves neither), and the cosine between
/// the tool axis and the target axis.
fn residual(robot: &Robot, world_from_base: &Pose, hole: &Hole, q: &[f64]) -> (DVector<f64>, DMatrix<f64>, f64) {
    let t = -hole.normal;
    let e1 = t.cross(&if t.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
    let e2 = t.cross(&e1);
    let kin = forward_kinematics_from(robot, q, world_from_base);
    let dp = kin.tip_position() - hole.position;
    let z = kin.tool_axis();
    let jac = tip_jacobian(&kin);
    let mut a = DMatrix::zeros(5, 6);
    for j in 0..6 {
        let w = jac.fixed_view::<3, 1>(3, j).into_owned();
        let dz = w.cross(&z);
        for k in 0..3 {
            a[(k, j)] = jac[(k, j)];
        }
        a[(3, j)] = dz.dot(&e1);
        a[(4, j)] = dz.dot(&e2);
    }
    (DVector::from_vec(vec![dp.x, dp.y, dp.z, z.dot(&e1), z.dot(&e2)]), a, z.dot(&t))
}

/// The unit vector spanning the null space of the 5×6 task Jacobian, on the side of `along`.
fn tangent(a: &DMatrix<f64>, along: Option<&DVector<f64>>) -> Option<DVector<f64>> {
    let svd = a.transpose().svd(true, false);
    // The left singular vector of Aᵀ (6×5) missing from its five: the complement of its column space.
    let u = svd.u?;
    let mut t = DVector::from_element(6, 0.0);
    // Gram–Schmidt of each unit vector against the five columns; keep the largest residual.
    for k in 0..6 {
        let mut e = DVector::from_element(6, 0.0);
        e[k] = 1.0;
        for c in 0..5 {
            let col = u.column(c);
            e -= &col * col.dot(&e);
        }
        if e.norm() > t.norm() {
            t = e;
        }
    }
    let mut t = t.normalize();
    if let Some(v) = along
        && t.dot(v) < 0.0
    {
        t = -t;
    }
    t.iter().all(|x| x.is_finite()).then_some(t)
}

/// Points every `h` rad (joint-space arc length in joints 1–6) along every branch of the
/// hole's solution curve in joints 1–6 that a seed reaches (joint 7 at 0), inside the joint
/// limits: each seed is solved with joint 3 held (limits ignored), and a point not already on
/// a traced branch is followed both ways by pseudo-arclength continuation (predict along the
/// tangent, correct by Newton with the step's length held) through and beyond the limits (up to
/// ±2π per joint) until it closes on itself or after `max` points each way.
fn trace(robot: &Robot, world_from_base: &Pose, hole: &Hole, seeds: &[Vec<f64>], h: f64, max: usize) -> Vec<Vec<f64>> {
    let mut visited: Vec<Vec<f64>> = Vec::new();
    for seed in seeds {
        let mut q = seed.clone();
        q[6] = 0.0;
        let Some(start) = solve(robot, world_from_base, hole, q) else { continue };
        if visited.iter().any(|p| distance(p, &start) < 3.0 * h) {
            continue;
        }
        visited.push(start.clone());
        let Some(t0) = tangent(&residual(robot, world_from_base, hole, &start).1, None) else { continue };
        for sign in [1.0, -1.0] {
            let (mut x, mut t) = (DVector::from_column_slice(&start[..6]), &t0 * sign);
            for step in 0..max {
                let mut y = &x + &t * h;
                let mut converged = false;
                for _ in 0..12 {
                    let mut q = y.as_slice().to_vec();
                    q.push(0.0);
                    let (r, a, _) = residual(robot, world_from_base, hole, &q);
                    let arc = t.dot(&(&y - &x)) - h;
                    if r.norm() < 1e-10 && arc.abs() < 1e-10 {
                        converged = true;
                        break;
                    }
                    let mut m = DMatrix::zeros(6, 6);
                    m.view_mut((0, 0), (5, 6)).copy_from(&a);
                    m.row_mut(5).copy_from(&t.transpose());
                    let rhs = DVector::from_iterator(6, r.iter().copied().chain(std::iter::once(arc)));
                    let Some(dy) = m.lu().solve(&rhs) else { break };
                    y -= dy;
                }
                let mut q = y.as_slice().to_vec();
                q.push(0.0);
                if !converged || q.iter().any(|v| v.abs() > std::f64::consts::TAU) {
                    break;
                }
                if step > 3 && distance(&q, &start) < 0.5 * h {
                    break; // closed on itself
                }
                let Some(next) = tangent(&residual(robot, world_from_base, hole, &q).1, Some(&t)) else { break };
                visited.push(q);
                x = y;
                t = next;
            }
        }
    }
    visited.retain(|q| robot.within_limits(q));
    visited
}
