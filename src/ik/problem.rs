//! One hole's optimisation problem: the robot, the collision world, the vibration model, and
//! the evaluations of `d` (counted).

use std::cell::{Cell, RefCell};

use rustc_hash::FxHashMap;

use nalgebra::{DMatrix, DVector, Matrix6};

use super::batch::{project_starts, ProjectionKernel};
use super::project::{gram, hole_error, project_holding, project_to_hole, task_jacobian, ProjectSettings};
use crate::collision::CollisionWorld;
use crate::dynamics::mass_matrix;
use crate::kinematics::{forward_kinematics, forward_kinematics_from, tip_jacobian};
use crate::math::Pose;
use crate::model::{Robot, Wrap};
use crate::task::Hole;
use crate::vibration::{band_gradient, band_gradient_with_kernel_given, band_value, band_value_given, band_value_with_kernel_given, displacement, force_direction, displacement_gradient, impact, natural_frequencies, resonance_margin, ImpactKernel, Metric, Simd, VibrationModel};

/// Everything shared by the holes of a run.
pub struct Problem<'a> {
    pub robot: &'a Robot,
    pub world: &'a CollisionWorld,
    pub world_from_base: Pose,
    /// With a world force direction turned into the robot's base frame.
    pub model: VibrationModel,
    pub metric: Metric,
    /// `b` of the band metric (0: `d` at ω).
    pub band: f64,
    /// `b` of each After entry's sensitivity: the band, or 0.05 when it is 0.
    pub sensitivity_band: f64,
    /// rad: `d` is the largest over the hole's manifold within this distance (0: off).
    pub robust_radius: f64,
    pub project: ProjectSettings,
    /// m: the tip's target at a hole is its contact point, this far out along the normal.
    pub rivet_tail: f64,
    /// The robot's joints that wrap: configurations are kept canonical, distances taken modulo
    /// whole turns.
    pub wrap: Wrap,
    /// The fixed-size kernel of `model` (built by [`Problem::new`]; `None` where it does not
    /// cover the model).
    kernel: Option<ImpactKernel>,
    /// The projection of starts in SIMD lanes for `robot` at `world_from_base` (built by
    /// [`Problem::new`]; `None` for arms of other than 6 or 7 joints).
    pub(super) projection: Option<ProjectionKernel>,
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
    /// The band's worst ω' found per configuration (see [`WorstMemo`]).
    worst: WorstMemo,
}

/// The band's worst ω' found for each configuration, ω and band (their bits) of one problem: a
/// configuration met again (its value, then its gradient; an After entry's sensitivity) is not
/// searched again. The search is a function of those alone.
#[derive(Default)]
struct WorstMemo(RefCell<FxHashMap<(Vec<u64>, u64, u64), f64>>);

impl WorstMemo {
    /// `search(known)`, given the worst ω' kept for `q`, ω and `band` (`None` when not met
    /// yet); keeps the one it returns.
    fn through<T, E>(&self, q: &[f64], omega: f64, band: f64, search: impl FnOnce(Option<f64>) -> Result<(T, f64), E>) -> Result<T, E> {
        let key = (q.iter().map(|x| x.to_bits()).collect(), omega.to_bits(), band.to_bits());
        let known = self.0.borrow().get(&key).copied();
        let (value, w) = search(known)?;
        self.0.borrow_mut().insert(key, w);
        Ok(value)
    }
}

impl<'a, 'p> HoleProblem<'a, 'p> {
    pub fn new(problem: &'p Problem<'a>, hole: Hole) -> HoleProblem<'a, 'p> {
        HoleProblem { problem, hole, evaluations: Cell::new(0), worst: WorstMemo::default() }
    }

    /// [`Problem::robustness`], through this hole's worst ω' memo.
    pub fn robustness(&self, q: &[f64], omega: f64) -> Option<Robustness> {
        self.problem.robustness_through(q, omega, Some(&self.worst))
    }
}

