//! Projections of many starts onto one hole, several at a time in SIMD lanes (8 with AVX-512, 4
//! with AVX2, 2 otherwise; chosen at run time), for arms of 6 and 7 joints.
//!
//! Each lane runs [`super::project::project_to_hole`]'s iterations on its own start: the forward
//! kinematics, the task Jacobian's columns, `A Aᵀ + μ² I`, its Cholesky solve and the step are
//! lane operations in the scalar path's order (see [`crate::vibration::lanes`]), the tests on
//! the result (converged, given up, the step's length, the clamp) are that path's code on the
//! lane's numbers. So every start ends where the scalar projection ends it, to the bit. A lane
//! whose start has ended takes the next one, so the lanes stay busy whatever each start needs.

use std::collections::VecDeque;

use nalgebra::Vector3;

use super::project::{gram_lanes, project_to_hole, solve_spd_lanes, ProjectSettings};
use crate::math::Pose;
use crate::model::Robot;
use crate::task::Hole;
use crate::vibration::kernel::{add3, cross, joint_data, m3, mat_vec, place, v3, JointData, Pose3, M3, V3};
use crate::vibration::lanes::Wide;
use crate::vibration::Simd;

/// The most lanes of any instruction set.
const MAX_LANES: usize = 8;

/// What one lock-step iteration gives for every lane: the tip's offset from the hole, the tool
/// axis, the step before its length is limited, and whether `A Aᵀ + μ² I` was positive definite.
struct Iterate<const N: usize> {
    dp: [[f64; MAX_LANES]; 3],
    z: [[f64; MAX_LANES]; 3],
    step: [[f64; MAX_LANES]; N],
    solved: u32,
}

#[derive(Clone, Debug)]
struct Arm<const N: usize> {
    joints: [JointData; N],
    body_from_tip: Pose,
    world_from_base: Pose,
}

#[derive(Clone, Debug)]
enum Dof {
    Six(Box<Arm<6>>),
    Seven(Box<Arm<7>>),
}

/// The projection of starts onto a hole in lanes, for one robot and base.
#[derive(Clone, Debug)]
pub struct ProjectionKernel {
    arm: Dof,
}

impl ProjectionKernel {
    /// The kernel of an arm of 6 or 7 joints placed at `world_from_base`; `None` for another dof.
    pub fn new(robot: &Robot, world_from_base: &Pose) -> Option<ProjectionKernel> {
        let arm = match robot.dof() {
            6 => Dof::Six(Box::new(Arm { joints: joint_data(robot), body_from_tip: robot.body_from_tip, world_from_base: *world_from_base })),
            7 => Dof::Seven(Box::new(Arm { joints: joint_data(robot), body_from_tip: robot.body_from_tip, world_from_base: *world_from_base })),
            _ => return None,
        };
        Some(ProjectionKernel { arm })
    }

    /// [`project_to_hole`] of every start (in order), [`Simd::detected`]'s lanes at a time;
    /// `robot` is the one the kernel was made for (its joint limits bound the steps).
    pub fn project_all(&self, robot: &Robot, hole: &Hole, starts: &[Vec<f64>], settings: &ProjectSettings) -> Vec<Option<Vec<f64>>> {
        self.project_all_with(Simd::detected(), robot, hole, starts, settings)
    }

    /// [`ProjectionKernel::project_all`] with the lanes of `simd` (at most what the processor
    /// offers, and fewer for four starts or fewer: [`project_starts`]).
    pub fn project_all_with(&self, simd: Simd, robot: &Robot, hole: &Hole, starts: &[Vec<f64>], settings: &ProjectSettings) -> Vec<Option<Vec<f64>>> {
        let base = match &self.arm {
            Dof::Six(arm) => arm.world_from_base,
            Dof::Seven(arm) => arm.world_from_base,
        };
        project_starts(Some(self), simd, robot, &base, hole, starts, settings)
    }
}

/// [`project_to_hole`] of every start (in order): by `kernel` (made for `robot` at
/// `world_from_base`) in the lanes of `simd` when there is one, else one by one.
///
/// Fewer starts take fewer lanes: one goes alone, up to four take at most four lanes (on a Zen 5
/// core an iteration in 8 lanes costs 1.7 times one start's, in 4 lanes 1.6 times).
pub fn project_starts(kernel: Option<&ProjectionKernel>, simd: Simd, robot: &Robot, world_from_base: &Pose, hole: &Hole, starts: &[Vec<f64>], settings: &ProjectSettings) -> Vec<Option<Vec<f64>>> {
    let kernel = kernel.filter(|_| starts.len() > 1);
    let simd = if starts.len() <= 4 && simd.supported() == Simd::Avx512 { Simd::Avx2 } else { simd };
    let mut next = starts.iter().cloned();
    let mut stream = Projections::new(kernel, simd, robot, world_from_base, hole, settings, move || next.next());
    std::iter::from_fn(|| stream.next()).collect()
}

/// One lane's start in progress.
#[derive(Clone, Copy, Debug)]
struct InFlight {
    /// The start's index in the stream.
    index: usize,
    iteration: usize,
    checkpoint: f64,
}

