//! `d` and its exact gradient for arms of 6 and 7 joints, sized at compile time: no heap
//! allocation per evaluation, and a batch form that evaluates several configurations at once in
//! SIMD lanes (struct of arrays; 8 lanes with AVX-512, 4 with AVX2, chosen at run time).
//!
//! The kernel covers the default model: the `impact` metric, damping proportional to stiffness
//! (the tridiagonal reduction of [`super::response`]), up to [`MAX_HARMONICS`] harmonics, 3 or 6
//! response rows, a fixed force direction or the tool axis. It performs the operations of
//! [`super::displacement_gradient`]'s general path one for one, in the same order, so that its
//! results equal that path's to the bit; a lane of the batch equals the scalar kernel to the bit
//! (see [`super::lanes`]). A configuration the kernel cannot finish alike (a singular system, a
//! zero displacement, a column the reduction skips in some lanes only) is handed to the general
//! path, which decides it.

use super::lanes::{Counted, Cx, Lane, OperationCounts, Wide};
use super::VibrationModel;
use crate::math::Pose;
use crate::model::{JointKind, Robot};

/// The most harmonics the kernel holds; more go to the general path.
pub const MAX_HARMONICS: usize = 16;

/// `[f(0), f(1), …]` written out as a loop (no closure: everything stays inlined into the
/// entry point compiled for the lanes' instruction set).
macro_rules! build {
    ($len:expr, $init:expr, |$i:ident| $body:expr) => {{
        let mut out = [$init; $len];
        for $i in 0..$len {
            out[$i] = $body;
        }
        out
    }};
}

pub(crate) type V3<T> = [T; 3];
pub(crate) type M3<T> = [[T; 3]; 3];

#[inline(always)]
pub(crate) fn v3<T: Lane>(v: &nalgebra::Vector3<f64>) -> V3<T> {
    [T::splat(v.x), T::splat(v.y), T::splat(v.z)]
}

#[inline(always)]
pub(crate) fn m3<T: Lane>(m: &nalgebra::Matrix3<f64>) -> M3<T> {
    let z = T::splat(0.0);
    build!(3, [z; 3], |i| build!(3, z, |j| T::splat(m[(i, j)])))
}

#[inline(always)]
pub(crate) fn add3<T: Lane>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn scale3<T: Lane>(a: V3<T>, s: T) -> V3<T> {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// nalgebra's `Vector3::dot`: `a + b + c`.
#[inline(always)]
pub(crate) fn dot3<T: Lane>(a: V3<T>, b: V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(crate) fn cross<T: Lane>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// nalgebra's product of 3×3 by 3-vector: the columns accumulated in order.
#[inline(always)]
pub(crate) fn mat_vec<T: Lane>(m: &M3<T>, v: V3<T>) -> V3<T> {
    build!(3, v[0], |i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

#[inline(always)]
fn mat_mul<T: Lane>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    build!(3, a[0], |i| build!(3, a[0][0], |j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]))
}

/// `a bᵀ`.
#[inline(always)]
fn mat_mul_transposed<T: Lane>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    build!(3, a[0], |i| build!(3, a[0][0], |j| a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2]))
}

#[derive(Clone, Copy)]
pub(crate) struct Pose3<T> {
    pub r: M3<T>,
    pub t: V3<T>,
}

#[inline(always)]
fn compose<T: Lane>(a: &Pose3<T>, b: &Pose3<T>) -> Pose3<T> {
    Pose3 { r: mat_mul(&a.r, &b.r), t: add3(mat_vec(&a.r, b.t), a.t) }
}

/// A twist `[angular; linear]` (see [`crate::math::Motion`]).
#[derive(Clone, Copy)]
pub(crate) struct Twist<T> {
    pub w: V3<T>,
    pub v: V3<T>,
}

/// A wrench `[moment; force]` (see [`crate::math::Force`]).
#[derive(Clone, Copy)]
struct Wrench<T> {
    n: V3<T>,
    f: V3<T>,
}

#[inline(always)]
fn twist_cross<T: Lane>(a: &Twist<T>, b: &Twist<T>) -> Twist<T> {
    Twist { w: cross(a.w, b.w), v: add3(cross(a.w, b.v), cross(a.v, b.w)) }
}

#[inline(always)]
fn power<T: Lane>(a: &Twist<T>, f: &Wrench<T>) -> T {
    dot3(a.w, f.n) + dot3(a.v, f.f)
}

#[derive(Clone, Copy)]
struct Inertia<T> {
    mass: T,
    h: V3<T>,
    i: M3<T>,
}

impl<T: Lane> Inertia<T> {
    #[inline(always)]
    fn zero() -> Inertia<T> {
        let z = T::splat(0.0);
        Inertia { mass: z, h: [z; 3], i: [[z; 3]; 3] }
    }

    #[inline(always)]
    fn add(&self, o: &Inertia<T>) -> Inertia<T> {
        Inertia {
            mass: self.mass + o.mass,
            h: add3(self.h, o.h),
            i: build!(3, self.i[0], |r| build!(3, self.mass, |c| self.i[r][c] + o.i[r][c])),
        }
    }

    #[inline(always)]
    fn apply(&self, s: &Twist<T>) -> Wrench<T> {
        Wrench { n: add3(mat_vec(&self.i, s.w), cross(self.h, s.v)), f: add3(scale3(s.v, self.mass), cross(s.w, self.h)) }
    }
}

/// What a joint's motion does to its placement, fixed by the robot.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Turn {
    Prismatic,
    /// About ±x, ±y or ±z: `(k, positive)`.
    Aligned(usize, bool),
    General,
}

#[derive(Clone, Debug)]
pub(crate) struct JointData {
    parent_from_joint: Pose,
    axis: nalgebra::Vector3<f64>,
    turn: Turn,
}

/// The joints' unit twists, the bodies placed (body `i + 1` at `i`) and the tip frame of an arm of
/// `N` joints at `q`, from its root placed at `root`.
pub(crate) struct Placement<T, const N: usize> {
    pub motion: [Twist<T>; N],
    pub placed: [Pose3<T>; N],
    pub tip: Pose3<T>,
}

/// The arm's joints as the kernels read them.
pub(crate) fn joint_data<const N: usize>(robot: &Robot) -> [JointData; N] {
    std::array::from_fn(|i| {
        let joint = &robot.joints[i];
        let axis = joint.axis;
        let turn = match joint.kind {
            JointKind::Prismatic => Turn::Prismatic,
            JointKind::Revolute | JointKind::Continuous => match (0..3).find(|&k| axis[k].abs() == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0) {
                Some(k) => Turn::Aligned(k, axis[k] > 0.0),
                None => Turn::General,
            },
        };
        JointData { parent_from_joint: joint.parent_from_joint, axis, turn }
    })
}