impl<'a> Problem<'a> {
    pub fn new(robot: &'a Robot, world: &'a CollisionWorld, world_from_base: Pose, model: &VibrationModel, metric: Metric, band: f64, rivet_tail: f64) -> Problem<'a> {
        let model = model.in_base(&world_from_base);
        let kernel = ImpactKernel::new(robot, &model);
        let projection = ProjectionKernel::new(robot, &world_from_base);
        Problem { robot, world, world_from_base, model, metric, band, sensitivity_band: sensitivity_band(band), robust_radius: 0.0, project: ProjectSettings::default(), rivet_tail, wrap: Wrap::of(robot), kernel, projection }
    }

    /// The fixed-size kernel when `d` and its gradient are the plain `impact` metric at a point
    /// (no band, no robust radius) and the kernel covers the model.
    pub fn point_kernel(&self) -> Option<&ImpactKernel> {
        self.kernel.as_ref().filter(|_| self.band == 0.0 && self.robust_radius == 0.0 && self.metric == Metric::Impact)
    }
}

/// A radius `r` of the joint-space robust metric: finite and ≥ 0, else what was expected.
pub fn check_radius(r: f64) -> Result<(), String> {
    if r.is_finite() && r >= 0.0 { Ok(()) } else { Err(format!("expected a radius in rad ≥ 0 on the hole's manifold, found {r}")) }
}

/// The band of the sensitivity a library reports: its own band, or 0.05 when it has none.
pub fn sensitivity_band(band: f64) -> f64 {
    if band > 0.0 { band } else { 0.05 }
}

/// What a library records of an After configuration's robustness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robustness {
    pub sensitivity: f64,
    pub worst_omega: f64,
    pub resonance_margin: f64,
}

impl Problem<'_> {
    /// The sensitivity (at [`Problem::sensitivity_band`]), its worst ω' and the resonance margin
    /// of `q` at ω.
    pub fn robustness(&self, q: &[f64], omega: f64) -> Option<Robustness> {
        self.robustness_through(q, omega, None)
    }

    /// [`Problem::robustness`] through a hole's worst ω' memo when one is given.
    fn robustness_through(&self, q: &[f64], omega: f64, memo: Option<&WorstMemo>) -> Option<Robustness> {
        let configuration = self.kernel.as_ref().map(|k| k.configuration(q));
        let (u, jac, mass) = match &configuration {
            Some(c) => (c.force_direction(), c.jacobian(), c.mass_matrix()),
            None => {
                let kin = forward_kinematics(self.robot, q);
                (force_direction(&self.model, &kin), tip_jacobian(&kin), mass_matrix(self.robot, &kin))
            }
        };
        let search = |known| band_value_given(&self.model, u, &jac, &mass, configuration.as_ref(), omega, self.sensitivity_band, self.metric, known);
        let band = match memo {
            Some(memo) => memo.through(q, omega, self.sensitivity_band, search),
            None => search(None).map(|(band, _)| band),
        }
        .ok()?;
        let natural = natural_frequencies(&mass, &self.model.stiffness).ok()?;
        Some(Robustness { sensitivity: band.sensitivity(), worst_omega: band.worst_omega, resonance_margin: resonance_margin(omega, self.model.coefficients.len(), &natural) })
    }
}

impl HoleProblem<'_, '_> {
    /// `d(q, ω)` under the run's metric (with the robust radius: the largest over the
    /// manifold's points within it, see [`HoleProblem::neighbours`]).
    pub fn d(&self, q: &[f64], omega: f64) -> f64 {
        let centre = self.point_d(q, omega);
        if self.problem.robust_radius == 0.0 || !centre.is_finite() {
            return centre;
        }
        self.neighbours(q).iter().map(|x| self.point_d(x, omega)).fold(centre, f64::max)
    }

    /// [`HoleProblem::d`] at each of `qs`, to the bit: in the kernel's SIMD lanes where
    /// [`Problem::point_kernel`] applies.
    pub fn d_all(&self, qs: &[Vec<f64>], omega: f64) -> Vec<f64> {
        let Some(kernel) = self.problem.point_kernel() else { return qs.iter().map(|q| self.d(q, omega)).collect() };
        let flat: Vec<f64> = qs.concat();
        let mut values = Vec::with_capacity(qs.len());
        kernel.value_batch(&flat, omega, &mut values);
        qs.iter()
            .zip(values)
            .map(|(q, v)| match v {
                Some(d) => {
                    self.evaluations.set(self.evaluations.get() + 1);
                    d
                }
                None => self.d(q, omega),
            })
            .collect()
    }

