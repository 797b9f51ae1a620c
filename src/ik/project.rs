//! Projection of a configuration onto a hole's task manifold by damped Gauss–Newton.
//!
//! Residual `f(q) = [p(q) − p_hole; z(q) + n]` (tip position, tool axis against the target
//! axis `−n`), Jacobian `[J_v; −[z]× J_ω]` (rank 5: rotation about the axis is free). Steps
//! `Δq = −Jᵀ (J Jᵀ + μ² I)⁻¹ f`, at most `max_step` long, clamped to the joint limits. A start
//! that stops converging (its residual not halved over 10 iterations) is given up early.
//!
//! The iterations take the joints' sines and cosines from [`crate::kinematics::trig`] (within 1
//! ulp of libm's, several lanes at once); the configuration they end at is measured again with
//! libm by everything downstream.

use nalgebra::{Matrix6, Matrix6xX, Vector3, Vector6};

use crate::kinematics::{forward_kinematics_from, tip_and_motions_by, tip_jacobian, trig, Kinematics};
use crate::math::{skew, Motion, Pose};
use crate::model::Robot;
use crate::vibration::lanes::Lane;
use crate::task::Hole;

/// Tolerances and budget of the projection.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectSettings {
    /// m; default 1e-4 (0.1 mm).
    pub position_tolerance: f64,
    /// rad; default 0.1° in rad.
    pub axis_tolerance: f64,
    /// Default 100.
    pub max_iterations: usize,
    /// Damping μ; default 1e-3.
    pub damping: f64,
    /// Longest joint-space step (rad); default 0.5.
    pub max_step: f64,
}

impl Default for ProjectSettings {
    fn default() -> Self {
        ProjectSettings { position_tolerance: 1e-4, axis_tolerance: 0.1f64.to_radians(), max_iterations: 100, damping: 1e-3, max_step: 0.5 }
    }
}

/// `(‖p − p_hole‖, angle between the tool axis and −n)` at `q`.
pub fn hole_error(robot: &Robot, world_from_base: &Pose, hole: &Hole, q: &[f64]) -> (f64, f64) {
    let kin = forward_kinematics_from(robot, q, world_from_base);
    let position = (kin.tip_position() - hole.position).norm();
    let axis = kin.tool_axis().dot(&-hole.normal).clamp(-1.0, 1.0).acos();
    (position, axis)
}

/// Joints of the longest chain whose projection step stays on the stack (longer: on the heap).
const MAX_JOINTS: usize = 64;

/// The 5-DoF task's Jacobian `A = [J_v; −[z]× J_ω]` (6 × n) at `kin`: the tip's velocity and
/// the tool axis' (z) rate of change per unit joint rate.
pub(crate) fn task_jacobian(kin: &Kinematics) -> Matrix6xX<f64> {
    let jac = tip_jacobian(kin);
    let mut a = Matrix6xX::zeros(jac.ncols());
    a.fixed_rows_mut::<3>(0).copy_from(&jac.fixed_rows::<3>(0));
    a.fixed_rows_mut::<3>(3).copy_from(&(-skew(&kin.tool_axis()) * jac.fixed_rows::<3>(3)));
    a
}

/// `A Aᵀ`, each entry summed over the columns in order. Written out: a general product of
/// dynamic matrices this size picks its SIMD kernel at run time, and its bits with it.
pub(crate) fn gram(a: &Matrix6xX<f64>) -> Matrix6<f64> {
    gram_of_columns(a.column_iter().map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]]))
}

/// [`gram`] of the matrix with these columns, in order.
fn gram_of_columns(columns: impl IntoIterator<Item = [f64; 6]>) -> Matrix6<f64> {
    let sums = gram_lanes(columns);
    Matrix6::from_fn(|r, c| if c <= r { sums[r][c] } else { sums[c][r] })
}

/// The lower triangle (`c ≤ r`) of [`gram_of_columns`], in lanes.
#[inline(always)]
pub(crate) fn gram_lanes<T: Lane>(columns: impl IntoIterator<Item = [T; 6]>) -> [[T; 6]; 6] {
    let mut sums = [[T::splat(0.0); 6]; 6];
    for column in columns {
        for r in 0..6 {
            for c in 0..=r {
                sums[r][c] = sums[r][c] + column[r] * column[c];
            }
        }
    }
    sums
}

/// `x` with `m x = f` for a symmetric positive definite `m`, by Cholesky (`m = L Lᵀ`, two
/// triangular solves); `None` when `m` is not positive definite.
pub(crate) fn solve_spd(m: &Matrix6<f64>, f: &Vector6<f64>) -> Option<Vector6<f64>> {
    let (x, definite) = solve_spd_lanes(&std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])), &std::array::from_fn(|r| f[r]));
    definite.then(|| Vector6::from_column_slice(&x))
}