/// Forward kinematics over lanes: the operations of `kinematics::forward_kinematics_by`, one for
/// one, so a lane's bits are those of the scalar path with the same sines and cosines: libm's,
/// or [`crate::kinematics::trig::sin_cos`]'s when `REDUCED` (called here, not passed in as a
/// function, so that it is inlined into a caller compiled for wider registers).
#[inline(always)]
pub(crate) fn place<T: Lane, const N: usize, const REDUCED: bool>(joints: &[JointData; N], body_from_tip: &Pose, root: Pose3<T>, q: &[T; N]) -> Placement<T, N> {
    let zero = T::splat(0.0);
    let one = T::splat(1.0);
    let identity: M3<T> = build!(3, [zero; 3], |i| build!(3, zero, |j| if i == j { one } else { zero }));
    let mut current = root;
    let mut motion = [Twist { w: [zero; 3], v: [zero; 3] }; N];
    let mut placed = [current; N];
    for (i, joint) in joints.iter().enumerate() {
        let parent = Pose3 { r: m3(&joint.parent_from_joint.rotation), t: v3(&joint.parent_from_joint.translation) };
        let at = compose(&current, &parent);
        let axis_local: V3<T> = v3(&joint.axis);
        let axis = mat_vec(&at.r, axis_local);
        let child = match joint.turn {
            Turn::Prismatic => {
                motion[i] = Twist { w: [zero; 3], v: axis };
                compose(&at, &Pose3 { r: identity, t: scale3(axis_local, q[i]) })
            }
            Turn::Aligned(k, positive) => {
                motion[i] = Twist { w: axis, v: cross(at.t, axis) };
                let (s, c) = if REDUCED { crate::kinematics::trig::sin_cos(q[i]) } else { q[i].sin_cos() };
                let (u, v) = ((k + 1) % 3, (k + 2) % 3);
                let s = if positive { s } else { -s };
                let mut r = [[zero; 3]; 3];
                for row in 0..3 {
                    let w = &at.r[row];
                    r[row][u] = w[u] * c + w[v] * s;
                    r[row][v] = w[u] * -s + w[v] * c;
                    r[row][k] = w[k] * ((one - c) + c);
                }
                Pose3 { r, t: at.t }
            }
            Turn::General => {
                motion[i] = Twist { w: axis, v: cross(at.t, axis) };
                let (s, c) = if REDUCED { crate::kinematics::trig::sin_cos(q[i]) } else { q[i].sin_cos() };
                let t = one - c;
                let [x, y, z] = axis_local;
                let turn = [
                    [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
                    [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                    [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
                ];
                Pose3 { r: mat_mul(&at.r, &turn), t: at.t }
            }
        };
        placed[i] = child;
        current = child;
    }
    let tip = compose(&current, &Pose3 { r: m3(&body_from_tip.rotation), t: v3(&body_from_tip.translation) });
    Placement { motion, placed, tip }
}

/// The robot and model constants a kernel of `N` joints reads.
#[derive(Clone, Debug)]
struct Plan<const N: usize> {
    joints: [JointData; N],
    /// Bodies 1 … N (the root's inertia never enters `M`); `None` for a massless body.
    bodies: [Option<crate::model::BodyInertia>; N],
    body_from_tip: Pose,
    /// `1/√K_i`.
    scale: [f64; N],
    /// `c` of `C = c K`.
    ratio: f64,
    /// `h`.
    harmonics: usize,
    /// `a_k`, k = 1 … h.
    coefficients: [f64; MAX_HARMONICS],
    /// `a_k φ_k` at θ = 0.
    weights: [(f64, f64); MAX_HARMONICS],
    rows: usize,
    force_direction: Option<nalgebra::Vector3<f64>>,
}

/// One configuration's `d` and `∂d/∂q`, sized for the largest arm the kernel takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// `d`, m.
    pub value: f64,
    /// `∂d/∂q` in its first `dof` entries.
    pub gradient: [f64; 7],
    /// `x(0)` in its first `rows` entries.
    pub impact_vector: [f64; 6],
}

impl Evaluation {
    /// As the general path's [`super::Gradient`].
    pub fn into_gradient(self, dof: usize, rows: usize) -> super::Gradient {
        super::Gradient {
            value: self.value,
            gradient: nalgebra::DVector::from_column_slice(&self.gradient[..dof]),
            impact_vector: nalgebra::DVector::from_column_slice(&self.impact_vector[..rows]),
            peak_phase: None,
        }
    }
}

/// What [`Plan::prepare`] finds of a configuration, for any ω: the joints' motion subspaces,
/// the composite inertias and their momenta, the tip's position, the Jacobian, the mass matrix,
/// the force direction, the reduced `T` (in `a`'s diagonal and subdiagonal), `P = S Q`,
/// `γ = Pᵀ J_vᵀ u`, `B = J_r P`, and the lanes the general path must decide.
struct Prepared<T: Lane, const N: usize> {
    motion: [Twist<T>; N],
    composite: [Inertia<T>; N],
    momentum: [Wrench<T>; N],
    p: V3<T>,
    jac: [[T; N]; 6],
    mass: [[T; N]; N],
    u: V3<T>,
    a: [[T; N]; N],
    pm: [[T; N]; N],
    gamma: [Cx<T>; N],
    b: [[T; N]; 6],
    redo: T::Mask,
}

/// A kernel's answer for a batch's lanes before the exceptional ones are re-done.
struct LaneOutput<T: Lane, const N: usize> {
    value: T,
    gradient: [T; N],
    impact: [T; 6],
    /// Lanes the general path must decide.
    redo: T::Mask,
}

impl<const N: usize> Plan<N> {
    fn new(robot: &Robot, model: &VibrationModel) -> Option<Plan<N>> {
        if robot.dof() != N || model.coefficients.len() > MAX_HARMONICS {
            return None;
        }
        let ratio = super::response::proportional_damping(model)?;
        let joints = joint_data(robot);
        let bodies = std::array::from_fn(|i| Some(robot.bodies[i + 1].clone()).filter(|b| b.mass != 0.0));
        let h = model.coefficients.len();
        let coefficients = std::array::from_fn(|k| if k < h { model.coefficients[k] } else { 0.0 });
        let weights = coefficients.map(|a| {
            let w = super::linalg::C64::from_polar(a, 0.0);
            (w.re, w.im)
        });
        Some(Plan {
            joints,
            bodies,
            body_from_tip: robot.body_from_tip,
            scale: std::array::from_fn(|i| 1.0 / model.stiffness[i].sqrt()),
            ratio,
            harmonics: h,
            coefficients,
            weights,
            rows: model.rows,
            force_direction: model.force_direction,
        })
    }

    /// The kernel over lanes `T`, `q[i]` joint `i` of every lane.
    #[inline(always)]
    fn evaluate<T: Lane, F: Harmonics<T, N>, const GRADIENT: bool>(&self, q: &[T; N], omega: f64, work: &mut Workspace<T, N, F>) -> LaneOutput<T, N> {
        self.answer::<T, F, GRADIENT>(&self.prepare(q), omega, work)
    }

    /// [`Plan::evaluate`] of a configuration already prepared.
    #[inline(always)]
    fn answer<T: Lane, F: Harmonics<T, N>, const GRADIENT: bool>(&self, prepared: &Prepared<T, N>, omega: f64, work: &mut Workspace<T, N, F>) -> LaneOutput<T, N> {
        let (value, impact, redo) = self.respond(prepared, omega, work);
        if !GRADIENT {
            return LaneOutput { value, gradient: [T::splat(0.0); N], impact, redo };
        }
        self.adjoint(prepared, omega, work, value, impact, redo)
    }

    /// The part of `d` at `q` that no ω enters: the kinematics, the mass matrix and its
    /// reduction.
    #[inline(always)]
    fn prepare<T: Lane>(&self, q: &[T; N]) -> Prepared<T, N> {
        let zero = T::splat(0.0);
        let one = T::splat(1.0);
        let mut redo = T::none();

        // Forward kinematics (`kinematics::forward_kinematics` from the identity).
        let identity: M3<T> = build!(3, [zero; 3], |i| build!(3, zero, |j| if i == j { one } else { zero }));
        let Placement { motion, placed, tip } = place::<T, N, false>(&self.joints, &self.body_from_tip, Pose3 { r: identity, t: [zero; 3] }, q);
        let p = tip.t;

        // The Jacobian, rows 0–2 linear and 3–5 angular.
        let mut jac = [[zero; N]; 6];
        for (j, s) in motion.iter().enumerate() {
            let v = add3(s.v, cross(s.w, p));
            for r in 0..3 {
                jac[r][j] = v[r];
                jac[r + 3][j] = s.w[r];
            }
        }

        // Composite inertias and the mass matrix (`dynamics::crba`).
        let mut composite = [Inertia::zero(); N];
        let mut acc = Inertia::zero();
        for j in (0..N).rev() {
            let body = match &self.bodies[j] {
                None => Inertia::zero(),
                Some(b) => {
                    let pose = &placed[j];
                    let com = add3(mat_vec(&pose.r, v3(&b.com)), pose.t);
                    let i_com = mat_mul_transposed(&mat_mul(&pose.r, &m3(&b.inertia_com)), &pose.r);
                    let n2 = com[0] * com[0] + com[1] * com[1] + com[2] * com[2];
                    let mass = T::splat(b.mass);
                    let shift: M3<T> = build!(3, [zero; 3], |r| build!(3, zero, |c| identity[r][c] * n2 - com[r] * com[c]));
                    Inertia {
                        mass,
                        h: scale3(com, mass),
                        i: build!(3, [zero; 3], |r| build!(3, zero, |c| i_com[r][c] + shift[r][c] * mass)),
                    }
                }
            };
            acc = acc.add(&body);
            composite[j] = acc;
        }
        let no_wrench = Wrench { n: [zero; 3], f: [zero; 3] };
        let momentum: [Wrench<T>; N] = build!(N, no_wrench, |j| composite[j].apply(&motion[j]));
        let mut mass = [[zero; N]; N];
        for j in 0..N {
            for i in 0..=j {
                let v = power(&motion[i], &momentum[j]);
                mass[i][j] = v;
                mass[j][i] = v;
            }
        }

        let u: V3<T> = match &self.force_direction {
            Some(u) => v3(u),
            None => [tip.r[0][2], tip.r[1][2], tip.r[2][2]],
        };
        let g: [T; N] = build!(N, zero, |j| jac[0][j] * u[0] + jac[1][j] * u[1] + jac[2][j] * u[2]);

        // The reduction S M S = Q T Qᵀ (`linalg::tridiagonalize`), `a[r][c] = (s_c M_cr) s_r`.
        let scale: [T; N] = build!(N, zero, |i| T::splat(self.scale[i]));
        let mut a = [[zero; N]; N];
        for r in 0..N {
            for c in 0..N {
                a[r][c] = scale[c] * mass[c][r] * scale[r];
            }
        }
        let mut qm = identity_n::<T, N>();
        let (mut v, mut w) = ([zero; N], [zero; N]);
        for k in 0..N.saturating_sub(2) {
            let mut norm = T::splat(-0.0);
            for c in k + 1..N {
                norm = norm + a[k][c] * a[k][c];
            }
            let norm = norm.sqrt();
            let skip = norm.eq(zero);
            if T::all(skip) {
                continue;
            }
            redo = T::or(redo, skip);
            let alpha = T::select(a[k][k + 1].gt(zero), -norm, norm);
            v[k + 1..N].copy_from_slice(&a[k][k + 1..N]);
            v[k + 1] = v[k + 1] - alpha;
            let mut vnorm = T::splat(-0.0);
            for c in k + 1..N {
                vnorm = vnorm + v[c] * v[c];
            }
            let vnorm = vnorm.sqrt();
            for x in &mut v[k + 1..N] {
                *x = *x / vnorm;
            }
            v[k] = zero;
            for i in k..N {
                let mut s = T::splat(-0.0);
                for c in k + 1..N {
                    s = s + a[i][c] * v[c];
                }
                w[i] = s;
            }
            let mut cdot = T::splat(-0.0);
            for c in k + 1..N {
                cdot = cdot + v[c] * w[c];
            }
            for i in k..N {
                w[i] = T::splat(2.0) * (w[i] - cdot * v[i]);
            }
            for i in k..N {
                let (vi, wi) = (v[i], w[i]);
                for c in k..N {
                    a[i][c] = a[i][c] - (vi * w[c] + wi * v[c]);
                }
            }
            for row in qm.iter_mut() {
                let mut dot = T::splat(-0.0);
                for c in k + 1..N {
                    dot = dot + row[c] * v[c];
                }
                for c in k + 1..N {
                    row[c] = row[c] - T::splat(2.0) * dot * v[c];
                }
            }
        }
        // P = S Q.
        let pm: [[T; N]; N] = build!(N, [zero; N], |i| build!(N, zero, |j| scale[i] * qm[i][j]));
        let gamma: [Cx<T>; N] = build!(N, Cx::zero(), |i| {
            let mut s = T::splat(-0.0);
            for j in 0..N {
                s = s + pm[j][i] * g[j];
            }
            Cx::real(s)
        });

        // B = J_r P (for the tip phasors).
        let rows = self.rows;
        let mut b = [[zero; N]; 6];
        for r in 0..rows {
            for i in 0..N {
                let mut s = T::splat(-0.0);
                for j in 0..N {
                    s = s + jac[r][j] * pm[j][i];
                }
                b[r][i] = s;
            }
        }
        Prepared { motion, composite, momentum, p, jac, mass, u, a, pm, gamma, b, redo }
    }

    /// `d` and `x(0)` at ω from a prepared configuration, the harmonics' factorisations and
    /// solutions left in `work`; with the lanes the general path must decide.
    #[inline(always)]
    fn respond<T: Lane, F: Harmonics<T, N>>(&self, prepared: &Prepared<T, N>, omega: f64, work: &mut Workspace<T, N, F>) -> (T, [T; 6], T::Mask) {
        let zero = T::splat(0.0);
        let Prepared { a, gamma, b, .. } = prepared;
        let mut redo = prepared.redo;
        // T_k = (1 + j kω c) I − (kω)² T, factorised together (`linalg::TridiagonalFamily`).
        let h = self.harmonics;
        let Workspace { family, y_hat, .. } = work;
        redo = T::or(redo, family.factorise_all(h, omega, self.ratio, a));
        family.solve_all(h, gamma, y_hat);

        // Tip phasors c_k = a_k B ŷ_k.
        let rows = self.rows;
        let mut impact = [zero; 6];
        for (m, yk) in y_hat[..h].iter().enumerate() {
            let a_k = T::splat(self.coefficients[m]);
            for r in 0..rows {
                let mut s = Cx::zero();
                for i in 0..N {
                    s = s.add(yk[i].scale(b[r][i]));
                }
                impact[r] = impact[r] + s.scale(a_k).re;
            }
        }
        let mut norm_squared = zero;
        for x in &impact[..rows] {
            norm_squared = norm_squared + *x * *x;
        }
        (norm_squared.sqrt(), impact, redo)
    }

    /// `d`'s gradient at ω by the adjoint pass (`gradient::displacement_gradient`), after
    /// [`Plan::respond`] left the harmonics in `work`.
    #[inline(always)]
    fn adjoint<T: Lane, F: Harmonics<T, N>>(&self, prepared: &Prepared<T, N>, omega: f64, work: &mut Workspace<T, N, F>, value: T, impact: [T; 6], mut redo: T::Mask) -> LaneOutput<T, N> {
        let zero = T::splat(0.0);
        let Prepared { motion, composite, momentum, jac, pm, .. } = prepared;
        let (p, u) = (prepared.p, prepared.u);
        let h = self.harmonics;
        let rows = self.rows;
        let no_wrench = Wrench { n: [zero; 3], f: [zero; 3] };
        let Workspace { family, y_hat, lambda } = work;
        let z = self.weighted_p_sum(&pm, &y_hat[..h]);
        let mut x = [zero; 6];
        for r in 0..rows {
            let mut s = T::splat(-0.0);
            for j in 0..N {
                s = s + jac[r][j] * z[j];
            }
            x[r] = s;
        }
        let mut xx = T::splat(-0.0);
        for xr in &x[..rows] {
            xx = xx + *xr * *xr;
        }
        let norm = xx.sqrt();
        redo = T::or(redo, norm.eq(zero));
        let rv: [T; 6] = build!(6, zero, |r| if r < rows { x[r] / norm } else { zero });
        let s: [T; N] = build!(N, zero, |j| {
            let mut t = T::splat(-0.0);
            for i in 0..rows {
                t = t + jac[i][j] * rv[i];
            }
            t
        });
        let sigma: [Cx<T>; N] = build!(N, Cx::zero(), |i| {
            let mut t = T::splat(-0.0);
            for j in 0..N {
                t = t + pm[j][i] * s[j];
            }
            Cx::real(t)
        });
        family.solve_all(h, &sigma, lambda);
        // Ŵ = Σ_k (kω)² Re(w_k λ̂_k ŷ_kᵀ), column-major as `w[column][row]`.
        let mut w_hat = [[zero; N]; N];
        for m in 0..h {
            let (wr, wi) = self.weights[m];
            let square = ((m + 1) as f64 * omega).powi(2);
            let scale = Cx::splat((wr * square, wi * square));
            // μ's real and imaginary parts apart, so a column's update runs down contiguous rows.
            let mu: [Cx<T>; N] = build!(N, Cx::zero(), |i| lambda[m][i].mul(scale));
            let (mu_re, mu_im): ([T; N], [T; N]) = (mu.map(|x| x.re), mu.map(|x| x.im));
            for (column, yj) in w_hat.iter_mut().zip(&y_hat[m]) {
                for ((x, &re), &im) in column.iter_mut().zip(&mu_re).zip(&mu_im) {
                    *x = *x + (re * yj.re - im * yj.im);
                }
            }
        }
        let rho = self.weighted_p_sum(&pm, &lambda[..h]);
        // W = P Ŵ Pᵀ (`gradient::congruence`), kept by columns (`[column][row]`, as `t = Ŵ Pᵀ`)
        // so that every sum runs down contiguous rows.
        let mut t = [[zero; N]; N];
        for j in 0..N {
            for k in 0..N {
                let pjk = pm[j][k];
                for i in 0..N {
                    t[j][i] = t[j][i] + w_hat[k][i] * pjk;
                }
            }
        }
        let pt: [[T; N]; N] = build!(N, [zero; N], |k| build!(N, zero, |i| pm[i][k]));
        let mut wm = [[zero; N]; N];
        for j in 0..N {
            for k in 0..N {
                let tkj = t[j][k];
                for i in 0..N {
                    wm[j][i] = wm[j][i] + pt[k][i] * tkj;
                }
            }
        }

        // r·(∂J_r/∂q) z + ρ·(∂J_vᵀ/∂q) u (`kinematics::tip_jacobian_contraction`).
        let r_v = [rv[0], rv[1], rv[2]];
        let r_w = if rows == 6 { [rv[3], rv[4], rv[5]] } else { [zero; 3] };
        let av: [V3<T>; N] = build!(N, [zero; 3], |j| add3(scale3(r_v, z[j]), scale3(u, rho[j])));
        let bv: [V3<T>; N] = build!(N, [zero; 3], |j| scale3(r_w, z[j]));
        let forces: [Wrench<T>; N] = build!(N, no_wrench, |j| Wrench { n: add3(cross(p, av[j]), bv[j]), f: av[j] });
        let mut spin = [zero; 3];
        for j in 0..N {
            spin = add3(spin, cross(av[j], motion[j].w));
        }
        let jacobian_part: [T; N] = build!(N, zero, |m| {
            let mut carried = T::splat(-0.0);
            for j in m + 1..N {
                carried = carried + power(&twist_cross(&motion[m], &motion[j]), &forces[j]);
            }
            carried + dot3(add3(motion[m].v, cross(motion[m].w, p)), spin)
        });

        // ⟨∂M/∂q_m, W⟩ (`dynamics::mass_matrix_derivative_contraction_from`).
        let mut gs: [Wrench<T>; N] = build!(N, no_wrench, |i| {
            let mut acc = Wrench { n: [zero; 3], f: [zero; 3] };
            for (j, f) in momentum.iter().enumerate() {
                let c = wm[j][i] + wm[i][j];
                acc = Wrench { n: add3(acc.n, scale3(f.n, c)), f: add3(acc.f, scale3(f.f, c)) };
            }
            acc
        });
        let mut ts = [Twist { w: [zero; 3], v: [zero; 3] }; N];
        let mut mass_part = [zero; N];
        for m in 0..N {
            let mut total = zero;
            for i in 0..m {
                let y = twist_cross(&motion[m], &motion[i]);
                let ct = composite[m].apply(&ts[i]);
                total = total - power(&y, &Wrench { n: add3(gs[i].n, ct.n), f: add3(gs[i].f, ct.f) });
            }
            mass_part[m] = total;
            for i in 0..N {
                let c = wm[m][i] + wm[i][m];
                for e in 0..3 {
                    gs[i].n[e] = gs[i].n[e] - momentum[m].n[e] * c;
                    gs[i].f[e] = gs[i].f[e] - momentum[m].f[e] * c;
                    ts[i].w[e] = ts[i].w[e] + motion[m].w[e] * c;
                    ts[i].v[e] = ts[i].v[e] + motion[m].v[e] * c;
                }
            }
        }

        // ∂u/∂q_m = ω_m × u when u is the tool axis.
        let mut jv_rho = [zero; 3];
        for j in 0..N {
            jv_rho = add3(jv_rho, scale3([jac[0][j], jac[1][j], jac[2][j]], rho[j]));
        }
        let gradient = build!(N, zero, |m| {
            let turning =
                if self.force_direction.is_none() { dot3(jv_rho, cross([jac[3][m], jac[4][m], jac[5][m]], u)) } else { zero };
            jacobian_part[m] + mass_part[m] + turning
        });
        LaneOutput { value, gradient, impact, redo }
    }

    /// `P Re Σ_k w_k v_k` over harmonic-major `v` (`gradient::weighted_sum`).
    #[inline(always)]
    fn weighted_p_sum<T: Lane>(&self, pm: &[[T; N]; N], v: &[[Cx<T>; N]]) -> [T; N] {
        let zero = T::splat(0.0);
        let mut sum = [zero; N];
        for (vk, &(wr, wi)) in v.iter().zip(&self.weights[..self.harmonics]) {
            let wk = Cx::splat((wr, wi));
            for (s, x) in sum.iter_mut().zip(vk) {
                *s = *s + x.mul(wk).re;
            }
        }
        let mut out = [zero; N];
        for (j, &vj) in sum.iter().enumerate() {
            for (o, row) in out.iter_mut().zip(pm) {
                *o = *o + row[j] * vj;
            }
        }
        out
    }
}

#[inline(always)]
fn identity_n<T: Lane, const N: usize>() -> [[T; N]; N] {
    let z = T::splat(0.0);
    build!(N, [z; N], |i| build!(N, z, |j| T::splat(if i == j { 1.0 } else { 0.0 })))
}

/// The harmonics' storage, set up once and reused by every evaluation that shares it: each
/// entry an evaluation reads, it has written before.
struct Workspace<T: Lane, const N: usize, F> {
    family: F,
    y_hat: [[Cx<T>; N]; MAX_HARMONICS],
    lambda: [[Cx<T>; N]; MAX_HARMONICS],
}

impl<T: Lane, const N: usize, F: Harmonics<T, N>> Workspace<T, N, F> {
    #[inline(always)]
    fn new() -> Workspace<T, N, F> {
        let z = Cx::zero();
        Workspace { family: F::new(), y_hat: [[z; N]; MAX_HARMONICS], lambda: [[z; N]; MAX_HARMONICS] }
    }
}

/// The harmonics' systems `T_k = (1 + j kω c) I − (kω)² T`, k = 1 … h, of the lanes `T`:
/// factorised, then solved against shared right-hand sides.
trait Harmonics<T: Lane, const N: usize>: 'static {
    fn new() -> Self;
    /// Sets up and factorises every `T_k` from `a` (the reduced `T` in its diagonal and
    /// subdiagonal); returns the lanes where one is singular.
    fn factorise_all(&mut self, h: usize, omega: f64, ratio: f64, a: &[[T; N]; N]) -> T::Mask;
    /// `T_k⁻¹ rhs` for every k, harmonic-major in `out`.
    fn solve_all(&mut self, h: usize, rhs: &[Cx<T>; N], out: &mut [[Cx<T>; N]; MAX_HARMONICS]);
}

/// One harmonic after the other, each member of the family a harmonic (any lanes: one
/// configuration or several).
struct ByHarmonic<T: Lane, const N: usize> {
    family: Family<T, N>,
    buffer: [[Cx<T>; MAX_HARMONICS]; N],
}

impl<T: Lane, const N: usize> Harmonics<T, N> for ByHarmonic<T, N> {
    #[inline(always)]
    fn new() -> Self {
        ByHarmonic { family: Family::new(), buffer: [[Cx::zero(); MAX_HARMONICS]; N] }
    }

    #[inline(always)]
    fn factorise_all(&mut self, h: usize, omega: f64, ratio: f64, a: &[[T; N]; N]) -> T::Mask {
        let family = &mut self.family;
        for m in 0..h {
            let wk = (m + 1) as f64 * omega;
            for i in 0..N - 1 {
                let off = Cx::real(T::splat(-wk * wk) * a[i + 1][i]);
                family.lower[i][m] = off;
                family.upper[i][m] = off;
            }
            for i in 0..N {
                family.diagonal[i][m] = Cx::new(T::splat(1.0) - T::splat(wk * wk) * a[i][i], T::splat(wk * ratio));
            }
        }
        family.factorise(h)
    }

    #[inline(always)]
    fn solve_all(&mut self, h: usize, rhs: &[Cx<T>; N], out: &mut [[Cx<T>; N]; MAX_HARMONICS]) {
        self.family.solve_shared(h, rhs, &mut self.buffer, out);
    }
}

/// One configuration's harmonics side by side in the lanes of `H`, `H::LANES` to a member of
/// the family: the operations of [`ByHarmonic`] on `f64`, lane by lane, so the same bits. The
/// lanes past the last harmonic repeat it (and are not read back).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
struct HarmonicLanes<H: Wide, const N: usize> {
    family: Family<H, N>,
    buffer: [[Cx<H>; MAX_HARMONICS]; N],
    out: [[Cx<H>; N]; MAX_HARMONICS],
}

impl<H: Wide, const N: usize> Harmonics<f64, N> for HarmonicLanes<H, N> {
    #[inline(always)]
    fn new() -> Self {
        HarmonicLanes { family: Family::new(), buffer: [[Cx::zero(); MAX_HARMONICS]; N], out: [[Cx::zero(); N]; MAX_HARMONICS] }
    }

    #[inline(always)]
    fn factorise_all(&mut self, h: usize, omega: f64, ratio: f64, a: &[[f64; N]; N]) -> bool {
        let lanes = H::LANES;
        let members = h.div_ceil(lanes);
        let family = &mut self.family;
        for c in 0..members {
            let (mut minus_square, mut square, mut damping) = ([0.0; 8], [0.0; 8], [0.0; 8]);
            for l in 0..lanes {
                let wk = ((c * lanes + l).min(h - 1) + 1) as f64 * omega;
                (minus_square[l], square[l], damping[l]) = (-wk * wk, wk * wk, wk * ratio);
            }
            let (minus_square, square, damping) = (H::load(&minus_square), H::load(&square), H::load(&damping));
            for i in 0..N - 1 {
                let off = Cx::real(minus_square * H::splat(a[i + 1][i]));
                family.lower[i][c] = off;
                family.upper[i][c] = off;
            }
            for i in 0..N {
                family.diagonal[i][c] = Cx::new(H::splat(1.0) - square * H::splat(a[i][i]), damping);
            }
        }
        !H::all(H::not(family.factorise(members)))
    }

    #[inline(always)]
    fn solve_all(&mut self, h: usize, rhs: &[Cx<f64>; N], out: &mut [[Cx<f64>; N]; MAX_HARMONICS]) {
        let lanes = H::LANES;
        let members = h.div_ceil(lanes);
        let shared: [Cx<H>; N] = std::array::from_fn(|i| Cx::new(H::splat(rhs[i].re), H::splat(rhs[i].im)));
        self.family.solve_shared(members, &shared, &mut self.buffer, &mut self.out);
        let (mut re, mut im) = ([0.0; 8], [0.0; 8]);
        for (c, solution) in self.out[..members].iter().enumerate() {
            for (i, x) in solution.iter().enumerate() {
                x.re.store(&mut re);
                x.im.store(&mut im);
                for l in 0..lanes.min(h - c * lanes) {
                    out[c * lanes + l][i] = Cx::new(re[l], im[l]);
                }
            }
        }
    }
}

thread_local! {
    /// Each thread's workspaces, one per lane type and size, kept between calls (looked up twice
    /// per evaluation: Fx hashing of the type's id).
    static KEPT: std::cell::RefCell<rustc_hash::FxHashMap<std::any::TypeId, Box<dyn std::any::Any>>> =
        std::cell::RefCell::new(rustc_hash::FxHashMap::default());
}

impl<T: Lane, const N: usize, F: Harmonics<T, N>> Workspace<T, N, F> {
    /// The thread's workspace of this type, or a new one: a call does not set up the storage of
    /// all [`MAX_HARMONICS`] harmonics again (tens of kilobytes with wide lanes, the cost of
    /// several evaluations for a small batch).
    fn take() -> Box<Workspace<T, N, F>> {
        let kept = KEPT.with(|k| k.borrow_mut().remove(&std::any::TypeId::of::<Workspace<T, N, F>>()));
        kept.and_then(|w| w.downcast().ok()).unwrap_or_else(|| Box::new(Workspace::new()))
    }

    /// Gives the workspace back to the thread.
    fn put(self: Box<Workspace<T, N, F>>) {
        KEPT.with(|k| k.borrow_mut().insert(std::any::TypeId::of::<Workspace<T, N, F>>(), self));
    }
}

/// The tridiagonal family of [`super::linalg::TridiagonalFamily`], element-major
/// (`[row][member]`), with the pivoting decided lane by lane.
struct Family<T: Lane, const N: usize> {
    lower: [[Cx<T>; MAX_HARMONICS]; N],
    diagonal: [[Cx<T>; MAX_HARMONICS]; N],
    upper: [[Cx<T>; MAX_HARMONICS]; N],
    upper2: [[Cx<T>; MAX_HARMONICS]; N],
    swapped: [[T::Mask; MAX_HARMONICS]; N],
}

impl<T: Lane, const N: usize> Family<T, N> {
    #[inline(always)]
    fn new() -> Family<T, N> {
        let z = Cx::zero();
        Family {
            lower: [[z; MAX_HARMONICS]; N],
            diagonal: [[z; MAX_HARMONICS]; N],
            upper: [[z; MAX_HARMONICS]; N],
            upper2: [[z; MAX_HARMONICS]; N],
            swapped: [[T::none(); MAX_HARMONICS]; N],
        }
    }

    /// `zgttrf` on members `0..h`; the diagonal is replaced by its reciprocals. Returns the
    /// lanes where a member is singular.
    #[inline(always)]
    fn factorise(&mut self, h: usize) -> T::Mask {
        let zero = T::splat(0.0);
        for row in self.upper2.iter_mut() {
            row[..h].fill(Cx::zero());
        }
        for i in 0..N - 1 {
            for m in 0..h {
                let (d, l, up) = (self.diagonal[i][m], self.lower[i][m], self.upper[i][m]);
                let d_next = self.diagonal[i + 1][m];
                let keep = d.abs1().ge(l.abs1());
                let swap = T::not(keep);
                let nonzero = T::not(T::and(d.re.eq(zero), d.im.eq(zero)));
                if T::BRANCHES && T::all(keep) {
                    // No interchange in any lane.
                    let fact = l.mul(d.recip());
                    if T::all(nonzero) {
                        self.lower[i][m] = fact;
                        self.diagonal[i + 1][m] = d_next.sub(fact.mul(up));
                    } else {
                        self.lower[i][m] = Cx::select(nonzero, fact, l);
                        self.diagonal[i + 1][m] = Cx::select(nonzero, d_next.sub(fact.mul(up)), d_next);
                    }
                } else if T::BRANCHES && T::all(swap) {
                    // Rows i and i + 1 interchanged in every lane.
                    let fact = d.mul(l.recip());
                    self.lower[i][m] = fact;
                    self.diagonal[i][m] = l;
                    self.upper[i][m] = d_next;
                    self.diagonal[i + 1][m] = up.sub(fact.mul(d_next));
                    if i + 2 < N {
                        let up_next = self.upper[i + 1][m];
                        self.upper2[i][m] = up_next;
                        self.upper[i + 1][m] = fact.neg().mul(up_next);
                    }
                } else {
                    // Both, chosen lane by lane.
                    let fact = l.mul(d.recip());
                    let eliminate = T::and(keep, nonzero);
                    let kept_lower = Cx::select(eliminate, fact, l);
                    let kept_next = Cx::select(eliminate, d_next.sub(fact.mul(up)), d_next);
                    let fact_s = d.mul(l.recip());
                    let swapped_next = up.sub(fact_s.mul(d_next));
                    self.lower[i][m] = Cx::select(keep, kept_lower, fact_s);
                    self.diagonal[i][m] = Cx::select(keep, d, l);
                    self.upper[i][m] = Cx::select(keep, up, d_next);
                    self.diagonal[i + 1][m] = Cx::select(keep, kept_next, swapped_next);
                    if i + 2 < N {
                        let up_next = self.upper[i + 1][m];
                        self.upper2[i][m] = Cx::select(keep, self.upper2[i][m], up_next);
                        self.upper[i + 1][m] = Cx::select(keep, up_next, fact_s.neg().mul(up_next));
                    }
                }
                self.swapped[i][m] = swap;
            }
        }
        let mut singular = T::none();
        for row in self.diagonal.iter_mut() {
            for d in &mut row[..h] {
                let zero_entry = T::and(d.re.eq(zero), d.im.eq(zero));
                singular = T::or(singular, T::or(zero_entry, T::or(d.re.not_finite(), d.im.not_finite())));
                *d = d.recip();
            }
        }
        singular
    }

    /// `zgttrs` of every member against the shared `rhs`; the solutions member-major in `out`.
    #[inline(always)]
    fn solve_shared(&self, h: usize, rhs: &[Cx<T>; N], b: &mut [[Cx<T>; MAX_HARMONICS]; N], out: &mut [[Cx<T>; N]; MAX_HARMONICS]) {
        for (row, &v) in b.iter_mut().zip(rhs) {
            row[..h].fill(v);
        }
        for i in 0..N - 1 {
            for m in 0..h {
                let (x, y, l) = (b[i][m], b[i + 1][m], self.lower[i][m]);
                let s = self.swapped[i][m];
                if T::BRANCHES && T::all(T::not(s)) {
                    b[i + 1][m] = y.sub(l.mul(x));
                } else if T::BRANCHES && T::all(s) {
                    b[i][m] = y;
                    b[i + 1][m] = x.sub(l.mul(y));
                } else {
                    b[i][m] = Cx::select(s, y, x);
                    b[i + 1][m] = Cx::select(s, x.sub(l.mul(y)), y.sub(l.mul(x)));
                }
            }
        }
        for i in (0..N).rev() {
            for m in 0..h {
                let inv = self.diagonal[i][m];
                b[i][m] = if i + 2 < N {
                    b[i][m].sub(self.upper[i][m].mul(b[i + 1][m])).sub(self.upper2[i][m].mul(b[i + 2][m])).mul(inv)
                } else if i + 1 < N {
                    b[i][m].sub(self.upper[i][m].mul(b[i + 1][m])).mul(inv)
                } else {
                    b[i][m].mul(inv)
                };
            }
        }
        for (i, row) in b.iter().enumerate() {
            for m in 0..h {
                out[m][i] = row[m];
            }
        }
    }
}

/// The fixed-size kernel of one robot and vibration model: `d` under the `impact` metric and its
/// exact gradient, for one configuration or a batch.
#[derive(Clone, Debug)]
pub struct ImpactKernel {
    plan: Dof,
}

#[derive(Clone, Debug)]
enum Dof {
    Six(Box<Plan<6>>),
    Seven(Box<Plan<7>>),
}

/// A configuration prepared by [`ImpactKernel::configuration`]: `d` at any ω (the bits of
/// [`ImpactKernel::value`]), and the Jacobian, mass matrix and force direction it was found
/// from (the bits of `kinematics::tip_jacobian`, `dynamics::mass_matrix` and the model's force
/// direction at that configuration).
pub struct KernelConfiguration<'a> {
    prepared: Prepared6or7<'a>,
}

