//! Fingerprints of what a library depends on: the robot (its chain, inertias, limits, collision
//! geometry with the mesh files' bytes), the structure (obstacles and the base's placement) and
//! the holes. A library records them; planning from it refuses a task whose parts differ.

use crate::model::{Geometry, MeshSource, Robot};
use crate::task::Task;

/// FNV-1a, 64 bits: stable across platforms and compiler versions (std's hasher is not).
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn text(&mut self, value: &impl std::fmt::Debug) {
        self.bytes(format!("{value:?}").as_bytes());
    }

    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The parts of a task a library depends on, each as a hex digest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    pub robot: String,
    pub scene: String,
    pub holes: String,
}

fn robot_digest(robot: &Robot) -> String {
    let mut h = Fnv::new();
    h.text(&robot.tip_frame);
    h.text(&robot.joints);
    h.text(&robot.bodies);
    h.text(&robot.body_from_tip);
    h.text(&robot.self_collision_pairs);
    for link in &robot.links {
        h.text(&(&link.name, link.body, &link.body_from_link));
        for shape in &link.collision {
            h.text(&shape.link_from_shape);
            match &shape.geometry {
                Geometry::Mesh { filename, source, scale } => {
                    h.text(&(filename, scale));
                    match source {
                        MeshSource::Embedded(bytes) => h.bytes(bytes),
                        MeshSource::File(path) => match std::fs::read(path) {
                            Ok(bytes) => h.bytes(&bytes),
                            Err(_) => h.text(path),
                        },
                    }
                }
                other => h.text(other),
            }
        }
    }
    h.hex()
}

/// The task's fingerprint.
pub fn fingerprint(task: &Task) -> Fingerprint {
    let mut scene = Fnv::new();
    scene.text(&task.scene.world_from_base);
    scene.text(&task.scene.obstacles);
    let mut holes = Fnv::new();
    holes.text(&task.scene.holes);
    Fingerprint { robot: robot_digest(&task.robot), scene: scene.hex(), holes: holes.hex() }
}

/// Whether a task's structure and holes are the default panel's (the paper's Table I figures are
/// for it alone).
pub fn is_default_panel(print: &Fingerprint) -> bool {
    let default = fingerprint(&crate::task::default_task());
    print.scene == default.scene && print.holes == default.holes
}

/// What of the task differs from what the library was made for, or `None`: the robot, the
/// structure and the holes by fingerprint, the vibration and collision settings field by field
/// (the metric and ω are the library's own choice).
pub fn library_mismatch(recorded: &serde_json::Value, task: &Task) -> Option<String> {
    let print = fingerprint(task);
    let recorded_print = &recorded["fingerprint"];
    if recorded_print.is_null() {
        return Some("task.fingerprint: the library records no fingerprint of its robot, structure and holes (made by an earlier rivet)".into());
    }
    for (part, ours, what) in [("robot", &print.robot, "robot (its URDF or meshes)"), ("scene", &print.scene, "structure (the scene's obstacles or the robot's base)"), ("holes", &print.holes, "holes")] {
        if recorded_print[part].as_str() != Some(ours.as_str()) {
            return Some(format!("task.fingerprint.{part}: the task's {what} differ from the library's"));
        }
    }
    let model = task.vibration.resolve(task.robot.dof()).ok()?;
    let v = &task.vibration;
    let vibration = [
        ("stiffness", serde_json::json!(model.stiffness.as_slice())),
        ("damping", serde_json::json!(model.damping.as_slice())),
        ("amplitude", serde_json::json!(v.amplitude)),
        ("duty", serde_json::json!(v.duty)),
        ("harmonics", serde_json::json!(v.harmonics)),
        ("rows", serde_json::json!(v.rows)),
        ("force_direction", serde_json::json!(v.force_direction)),
    ];
    for (field, ours) in vibration {
        let theirs = &recorded["vibration"][field];
        if theirs != &ours {
            return Some(format!("task.vibration.{field}: the task's {field} ({ours}) differs from the library's ({theirs})"));
        }
    }
    let c = &task.collision;
    for (field, ours) in [("rivet_tail", serde_json::json!(c.rivet_tail)), ("margin", serde_json::json!(c.margin)), ("ignore_pairs", serde_json::json!(c.ignore_pairs))] {
        let theirs = &recorded["collision"][field];
        if theirs != &ours {
            return Some(format!("task.collision.{field}: the task's {field} ({ours}) differs from the library's ({theirs})"));
        }
    }
    None
}