    /// [`HoleProblem::d_gradient`] at each of `qs`, to the bit: in the kernel's SIMD lanes where
    /// [`Problem::point_kernel`] applies.
    pub fn d_gradient_all(&self, qs: &[Vec<f64>], omega: f64) -> Vec<Option<(f64, DVector<f64>)>> {
        let Some(kernel) = self.problem.point_kernel() else { return qs.iter().map(|q| self.d_gradient(q, omega)).collect() };
        let flat: Vec<f64> = qs.concat();
        let mut batch = Vec::with_capacity(qs.len());
        kernel.evaluate_batch(&flat, omega, &mut batch);
        qs.iter()
            .zip(batch)
            .map(|(q, e)| match e {
                Some(e) => {
                    self.evaluations.set(self.evaluations.get() + 1);
                    Some((e.value, DVector::from_column_slice(&e.gradient[..q.len()])))
                }
                None => self.d_gradient(q, omega),
            })
            .collect()
    }

    /// `d` and `∂d/∂q`: with the robust radius, those at the worst of the neighbours (the
    /// gradient there, carried to `q` unchanged: the neighbours move with `q` along the
    /// manifold, to first order by the same step).
    pub fn d_gradient(&self, q: &[f64], omega: f64) -> Option<(f64, DVector<f64>)> {
        let centre = self.point_gradient(q, omega)?;
        if self.problem.robust_radius == 0.0 {
            return Some(centre);
        }
        let mut best = centre;
        for x in self.neighbours(q) {
            if let Some(g) = self.point_gradient(&x, omega)
                && g.0 > best.0 {
                    best = g;
                }
        }
        Some(best)
    }

    /// Points of the hole's manifold at the robust radius from `q`: along ± each direction of
    /// an orthonormal basis of the task's null space at `q` (and ± the diagonals of pairs, for
    /// a null space of at most 3 dimensions), projected back onto the hole; those the
    /// projection does not bring back within the limits are left out, and so are those it
    /// brings back within r/2 of `q` (a direction out through a joint limit at `q`, which the
    /// projection's clamping folds back onto `q`).
    pub fn neighbours(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let p = self.problem;
        let r = p.robust_radius;
        let projector = self.null_space(q);
        let eigen = nalgebra::SymmetricEigen::new(projector);
        let basis: Vec<DVector<f64>> = (0..q.len()).filter(|&i| eigen.eigenvalues[i] > 0.5).map(|i| eigen.eigenvectors.column(i).into_owned()).collect();
        let mut directions: Vec<DVector<f64>> = Vec::new();
        for (i, e) in basis.iter().enumerate() {
            directions.push(e.clone());
            directions.push(-e);
            if basis.len() <= 3 {
                for f in &basis[i + 1..] {
                    directions.push((e + f) / 2f64.sqrt());
                    directions.push((e - f) / 2f64.sqrt());
                    directions.push(-(e + f) / 2f64.sqrt());
                    directions.push((f - e) / 2f64.sqrt());
                }
            }
        }
        directions
            .iter()
            .filter_map(|t| {
                let start: Vec<f64> = q.iter().zip(t.iter()).map(|(a, b)| a + r * b).collect();
                project_to_hole(p.robot, &p.world_from_base, &self.hole, &start, &p.project).filter(|x| p.robot.within_limits(x) && p.wrap.distance(x, q) > 0.5 * r)
            })
            .collect()
    }

    /// `d(q, ω)` at the configuration itself.
    fn point_d(&self, q: &[f64], omega: f64) -> f64 {
        self.evaluations.set(self.evaluations.get() + 1);
        let p = self.problem;
        if p.band > 0.0 {
            let value = match &p.kernel {
                Some(kernel) => self.worst.through(q, omega, p.band, |known| band_value_with_kernel_given(&p.model, kernel, q, omega, p.band, p.metric, known)),
                None => band_value(p.robot, &p.model, q, omega, p.band, p.metric),
            };
            return value.map_or(f64::INFINITY, |b| b.value);
        }
        if p.metric == Metric::Impact
            && let Some(d) = p.kernel.as_ref().and_then(|k| k.value(q, omega))
        {
            return d;
        }
        let kin = forward_kinematics(p.robot, q);
        let jac = tip_jacobian(&kin);
        let mass = mass_matrix(p.robot, &kin);
        let value = match p.metric {
            Metric::Impact => impact(&p.model, &kin, &jac, &mass, omega).map(|r| r.0),
            Metric::Peak => displacement(&p.model, &kin, &jac, &mass, omega).map(|r| r.peak),
        };
        value.unwrap_or(f64::INFINITY)
    }

