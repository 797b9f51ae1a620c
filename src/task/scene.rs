//! The scene format of `scenes/README.md`: obstacles (box, cylinder, sphere, mesh) and holes,
//! in the world frame, with the robot base placed in it.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::holes::{check_holes, Hole};
use super::TaskError;
use crate::math::{rotation_from_rpy, Pose};
use crate::mesh::{load_mesh_file, TriangleMesh};

/// The default scene: the curved 64-hole panel in front of the Panda.
pub const PANEL64_JSON: &str = include_str!("../../scenes/panel64.json");

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    /// The file it was read from, or `embedded:panel64.json`.
    pub source: String,
    /// Where the robot's root link sits in the world.
    pub world_from_base: Pose,
    pub obstacles: Vec<Obstacle>,
    /// In the list's order, which is the default visiting order.
    pub holes: Vec<Hole>,
}

#[derive(Clone, Debug)]
pub struct Obstacle {
    pub name: String,
    pub world_from_obstacle: Pose,
    pub shape: ObstacleShape,
}

#[derive(Clone, Debug)]
pub enum ObstacleShape {
    /// Full edge lengths along the obstacle's x, y, z.
    Box { size: [f64; 3] },
    /// Axis along local z, centred.
    Cylinder { radius: f64, length: f64 },
    Sphere { radius: f64 },
    /// Vertices already scaled.
    Mesh { file: PathBuf, mesh: TriangleMesh },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default)]
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    #[serde(default)]
    units: Option<RawUnits>,
    #[serde(default)]
    robot_base: Option<RawPose>,
    /// Informational (the geometry comes from the URDF).
    #[serde(default)]
    #[allow(dead_code)]
    tool: Option<serde_json::Value>,
    /// Informational: how a generated scene was made.
    #[serde(default)]
    #[allow(dead_code)]
    generator_params: Option<serde_json::Value>,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
    #[serde(default)]
    holes: Vec<RawHole>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUnits {
    #[serde(default)]
    length: Option<String>,
    #[serde(default)]
    angle: Option<String>,
}

/// The scene's units, as factors to SI.
#[derive(Clone, Copy)]
struct Units {
    /// m per length unit.
    length: f64,
    /// rad per angle unit.
    angle: f64,
}

fn units(raw: Option<&RawUnits>) -> Result<Units, (String, String)> {
    let length = match raw.and_then(|u| u.length.as_deref()) {
        None | Some("m") => 1.0,
        Some("mm") => 1e-3,
        Some(other) => return Err(("units.length".into(), format!("expected \"m\" or \"mm\", found \"{other}\""))),
    };
    let angle = match raw.and_then(|u| u.angle.as_deref()) {
        None | Some("rad") => 1.0,
        Some("deg") => std::f64::consts::PI / 180.0,
        Some(other) => return Err(("units.angle".into(), format!("expected \"rad\" or \"deg\", found \"{other}\""))),
    };
    Ok(Units { length, angle })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPose {
    #[serde(default)]
    position: Option<[f64; 3]>,
    #[serde(default)]
    rpy: Option<[f64; 3]>,
    #[serde(default)]
    quaternion_wxyz: Option<[f64; 4]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    name: String,
    shape: String,
    #[serde(default)]
    pose: Option<RawPose>,
    size: Option<[f64; 3]>,
    radius: Option<f64>,
    length: Option<f64>,
    file: Option<String>,
    scale: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawHole {
    pub id: String,
    #[serde(default)]
    pub group: Option<String>,
    #[serde(default)]
    pub cluster: Option<String>,
    pub position: [f64; 3],
    pub normal: [f64; 3],
}

/// Reads a scene file; mesh files are relative to it.
pub fn load_scene_file(path: &Path) -> Result<Scene, TaskError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| TaskError::Read { file: file.clone(), kind: e.kind(), message: e.to_string() })?;
    parse_scene(&text, &file, path.parent().unwrap_or(Path::new(".")))
}

/// The embedded default scene.
pub fn panel64() -> Scene {
    parse_scene(PANEL64_JSON, "embedded:panel64.json", Path::new(".")).expect("the embedded scene is valid")
}