/// The projections of a stream of starts onto one hole, handed out in the starts' order: each
/// [`Projections::next`] is [`project_to_hole`] of the next start. Starts are drawn from the
/// source as lanes fall free, so a few are drawn (and projected) beyond the last one asked for.
pub struct Projections<'k, S> {
    kernel: Option<&'k ProjectionKernel>,
    lanes: usize,
    simd: Simd,
    robot: &'k Robot,
    world_from_base: Pose,
    hole: Hole,
    settings: ProjectSettings,
    source: S,
    exhausted: bool,
    /// Starts drawn so far.
    drawn: usize,
    /// Results of the starts from `handed` on, `None` while in progress.
    ready: VecDeque<Option<Option<Vec<f64>>>>,
    /// Starts handed out so far.
    handed: usize,
    /// `q[j][l]`: joint `j` of lane `l`.
    q: [[f64; MAX_LANES]; 7],
    flight: [Option<InFlight>; MAX_LANES],
}

impl<'k, S: FnMut() -> Option<Vec<f64>>> Projections<'k, S> {
    /// The projections of the starts `source` gives (until it gives `None`) onto `hole` of the
    /// robot placed at `world_from_base`: by `kernel` (made for that robot and base) when there
    /// is one, else one by one by [`project_to_hole`].
    pub fn new(kernel: Option<&'k ProjectionKernel>, simd: Simd, robot: &'k Robot, world_from_base: &Pose, hole: &Hole, settings: &ProjectSettings, source: S) -> Projections<'k, S> {
        let simd = simd.supported();
        // The lanes are x86-64 vector registers; elsewhere the starts go one by one.
        let kernel = if cfg!(target_arch = "x86_64") { kernel } else { None };
        Projections {
            kernel,
            lanes: simd.lanes(),
            simd,
            robot,
            world_from_base: *world_from_base,
            hole: hole.clone(),
            settings: settings.clone(),
            source,
            exhausted: false,
            drawn: 0,
            ready: VecDeque::new(),
            handed: 0,
            q: [[0.0; MAX_LANES]; 7],
            flight: [None; MAX_LANES],
        }
    }

    /// The projection of the next start, or `None` when the source has no more.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Option<Vec<f64>>> {
        let Some(kernel) = self.kernel else {
            let start = (self.source)()?;
            return Some(project_to_hole(self.robot, &self.world_from_base, &self.hole, &start, &self.settings));
        };
        loop {
            if let Some(Some(_)) = self.ready.front() {
                self.handed += 1;
                return self.ready.pop_front().flatten();
            }
            self.fill();
            if self.flight.iter().all(Option::is_none) {
                return None;
            }
            match &kernel.arm {
                Dof::Six(arm) => self.advance(arm),
                Dof::Seven(arm) => self.advance(arm),
            }
        }
    }

    /// Gives every free lane the next start of the source.
    fn fill(&mut self) {
        for l in 0..self.lanes {
            if self.flight[l].is_some() || self.exhausted {
                continue;
            }
            match (self.source)() {
                None => self.exhausted = true,
                Some(start) => {
                    assert_eq!(start.len(), self.robot.dof(), "a start has one value per joint");
                    for (j, x) in start.iter().enumerate() {
                        self.q[j][l] = *x;
                    }
                    self.flight[l] = Some(InFlight { index: self.drawn, iteration: 0, checkpoint: f64::INFINITY });
                    self.drawn += 1;
                    self.ready.push_back(None);
                }
            }
        }
    }

    /// One iteration of every lane's projection; lanes whose start ends record its result.
    fn advance<const N: usize>(&mut self, arm: &Arm<N>) {
        let q: &[[f64; MAX_LANES]; N] = self.q[..N].try_into().expect("N ≤ 7");
        let out = iterate_with(self.simd, arm, &self.hole, self.settings.damping, q);
        let settings = &self.settings;
        let target_axis: Vector3<f64> = -self.hole.normal;
        let cos_tolerance = settings.axis_tolerance.min(std::f64::consts::PI).cos();
        for l in 0..self.lanes {
            let Some(mut flight) = self.flight[l] else { continue };
            let mut qi = [0.0; N];
            for (j, x) in qi.iter_mut().enumerate() {
                *x = self.q[j][l];
            }
            let z = Vector3::new(out.z[0][l], out.z[1][l], out.z[2][l]);
            let dp = Vector3::new(out.dp[0][l], out.dp[1][l], out.dp[2][l]);
            let dz = z - target_axis;
            // The scalar projection's decisions, in its order.
            let ended = if dp.norm() <= settings.position_tolerance && z.dot(&target_axis).clamp(-1.0, 1.0) >= cos_tolerance && self.robot.within_limits(&qi) {
                Some(Some(qi.to_vec()))
            } else {
                let residual = dp.norm() + 0.1 * dz.norm();
                // Given up (not halved over 10 iterations), or `A Aᵀ + μ² I` not positive definite.
                if (flight.iteration % 10 == 0 && residual > 0.5 * flight.checkpoint) || out.solved >> l & 1 == 0 {
                    Some(None)
                } else {
                    if flight.iteration % 10 == 0 {
                        flight.checkpoint = residual;
                    }
                    let mut step = [0.0; N];
                    for (j, s) in step.iter_mut().enumerate() {
                        *s = out.step[j][l];
                    }
                    let length = step.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if length > settings.max_step {
                        let scale = settings.max_step / length;
                        step.iter_mut().for_each(|x| *x *= scale);
                    }
                    for (j, joint) in self.robot.joints.iter().enumerate() {
                        self.q[j][l] = (qi[j] - step[j]).clamp(joint.lower, joint.upper);
                    }
                    flight.iteration += 1;
                    (flight.iteration == settings.max_iterations).then_some(None)
                }
            };
            match ended {
                Some(result) => {
                    self.ready[flight.index - self.handed] = Some(result);
                    self.flight[l] = None;
                }
                None => self.flight[l] = Some(flight),
            }
        }
    }
}