    /// `d` and `∂d/∂q` at the configuration itself.
    pub(super) fn point_gradient(&self, q: &[f64], omega: f64) -> Option<(f64, DVector<f64>)> {
        self.evaluations.set(self.evaluations.get() + 1);
        let p = self.problem;
        if p.band > 0.0 {
            let gradient = match &p.kernel {
                Some(kernel) => self.worst.through(q, omega, p.band, |known| band_gradient_with_kernel_given(p.robot, &p.model, kernel, q, omega, p.band, p.metric, known).map(|(g, w)| ((g, w), w))),
                None => band_gradient(p.robot, &p.model, q, omega, p.band, p.metric),
            };
            return gradient.ok().map(|(g, _)| (g.value, g.gradient));
        }
        if p.metric == Metric::Impact
            && let Some(e) = p.kernel.as_ref().and_then(|k| k.evaluate(q, omega))
        {
            return Some((e.value, DVector::from_column_slice(&e.gradient[..q.len()])));
        }
        displacement_gradient(p.robot, &p.model, q, omega, p.metric).ok().map(|g| (g.value, g.gradient))
    }

    /// Projects a start onto the hole and checks it: a valid configuration (canonical on
    /// wrapping joints) or why not.
    pub fn accept(&self, q0: &[f64]) -> Result<Vec<f64>, Rejection> {
        let p = self.problem;
        self.accept_projected(project_to_hole(p.robot, &p.world_from_base, &self.hole, q0, &p.project))
    }

    /// [`HoleProblem::accept`] of each start, the valid ones only (`None` for the rest): the
    /// starts projected in the projection's lanes, the projections checked together
    /// ([`HoleProblem::are_free`]); the same answers.
    pub fn accept_all(&self, starts: &[Vec<f64>]) -> Vec<Option<Vec<f64>>> {
        let projected: Vec<Option<Vec<f64>>> = self.project_all(starts).into_iter().map(Result::ok).collect();
        let mut free = self.are_free(&projected.iter().flatten().map(Vec::as_slice).collect::<Vec<_>>()).into_iter();
        projected.into_iter().map(|q| q.filter(|_| free.next().expect("a check per projection"))).collect()
    }

    /// [`HoleProblem::accept`] of a start whose projection onto [`HoleProblem::hole`] (with
    /// the problem's settings) is `projected`.
    pub fn accept_projected(&self, projected: Option<Vec<f64>>) -> Result<Vec<f64>, Rejection> {
        let q = self.canonical_within_limits(projected)?;
        if self.is_free(&q) { Ok(q) } else { Err(Rejection::Collision) }
    }

    /// [`HoleProblem::accept`] without the collision check: the start projected onto the hole,
    /// canonical, within the limits.
    pub fn project(&self, q0: &[f64]) -> Result<Vec<f64>, Rejection> {
        let p = self.problem;
        self.canonical_within_limits(project_to_hole(p.robot, &p.world_from_base, &self.hole, q0, &p.project))
    }

    /// [`HoleProblem::project`] of each start, in SIMD lanes where the arm has 6 or 7 joints
    /// (the same results, to the bit).
    pub fn project_all(&self, starts: &[Vec<f64>]) -> Vec<Result<Vec<f64>, Rejection>> {
        let p = self.problem;
        let projected = project_starts(p.projection.as_ref(), Simd::detected(), p.robot, &p.world_from_base, &self.hole, starts, &p.project);
        projected.into_iter().map(|q| self.canonical_within_limits(q)).collect()
    }

    /// A projection's result made canonical on wrapping joints, or why it is refused.
    fn canonical_within_limits(&self, projected: Option<Vec<f64>>) -> Result<Vec<f64>, Rejection> {
        let p = self.problem;
        match projected.map(|q| p.wrap.canonical(q)) {
            None => Err(Rejection::NotConverged),
            Some(q) if !p.robot.within_limits(&q) => Err(Rejection::JointLimits),
            Some(q) => Ok(q),
        }
    }

