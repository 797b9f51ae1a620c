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
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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
    h.text(&robot.disabled_collisions);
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
    if !task.cell.stations.is_empty() {
        scene.text(&task.cell.stations);
    }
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