/// A prepared configuration with the plan that prepared it.
enum Prepared6or7<'a> {
    Six(&'a Plan<6>, Box<Prepared<f64, 6>>),
    Seven(&'a Plan<7>, Box<Prepared<f64, 7>>),
}

impl KernelConfiguration<'_> {
    /// `d` at fundamental ω (the bits of [`ImpactKernel::value`]), or `None` when the general
    /// path must decide.
    pub fn value(&self, omega: f64) -> Option<f64> {
        self.answer::<false>(omega).map(|e| e.value)
    }

    /// `d` and `∂d/∂q` at fundamental ω (the bits of [`ImpactKernel::evaluate`]), or `None`
    /// when the general path must decide.
    pub fn evaluate(&self, omega: f64) -> Option<Evaluation> {
        self.answer::<true>(omega)
    }

    fn answer<const GRADIENT: bool>(&self, omega: f64) -> Option<Evaluation> {
        match &self.prepared {
            Prepared6or7::Six(plan, p) => answer::<6, GRADIENT>(plan, p, omega),
            Prepared6or7::Seven(plan, p) => answer::<7, GRADIENT>(plan, p, omega),
        }
    }

    /// The tip Jacobian (rows 0–2 linear, 3–5 angular).
    pub fn jacobian(&self) -> nalgebra::Matrix6xX<f64> {
        match &self.prepared {
            Prepared6or7::Six(_, p) => nalgebra::Matrix6xX::from_fn(6, |r, c| p.jac[r][c]),
            Prepared6or7::Seven(_, p) => nalgebra::Matrix6xX::from_fn(7, |r, c| p.jac[r][c]),
        }
    }

    /// The joint-space mass matrix.
    pub fn mass_matrix(&self) -> nalgebra::DMatrix<f64> {
        match &self.prepared {
            Prepared6or7::Six(_, p) => nalgebra::DMatrix::from_fn(6, 6, |r, c| p.mass[r][c]),
            Prepared6or7::Seven(_, p) => nalgebra::DMatrix::from_fn(7, 7, |r, c| p.mass[r][c]),
        }
    }

    /// The hammer's force direction in the base frame (the model's, or the tool axis).
    pub fn force_direction(&self) -> nalgebra::Vector3<f64> {
        let u = match &self.prepared {
            Prepared6or7::Six(_, p) => p.u,
            Prepared6or7::Seven(_, p) => p.u,
        };
        nalgebra::Vector3::new(u[0], u[1], u[2])
    }
}

