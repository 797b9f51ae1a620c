//! Exact derivatives of the tip pose and Jacobian with respect to `q`.
//!
//! Analytic, from `∂S_i/∂q_m = S_m × S_i` (`m < i`, zero otherwise) and `∂p_tip/∂q_m = J_v,m`.
//! Chosen over forward-mode dual numbers by cost: the whole set `∂J/∂q_m`, `m = 1…n`, is
//! `n(n−1)/2` twist cross products, while a dual-number pass carries `n + 1` lanes through every
//! operation of the forward pass. Measured (BENCHMARKS.md): the displacement's value costs
//! 2.5 µs and value with its analytic adjoint gradient 4.6 µs, where 8-lane duals would cost at
//! least 7 more value passes' arithmetic (≥ 20 µs).

use nalgebra::{Matrix3, Matrix6xX, Vector3};

use super::Kinematics;
use crate::math::{skew, Force};

/// `∂J/∂q_m` for `m = 0 … n−1`, each 6×n like [`super::tip_jacobian`].
pub fn tip_jacobian_derivatives(kin: &Kinematics) -> Vec<Matrix6xX<f64>> {
    let n = kin.joint_motion.len();
    let p = kin.tip_position();
    let s = &kin.joint_motion;
    (0..n)
        .map(|m| {
            let dp = s[m].velocity_at(&p);
            let mut d = Matrix6xX::zeros(n);
            for i in 0..n {
                let (ds_angular, ds_linear) = if m < i {
                    let c = s[m].cross(&s[i]);
                    (c.angular, c.linear)
                } else {
                    (Vector3::zeros(), Vector3::zeros())
                };
                let dv = ds_linear + ds_angular.cross(&p) + s[i].angular.cross(&dp);
                d.fixed_view_mut::<3, 1>(0, i).copy_from(&dv);
                d.fixed_view_mut::<3, 1>(3, i).copy_from(&ds_angular);
            }
            d
        })
        .collect()
}

/// `(∂p_tip/∂q_m, ∂R_tip/∂q_m)` with `R_tip = world_from_tip.rotation`.
pub fn tip_pose_derivative(kin: &Kinematics, m: usize) -> (Vector3<f64>, Matrix3<f64>) {
    let s = &kin.joint_motion[m];
    let dp = s.velocity_at(&kin.tip_position());
    let dr = skew(&s.angular) * kin.world_from_tip.rotation;
    (dp, dr)
}

/// `Σ_j a_j · ∂J_v,j/∂q_m + b_j · ∂J_ω,j/∂q_m` for every `m`, without forming `∂J/∂q`
/// (O(n²) instead of O(n³)): the contraction that gradients of functions of `J` need.
///
/// With `X_mj = S_m × S_j` and `f_j = [p × a_j + b_j; a_j]`, the term is
/// `Σ_{j>m} X_mj · f_j + J_v,m · Σ_j a_j × ω_j`.
pub fn tip_jacobian_contraction(kin: &Kinematics, a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Vec<f64> {
    let p = kin.tip_position();
    let s = &kin.joint_motion;
    let n = s.len();
    let forces: Vec<Force> = a.iter().zip(b).map(|(a, b)| Force { moment: p.cross(a) + b, force: *a }).collect();
    let spin: Vector3<f64> = a.iter().zip(s).map(|(a, sj)| a.cross(&sj.angular)).sum();
    (0..n)
        .map(|m| {
            let carried: f64 = (m + 1..n).map(|j| s[m].cross(&s[j]).dot(&forces[j])).sum();
            carried + s[m].velocity_at(&p).dot(&spin)
        })
        .collect()
}
