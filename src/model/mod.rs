//! The robot model: an immutable serial chain from a root link to a tip frame, read from a URDF.
//!
//! Fixed joints are merged away: every link hangs on the *body* of the nearest movable joint
//! above it (or on the root body), with its placement in that body's frame, and its inertia is
//! added to the body's. Bodies are numbered `0` (the root, which never moves) to `n`, body `i + 1`
//! being moved by joint `i`. Links behind a movable joint that is not on the chain are left out.

mod embedded;
mod srdf;
mod urdf;

use std::path::PathBuf;

use nalgebra::{Matrix3, Vector3};

use crate::math::Pose;

pub use embedded::{panda, PANDA_SRDF, PANDA_TIP, PANDA_URDF};
pub use srdf::{load_srdf_file, parse_srdf, GroupState, Semantics};
pub use urdf::{load_urdf_file, load_urdf_str};

/// How a movable joint moves its child.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis, within limits.
    Prismatic,
}

impl JointKind {
    pub fn is_prismatic(self) -> bool {
        self == JointKind::Prismatic
    }
}

/// A movable joint of the chain.
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// The joint frame at `q = 0` in the frame of the body it hangs on (fixed joints between
    /// them folded in).
    pub parent_from_joint: Pose,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Position limits (rad or m); `±inf` for a continuous joint.
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), `inf` when the URDF gives none.
    pub velocity_limit: f64,
    /// Effort limit (N·m or N), `inf` when the URDF gives none.
    pub effort_limit: f64,
}

/// Mass properties of one body, in the body's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// kg; zero for a massless body.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body axes, kg·m².
    pub inertia_com: Matrix3<f64>,
}

impl BodyInertia {
    pub const MASSLESS: BodyInertia =
        BodyInertia { mass: 0.0, com: Vector3::new(0.0, 0.0, 0.0), inertia_com: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) };

    /// The union of two rigidly joined inertias, both in the same frame.
    pub fn merge(&self, other: &BodyInertia) -> BodyInertia {
        let mass = self.mass + other.mass;
        // Without mass, rotational inertia alone (as a URDF with a zero mass may give) is the
        // same about every point: no parallel-axis term, any centre.
        let com = if mass == 0.0 { self.com } else { (self.com * self.mass + other.com * other.mass) / mass };
        let shifted = |b: &BodyInertia| {
            let d = b.com - com;
            b.inertia_com + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        BodyInertia { mass, com, inertia_com: shifted(self) + shifted(other) }
    }

    /// This inertia seen from a frame in which its own frame sits at `pose`.
    pub fn transformed(&self, pose: &Pose) -> BodyInertia {
        BodyInertia {
            mass: self.mass,
            com: pose.transform_point(&self.com),
            inertia_com: pose.rotation * self.inertia_com * pose.rotation.transpose(),
        }
    }
}

/// Where a mesh's bytes come from.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSource {
    /// A file on disk (resolved against the URDF's folder; may not exist, checked on use).
    File(PathBuf),
    /// Bytes compiled into the binary (the embedded default robot).
    Embedded(&'static [u8]),
}

/// A URDF `<geometry>`.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// Full edge lengths.
    Box { size: [f64; 3] },
    /// Axis along local z, centred.
    Cylinder { radius: f64, length: f64 },
    /// Axis along local z, centred; `length` between the sphere centres.
    Capsule { radius: f64, length: f64 },
    Sphere { radius: f64 },
    Mesh { filename: String, source: MeshSource, scale: [f64; 3] },
}

/// One `<collision>` or `<visual>` element: a geometry placed in its link.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    pub link_from_shape: Pose,
    pub geometry: Geometry,
}

/// A URDF link that belongs to the model, with the geometry kept for collision and drawing.
#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    /// The body it is rigidly attached to (0 = root).
    pub body: usize,
    pub body_from_link: Pose,
    pub collision: Vec<Shape>,
    pub visual: Vec<Shape>,
}

/// An immutable serial-chain robot. Every algorithm takes `&Robot` and the joint vector.
#[derive(Clone, Debug)]
pub struct Robot {
    pub name: String,
    /// The file it was read from, or `embedded:<name>`.
    pub source: String,
    pub root_link: String,
    pub tip_frame: String,
    /// Movable joints, root to tip.
    pub joints: Vec<Joint>,
    /// `joints.len() + 1` bodies; body `i + 1` is moved by joint `i`.
    pub bodies: Vec<BodyInertia>,
    /// Every link on the chain or fixed to it.
    pub links: Vec<Link>,
    /// The tip frame in the last body's frame.
    pub body_from_tip: Pose,
    /// The SRDF's `disable_collisions` pairs (those between links of the model): with an SRDF,
    /// every other pair of links on different bodies is checked for self-collision. `None` (no
    /// SRDF): every pair of links on bodies not joined by one joint.
    pub disabled_collisions: Option<Vec<(String, String)>>,
    /// The SRDF the robot's semantics were read from.
    pub srdf: Option<String>,
    /// The SRDF's named configurations.
    pub states: Vec<GroupState>,
    /// Links and joints of the URDF that the model leaves out (behind movable joints off the
    /// chain, or fixed joints merged away): an SRDF may name them.
    pub left_out_links: Vec<String>,
    pub left_out_joints: Vec<String>,
}

