//! The bodies' placements of several configurations at once, in SIMD lanes (4 with AVX2, 2
//! otherwise; chosen at run time), for arms of 6 and 7 joints: the steps of a motion that the
//! collision check visits one after the other.
//!
//! Every lane runs [`super::body_placements_into`]'s operations in its order (the kernels' forward
//! kinematics over `Lane`, with [`super::trig::sin_cos`]), so each
//! configuration's placements are that function's, to the bit.

use crate::math::Pose;
use crate::model::Robot;
use crate::vibration::kernel::{joint_data, m3, place, v3, JointData, Pose3};
use crate::vibration::lanes::Wide;
use crate::vibration::Simd;

/// The most configurations placed together.
pub const MAX_LANES: usize = 4;

#[derive(Clone, Debug)]
struct Arm<const N: usize> {
    joints: [JointData; N],
    body_from_tip: Pose,
}

#[derive(Clone, Debug)]
enum Dof {
    Six(Box<Arm<6>>),
    Seven(Box<Arm<7>>),
}

/// One lane call's output: per body `1 … N`, its rotation (row by row) and translation, lane by
/// lane.
struct Placed<const N: usize> {
    r: [[[[f64; MAX_LANES]; 3]; 3]; N],
    t: [[[f64; MAX_LANES]; 3]; N],
}

/// The bodies' placements of one robot in lanes.
#[derive(Clone, Debug)]
pub struct PlacementLanes {
    arm: Dof,
    simd: Simd,
}

impl PlacementLanes {
    /// For an arm of 6 or 7 joints; `None` for another dof, or without x86-64 vector registers.
    pub fn new(robot: &Robot) -> Option<PlacementLanes> {
        Self::with(Simd::detected(), robot)
    }

    /// As [`PlacementLanes::new`], with at most `simd`'s lanes (AVX-512 runs 4, as AVX2).
    pub fn with(simd: Simd, robot: &Robot) -> Option<PlacementLanes> {
        if !cfg!(target_arch = "x86_64") {
            return None;
        }
        let arm = match robot.dof() {
            6 => Dof::Six(Box::new(Arm { joints: joint_data(robot), body_from_tip: robot.body_from_tip })),
            7 => Dof::Seven(Box::new(Arm { joints: joint_data(robot), body_from_tip: robot.body_from_tip })),
            _ => return None,
        };
        let simd = match simd.supported() {
            Simd::Avx512 | Simd::Avx2 => Simd::Avx2,
            Simd::Baseline => Simd::Baseline,
        };
        Some(PlacementLanes { arm, simd })
    }

    /// Configurations placed by one call.
    pub fn lanes(&self) -> usize {
        self.simd.lanes().min(MAX_LANES)
    }

    /// `out[l]`: [`super::body_placements_into`] of `qs[l]` from `world_from_root`, for
    /// `qs.len() ≤` [`PlacementLanes::lanes`] configurations of the arm's dof (`out` at least as
    /// long; each list cleared first).
    pub fn place_into(&self, qs: &[&[f64]], world_from_root: &Pose, out: &mut [Vec<Pose>]) {
        assert!(qs.len() <= self.lanes() && out.len() >= qs.len(), "at most {} configurations, and room for each", self.lanes());
        match &self.arm {
            Dof::Six(arm) => self.place_arm(arm, qs, world_from_root, out),
            Dof::Seven(arm) => self.place_arm(arm, qs, world_from_root, out),
        }
    }

    fn place_arm<const N: usize>(&self, arm: &Arm<N>, qs: &[&[f64]], world_from_root: &Pose, out: &mut [Vec<Pose>]) {
        let mut q = [[0.0; MAX_LANES]; N];
        for (l, ql) in qs.iter().enumerate() {
            assert_eq!(ql.len(), N, "joint vector length must equal the robot's dof");
            for (j, &x) in ql.iter().enumerate() {
                q[j][l] = x;
            }
        }
        let placed = place_with(self.simd, arm, world_from_root, &q);
        for (l, bodies) in out.iter_mut().enumerate().take(qs.len()) {
            bodies.clear();
            bodies.push(*world_from_root);
            for b in 0..N {
                let rotation = nalgebra::Matrix3::from_fn(|i, j| placed.r[b][i][j][l]);
                let translation = nalgebra::Vector3::from_fn(|i, _| placed.t[b][i][l]);
                bodies.push(Pose::new(rotation, translation));
            }
        }
    }
}

