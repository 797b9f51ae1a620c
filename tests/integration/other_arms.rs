//! The loader and the algorithms on arms other than the Panda, against closed forms.

use crate::common;

use std::f64::consts::FRAC_PI_2;
use std::path::Path;

use common::{assert_close, central_difference, random_configurations};
use nalgebra::{Matrix4, Vector3};
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::model::{load_urdf_str, panda, JointKind, Robot};

fn load(text: &str, tip: &str) -> Robot {
    load_urdf_str(text, "test.urdf", tip, Path::new(".")).unwrap()
}

/// Planar two-link arm turning about z: link i has mass m_i, its centre of mass `lc_i` along
/// the link, and inertia `I_i` about z at the centre of mass.
fn planar_2r(fixed_tool_mass: Option<f64>) -> String {
    let tool = match fixed_tool_mass {
        None => String::new(),
        Some(m) => format!(
            r#"<link name="tool"><inertial><origin xyz="0.1 0 0"/><mass value="{m}"/>
               <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
               <joint name="tool_mount" type="fixed"><parent link="link2"/><child link="tool"/><origin xyz="0.5 0 0"/></joint>"#
        ),
    };
    format!(
        r#"<robot name="planar">
  <link name="base"/>
  <link name="link1"><inertial><origin xyz="0.4 0 0"/><mass value="2.0"/>
    <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.07"/></inertial></link>
  <link name="link2"><inertial><origin xyz="0.25 0 0"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>
  <link name="tip"/>
  <link name="camera"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0.8 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="link2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
  <joint name="pan" type="revolute"><parent link="link1"/><child link="camera"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  {tool}
</robot>"#
    )
}

#[test]
fn planar_two_link_arm_has_the_textbook_mass_matrix() {
    let robot = load(&planar_2r(None), "tip");
    assert_eq!(robot.joint_names(), ["j1", "j2"], "the off-chain joint `pan` is left out");
    let (m1, m2, l1, lc1, lc2, i1, i2) = (2.0, 1.5, 0.8, 0.4, 0.25, 0.07, 0.04);
    for q in random_configurations(&robot, 30, 11) {
        let kin = forward_kinematics(&robot, &q);
        let (c2, c1, c12, s1, s12) = (q[1].cos(), q[0].cos(), (q[0] + q[1]).cos(), q[0].sin(), (q[0] + q[1]).sin());
        let tip = [l1 * c1 + 0.5 * c12, l1 * s1 + 0.5 * s12, 0.0];
        assert_close("planar tip", kin.tip_position().as_slice(), &tip, 1e-14, 1.0);
        let m = mass_matrix(&robot, &kin);
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        assert_close("planar M", m.as_slice(), &[m11, m12, m12, m22], 1e-13, 1.0);
    }
}

#[test]
fn a_fixed_tool_is_merged_into_its_parent_body() {
    let bare = load(&planar_2r(None), "tip");
    let tooled = load(&planar_2r(Some(0.7)), "tip");
    assert!(tooled.link("tool").is_some_and(|l| l.body == 2), "tool rides on body 2");
    assert!((tooled.bodies[2].mass - (1.5 + 0.7)).abs() < 1e-15);
    // The tool's centre of mass sits at 0.6 m along link 2: M grows by the point mass there
    // (plus its small inertia about z).
    let q = [0.3, -1.2];
    let m_bare = mass_matrix(&bare, &forward_kinematics(&bare, &q));
    let m_tool = mass_matrix(&tooled, &forward_kinematics(&tooled, &q));
    let (mt, r, l1, c2, it) = (0.7, 0.6, 0.8, q[1].cos(), 1e-4);
    let extra = [mt * (l1 * l1 + r * r + 2.0 * l1 * r * c2) + it, mt * (r * r + l1 * r * c2) + it, mt * (r * r + l1 * r * c2) + it, mt * r * r + it];
    let diff: Vec<f64> = m_tool.iter().zip(m_bare.iter()).map(|(a, b)| a - b).collect();
    assert_close("tool contribution to M", &diff, &extra, 1e-13, 1.0);
}

#[test]
fn prismatic_then_revolute_arm_has_its_closed_form_mass_matrix() {
    let text = r#"<robot name="pr">
      <link name="rail"/>
      <link name="carriage"><inertial><mass value="3"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="1.2"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.05"/></inertial></link>
      <link name="end"/>
      <joint name="slide" type="prismatic"><parent link="rail"/><child link="carriage"/><axis xyz="2 0 0"/>
        <limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
      <joint name="turn" type="revolute"><parent link="carriage"/><child link="arm"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="end_joint" type="fixed"><parent link="arm"/><child link="end"/><origin xyz="0.6 0 0"/></joint>
    </robot>"#;
    let robot = load(text, "end");
    assert_eq!(robot.joints[0].kind, JointKind::Prismatic);
    for q in random_configurations(&robot, 20, 12) {
        let kin = forward_kinematics(&robot, &q);
        let tip = [q[0] + 0.6 * q[1].cos(), 0.6 * q[1].sin(), 0.0];
        assert_close("PR tip", kin.tip_position().as_slice(), &tip, 1e-14, 1.0);
        let m = mass_matrix(&robot, &kin);
        let (m1, m2, lc, i2) = (3.0, 1.2, 0.3, 0.05);
        let m12 = -m2 * lc * q[1].sin();
        assert_close("PR M", m.as_slice(), &[m1 + m2, m12, m12, m2 * lc * lc + i2], 1e-13, 1.0);
        let jac = tip_jacobian(&kin);
        let position = |q: &[f64]| forward_kinematics(&robot, q).tip_position().as_slice().to_vec();
        for j in 0..2 {
            let fd = central_difference(&position, &q, j, 1e-6);
            assert_close("PR J_v", jac.fixed_view::<3, 1>(0, j).as_slice(), &fd, 1e-8, 1.0);
        }
    }
}

