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
use crate::math::{Force, SpatialInertia};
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

/// Composite inertias `C_j` of the bodies moved by joint `j` (`j = 0 … n−1`).
fn composites(robot: &Robot, kin: &Kinematics) -> Vec<SpatialInertia> {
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
    let n = robot.dof();
    let composite = composites(robot, kin);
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
    let composite = composites(robot, kin);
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
