//! Building `parry3d-f64` shapes: the robot's links, whole, and the scene's obstacles.

use nalgebra::Vector3;
use parry3d_f64::math::{Matrix as Mat3, Pose as ParryPose, Rotation as Quat, Vector as Vec3};
use parry3d_f64::shape::SharedShape;

use super::CollisionError;
use crate::math::{rotation_about, Pose};
use crate::mesh::load_mesh;
use crate::model::{Geometry, Robot};
use crate::task::{Obstacle, ObstacleShape};

/// One convex piece of the robot, rigidly on `body`.
#[derive(Clone)]
pub struct RobotShape {
    /// Index into `Robot::links`.
    pub link: usize,
    pub body: usize,
    pub body_from_shape: Pose,
    pub shape: SharedShape,
    /// Bounding sphere in the body frame: centre and radius (m).
    pub center: Vector3<f64>,
    pub radius: f64,
    /// Bounding box along the body's axes: centre (body frame) and half extents (m).
    pub box_center: Vector3<f64>,
    pub box_half: Vector3<f64>,
}

/// The rotation of a pose, as `parry3d-f64` takes it.
pub fn parry_rotation(p: &Pose) -> Quat {
    let r = p.rotation;
    let m = Mat3::from_cols(
        Vec3::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]),
        Vec3::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]),
        Vec3::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]),
    );
    Quat::from_mat3(&m).normalize()
}

pub fn parry_pose(p: &Pose) -> ParryPose {
    let t = p.translation;
    ParryPose::from_parts(Vec3::new(t.x, t.y, t.z), parry_rotation(p))
}

fn vec3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// parry's cylinders run along y; URDF's and the scene's along z.
fn z_axis_to_y() -> Pose {
    Pose::new(rotation_about(&Vector3::x(), std::f64::consts::FRAC_PI_2), Vector3::zeros())
}

/// Points of a shape in its own frame, conservative (they bound the shape) for curved ones.
fn outline(geometry: &Geometry, mesh_points: Option<&[[f64; 3]]>) -> Vec<Vector3<f64>> {
    let corners = |h: [f64; 3]| {
        let mut v = Vec::new();
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    v.push(Vector3::new(sx * h[0], sy * h[1], sz * h[2]));
                }
            }
        }
        v
    };
    match geometry {
        Geometry::Box { size } => corners([size[0] / 2.0, size[1] / 2.0, size[2] / 2.0]),
        Geometry::Sphere { radius } => corners([*radius; 3]),
        Geometry::Capsule { radius, length } => corners([*radius, *radius, length / 2.0 + radius]),
        Geometry::Cylinder { radius, length } => {
            // A circumscribed 64-gon prism.
            let sides = 64;
            let r = radius / (std::f64::consts::PI / sides as f64).cos();
            let mut v = Vec::new();
            for k in 0..sides {
                let a = 2.0 * std::f64::consts::PI * k as f64 / sides as f64;
                for z in [-length / 2.0, length / 2.0] {
                    v.push(Vector3::new(r * a.cos(), r * a.sin(), z));
                }
            }
            v
        }
        Geometry::Mesh { .. } => mesh_points.unwrap_or(&[]).iter().map(|p| Vector3::from(*p)).collect(),
    }
}

fn bounding_sphere(points: &[Vector3<f64>]) -> (Vector3<f64>, f64) {
    let (lo, hi) = bounds(points);
    let center = (lo + hi) / 2.0;
    let radius = points.iter().map(|p| (p - center).norm()).fold(0.0, f64::max);
    (center, radius)
}

fn hull(points: &[Vector3<f64>], link: &str) -> Result<SharedShape, CollisionError> {
    let pts: Vec<Vec3> = points.iter().map(vec3).collect();
    SharedShape::convex_hull(&pts).ok_or_else(|| CollisionError::Geometry { link: link.into(), message: "its collision geometry has no volume (degenerate convex hull)".into() })
}

/// The robot's collision shapes, every one whole: no part of the robot is left out of a check.
pub fn robot_shapes(robot: &Robot) -> Result<Vec<RobotShape>, CollisionError> {
    let mut shapes = Vec::new();
    for (li, link) in robot.links.iter().enumerate() {
        for s in &link.collision {
            let body_from_shape = link.body_from_link.compose(&s.link_from_shape);
            let mesh_points = match &s.geometry {
                Geometry::Mesh { filename, source, scale } => {
                    let mesh = load_mesh(source, filename).map_err(|e| CollisionError::Geometry { link: link.name.clone(), message: e.to_string() })?;
                    Some(mesh.vertices.iter().map(|v| [v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]]).collect::<Vec<_>>())
                }
                _ => None,
            };
            let local = outline(&s.geometry, mesh_points.as_deref());
            let in_body: Vec<Vector3<f64>> = local.iter().map(|p| body_from_shape.transform_point(p)).collect();
            let (shape, body_from_shape) = match &s.geometry {
                Geometry::Box { size } => (SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0), body_from_shape),
                Geometry::Sphere { radius } => (SharedShape::ball(*radius), body_from_shape),
                Geometry::Cylinder { radius, length } => (SharedShape::cylinder(length / 2.0, *radius), body_from_shape.compose(&z_axis_to_y())),
                Geometry::Capsule { radius, length } => (SharedShape::capsule_z(length / 2.0, *radius), body_from_shape),
                Geometry::Mesh { .. } => (hull(&local, &link.name)?, body_from_shape),
            };
            shapes.push(finish(li, link.body, body_from_shape, shape, &in_body));
        }
    }
    Ok(shapes)
}

fn finish(link: usize, body: usize, body_from_shape: Pose, shape: SharedShape, points_in_body: &[Vector3<f64>]) -> RobotShape {
    let (center, radius) = bounding_sphere(points_in_body);
    let (lo, hi) = bounds(points_in_body);
    RobotShape { link, body, body_from_shape, shape, center, radius, box_center: (lo + hi) / 2.0, box_half: (hi - lo) / 2.0 }
}

fn bounds(points: &[Vector3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    points.iter().fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
}

/// An obstacle as a `parry3d-f64` shape and its world pose.
pub fn obstacle_shape(o: &Obstacle) -> Result<(SharedShape, Pose), CollisionError> {
    let pose = o.world_from_obstacle;
    Ok(match &o.shape {
        ObstacleShape::Box { size } => (SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0), pose),
        ObstacleShape::Sphere { radius } => (SharedShape::ball(*radius), pose),
        ObstacleShape::Cylinder { radius, length } => (SharedShape::cylinder(length / 2.0, *radius), pose.compose(&z_axis_to_y())),
        ObstacleShape::Mesh { mesh, file } => {
            let vertices = mesh.vertices.iter().map(|v| Vec3::new(v[0], v[1], v[2])).collect();
            let shape = SharedShape::trimesh(vertices, mesh.triangles.clone())
                .map_err(|e| CollisionError::Obstacle { obstacle: o.name.clone(), message: format!("{}: {e:?}", file.display()) })?;
            (shape, pose)
        }
    })
}