fn iterate_with<const N: usize>(simd: Simd, arm: &Arm<N>, hole: &Hole, damping: f64, q: &[[f64; MAX_LANES]; N]) -> Iterate<N> {
    #[cfg(target_arch = "x86_64")]
    match simd {
        // SAFETY: the features were detected on this processor (`Simd::detected`).
        Simd::Avx512 => unsafe { iterate_avx512(arm, hole, damping, q) },
        Simd::Avx2 => unsafe { iterate_avx2(arm, hole, damping, q) },
        // SSE2 is part of x86-64.
        Simd::Baseline => iterate::<crate::vibration::lanes::F64x2, N>(arm, hole, damping, q),
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (simd, arm, hole, damping, q);
        unreachable!("without x86-64 vector registers the projections go one by one")
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn iterate_avx512<const N: usize>(arm: &Arm<N>, hole: &Hole, damping: f64, q: &[[f64; MAX_LANES]; N]) -> Iterate<N> {
    iterate::<crate::vibration::lanes::F64x8, N>(arm, hole, damping, q)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn iterate_avx2<const N: usize>(arm: &Arm<N>, hole: &Hole, damping: f64, q: &[[f64; MAX_LANES]; N]) -> Iterate<N> {
    iterate::<crate::vibration::lanes::F64x4, N>(arm, hole, damping, q)
}

/// The lane part of one iteration of [`project_to_hole`] (the tip, the task Jacobian `A`, the
/// solve of `(A Aᵀ + μ² I) y = f` and the step `Aᵀ y`), in that function's operations.
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn iterate<T: Wide, const N: usize>(arm: &Arm<N>, hole: &Hole, damping: f64, q: &[[f64; MAX_LANES]; N]) -> Iterate<N> {
    let zero = T::splat(0.0);
    let mut lanes = [zero; N];
    for (x, column) in lanes.iter_mut().zip(q) {
        *x = T::load(column);
    }
    let root = Pose3 { r: m3(&arm.world_from_base.rotation), t: v3(&arm.world_from_base.translation) };
    let placement = place::<T, N, true>(&arm.joints, &arm.body_from_tip, root, &lanes);
    let tip = placement.tip;
    let z: V3<T> = [tip.r[0][2], tip.r[1][2], tip.r[2][2]];
    let dp: V3<T> = [tip.t[0] - T::splat(hole.position.x), tip.t[1] - T::splat(hole.position.y), tip.t[2] - T::splat(hole.position.z)];
    let target = -hole.normal;
    let dz: V3<T> = [z[0] - T::splat(target.x), z[1] - T::splat(target.y), z[2] - T::splat(target.z)];
    // `−[z]×` as `-skew(&z)` builds it.
    let skew: M3<T> = [[zero, -z[2], z[1]], [z[2], zero, -z[0]], [-z[1], z[0], zero]];
    let turn: M3<T> = skew.map(|row| row.map(|x| -x));
    let columns: [[T; 6]; N] = std::array::from_fn(|j| {
        let m = &placement.motion[j];
        let v = add3(m.v, cross(m.w, tip.t));
        let w = mat_vec(&turn, m.w);
        [v[0], v[1], v[2], w[0], w[1], w[2]]
    });
    // `A Aᵀ + μ² I`, each entry summed over the columns in order.
    let sums = gram_lanes(columns);
    let mu2 = T::splat(damping.powi(2));
    let m: [[T; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| if c <= r { sums[r][c] } else { sums[c][r] } + if r == c { mu2 } else { zero }));
    let f = [dp[0], dp[1], dp[2], dz[0], dz[1], dz[2]];
    let (solution, solved) = solve_spd_lanes(&m, &f);
    let mut out = Iterate { dp: [[0.0; MAX_LANES]; 3], z: [[0.0; MAX_LANES]; 3], step: [[0.0; MAX_LANES]; N], solved: T::bits(solved) };
    for (j, column) in columns.iter().enumerate() {
        let mut s = zero;
        for r in 0..6 {
            s = s + column[r] * solution[r];
        }
        s.store(&mut out.step[j]);
    }
    for k in 0..3 {
        dp[k].store(&mut out.dp[k]);
        z[k].store(&mut out.z[k]);
    }
    out
}
