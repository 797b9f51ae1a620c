//! The default robot compiled into the binary: the Franka Emika Panda holding a steel bucking
//! bar (`robots/panda_bucking_bar.urdf`, sources of every number in `robots/README.md`), with
//! its collision meshes and its SRDF, so that no file is needed to run.

use super::{srdf, urdf, MeshSource, Robot};

/// The URDF text of the default robot.
pub const PANDA_URDF: &str = include_str!("../../robots/panda_bucking_bar.urdf");

/// Its semantic description (MoveIt SRDF): the self-collision pairs left unchecked and the
/// `ready` pose, the planner's hub.
pub const PANDA_SRDF: &str = include_str!("../../robots/panda_bucking_bar.srdf");

/// The default tip frame: the far end of the bar.
pub const PANDA_TIP: &str = "bar_tip";

const PANDA_MESHES: [(&str, &[u8]); 8] = [
    ("panda/meshes/collision/link0.stl", include_bytes!("../../robots/panda/meshes/collision/link0.stl")),
    ("panda/meshes/collision/link1.stl", include_bytes!("../../robots/panda/meshes/collision/link1.stl")),
    ("panda/meshes/collision/link2.stl", include_bytes!("../../robots/panda/meshes/collision/link2.stl")),
    ("panda/meshes/collision/link3.stl", include_bytes!("../../robots/panda/meshes/collision/link3.stl")),
    ("panda/meshes/collision/link4.stl", include_bytes!("../../robots/panda/meshes/collision/link4.stl")),
    ("panda/meshes/collision/link5.stl", include_bytes!("../../robots/panda/meshes/collision/link5.stl")),
    ("panda/meshes/collision/link6.stl", include_bytes!("../../robots/panda/meshes/collision/link6.stl")),
    ("panda/meshes/collision/link7.stl", include_bytes!("../../robots/panda/meshes/collision/link7.stl")),
];

fn embedded_mesh(filename: &str) -> MeshSource {
    PANDA_MESHES
        .iter()
        .find(|(name, _)| *name == filename)
        .map(|(_, bytes)| MeshSource::Embedded(bytes))
        .unwrap_or_else(|| MeshSource::File(filename.into()))
}

/// The embedded Panda with bar, chain from `panda_link0` to `tip`.
pub fn panda(tip: &str) -> Result<Robot, super::ModelError> {
    let mut robot = urdf::load(PANDA_URDF, "embedded:panda_bucking_bar.urdf", tip, &embedded_mesh)?;
    robot.source = "embedded:panda_bucking_bar.urdf".into();
    robot.apply_srdf(srdf::parse_srdf(PANDA_SRDF, "embedded:panda_bucking_bar.srdf")?)?;
    Ok(robot)
}