impl Robot {
    /// Degrees of freedom `n`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    pub fn lower_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.lower).collect()
    }

    pub fn upper_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.upper).collect()
    }

    /// Whether every joint value lies within its limits (inclusive).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.iter().zip(&self.joints).all(|(&v, j)| v >= j.lower && v <= j.upper)
    }

    /// Checks that `q` has one finite value per joint.
    pub fn check_configuration(&self, q: &[f64]) -> Result<(), ConfigurationError> {
        if q.len() != self.dof() {
            return Err(ConfigurationError::WrongLength { expected: self.dof(), found: q.len() });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(ConfigurationError::NotFinite { joint: self.joints[i].name.clone(), value: q[i] });
        }
        Ok(())
    }

    /// As [`Robot::check_configuration`], and every value inside its joint's limits.
    pub fn check_within_limits(&self, q: &[f64]) -> Result<(), ConfigurationError> {
        self.check_configuration(q)?;
        match q.iter().zip(&self.joints).find(|(v, j)| **v < j.lower || **v > j.upper) {
            Some((&value, j)) => Err(ConfigurationError::OutsideLimits { joint: j.name.clone(), value, lower: j.lower, upper: j.upper }),
            None => Ok(()),
        }
    }

    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }

    /// An upper bound (m) of how far the tip can be from the root link's origin: the lengths
    /// along the chain (joint offsets, prismatic travel, the tip's offset).
    pub fn reach(&self) -> f64 {
        let hops: f64 = self
            .joints
            .iter()
            .map(|j| j.parent_from_joint.translation.norm() + if j.kind == JointKind::Prismatic { j.lower.abs().max(j.upper.abs()) } else { 0.0 })
            .sum();
        hops + self.body_from_tip.translation.norm()
    }
}

/// Joints whose range exceeds one turn (a UR's ±360°, continuous joints): on them `q` and
/// `q ± 2π` are one posture. Distances are taken to the nearest representative within the limits;
/// a configuration's canonical representative is the one nearest the middle of each range.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Wrap {
    /// Per joint, its limits when it wraps.
    joints: Vec<Option<(f64, f64)>>,
}

const TURN: f64 = 2.0 * std::f64::consts::PI;

/// `v + 2πk` within `[lower, upper]` nearest to `to` (`v` itself when no turn fits).
fn nearest_turn(v: f64, to: f64, lower: f64, upper: f64) -> f64 {
    let (k_min, k_max) = (((lower - v) / TURN).ceil(), ((upper - v) / TURN).floor());
    if !(k_min <= k_max) {
        return v;
    }
    let k = ((to - v) / TURN).round().clamp(k_min, k_max);
    if k == 0.0 {
        v
    } else {
        v + k * TURN
    }
}

impl Wrap {
    pub fn of(robot: &Robot) -> Wrap {
        let joints: Vec<Option<(f64, f64)>> = robot.joints.iter().map(|j| (!j.kind.is_prismatic() && j.upper - j.lower > TURN).then_some((j.lower, j.upper))).collect();
        Wrap { joints: if joints.iter().any(Option::is_some) { joints } else { Vec::new() } }
    }

    /// Whether no joint wraps (every configuration is its own and only representative).
    pub fn is_none(&self) -> bool {
        self.joints.is_empty()
    }

    /// Whether joint `i` wraps.
    pub fn wraps(&self, i: usize) -> bool {
        self.joints.get(i).is_some_and(Option::is_some)
    }

    /// The representative of `q` (each wrapping joint moved by whole turns within its limits)
    /// nearest to `to`.
    pub fn nearest(&self, q: &[f64], to: &[f64]) -> Vec<f64> {
        if self.is_none() {
            return q.to_vec();
        }
        q.iter().zip(to).zip(&self.joints).map(|((&v, &t), j)| j.map_or(v, |(l, u)| nearest_turn(v, t, l, u))).collect()
    }

    /// The canonical representative: each wrapping joint nearest the middle of its range (of
    /// 0 for a continuous joint), so that one posture has one configuration.
    pub fn canonical(&self, mut q: Vec<f64>) -> Vec<f64> {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            if let Some((l, u)) = *j {
                let middle = if (l + u).is_finite() { 0.5 * (l + u) } else { 0.0 };
                *v = nearest_turn(*v, middle, l, u);
            }
        }
        q
    }

    /// `‖b' − a‖²`, `b'` the representative of `b` nearest to `a` (the plain squared distance
    /// when no joint wraps).
    pub fn distance_squared(&self, a: &[f64], b: &[f64]) -> f64 {
        if self.is_none() {
            return a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        }
        a.iter()
            .zip(b)
            .zip(&self.joints)
            .map(|((&x, &y), j)| {
                let y = j.map_or(y, |(l, u)| nearest_turn(y, x, l, u));
                (x - y) * (x - y)
            })
            .sum()
    }

    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.distance_squared(a, b).sqrt()
    }
}

/// A joint vector that does not fit the robot.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigurationError {
    #[error("expected {expected} joint values (one per movable joint), found {found}")]
    WrongLength { expected: usize, found: usize },
    #[error("joint `{joint}` has value {value}; expected a finite number")]
    NotFinite { joint: String, value: f64 },
    #[error("joint `{joint}` has value {value}, outside its limits [{lower}, {upper}]")]
    OutsideLimits { joint: String, value: f64, lower: f64, upper: f64 },
}

/// Errors in reading a URDF. Each names the file, and where it can the line and element.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read `{path}`: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{file}:{line}:{column}: malformed XML: {message}")]
    Xml { file: String, line: u32, column: u32, message: String },
    #[error("{file}:{line}: {element}: {message}")]
    Invalid { file: String, line: u32, element: String, message: String },
    #[error("{file}: {message}")]
    Structure { file: String, message: String },
}
