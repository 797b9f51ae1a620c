//! The bar's end at the structure: the whole bar is checked everywhere (no tip allowance), the
//! tip stands on the rivet's tail at a hole, and the final validation of a motion (continuous,
//! by conservative advancement) finds what the planner's sampled check lets through.

use crate::common;

use common::{hole, on_target, world};
use nalgebra::Vector3;
use rivet::collision::{validate_motion, CollisionSettings, CollisionWorld};
use rivet::kinematics::forward_kinematics_from;
use rivet::model::load_urdf_str;
use rivet::task::{default_task, parse_scene, Hole, Obstacle, ObstacleShape, Task};


/// The skin strip a hole lies on: the skin box nearest to it.
fn skin_of<'a>(task: &'a Task, h: &Hole) -> &'a Obstacle {
    task.scene
        .obstacles
        .iter()
        .filter(|o| o.name.starts_with("skin_"))
        .min_by(|a, b| (a.world_from_obstacle.translation - h.position).norm().total_cmp(&(b.world_from_obstacle.translation - h.position).norm()))
        .unwrap()
}

/// The skin's outward normal (its thin axis, toward the hole's side) and the signed distance of
/// `p` from its outer face.
fn above_skin(skin: &Obstacle, toward: &Vector3<f64>, p: &Vector3<f64>) -> f64 {
    let ObstacleShape::Box { size } = skin.shape else { panic!("skins are boxes") };
    let mut s: Vector3<f64> = skin.world_from_obstacle.rotation.column(0).into_owned();
    if s.dot(toward) < 0.0 {
        s = -s;
    }
    (p - skin.world_from_obstacle.translation).dot(&s) - size[0] / 2.0
}

#[test]
fn a_tip_pressed_2_mm_into_the_skin_is_refused() {
    let task = default_task();
    let w = world(&task);
    let h = hole(&task, "R-T05").clone();
    let pressed = Hole { position: h.position - h.normal * 0.002, ..h.clone() };
    let configs = on_target(&task, &pressed, 200, 34);
    assert!(configs.len() > 10, "the pressed target is reachable ({} configurations)", configs.len());
    for q in &configs {
        let check = w.check(&task.robot, q);
        assert!(check.collisions.iter().any(|[l, o]| l == "bucking_bar" && o.starts_with("skin_")), "{:?}", check.collisions);
        assert!(!w.is_valid(&task.robot, q));
    }
}

#[test]
fn a_bar_end_3_mm_into_a_shelf_is_refused() {
    let task = default_task();
    let w = world(&task);
    // The bar's end 3 mm into a shelf, pushed down onto its top or up into its underside, at
    // the middle of each shelf in turn until one is reachable.
    let mut tested = 0;
    for shelf in task.scene.obstacles.iter().filter(|o| o.name.starts_with("shelf")) {
        let ObstacleShape::Box { size } = shelf.shape else { panic!() };
        for side in [1.0, -1.0] {
            let face = shelf.world_from_obstacle.translation + Vector3::z() * (side * (size[2] / 2.0 - 0.003));
            let target = Hole { id: "shelf".into(), position: face, normal: Vector3::z() * side, group: String::new(), cluster: String::new() };
            for q in on_target(&task, &target, 40, 35) {
                let check = w.check(&task.robot, &q);
                assert!(check.collisions.iter().any(|[l, o]| l == "bucking_bar" && o == &shelf.name), "{}: {:?}", shelf.name, check.collisions);
                tested += 1;
            }
        }
        if tested >= 10 {
            break;
        }
    }
    assert!(tested >= 10, "only {tested} configurations reach into a shelf");
}