/// The widest lanes this processor runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// 8 lanes of f64 in AVX-512 registers.
    Avx512,
    /// 4 lanes in AVX2 registers.
    Avx2,
    /// 2 lanes (SSE2, or no vector unit at all).
    Baseline,
}

impl Simd {
    /// What this processor offers, detected once.
    pub fn detected() -> Simd {
        static LEVEL: std::sync::OnceLock<Simd> = std::sync::OnceLock::new();
        *LEVEL.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx512f") {
                    return Simd::Avx512;
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    return Simd::Avx2;
                }
            }
            Simd::Baseline
        })
    }

    /// These lanes, or the widest this processor runs when it offers fewer.
    pub fn supported(self) -> Simd {
        match (self, Simd::detected()) {
            (Simd::Avx512, Simd::Avx512) => Simd::Avx512,
            (Simd::Avx512 | Simd::Avx2, Simd::Avx512 | Simd::Avx2) => Simd::Avx2,
            _ => Simd::Baseline,
        }
    }

    /// Configurations evaluated together.
    pub fn lanes(self) -> usize {
        match self {
            Simd::Avx512 => 8,
            Simd::Avx2 => 4,
            Simd::Baseline => 2,
        }
    }
}

impl ImpactKernel {
    /// The kernel of the `impact` metric (whatever `model.metric` says) for `robot` under
    /// `model`, or `None` when the model is outside what it covers: a dof other than 6 or 7,
    /// damping not proportional to stiffness, or more than [`MAX_HARMONICS`] harmonics.
    pub fn new(robot: &Robot, model: &VibrationModel) -> Option<ImpactKernel> {
        let plan = match robot.dof() {
            6 => Dof::Six(Box::new(Plan::new(robot, model)?)),
            7 => Dof::Seven(Box::new(Plan::new(robot, model)?)),
            _ => return None,
        };
        Some(ImpactKernel { plan })
    }