fn place_with<const N: usize>(simd: Simd, arm: &Arm<N>, root: &Pose, q: &[[f64; MAX_LANES]; N]) -> Placed<N> {
    #[cfg(target_arch = "x86_64")]
    match simd {
        // SAFETY: the features were detected on this processor (`Simd::supported`).
        Simd::Avx512 | Simd::Avx2 => unsafe { place_avx2(arm, root, q) },
        // SSE2 is part of x86-64.
        Simd::Baseline => place_lanes::<crate::vibration::lanes::F64x2, N>(arm, root, q),
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (simd, arm, root, q);
        unreachable!("without x86-64 vector registers the placements go one by one")
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn place_avx2<const N: usize>(arm: &Arm<N>, root: &Pose, q: &[[f64; MAX_LANES]; N]) -> Placed<N> {
    place_lanes::<crate::vibration::lanes::F64x4, N>(arm, root, q)
}

#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn place_lanes<T: Wide, const N: usize>(arm: &Arm<N>, root: &Pose, q: &[[f64; MAX_LANES]; N]) -> Placed<N> {
    let zero = T::splat(0.0);
    let mut lanes = [zero; N];
    for (x, column) in lanes.iter_mut().zip(q) {
        *x = T::load(column);
    }
    let root = Pose3 { r: m3(&root.rotation), t: v3(&root.translation) };
    let placement = place::<T, N, true>(&arm.joints, &arm.body_from_tip, root, &lanes);
    let mut out = Placed { r: [[[[0.0; MAX_LANES]; 3]; 3]; N], t: [[[0.0; MAX_LANES]; 3]; N] };
    for (b, pose) in placement.placed.iter().enumerate() {
        for i in 0..3 {
            for j in 0..3 {
                pose.r[i][j].store(&mut out.r[b][i][j]);
            }
            pose.t[i].store(&mut out.t[b][i]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::body_placements_into;
    use crate::math::rotation_about;
    use crate::model::JointKind;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};

    /// Every lane's placements are the scalar function's, to the bit: the Panda, the same arm
    /// with a prismatic joint and turned axes, and a six-joint arm, 2 and 4 lanes, partly filled.
    #[test]
    fn lanes_place_the_bodies_as_one_configuration_after_the_other() {
        let panda = crate::model::panda("bar_tip").unwrap();
        let mut other = panda.clone();
        other.joints[2].kind = JointKind::Prismatic;
        other.joints[2].axis = Vector3::new(0.0, 0.6, 0.8);
        (other.joints[2].lower, other.joints[2].upper) = (-0.2, 0.3);
        other.joints[4].axis = Vector3::new(0.6, 0.0, -0.8);
        other.joints[5].axis = -Vector3::y();
        let mut six = panda.clone();
        six.joints.truncate(6);
        six.links.truncate(7);
        let root = Pose::new(rotation_about(&Vector3::new(0.6, 0.0, 0.8), -0.4), Vector3::new(-0.3, 0.2, 0.1));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut compared = 0;
        for robot in [&panda, &other, &six] {
            for simd in [Simd::Avx2, Simd::Baseline] {
                let Some(lanes) = PlacementLanes::with(simd, robot) else { continue };
                let mut out = vec![Vec::new(); lanes.lanes()];
                let mut one = Vec::new();
                for round in 0..200 {
                    let count = 1 + round % lanes.lanes();
                    // Within the limits and far beyond them (the sines' reduction of large angles).
                    let qs: Vec<Vec<f64>> =
                        (0..count).map(|_| robot.joints.iter().map(|j| if round % 5 == 0 { rng.random_range(-40.0..40.0) } else { rng.random_range(j.lower..=j.upper) }).collect()).collect();
                    let refs: Vec<&[f64]> = qs.iter().map(Vec::as_slice).collect();
                    lanes.place_into(&refs, &root, &mut out);
                    for (q, bodies) in qs.iter().zip(&out) {
                        body_placements_into(robot, q, &root, &mut one);
                        assert_eq!(bodies.len(), one.len());
                        for (a, b) in bodies.iter().zip(&one) {
                            assert_eq!(a.rotation, b.rotation, "at {q:?}");
                            assert_eq!(a.translation, b.translation, "at {q:?}");
                        }
                        compared += 1;
                    }
                }
            }
        }
        assert!(cfg!(not(target_arch = "x86_64")) || compared > 1000, "{compared} configurations compared");
    }
}