#[test]
fn tilted_holes_are_reached_on_the_rivet_tail_with_the_whole_bar_clear_of_the_skin() {
    let task = default_task();
    let w = world(&task);
    let tail = task.collision.rivet_tail;
    let tilt = |h: &Hole| {
        let skin = skin_of(&task, h);
        let s = skin.world_from_obstacle.rotation.column(0).into_owned();
        h.normal.dot(&s).abs().clamp(-1.0, 1.0).acos()
    };
    let mut tilted: Vec<&Hole> = task.scene.holes.iter().filter(|h| tilt(h) > 7f64.to_radians()).collect();
    tilted.sort_by(|a, b| tilt(b).total_cmp(&tilt(a)));
    assert!(!tilted.is_empty(), "the default panel has holes drilled at an angle to the skin");
    let mut checked = 0;
    for h in tilted.iter().take(4) {
        let skin = skin_of(&task, h);
        let contact = h.contact(tail);
        for q in on_target(&task, &contact, 60, 36).iter().filter(|q| w.is_valid(&task.robot, q)) {
            let kin = forward_kinematics_from(&task.robot, q, &task.scene.world_from_base);
            let (tip, axis) = (kin.tip_position(), kin.tool_axis());
            assert!((tip - (h.position + h.normal * tail)).norm() < 1e-4, "the tip stands on the rivet's tail");
            // The rim of the bar's 40 mm face, all round: outside the skin (independent of the
            // collision code: plane geometry only).
            let e1 = axis.cross(&Vector3::x()).try_normalize(1e-9).unwrap_or_else(|| axis.cross(&Vector3::y()).normalize());
            let e2 = axis.cross(&e1);
            let lowest = (0..360)
                .map(|k| {
                    let a = (k as f64).to_radians();
                    tip + (e1 * a.cos() + e2 * a.sin()) * 0.02
                })
                .map(|p| above_skin(skin, &h.normal, &p))
                .fold(f64::INFINITY, f64::min);
            // tail · cos θ − r · sin θ, with θ the hole's tilt.
            let expected = tail * tilt(h).cos() - 0.02 * tilt(h).sin();
            assert!(lowest > 0.0 && (lowest - expected).abs() < 2e-4, "{}: rim {lowest} m above the skin, expected {expected}", h.id);
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} configurations at tilted holes");
}

#[test]
fn a_motion_that_sweeps_the_bar_end_3_mm_through_the_skin_is_refused() {
    let task = default_task();
    let w = world(&task);
    let h = hole(&task, "R-M05").clone();
    let contact = h.contact(task.collision.rivet_tail);
    let free: Vec<Vec<f64>> = on_target(&task, &contact, 300, 37).into_iter().filter(|q| w.is_valid(&task.robot, q)).collect();
    assert!(free.len() >= 10, "free configurations at the hole");
    // Two postures at one hole: the straight joint motion between them leaves the hole's
    // manifold, and the tip's path bends toward or away from the skin. Find a pair whose tip
    // dips 2.5–3.5 mm below the surface on the way.
    let depth = |q: &[f64]| (forward_kinematics_from(&task.robot, q, &task.scene.world_from_base).tip_position() - h.position).dot(&h.normal);
    let lerp = |a: &[f64], b: &[f64], t: f64| a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect::<Vec<f64>>();
    let mut found = None;
    'search: for (i, a) in free.iter().enumerate() {
        for b in &free[i + 1..] {
            let (t, deepest) = (0..=200).map(|k| (k as f64 / 200.0, depth(&lerp(a, b, k as f64 / 200.0)))).min_by(|x, y| x.1.total_cmp(&y.1)).unwrap();
            if (-0.0035..-0.0025).contains(&deepest) {
                found = Some((a.clone(), b.clone(), t));
                break 'search;
            }
        }
    }
    let (qa, qb, t) = found.expect("a pair of postures whose straight motion dips 3 mm into the skin");
    let check = w.check(&task.robot, &lerp(&qa, &qb, t));
    assert!(check.collisions.iter().any(|[l, o]| l == "bucking_bar" && o.starts_with("skin_")), "the bar end is in the skin there: {:?}", check.collisions);
    assert!(!w.motion_valid(&task.robot, &qa, &qb), "the planner's check refuses the motion");
    let v = validate_motion(&w, &task.robot, &qa, &qb);
    assert!(!v.valid, "the final validation refuses the motion");
}

/// A hole the paddle scenes need (a scene has at least one).
const HOLE: &str = r#"{"id": "H", "position": [0.0, 0.0, 1.0], "normal": [0.0, 0.0, 1.0]}"#;

/// One revolute joint about z turning a paddle 1 m long and 1 mm thick (along its motion).
const PADDLE: &str = r#"<robot name="paddle">
  <link name="base"/>
  <joint name="turn" type="revolute">
    <parent link="base"/><child link="paddle"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="paddle">
    <inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.08"/></inertial>
    <collision><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.001 0.05"/></geometry></collision>
  </link>
  <joint name="end" type="fixed"><parent link="paddle"/><child link="tip"/><origin xyz="1 0 0"/></joint>
  <link name="tip"/>
</robot>"#;

#[test]
fn an_edge_through_a_2_mm_plate_between_the_planners_samples_is_found_by_the_final_validation() {
    let robot = load_urdf_str(PADDLE, "paddle.urdf", "tip", std::path::Path::new(".")).unwrap();
    let settings = CollisionSettings::default();
    let empty = parse_scene(r#"{"obstacles": [], "holes": [HOLE]}"#.replace("HOLE", HOLE).as_str(), "empty.json", std::path::Path::new(".")).unwrap();
    let (q0, q1) = ([0.0], [1.0]);
    let steps = CollisionWorld::new(&robot, &empty, &settings).unwrap().motion_steps(&robot, &q0, &q1);
    // A plate 2 mm thick (tangential), radial from 0.9 to 1.0 m, halfway between two samples.
    let angle = (steps as f64 / 2.0).floor() / steps as f64 + 0.5 / steps as f64;
    let (r, half_gap) = (0.95, 0.5 / steps as f64 * 0.95);
    assert!(half_gap > 0.001 + 0.0005, "samples {:.2} mm apart at the plate: the plate fits between them", 2e3 * half_gap);
    let scene = format!(
        r#"{{"obstacles": [{{"name": "plate", "shape": "box", "size": [0.1, 0.002, 0.02], "pose": {{"position": [{}, {}, 0.0], "rpy": [0.0, 0.0, {angle}]}}}}], "holes": [{HOLE}]}}"#,
        r * angle.cos(),
        r * angle.sin()
    );
    let scene = parse_scene(&scene, "plate.json", std::path::Path::new(".")).unwrap();
    let w = CollisionWorld::new(&robot, &scene, &settings).unwrap();
    assert!(!w.is_valid(&robot, &[angle]), "the paddle at the plate's angle is in it");
    assert!(w.motion_valid(&robot, &q0, &q1), "the sampled check misses the plate between two samples");
    let v = validate_motion(&w, &robot, &q0, &q1);
    assert!(!v.valid, "the final validation finds the plate");
    let (t, pair) = v.failure.unwrap();
    assert_eq!(pair, ["paddle".to_string(), "plate".to_string()]);
    // It stops where the paddle's near face meets the plate (within the certification distance).
    let meets = angle - (0.001 + 0.0005) / r;
    assert!(t <= angle && t > meets - 0.01, "failure at {t}, the plate at {angle}");
    // Motions that stop short of it, or start beyond it, are certified free.
    assert!(validate_motion(&w, &robot, &q0, &[angle - 0.01]).valid);
    assert!(validate_motion(&w, &robot, &[angle + 0.01], &q1).valid);
}