    pub fn dof(&self) -> usize {
        match &self.plan {
            Dof::Six(_) => 6,
            Dof::Seven(_) => 7,
        }
    }

    /// `d` and `∂d/∂q` at `q` (length [`ImpactKernel::dof`]) and fundamental ω, or `None` when
    /// the general path must decide (a singular system, `d` = 0, a degenerate reduction).
    pub fn evaluate(&self, q: &[f64], omega: f64) -> Option<Evaluation> {
        match &self.plan {
            Dof::Six(plan) => scalar::<6, true>(plan, q, omega),
            Dof::Seven(plan) => scalar::<7, true>(plan, q, omega),
        }
    }

    /// [`ImpactKernel::evaluate`] with the harmonics side by side in the lanes of `simd` (at most
    /// what the processor offers): the same bits whatever the lanes.
    pub fn evaluate_with(&self, simd: Simd, q: &[f64], omega: f64) -> Option<Evaluation> {
        match &self.plan {
            Dof::Six(plan) => one::<6, true>(simd, plan, Start::Q(dof_sized(q)), omega),
            Dof::Seven(plan) => one::<7, true>(simd, plan, Start::Q(dof_sized(q)), omega),
        }
    }

    /// [`ImpactKernel::evaluate`] for the configurations `qs` (flat, [`ImpactKernel::dof`]
    /// values each), [`Simd::detected`]'s lanes at a time; one entry each in `out` (cleared
    /// first). Equal to [`ImpactKernel::evaluate`] of each, to the bit.
    pub fn evaluate_batch(&self, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
        self.evaluate_batch_with(Simd::detected(), qs, omega, out)
    }