/// [`solve_spd`] in lanes (`m[r][c]`): the solution, and which lanes' `m` is positive definite
/// (the others' solution is meaningless).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub(crate) fn solve_spd_lanes<T: Lane>(m: &[[T; 6]; 6], f: &[T; 6]) -> ([T; 6], T::Mask) {
    let zero = T::splat(0.0);
    let mut definite = T::not(T::none());
    let mut l = [[zero; 6]; 6];
    for j in 0..6 {
        let mut diagonal = m[j][j];
        for k in 0..j {
            diagonal = diagonal - l[j][k] * l[j][k];
        }
        definite = T::and(definite, diagonal.gt(zero));
        let pivot = diagonal.sqrt();
        l[j][j] = pivot;
        for i in j + 1..6 {
            let mut x = m[i][j];
            for k in 0..j {
                x = x - l[i][k] * l[j][k];
            }
            l[i][j] = x / pivot;
        }
    }
    let mut y = [zero; 6];
    for i in 0..6 {
        let mut x = f[i];
        for k in 0..i {
            x = x - l[i][k] * y[k];
        }
        y[i] = x / l[i][i];
    }
    let mut out = [zero; 6];
    for i in (0..6).rev() {
        let mut x = y[i];
        for k in i + 1..6 {
            x = x - l[k][i] * out[k];
        }
        out[i] = x / l[i][i];
    }
    (out, definite)
}

/// Projects `q0` onto the hole; `None` if it does not converge within the limits.
pub fn project_to_hole(robot: &Robot, world_from_base: &Pose, hole: &Hole, q0: &[f64], settings: &ProjectSettings) -> Option<Vec<f64>> {
    project_holding(robot, world_from_base, hole, q0, settings, &[])
}