    /// A start beyond the joint limits brought onto the edge of the hole's manifold: the joints
    /// outside their limits set to the limit they passed and held there while the others
    /// project. `Err(JointLimits)` when the start is within the limits.
    pub fn project_to_limits(&self, q0: &[f64]) -> Result<Vec<f64>, Rejection> {
        let p = self.problem;
        let mut start = q0.to_vec();
        let mut held = Vec::new();
        for (i, j) in p.robot.joints.iter().enumerate() {
            if !(j.lower..=j.upper).contains(&start[i]) {
                start[i] = start[i].clamp(j.lower, j.upper);
                held.push(i);
            }
        }
        if held.is_empty() {
            return Err(Rejection::JointLimits);
        }
        self.canonical_within_limits(project_holding(p.robot, &p.world_from_base, &self.hole, &start, &p.project, &held))
    }

    /// The collision check of [`HoleProblem::accept`].
    pub fn is_free(&self, q: &[f64]) -> bool {
        self.problem.world.is_valid(self.problem.robot, q)
    }

    /// [`HoleProblem::is_free`] of each of `qs` (the bodies placed in lanes: the same answers).
    pub fn are_free(&self, qs: &[&[f64]]) -> Vec<bool> {
        self.problem.world.are_valid(self.problem.robot, qs)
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
        let a = task_jacobian(&kin);
        let aat = gram(&a) + Matrix6::identity() * 1e-10;
        let Some(c) = aat.cholesky() else { return DMatrix::zeros(n, n) };
        // I − Aᵀ X with X = (A Aᵀ)⁻¹ A, each entry summed over the rows in order.
        let x = c.solve(&a);
        DMatrix::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) - (0..6).fold(0.0, |s, r| s + a[(r, i)] * x[(r, j)]))
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    /// Under the band metric, a configuration's value, gradient and robustness met again (the
    /// memo's worst ω') are those of a hole problem that meets it for the first time, bit for
    /// bit, in either order, at two ω and two bands.
    #[test]
    fn the_worst_omega_memo_gives_the_searchs_bits() {
        let cell = crate::pipeline::Cell::new(crate::task::default_task()).unwrap();
        let task = &cell.task;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut compared, mut off_omega) = (0, 0);
        for band in [0.05, 0.2] {
            let problem = Problem::new(&task.robot, &cell.world, task.scene.world_from_base, &cell.model, Metric::Impact, band, task.collision.rivet_tail);
            let hole = task.scene.holes[0].contact(task.collision.rivet_tail);
            let memo = HoleProblem::new(&problem, hole.clone());
            for k in 0..40 {
                let q = crate::ik::random_configuration(&task.robot, &mut rng);
                for omega in [70.0, 150.0] {
                    let fresh = || HoleProblem::new(&problem, hole.clone());
                    let (d, gradient, robust) = (fresh().point_d(&q, omega), fresh().point_gradient(&q, omega), fresh().robustness(&q, omega));
                    // Value first, then gradient, on even turns; the other way round on odd ones.
                    let (d_memo, gradient_memo) = if k % 2 == 0 {
                        let d = memo.point_d(&q, omega);
                        (d, memo.point_gradient(&q, omega))
                    } else {
                        let g = memo.point_gradient(&q, omega);
                        (memo.point_d(&q, omega), g)
                    };
                    assert_eq!(d.to_bits(), d_memo.to_bits(), "d at {q:?}");
                    assert_eq!(gradient, gradient_memo, "gradient at {q:?}");
                    assert_eq!(robust, memo.robustness(&q, omega), "robustness at {q:?}");
                    assert_eq!(robust, problem.robustness(&q, omega));
                    off_omega += usize::from(robust.is_some_and(|r| r.worst_omega != omega));
                    compared += 1;
                }
            }
            assert!(memo.worst.0.borrow().len() >= 80, "the memo holds every configuration met");
        }
        assert!(compared == 160 && off_omega > 20, "{off_omega} of {compared} with the worst ω' off ω");
    }
}