/// Standard DH parameters of a UR5 (d, a, α), as written in Universal Robots' documentation.
const UR5_DH: [(f64, f64, f64); 6] =
    [(0.089159, 0.0, FRAC_PI_2), (0.0, -0.425, 0.0), (0.0, -0.39225, 0.0), (0.10915, 0.0, FRAC_PI_2), (0.09465, 0.0, -FRAC_PI_2), (0.0823, 0.0, 0.0)];

/// The same arm as a URDF with continuous joints: joint i's origin is `Tx(a_{i−1}) Rx(α_{i−1}) Tz(d_i)`.
fn ur5_urdf() -> String {
    let mut s = String::from(r#"<robot name="ur5_dh"><link name="base"/>"#);
    let masses = [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879];
    let mut prev = (0.0, 0.0);
    for (i, &(d, a, alpha)) in UR5_DH.iter().enumerate() {
        let (pa, palpha): (f64, f64) = prev;
        s += &format!(
            r#"<link name="l{i}"><inertial><origin xyz="0.01 0.02 0.03"/><mass value="{}"/>
               <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial></link>
               <joint name="j{i}" type="continuous"><parent link="{}"/><child link="l{i}"/>
               <origin xyz="{pa} {} {}" rpy="{palpha} 0 0"/><axis xyz="0 0 1"/></joint>"#,
            masses[i],
            if i == 0 { "base".to_string() } else { format!("l{}", i - 1) },
            -palpha.sin() * d,
            palpha.cos() * d,
        );
        prev = (a, alpha);
    }
    s += r#"<link name="flange"/><joint name="flange_joint" type="fixed"><parent link="l5"/><child link="flange"/></joint></robot>"#;
    s
}

fn dh_forward(q: &[f64]) -> Matrix4<f64> {
    UR5_DH.iter().zip(q).fold(Matrix4::identity(), |t, (&(d, a, alpha), &theta)| {
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = alpha.sin_cos();
        t * Matrix4::new(ct, -st * ca, st * sa, a * ct, st, ct * ca, -ct * sa, a * st, 0.0, sa, ca, d, 0.0, 0.0, 0.0, 1.0)
    })
}

#[test]
fn six_axis_arm_with_continuous_joints_matches_its_dh_kinematics() {
    let robot = load(&ur5_urdf(), "flange");
    assert_eq!(robot.dof(), 6);
    assert!(robot.joints.iter().all(|j| j.kind == JointKind::Continuous && j.lower == f64::NEG_INFINITY && j.upper == f64::INFINITY));
    for q in random_configurations(&robot, 30, 13) {
        let kin = forward_kinematics(&robot, &q);
        let t = dh_forward(&q);
        let expected_p: Vec<f64> = (0..3).map(|i| t[(i, 3)]).collect();
        assert_close("UR5 tip position", kin.tip_position().as_slice(), &expected_p, 1e-14, 1.0);
        let expected_r: Vec<f64> = t.fixed_view::<3, 3>(0, 0).iter().copied().collect();
        assert_close("UR5 tip rotation", kin.world_from_tip.rotation.as_slice(), &expected_r, 1e-14, 1.0);
        let m = mass_matrix(&robot, &kin);
        assert!(m.clone().symmetric_eigen().eigenvalues.min() > 0.0);
        assert!(robot.within_limits(&[10.0, -10.0, 4.0, 0.0, 100.0, -7.0]));
    }
}

#[test]
fn tip_frames_on_the_same_body_share_the_mass_matrix() {
    // The bar and its tip are fixed to link 8, itself fixed to link 7: the dynamics are the same
    // whichever of these frames is the tip, only the Jacobian's reference point moves.
    let at_tip = panda("bar_tip").unwrap();
    let at_flange = panda("panda_link8").unwrap();
    for q in random_configurations(&at_tip, 5, 14) {
        let a = mass_matrix(&at_tip, &forward_kinematics(&at_tip, &q));
        let b = mass_matrix(&at_flange, &forward_kinematics(&at_flange, &q));
        assert_close("M by tip frame", a.as_slice(), b.as_slice(), 1e-15, 1.0);
        let tip = forward_kinematics(&at_tip, &q);
        let flange = forward_kinematics(&at_flange, &q);
        let offset = flange.world_from_tip.rotation * Vector3::new(0.0, 0.0, 0.15);
        assert_close("bar length", tip.tip_position().as_slice(), (flange.tip_position() + offset).as_slice(), 1e-15, 1.0);
    }
    let shorter = panda("panda_link4").unwrap();
    assert_eq!(shorter.dof(), 4, "a tip midway down the chain gives the joints above it");
}