    /// [`ImpactKernel::evaluate_batch`] with the lanes of `simd` (at most what the processor
    /// offers; more falls back to what it has), a short tail in narrower ones.
    pub fn evaluate_batch_with(&self, simd: Simd, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
        self.batch::<true>(simd, qs, omega, out)
    }

    /// `d` alone at `q` (the value of [`ImpactKernel::evaluate`], with no adjoint pass), or
    /// `None` when the general path must decide.
    pub fn value(&self, q: &[f64], omega: f64) -> Option<f64> {
        let e = match &self.plan {
            Dof::Six(plan) => scalar::<6, false>(plan, q, omega),
            Dof::Seven(plan) => scalar::<7, false>(plan, q, omega),
        };
        e.map(|e| e.value)
    }

    /// `q` prepared for `d` at any number of fundamentals: what no ω enters (the kinematics, the
    /// mass matrix and its reduction) is computed once, here.
    pub fn configuration(&self, q: &[f64]) -> KernelConfiguration<'_> {
        let prepared = match &self.plan {
            Dof::Six(plan) => Prepared6or7::Six(plan, Box::new(plan.prepare(dof_sized(q)))),
            Dof::Seven(plan) => Prepared6or7::Seven(plan, Box::new(plan.prepare(dof_sized(q)))),
        };
        KernelConfiguration { prepared }
    }

    /// [`ImpactKernel::value`] for the configurations `qs` (flat), in [`Simd::detected`]'s
    /// lanes; one entry each in `out` (cleared first), to the bit those of `value`.
    pub fn value_batch(&self, qs: &[f64], omega: f64, out: &mut Vec<Option<f64>>) {
        self.value_batch_with(Simd::detected(), qs, omega, out)
    }

    /// [`ImpactKernel::value_batch`] with the lanes of `simd`.
    pub fn value_batch_with(&self, simd: Simd, qs: &[f64], omega: f64, out: &mut Vec<Option<f64>>) {
        let mut full = Vec::with_capacity(qs.len() / self.dof());
        self.batch::<false>(simd, qs, omega, &mut full);
        out.clear();
        out.extend(full.iter().map(|e| e.map(|e| e.value)));
    }

    /// The operations [`ImpactKernel::evaluate`] performs at `q` (the kernel has no branch on
    /// the data but its pivoting and skips, so the count is nearly the same at every
    /// configuration), with the evaluation the counting run gave (equal to `evaluate`'s).
    pub fn operation_counts(&self, q: &[f64], omega: f64) -> (OperationCounts, Option<Evaluation>) {
        let (total, _, evaluation) = self.counted(q, omega);
        (total, evaluation)
    }

    /// Of [`ImpactKernel::operation_counts`], those of the harmonics' systems (set up,
    /// factorised and solved for `d` and for the adjoint): what one configuration runs with its
    /// harmonics side by side in vector lanes.
    pub fn harmonic_system_counts(&self, q: &[f64], omega: f64) -> OperationCounts {
        self.counted(q, omega).1
    }

    fn counted(&self, q: &[f64], omega: f64) -> (OperationCounts, OperationCounts, Option<Evaluation>) {
        match &self.plan {
            Dof::Six(plan) => counted(plan, q, omega),
            Dof::Seven(plan) => counted(plan, q, omega),
        }
    }

    fn batch<const GRADIENT: bool>(&self, simd: Simd, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
        out.clear();
        let simd = simd.supported();
        match &self.plan {
            Dof::Six(plan) => batch::<6, GRADIENT>(plan, simd, qs, omega, out),
            Dof::Seven(plan) => batch::<7, GRADIENT>(plan, simd, qs, omega, out),
        }
    }
}