/// [`project_to_hole`] with the joints marked in `held` (indices; none when empty) kept at
/// their values in `q0`: the steps move the other joints only.
pub fn project_holding(robot: &Robot, world_from_base: &Pose, hole: &Hole, q0: &[f64], settings: &ProjectSettings, held: &[usize]) -> Option<Vec<f64>> {
    let n = robot.dof();
    let target_axis: Vector3<f64> = -hole.normal;
    // `acos(z · t) ≤ tolerance`, without the arccosine.
    let cos_tolerance = settings.axis_tolerance.min(std::f64::consts::PI).cos();
    let mut q = q0.to_vec();
    let mut checkpoint = f64::INFINITY;
    // The joints' twists, the task Jacobian's columns and the step: on the stack up to
    // MAX_JOINTS joints, no allocation per iteration.
    let (mut motions_stack, mut motions_heap) = ([Motion::default(); MAX_JOINTS], Vec::new());
    let (mut columns_stack, mut columns_heap) = ([[0.0; 6]; MAX_JOINTS], Vec::new());
    let (mut step_stack, mut step_heap) = ([0.0; MAX_JOINTS], Vec::new());
    let (motions, columns, step): (&mut [Motion], &mut [[f64; 6]], &mut [f64]) = if n <= MAX_JOINTS {
        (&mut motions_stack[..n], &mut columns_stack[..n], &mut step_stack[..n])
    } else {
        motions_heap.resize(n, Motion::default());
        columns_heap.resize(n, [0.0; 6]);
        step_heap.resize(n, 0.0);
        (&mut motions_heap, &mut columns_heap, &mut step_heap)
    };
    for iteration in 0..settings.max_iterations {
        let tip = tip_and_motions_by(robot, &q, world_from_base, trig::sin_cos, motions);
        let z: Vector3<f64> = tip.rotation.column(2).into_owned();
        let dp = tip.translation - hole.position;
        let dz = z - target_axis;
        if dp.norm() <= settings.position_tolerance && z.dot(&target_axis).clamp(-1.0, 1.0) >= cos_tolerance && robot.within_limits(&q) {
            return Some(q);
        }
        let residual = dp.norm() + 0.1 * dz.norm();
        if iteration % 10 == 0 {
            if residual > 0.5 * checkpoint {
                return None;
            }
            checkpoint = residual;
        }
        // The task Jacobian `[J_v; −[z]× J_ω]` column by column; the step `Aᵀ y`, each entry
        // summed over the rows in order.
        let turn = -skew(&z);
        for (column, motion) in columns.iter_mut().zip(motions.iter()) {
            let (v, w) = (motion.velocity_at(&tip.translation), turn * motion.angular);
            *column = [v.x, v.y, v.z, w.x, w.y, w.z];
        }
        for &j in held {
            columns[j] = [0.0; 6];
        }
        let f = Vector6::new(dp.x, dp.y, dp.z, dz.x, dz.y, dz.z);
        let jjt = gram_of_columns(columns.iter().copied()) + Matrix6::identity() * settings.damping.powi(2);
        let y = solve_spd(&jjt, &f)?;
        for (s, column) in step.iter_mut().zip(columns.iter()) {
            *s = (0..6).fold(0.0, |sum, r| sum + column[r] * y[r]);
        }
        let length = step.iter().map(|x| x * x).sum::<f64>().sqrt();
        if length > settings.max_step {
            let scale = settings.max_step / length;
            step.iter_mut().for_each(|x| *x *= scale);
        }
        for (i, j) in robot.joints.iter().enumerate() {
            q[i] = (q[i] - step[i]).clamp(j.lower, j.upper);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The projection as first written: the full forward kinematics and the task Jacobian as
    /// matrices at every iteration.
    fn reference(robot: &Robot, world_from_base: &Pose, hole: &Hole, q0: &[f64], settings: &ProjectSettings) -> Option<Vec<f64>> {
        let target_axis: Vector3<f64> = -hole.normal;
        let mut q = q0.to_vec();
        let mut checkpoint = f64::INFINITY;
        for iteration in 0..settings.max_iterations {
            let kin = crate::kinematics::forward_kinematics_by(robot, &q, world_from_base, trig::sin_cos);
            let z = kin.tool_axis();
            let dp = kin.tip_position() - hole.position;
            let dz = z - target_axis;
            let axis_angle = z.dot(&target_axis).clamp(-1.0, 1.0).acos();
            if dp.norm() <= settings.position_tolerance && axis_angle <= settings.axis_tolerance && robot.within_limits(&q) {
                return Some(q);
            }
            let residual = dp.norm() + 0.1 * dz.norm();
            if iteration % 10 == 0 {
                if residual > 0.5 * checkpoint {
                    return None;
                }
                checkpoint = residual;
            }
            let a = task_jacobian(&kin);
            let f = Vector6::new(dp.x, dp.y, dp.z, dz.x, dz.y, dz.z);
            let y = solve_spd(&(gram(&a) + Matrix6::identity() * settings.damping.powi(2)), &f)?;
            let mut step: Vec<f64> = (0..q.len()).map(|i| (0..6).fold(0.0, |s, r| s + a[(r, i)] * y[r])).collect();
            let length = step.iter().map(|x| x * x).sum::<f64>().sqrt();
            if length > settings.max_step {
                step.iter_mut().for_each(|x| *x *= settings.max_step / length);
            }
            for (i, j) in robot.joints.iter().enumerate() {
                q[i] = (q[i] - step[i]).clamp(j.lower, j.upper);
            }
        }
        None
    }

    #[test]
    fn the_projection_gives_the_bits_of_the_matrix_form() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let base = Pose::new(crate::math::rotation_about(&Vector3::new(0.0, 0.0, 1.0), 0.3), Vector3::new(0.1, -0.2, 0.05));
        let settings = ProjectSettings::default();
        let (mut converged, mut failed) = (0, 0);
        for _ in 0..400 {
            let start: Vec<f64> = robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect();
            let normal = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)).normalize();
            let hole = Hole { id: String::new(), position: Vector3::new(rng.random_range(0.3..0.7), rng.random_range(-0.4..0.4), rng.random_range(0.1..0.7)), normal, group: String::new(), cluster: String::new() };
            let ours = project_to_hole(&robot, &base, &hole, &start, &settings);
            assert_eq!(ours, reference(&robot, &base, &hole, &start, &settings));
            if ours.is_some() { converged += 1 } else { failed += 1 }
        }
        assert!(converged > 50 && failed > 50, "{converged} converged, {failed} failed");
    }

    #[test]
    fn the_cholesky_solve_agrees_with_nalgebra_s() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..200 {
            let a = Matrix6xX::from_fn(7, |_, _| rng.random_range(-1.0..1.0));
            let m = gram(&a) + Matrix6::identity() * 1e-6;
            let f = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let ours = solve_spd(&m, &f).unwrap();
            let theirs = m.cholesky().unwrap().solve(&f);
            assert!((ours - theirs).norm() <= 1e-9 * theirs.norm().max(1.0), "{ours} vs {theirs}");
            assert!((m * ours - f).norm() <= 1e-9);
        }
        // Not positive definite: refused, as nalgebra refuses it.
        let m = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, -1.0, 1.0, 1.0, 1.0));
        assert!(solve_spd(&m, &Vector6::zeros()).is_none() && m.cholesky().is_none());
    }
}