pub fn parse_scene(text: &str, file: &str, base_dir: &Path) -> Result<Scene, TaskError> {
    let raw: RawScene = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(|e| {
        let at = e.path().to_string();
        let message = if at == "." { e.inner().to_string() } else { format!("{at}: {}", e.inner()) };
        TaskError::Parse { file: file.into(), message }
    })?;
    let invalid = |field: String, message: String| TaskError::Invalid { file: file.into(), field, message };
    let units = units(raw.units.as_ref()).map_err(|(f, m)| invalid(f, m))?;
    let world_from_base = match &raw.robot_base {
        None => Pose::IDENTITY,
        Some(p) => pose(p, "robot_base", units).map_err(|(f, m)| invalid(f, m))?,
    };
    let mut names = HashSet::new();
    let mut obstacles = Vec::with_capacity(raw.obstacles.len());
    for (i, o) in raw.obstacles.iter().enumerate() {
        let at = format!("obstacles[{i}] (\"{}\")", o.name);
        if o.name.trim().is_empty() {
            return Err(invalid(format!("obstacles[{i}].name"), "expected a non-empty name".into()));
        }
        if !names.insert(o.name.clone()) {
            return Err(invalid(format!("{at}.name"), "duplicate obstacle name".into()));
        }
        let world_from_obstacle = match &o.pose {
            None => Pose::IDENTITY,
            Some(p) => pose(p, &format!("{at}.pose"), units).map_err(|(f, m)| invalid(f, m))?,
        };
        let shape = obstacle_shape(o, &at, base_dir, units.length).map_err(|(f, m)| invalid(f, m))?;
        obstacles.push(Obstacle { name: o.name.clone(), world_from_obstacle, shape });
    }
    let scaled = |mut h: RawHole| {
        h.position = h.position.map(|x| x * units.length);
        h
    };
    let holes = check_holes(raw.holes.into_iter().map(|h| (scaled(h), None)).collect(), file)?;
    Ok(Scene { name: raw.name, source: file.to_string(), world_from_base, obstacles, holes })
}

fn finite<const N: usize>(v: [f64; N], field: &str) -> Result<[f64; N], (String, String)> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err((field.into(), format!("expected finite numbers, found {v:?}")))
    }
}

/// A pose given in metres and radians (a task file's), `at` naming its field.
pub(crate) fn pose_si(p: &RawPose, at: &str) -> Result<Pose, (String, String)> {
    pose(p, at, Units { length: 1.0, angle: 1.0 })
}

fn pose(p: &RawPose, at: &str, units: Units) -> Result<Pose, (String, String)> {
    let position = finite(p.position.unwrap_or([0.0; 3]), &format!("{at}.position"))?.map(|x| x * units.length);
    let rotation = match (p.rpy, p.quaternion_wxyz) {
        (Some(_), Some(_)) => return Err((at.into(), "expected either `rpy` or `quaternion_wxyz`, found both".into())),
        (Some(rpy), None) => {
            let rpy = finite(rpy, &format!("{at}.rpy"))?;
            if units.angle == 1.0
                && let Some(big) = rpy.iter().find(|a| a.abs() > 2.0 * std::f64::consts::PI)
            {
                return Err((format!("{at}.rpy"), format!("expected angles in rad (|a| ≤ 2π), found {big}: degrees? (set \"units\": {{\"angle\": \"deg\"}})")));
            }
            rotation_from_rpy(rpy.map(|a| a * units.angle))
        }
        (None, Some(q)) => {
            let [w, x, y, z] = finite(q, &format!("{at}.quaternion_wxyz"))?;
            let norm = (w * w + x * x + y * y + z * z).sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err((format!("{at}.quaternion_wxyz"), format!("expected a unit quaternion, found norm {norm}")));
            }
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).to_rotation_matrix().into_inner()
        }
        (None, None) => nalgebra::Matrix3::identity(),
    };
    Ok(Pose::new(rotation, Vector3::from(position)))
}

fn positive(v: Option<f64>, field: String, unit: f64) -> Result<f64, (String, String)> {
    match v {
        None => Err((field, "missing; expected a positive length".into())),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x * unit),
        Some(x) => Err((field, format!("expected a positive length, found {x}"))),
    }
}

fn obstacle_shape(o: &RawObstacle, at: &str, base_dir: &Path, unit: f64) -> Result<ObstacleShape, (String, String)> {
    match o.shape.as_str() {
        "box" => {
            let size = o.size.ok_or((format!("{at}.size"), "missing; expected [sx, sy, sz]".to_string()))?;
            if size.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                return Err((format!("{at}.size"), format!("expected three positive lengths, found {size:?}")));
            }
            Ok(ObstacleShape::Box { size: size.map(|x| x * unit) })
        }
        "cylinder" => Ok(ObstacleShape::Cylinder { radius: positive(o.radius, format!("{at}.radius"), unit)?, length: positive(o.length, format!("{at}.length"), unit)? }),
        "sphere" => Ok(ObstacleShape::Sphere { radius: positive(o.radius, format!("{at}.radius"), unit)? }),
        "mesh" => {
            let name = o.file.as_ref().ok_or((format!("{at}.file"), "missing; expected a mesh file path (STL or OBJ)".to_string()))?;
            // Mesh vertices are in the scene's length unit too.
            let scale = finite(o.scale.unwrap_or([1.0; 3]), &format!("{at}.scale"))?.map(|x| x * unit);
            if scale.contains(&0.0) {
                return Err((format!("{at}.scale"), "expected non-zero scale factors".into()));
            }
            let file = base_dir.join(name);
            let mut mesh = load_mesh_file(&file).map_err(|e| (format!("{at}.file"), e.to_string()))?;
            for v in &mut mesh.vertices {
                for k in 0..3 {
                    v[k] *= scale[k];
                }
            }
            Ok(ObstacleShape::Mesh { file, mesh })
        }
        other => Err((format!("{at}.shape"), format!("unknown shape `{other}`; expected box, cylinder, sphere or mesh"))),
    }
}