/// The kernel run once at `q` on [`super::lanes::Counted`] numbers: its operations, and whether
/// it gives the scalar kernel's answer (it must: the same operations on the same values).
fn counted<const N: usize>(plan: &Plan<N>, q: &[f64], omega: f64) -> (OperationCounts, OperationCounts, Option<Evaluation>) {
    let mut x = [Counted(0.0); N];
    for (xi, &qi) in x.iter_mut().zip(q) {
        *xi = Counted(qi);
    }
    Counted::take();
    let mut work = Workspace::new();
    let r = plan.evaluate::<Counted, Tallied<N>, true>(&x, omega, &mut work);
    let counts = Counted::take();
    let mut gradient = [0.0; 7];
    for (g, x) in gradient.iter_mut().zip(&r.gradient) {
        *g = x.0;
    }
    let mut impact = [0.0; 6];
    for (v, x) in impact.iter_mut().zip(&r.impact) {
        *v = x.0;
    }
    (counts, work.family.tally, (!r.redo).then_some(Evaluation { value: r.value.0, gradient, impact_vector: impact }))
}

/// [`ByHarmonic`] on counting numbers, keeping apart the operations of its own calls.
struct Tallied<const N: usize> {
    inner: ByHarmonic<Counted, N>,
    tally: OperationCounts,
}

impl<const N: usize> Tallied<N> {
    fn tallied<R>(&mut self, f: impl FnOnce(&mut ByHarmonic<Counted, N>) -> R) -> R {
        let before = Counted::take();
        let r = f(&mut self.inner);
        let own = Counted::take();
        self.tally = self.tally.plus(&own);
        Counted::add(before.plus(&own));
        r
    }
}

impl<const N: usize> Harmonics<Counted, N> for Tallied<N> {
    fn new() -> Self {
        Tallied { inner: ByHarmonic::new(), tally: OperationCounts::default() }
    }

    fn factorise_all(&mut self, h: usize, omega: f64, ratio: f64, a: &[[Counted; N]; N]) -> bool {
        self.tallied(|f| f.factorise_all(h, omega, ratio, a))
    }

    fn solve_all(&mut self, h: usize, rhs: &[Cx<Counted>; N], out: &mut [[Cx<Counted>; N]; MAX_HARMONICS]) {
        self.tallied(|f| f.solve_all(h, rhs, out))
    }
}

/// `q` as an array of the kernel's dof.
fn dof_sized<const N: usize>(q: &[f64]) -> &[f64; N] {
    q.try_into().expect("the configuration's length must equal the kernel's dof")
}

/// Where one configuration's evaluation starts.
#[derive(Clone, Copy)]
enum Start<'a, const N: usize> {
    Q(&'a [f64; N]),
    Prepared(&'a Prepared<f64, N>),
}

/// The lanes one configuration's harmonics take: AVX2's 4 where the processor has them (on
/// AVX-512 too: with 9 harmonics 8 lanes leave 7 of 16 idle, and measured slower).
fn harmonic_lanes() -> Simd {
    Simd::Avx2.supported()
}

fn scalar<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, q: &[f64], omega: f64) -> Option<Evaluation> {
    one::<N, GRADIENT>(harmonic_lanes(), plan, Start::Q(dof_sized(q)), omega)
}

/// [`scalar`] of a configuration already prepared.
fn answer<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, prepared: &Prepared<f64, N>, omega: f64) -> Option<Evaluation> {
    one::<N, GRADIENT>(harmonic_lanes(), plan, Start::Prepared(prepared), omega)
}

