//! Composite rigid body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, §6.2) in
//! world axes, and `∂M/∂q` from the same composites.
//!
//! With `C_j` the composite inertia of the bodies moved by joint `j` (all in world axes, about
//! the world origin), `M_ij = S_i · C_j S_j` for `i ≤ j`. Derivatives (`i ≤ j`; everything
//! carried by joint `m` turns at rate `S_m ×`, and `v · (S ×* f) = −(S × v) · f`):
//! - `m ≤ i`: 0 (the whole term moves rigidly);
//! - `i < m ≤ j`: `−(S_m × S_i) · C_j S_j`;
//! - `j < m`: `−(S_m × S_i) · C_m S_j − (S_m × S_j) · C_m S_i`.

use nalgebra::DMatrix;

use crate::kinematics::Kinematics;
use crate::math::{Force, Motion, SpatialInertia};
use crate::model::Robot;

/// The spatial inertia of every body (`0` = root) in world axes about the world origin.
pub fn world_inertias(robot: &Robot, kin: &Kinematics) -> Vec<SpatialInertia> {
    robot
        .bodies
        .iter()
        .zip(&kin.world_from_body)
        .map(|(b, pose)| {
            if b.mass == 0.0 {
                return SpatialInertia::ZERO;
            }
            let com = pose.transform_point(&b.com);
            let i_com = pose.rotation * b.inertia_com * pose.rotation.transpose();
            SpatialInertia::from_com(b.mass, &com, &i_com)
        })
        .collect()
}

/// Composite inertias `C_j` of the bodies moved by joint `j` (`j = 0 … n−1`), world axes.
pub fn composite_inertias(robot: &Robot, kin: &Kinematics) -> Vec<SpatialInertia> {
    let bodies = world_inertias(robot, kin);
    let n = robot.dof();
    let mut composite = vec![SpatialInertia::ZERO; n];
    let mut acc = SpatialInertia::ZERO;
    for j in (0..n).rev() {
        acc = acc.add(&bodies[j + 1]);
        composite[j] = acc;
    }
    composite
}

/// The joint-space mass matrix `M(q)` (n×n, symmetric).
pub fn mass_matrix(robot: &Robot, kin: &Kinematics) -> DMatrix<f64> {
    mass_matrix_from_composites(kin, &composite_inertias(robot, kin))
}

/// `M(q)` from the composite inertias of [`composite_inertias`] at the same configuration.
pub fn mass_matrix_from_composites(kin: &Kinematics, composite: &[SpatialInertia]) -> DMatrix<f64> {
    let n = composite.len();
    let s = &kin.joint_motion;
    let mut m = DMatrix::zeros(n, n);
    for j in 0..n {
        let f = composite[j].apply(&s[j]);
        for i in 0..=j {
            let v = s[i].dot(&f);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// `∂M/∂q_m` for `m = 0 … n−1`.
pub fn mass_matrix_derivatives(robot: &Robot, kin: &Kinematics) -> Vec<DMatrix<f64>> {
    let n = robot.dof();
    let composite = composite_inertias(robot, kin);
    let s = &kin.joint_motion;
    // f[j] = C_j S_j; g[m][i] = C_m S_i for i < m.
    let f: Vec<Force> = (0..n).map(|j| composite[j].apply(&s[j])).collect();
    let mut out = vec![DMatrix::zeros(n, n); n];
    for (m, dm) in out.iter_mut().enumerate().skip(1) {
        let cross: Vec<_> = (0..m).map(|i| s[m].cross(&s[i])).collect();
        let g: Vec<Force> = (0..m).map(|i| composite[m].apply(&s[i])).collect();
        for j in 0..n {
            for i in 0..=j.min(m - 1) {
                let v = if m <= j {
                    -cross[i].dot(&f[j])
                } else {
                    -cross[i].dot(&g[j]) - cross[j].dot(&g[i])
                };
                dm[(i, j)] = v;
                dm[(j, i)] = v;
            }
        }
    }
    out
}

/// `⟨∂M/∂q_m, W⟩ = Σ_ij (∂M/∂q_m)_ij W_ij` for every `m`, without forming `∂M/∂q` (O(n²)
/// spatial operations instead of O(n³)).
///
/// With `W̃ = W + Wᵀ`, `Y_i = S_m × S_i` and the cases of the module doc,
/// `⟨∂M/∂q_m, W⟩ = −Σ_{i<m} Y_i · (G_i + C_m T_i)`, where `G_i = Σ_{j≥m} W̃_ij C_j S_j` and
/// `T_i = Σ_{j<m} W̃_ij S_j` are kept as running sums over `m`.
pub fn mass_matrix_derivative_contraction(robot: &Robot, kin: &Kinematics, w: &DMatrix<f64>) -> Vec<f64> {
    mass_matrix_derivative_contraction_from(kin, &composite_inertias(robot, kin), w)
}

/// [`mass_matrix_derivative_contraction`] from the composite inertias at the same configuration.
pub fn mass_matrix_derivative_contraction_from(kin: &Kinematics, composite: &[SpatialInertia], w: &DMatrix<f64>) -> Vec<f64> {
    let n = composite.len();
    let s = &kin.joint_motion;
    let f: Vec<Force> = (0..n).map(|j| composite[j].apply(&s[j])).collect();
    let wt = |i: usize, j: usize| w[(i, j)] + w[(j, i)];
    // G_i for m = 0: Σ_j W̃_ij F_j; T_i = 0.
    let mut g: Vec<Force> = (0..n)
        .map(|i| {
            (0..n).fold(Force::default(), |acc, j| {
                let c = wt(i, j);
                Force { moment: acc.moment + f[j].moment * c, force: acc.force + f[j].force * c }
            })
        })
        .collect();
    let mut t: Vec<Motion> = vec![Motion::ZERO; n];
    let mut out = vec![0.0; n];
    for m in 0..n {
        let mut total = 0.0;
        for i in 0..m {
            let y = s[m].cross(&s[i]);
            let ct = composite[m].apply(&t[i]);
            total -= y.dot(&Force { moment: g[i].moment + ct.moment, force: g[i].force + ct.force });
        }
        out[m] = total;
        // Move column m from the G sums to the T sums.
        for i in 0..n {
            let c = wt(i, m);
            g[i].moment -= f[m].moment * c;
            g[i].force -= f[m].force * c;
            t[i].angular += s[m].angular * c;
            t[i].linear += s[m].linear * c;
        }
    }
    out
}
