//! One hole's optimisation problem: the robot, the collision world, the vibration model, and
//! the evaluations of `d` (counted).

use std::cell::Cell;

use nalgebra::{DMatrix, DVector};

use super::project::{hole_error, project_to_hole, ProjectSettings};
use crate::collision::CollisionWorld;
use crate::dynamics::mass_matrix;
use crate::kinematics::{forward_kinematics, forward_kinematics_from, tip_jacobian};
use crate::math::{skew, Pose};
use crate::model::Robot;
use crate::task::Hole;
use crate::vibration::{displacement, displacement_gradient, impact, Metric, VibrationModel};

/// Everything shared by the holes of a run.
pub struct Problem<'a> {
    pub robot: &'a Robot,
    pub world: &'a CollisionWorld,
    pub world_from_base: Pose,
    /// With a world force direction turned into the robot's base frame.
    pub model: VibrationModel,
    pub metric: Metric,
    pub project: ProjectSettings,
    /// m: the tip's target at a hole is its contact point, this far out along the normal.
    pub rivet_tail: f64,
}

/// Why a start gave no configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    NotConverged,
    JointLimits,
    Collision,
}

/// One hole's view of the problem, counting evaluations.
pub struct HoleProblem<'a, 'p> {
    pub problem: &'p Problem<'a>,
    /// The hole's contact target (the surface hole moved out by the rivet's tail).
    pub hole: Hole,
    pub evaluations: Cell<u64>,
}

impl<'a> Problem<'a> {
    pub fn new(robot: &'a Robot, world: &'a CollisionWorld, world_from_base: Pose, model: &VibrationModel, metric: Metric, rivet_tail: f64) -> Problem<'a> {
        let mut model = model.clone();
        model.force_direction = model.force_direction.map(|u| world_from_base.rotation.transpose() * u);
        Problem { robot, world, world_from_base, model, metric, project: ProjectSettings::default(), rivet_tail }
    }
}

impl HoleProblem<'_, '_> {
    /// `d(q, ω)` under the run's metric.
    pub fn d(&self, q: &[f64], omega: f64) -> f64 {
        self.evaluations.set(self.evaluations.get() + 1);
        let p = self.problem;
        let kin = forward_kinematics(p.robot, q);
        let jac = tip_jacobian(&kin);
        let mass = mass_matrix(p.robot, &kin);
        let value = match p.metric {
            Metric::Impact => impact(&p.model, &kin, &jac, &mass, omega).map(|r| r.0),
            Metric::Peak => displacement(&p.model, &kin, &jac, &mass, omega).map(|r| r.peak),
        };
        value.unwrap_or(f64::INFINITY)
    }

    /// `d` and `∂d/∂q`.
    pub fn d_gradient(&self, q: &[f64], omega: f64) -> Option<(f64, DVector<f64>)> {
        self.evaluations.set(self.evaluations.get() + 1);
        let p = self.problem;
        displacement_gradient(p.robot, &p.model, q, omega, p.metric).ok().map(|g| (g.value, g.gradient))
    }

    /// Projects a start onto the hole and checks it: a valid configuration or why not.
    pub fn accept(&self, q0: &[f64]) -> Result<Vec<f64>, Rejection> {
        let p = self.problem;
        match project_to_hole(p.robot, &p.world_from_base, &self.hole, q0, &p.project) {
            None => Err(Rejection::NotConverged),
            Some(q) if !p.robot.within_limits(&q) => Err(Rejection::JointLimits),
            Some(q) if !p.world.is_valid(p.robot, &q) => Err(Rejection::Collision),
            Some(q) => Ok(q),
        }
    }

    /// `(position error m, axis error rad)`.
    pub fn errors(&self, q: &[f64]) -> (f64, f64) {
        hole_error(self.problem.robot, &self.problem.world_from_base, &self.hole, q)
    }

    /// The projector onto the null space of the 5-DoF task at `q`: `I − Aᵀ (A Aᵀ + μ² I)⁻¹ A`
    /// with `A = [J_v; −[z]× J_ω]`.
    pub fn null_space(&self, q: &[f64]) -> DMatrix<f64> {
        let p = self.problem;
        let n = p.robot.dof();
        let kin = forward_kinematics_from(p.robot, q, &p.world_from_base);
        let jac = tip_jacobian(&kin);
        let mut a = DMatrix::zeros(6, n);
        a.view_mut((0, 0), (3, n)).copy_from(&jac.fixed_rows::<3>(0));
        a.view_mut((3, 0), (3, n)).copy_from(&(-skew(&kin.tool_axis()) * jac.fixed_rows::<3>(3)));
        let aat = &a * a.transpose() + DMatrix::identity(6, 6) * 1e-10;
        match aat.cholesky() {
            Some(c) => DMatrix::identity(n, n) - a.transpose() * c.solve(&a),
            None => DMatrix::zeros(n, n),
        }
    }
}