/// One configuration, its harmonics in the lanes of `simd` (at most what the processor
/// offers).
fn one<const N: usize, const GRADIENT: bool>(simd: Simd, plan: &Plan<N>, start: Start<N>, omega: f64) -> Option<Evaluation> {
    #[cfg(target_arch = "x86_64")]
    match simd.supported() {
        // SAFETY: the features were detected on this processor (`Simd::supported`).
        Simd::Avx512 => unsafe { one_avx512::<N, GRADIENT>(plan, start, omega) },
        Simd::Avx2 => unsafe { one_avx2::<N, GRADIENT>(plan, start, omega) },
        // SSE2 is part of x86-64.
        Simd::Baseline => one_by::<HarmonicLanes<super::lanes::F64x2, N>, N, GRADIENT>(plan, start, omega),
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = simd;
        one_by::<ByHarmonic<f64, N>, N, GRADIENT>(plan, start, omega)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn one_avx512<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, start: Start<N>, omega: f64) -> Option<Evaluation> {
    one_by::<HarmonicLanes<super::lanes::F64x8, N>, N, GRADIENT>(plan, start, omega)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn one_avx2<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, start: Start<N>, omega: f64) -> Option<Evaluation> {
    one_by::<HarmonicLanes<super::lanes::F64x4, N>, N, GRADIENT>(plan, start, omega)
}

/// One configuration with the harmonics' systems `F`.
#[inline(always)]
fn one_by<F: Harmonics<f64, N>, const N: usize, const GRADIENT: bool>(plan: &Plan<N>, start: Start<N>, omega: f64) -> Option<Evaluation> {
    let mut work = Workspace::<f64, N, F>::take();
    let r = match start {
        Start::Q(q) => plan.evaluate::<f64, F, GRADIENT>(q, omega, &mut work),
        Start::Prepared(prepared) => plan.answer::<f64, F, GRADIENT>(prepared, omega, &mut work),
    };
    work.put();
    evaluation(r)
}

/// One configuration's answer, or `None` when the general path must decide.
fn evaluation<const N: usize>(r: LaneOutput<f64, N>) -> Option<Evaluation> {
    if r.redo {
        return None;
    }
    let mut gradient = [0.0; 7];
    gradient[..N].copy_from_slice(&r.gradient);
    Some(Evaluation { value: r.value, gradient, impact_vector: r.impact })
}

/// The lanes of the next chunk when `left` configurations remain, at most `simd`'s: 8 while more
/// than 4 are left, 4 (or 2) while more than one, `None` for the last one alone. A register
/// mostly idle costs more than a narrower one: on a Zen 5 core the 8-lane evaluation of `d` and
/// its gradient takes 6.8 µs, the 4-lane one 4.7 µs and one configuration 3.05 µs.
fn chunk_lanes(simd: Simd, left: usize) -> Option<Simd> {
    match simd {
        Simd::Avx512 if left > 4 => Some(Simd::Avx512),
        Simd::Avx512 | Simd::Avx2 if left > 1 => Some(Simd::Avx2),
        Simd::Baseline if left > 1 => Some(Simd::Baseline),
        _ => None,
    }
}

/// The configurations `qs` in chunks of [`chunk_lanes`]: every width gives the scalar bits.
fn batch<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, simd: Simd, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
    assert_eq!(qs.len() % N, 0, "the configurations' length must be a multiple of the kernel's dof");
    let count = qs.len() / N;
    out.reserve(count);
    let mut start = 0;
    while start < count {
        let Some(lanes) = chunk_lanes(simd, count - start) else {
            out.push(scalar::<N, GRADIENT>(plan, &qs[start * N..(start + 1) * N], omega));
            start += 1;
            continue;
        };
        let end = (start + lanes.lanes()).min(count);
        let chunk = &qs[start * N..end * N];
        #[cfg(target_arch = "x86_64")]
        match lanes {
            // SAFETY: the features were detected on this processor (`Simd::detected`, and
            // `chunk_lanes` never goes beyond `simd`).
            Simd::Avx512 => unsafe { batch_avx512::<N, GRADIENT>(plan, chunk, omega, out) },
            Simd::Avx2 => unsafe { batch_avx2::<N, GRADIENT>(plan, chunk, omega, out) },
            // SSE2 is part of x86-64.
            Simd::Baseline => batch_wide::<super::lanes::F64x2, N, GRADIENT>(plan, chunk, omega, out),
        }
        #[cfg(not(target_arch = "x86_64"))]
        out.extend(chunk.chunks_exact(N).map(|q| scalar::<N, GRADIENT>(plan, q, omega)));
        start = end;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn batch_avx512<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
    batch_wide::<super::lanes::F64x8, N, GRADIENT>(plan, qs, omega, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn batch_avx2<const N: usize, const GRADIENT: bool>(plan: &Plan<N>, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
    batch_wide::<super::lanes::F64x4, N, GRADIENT>(plan, qs, omega, out)
}

#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn batch_wide<T: Wide, const N: usize, const GRADIENT: bool>(plan: &Plan<N>, qs: &[f64], omega: f64, out: &mut Vec<Option<Evaluation>>) {
    let lanes = T::LANES;
    let mut buffer = [0.0; 8];
    let mut work = Workspace::<T, N, ByHarmonic<T, N>>::take();
    for chunk in qs.chunks(lanes * N) {
        let count = chunk.len() / N;
        // A short last chunk repeats its last configuration in the spare lanes.
        let mut q = [T::splat(0.0); N];
        for (j, qj) in q.iter_mut().enumerate() {
            for (l, b) in buffer[..lanes].iter_mut().enumerate() {
                *b = chunk[l.min(count - 1) * N + j];
            }
            *qj = T::load(&buffer);
        }
        let r = plan.evaluate::<T, ByHarmonic<T, N>, GRADIENT>(&q, omega, &mut work);
        let redo = T::bits(r.redo);
        let mut value = [0.0; 8];
        r.value.store(&mut value);
        let mut gradient = [[0.0; 8]; N];
        for (g, x) in gradient.iter_mut().zip(r.gradient) {
            x.store(g);
        }
        let mut impact = [[0.0; 8]; 6];
        for (v, x) in impact.iter_mut().zip(r.impact) {
            x.store(v);
        }
        for l in 0..count {
            out.push((redo >> l & 1 == 0).then(|| {
                let mut g = [0.0; 7];
                for (gm, column) in g.iter_mut().zip(&gradient) {
                    *gm = column[l];
                }
                let mut x = [0.0; 6];
                for (xr, v) in x.iter_mut().zip(&impact) {
                    *xr = v[l];
                }
                Evaluation { value: value[l], gradient: g, impact_vector: x }
            }));
        }
    }
    work.put();
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The harmonics in lanes (every width the processor offers) against one harmonic after the
    /// other, to the bit: value, gradient and impact vector, and which configurations are handed
    /// back. Arms of 6 and 7 joints, models of 1 to 16 harmonics (every filling of the last
    /// register), ω from far below the first resonance to far above it.
    #[test]
    fn harmonics_in_lanes_give_the_bits_of_one_harmonic_after_the_other() {
        use crate::vibration::VibrationSettings;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let ur5e = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/robots/ur5e_bar.urdf");
        let arms = [crate::model::panda("bar_tip").unwrap(), crate::model::load_urdf_file(&ur5e, "bar_tip").unwrap()];
        let (mut compared, mut handed_back) = (0, 0);
        for robot in &arms {
            for harmonics in [1, 2, 3, 4, 5, 7, 8, 9, 12, 16] {
                let model = VibrationSettings { harmonics, ..VibrationSettings::default() }.resolve(robot.dof()).unwrap();
                let kernel = ImpactKernel::new(robot, &model).unwrap();
                for _ in 0..40 {
                    let q = crate::ik::random_configuration(robot, &mut rng);
                    for omega in [3.0, 70.0, 150.0, 900.0] {
                        let slow = match &kernel.plan {
                            Dof::Six(plan) => one_by::<ByHarmonic<f64, 6>, 6, true>(plan, Start::Q(dof_sized(&q)), omega),
                            Dof::Seven(plan) => one_by::<ByHarmonic<f64, 7>, 7, true>(plan, Start::Q(dof_sized(&q)), omega),
                        };
                        for simd in [Simd::Baseline, Simd::Avx2, Simd::Avx512] {
                            let fast = kernel.evaluate_with(simd, &q, omega);
                            let bits = |e: &Option<Evaluation>| e.map(|e| (e.value.to_bits(), e.gradient.map(f64::to_bits), e.impact_vector.map(f64::to_bits)));
                            assert_eq!(bits(&fast), bits(&slow), "{harmonics} harmonics, ω = {omega}, {simd:?}, q = {q:?}");
                            compared += 1;
                        }
                        handed_back += usize::from(slow.is_none());
                    }
                }
            }
        }
        assert!(compared > 9000 && handed_back < compared / 10, "{compared} compared, {handed_back} handed back");
    }
}
