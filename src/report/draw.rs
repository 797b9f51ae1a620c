//! Pictures of the robot in the structure, as SVG: the collision geometry (the URDF's meshes as
//! the checker sees them, the scene's obstacles) as shaded triangles, seen through an
//! orthographic camera and drawn far to near (painter's algorithm, large faces subdivided so
//! that the order holds).

use std::fmt::Write;

use nalgebra::Vector3;
use parry3d_f64::shape::SharedShape;

use crate::collision::{obstacle_shape, robot_shapes, RobotShape};
use crate::kinematics::forward_kinematics_from;
use crate::math::Pose;
use crate::model::Robot;
use crate::task::Scene;

/// Faces longer than this (m) are split before sorting.
const LONGEST_EDGE: f64 = 0.12;

/// A robot's convex hulls are drawn through at most this many of their vertices.
const HULL_POINTS: usize = 32;

#[derive(Clone, Copy)]
struct Triangle {
    points: [Vector3<f64>; 3],
    color: [f64; 3],
    /// Closed surfaces are seen from outside only: their back faces are left out.
    closed: bool,
    /// The obstacle it belongs to (`None`: the robot's).
    owner: Option<usize>,
}

/// A colour for each hole group, in order of first appearance (top, middle, bottom in the
/// default scene: red, green, blue).
pub const GROUP_COLORS: [&str; 6] = ["#d62728", "#2ca02c", "#1f77b4", "#9467bd", "#ff7f0e", "#8c564b"];

/// A hole drawn as a dot in its group's colour.
pub struct Dot {
    pub id: String,
    /// The obstacle whose surface is nearest to the hole (the one it lies on).
    pub on: Option<usize>,
    pub position: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub color: &'static str,
}

/// An orthographic view: `toward_eye` points from the scene to the viewer; world z is up.
pub struct Camera {
    pub toward_eye: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    /// World point at the picture's centre, and the picture's half extent (m) along its width.
    center: Vector3<f64>,
    half_width: f64,
    pub width: f64,
    pub height: f64,
}

impl Camera {
    /// A camera looking along `-toward_eye` that frames every point of `frame`.
    pub fn framing(toward_eye: Vector3<f64>, frame: &[Vector3<f64>], width: f64, height: f64) -> Camera {
        let toward_eye = toward_eye.normalize();
        let right = Vector3::z().cross(&toward_eye).normalize();
        let up = toward_eye.cross(&right);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in frame {
            let (x, y) = (p.dot(&right), p.dot(&up));
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
        let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
        let half_width = ((hi[0] - lo[0]) / 2.0).max((hi[1] - lo[1]) / 2.0 * width / height).max(1e-3) * 1.12;
        Camera { toward_eye, right, up, center: right * cx + up * cy, half_width, width, height }
    }

    /// Picture coordinates (px) and depth (larger is nearer the viewer) of a world point.
    pub fn project(&self, p: &Vector3<f64>) -> (f64, f64, f64) {
        let s = self.width / 2.0 / self.half_width;
        let d = p - self.center;
        (self.width / 2.0 + d.dot(&self.right) * s, self.height / 2.0 - d.dot(&self.up) * s, p.dot(&self.toward_eye))
    }
}

/// Triangles of a `parry3d` shape in its own frame, and whether the surface is closed.
fn shape_triangles(shape: &SharedShape) -> (Vec<[Vector3<f64>; 3]>, bool) {
    let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
    let (vertices, indices, closed): (Vec<Vector3<f64>>, Vec<[u32; 3]>, bool) = if let Some(c) = shape.as_cuboid() {
        let (p, i) = c.to_trimesh();
        (p.iter().map(|p| v(p.x, p.y, p.z)).collect(), i, true)
    } else if let Some(b) = shape.as_ball() {
        let (p, i) = b.to_trimesh(16, 8);
        (p.iter().map(|p| v(p.x, p.y, p.z)).collect(), i, true)
    } else if let Some(c) = shape.as_cylinder() {
        let (p, i) = c.to_trimesh(24);
        (p.iter().map(|p| v(p.x, p.y, p.z)).collect(), i, true)
    } else if let Some(c) = shape.as_capsule() {
        let (p, i) = c.to_trimesh(16, 8);
        (p.iter().map(|p| v(p.x, p.y, p.z)).collect(), i, true)
    } else if let Some(c) = shape.as_convex_polyhedron() {
        let (p, i) = c.to_trimesh();
        (p.iter().map(|p| v(p.x, p.y, p.z)).collect(), i, true)
    } else if let Some(m) = shape.as_trimesh() {
        (m.vertices().iter().map(|p| v(p.x, p.y, p.z)).collect(), m.indices().to_vec(), false)
    } else {
        (Vec::new(), Vec::new(), true)
    };
    (indices.iter().map(|t| t.map(|i| vertices[i as usize])).collect(), closed)
}

/// A convex hull through at most `HULL_POINTS` of the shape's vertices, spread by farthest-point
/// sampling (the look of the link at a fraction of its faces); other shapes as they are.
fn for_drawing(shape: &SharedShape) -> SharedShape {
    let Some(c) = shape.as_convex_polyhedron() else { return shape.clone() };
    let points = c.points();
    if points.len() <= HULL_POINTS {
        return shape.clone();
    }
    let mut chosen = vec![0usize];
    let mut nearest: Vec<f64> = points.iter().map(|p| (*p - points[0]).length()).collect();
    while chosen.len() < HULL_POINTS {
        let far = (0..points.len()).max_by(|&a, &b| nearest[a].total_cmp(&nearest[b])).unwrap();
        chosen.push(far);
        for (d, p) in nearest.iter_mut().zip(points) {
            *d = d.min((*p - points[far]).length());
        }
    }
    let subset: Vec<_> = chosen.iter().map(|&i| points[i]).collect();
    SharedShape::convex_hull(&subset).unwrap_or_else(|| shape.clone())
}

/// Splits `t` at the middle of its longest edge until no edge is longer than `LONGEST_EDGE`.
fn subdivide(t: Triangle, out: &mut Vec<Triangle>) {
    let [a, b, c] = t.points;
    let edges = [(b - c).norm(), (c - a).norm(), (a - b).norm()];
    let longest = (0..3).max_by(|&i, &j| edges[i].total_cmp(&edges[j])).unwrap();
    if edges[longest] <= LONGEST_EDGE {
        out.push(t);
        return;
    }
    // Rotate so that the longest edge is b–c, then split it at its middle.
    let [a, b, c] = [[a, b, c], [b, c, a], [c, a, b]][longest];
    let m = (b + c) / 2.0;
    subdivide(Triangle { points: [a, b, m], ..t }, out);
    subdivide(Triangle { points: [a, m, c], ..t }, out);
}

fn placed(shape: &SharedShape, world_from_shape: &Pose, color: [f64; 3], owner: Option<usize>, out: &mut Vec<Triangle>) {
    let (triangles, closed) = shape_triangles(shape);
    for t in triangles {
        subdivide(Triangle { points: t.map(|p| world_from_shape.transform_point(&p)), color, closed, owner }, out);
    }
}

/// The distance from `p` to the triangle `[a, b, c]` (the closest point by its Voronoi regions).
fn point_triangle_distance(p: &Vector3<f64>, [a, b, c]: &[Vector3<f64>; 3]) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).norm();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).norm();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
    }
    let denom = 1.0 / (va + vb + vc);
    (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm()
}

/// The structure and the robot's geometry, ready to draw at any configuration.
pub struct Stage<'a> {
    robot: &'a Robot,
    world_from_base: Pose,
    shapes: Vec<RobotShape>,
    structure: Vec<Triangle>,
    /// Corners of every obstacle's bounding box but the background slabs (a floor, a table
    /// top: thinner than 5 cm, wider than 1.5 m both ways), which pictures need not hold whole.
    framed: Vec<Vector3<f64>>,
    pub dots: Vec<Dot>,
    /// Mark the robot's polygons (`class="robot"`), the structure's with their obstacle
    /// (`data-o`), and every hole's marker (`data-hole`, `data-on` the obstacle it lies on, and
    /// `data-facing` when it faces the camera), so that a browser test can tell what covers what.
    pub tagged: bool,
}

impl<'a> Stage<'a> {
    pub fn new(robot: &'a Robot, scene: &Scene) -> Result<Stage<'a>, crate::collision::CollisionError> {
        let shapes = robot_shapes(robot)?.into_iter().map(|s| RobotShape { shape: for_drawing(&s.shape), ..s }).collect();
        let mut structure = Vec::new();
        let mut framed = Vec::new();
        for (k, o) in scene.obstacles.iter().enumerate() {
            let (shape, pose) = obstacle_shape(o)?;
            let first = structure.len();
            placed(&shape, &pose, [0.72, 0.74, 0.78], Some(k), &mut structure);
            let (lo, hi) = structure[first..].iter().flat_map(|t| t.points.iter()).fold(
                (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)),
                |(lo, hi), p| (lo.inf(p), hi.sup(p)),
            );
            let mut size: Vec<f64> = (hi - lo).iter().copied().collect();
            size.sort_by(f64::total_cmp);
            if first < structure.len() && !(size[0] < 0.05 && size[1] > 1.5) {
                framed.extend((0..8).map(|c| Vector3::new(if c & 1 == 0 { lo.x } else { hi.x }, if c & 2 == 0 { lo.y } else { hi.y }, if c & 4 == 0 { lo.z } else { hi.z })));
            }
        }
        let mut groups: Vec<&str> = Vec::new();
        let dots = scene
            .holes
            .iter()
            .map(|h| {
                let g = groups.iter().position(|g| *g == h.group).unwrap_or_else(|| {
                    groups.push(&h.group);
                    groups.len() - 1
                });
                let on = structure.iter().map(|t| (point_triangle_distance(&h.position, &t.points), t.owner)).min_by(|a, b| a.0.total_cmp(&b.0)).and_then(|(_, o)| o);
                Dot { id: h.id.clone(), position: h.position, normal: h.normal, color: GROUP_COLORS[g % GROUP_COLORS.len()], on }
            })
            .collect();
        Ok(Stage { robot, world_from_base: scene.world_from_base, shapes, structure, framed, dots, tagged: false })
    }

    fn robot_triangles(&self, q: &[f64]) -> Vec<Triangle> {
        let kin = forward_kinematics_from(self.robot, q, &self.world_from_base);
        let tip_body = self.robot.dof();
        let mut out = Vec::new();
        for s in &self.shapes {
            let color = if s.body == tip_body && s.link != tip_link(self.robot) { [0.25, 0.25, 0.28] } else { [0.93, 0.93, 0.95] };
            placed(&s.shape, &kin.world_from_body[s.body].compose(&s.body_from_shape), color, None, &mut out);
        }
        out
    }

    /// Points a picture of the robot at `configurations` should hold: the holes, every obstacle
    /// but the background slabs, the robot's base and every body origin.
    pub fn frame_points(&self, configurations: &[Vec<f64>]) -> Vec<Vector3<f64>> {
        let mut points: Vec<Vector3<f64>> = self.dots.iter().map(|d| d.position).collect();
        points.extend(self.framed.iter().copied());
        for q in configurations {
            let kin = forward_kinematics_from(self.robot, q, &self.world_from_base);
            points.extend(kin.world_from_body.iter().map(|p| p.translation));
            points.push(kin.tip_position());
        }
        points
    }

    /// The structure, the holes and the robot at `q` (if given), far to near.
    pub fn picture(&self, camera: &Camera, q: Option<&[f64]>, highlight: Option<usize>) -> String {
        let mut items = Vec::new();
        push_triangles(camera, &self.structure, &mut items);
        if self.tagged {
            items.iter_mut().for_each(|i| i.tag = i.owner.map(|k| format!(" data-o=\"{k}\"")));
        }
        if let Some(q) = q {
            let first = items.len();
            push_triangles(camera, &self.robot_triangles(q), &mut items);
            if self.tagged {
                items[first..].iter_mut().for_each(|i| i.tag = Some(" class=\"robot\"".into()));
            }
        }
        let first = items.len();
        push_dots(camera, &self.dots, highlight, &mut items);
        if self.tagged {
            for (item, d) in items[first..].iter_mut().zip(&self.dots) {
                let facing = if d.normal.dot(&camera.toward_eye) > 0.0 { " data-facing=\"1\"" } else { "" };
                let on = d.on.map(|k| format!(" data-on=\"{k}\"")).unwrap_or_default();
                item.tag = Some(format!(" data-hole=\"{}\"{facing}{on}", super::charts::escape(&d.id)));
            }
        }
        draw(items)
    }

    /// Every hole's id beside its marker and its normal as a 3 cm arrow, over a picture.
    pub fn annotations(&self, camera: &Camera, ids: &[String]) -> String {
        let mut out = String::new();
        for (d, id) in self.dots.iter().zip(ids) {
            let (x0, y0, _) = camera.project(&d.position);
            let (x1, y1, _) = camera.project(&(d.position + d.normal * 0.03));
            let _ = write!(out, "<line x1=\"{x0:.1}\" y1=\"{y0:.1}\" x2=\"{x1:.1}\" y2=\"{y1:.1}\" stroke=\"{}\" stroke-width=\"1.2\" marker-end=\"url(#arrow)\"/>", d.color);
            let _ = write!(out, "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"7\" font-family=\"sans-serif\" fill=\"#222\">{}</text>", x0 + 4.0, y0 - 4.0, super::charts::escape(id));
        }
        out
    }

    /// The structure alone: no holes, no robot.
    pub fn structure_picture(&self, camera: &Camera) -> String {
        let mut items = Vec::new();
        push_triangles(camera, &self.structure, &mut items);
        draw(items)
    }

    /// The structure and holes alone (the background of an animation).
    pub fn background(&self, camera: &Camera) -> String {
        self.picture(camera, None, None)
    }

    /// The robot at `q` over the background, with the structure's faces that lie in front of
    /// it drawn again on top.
    pub fn robot_layer(&self, camera: &Camera, q: &[f64]) -> String {
        let mut items = Vec::new();
        push_triangles(camera, &self.robot_triangles(q), &mut items);
        let robot: Vec<([f64; 4], f64)> = items.iter().map(|r| (bounds(&r.points), r.depth)).collect();
        let mut structure = Vec::new();
        push_triangles(camera, &self.structure, &mut structure);
        items.extend(structure.into_iter().filter(|t| {
            let b = bounds(&t.points);
            robot.iter().any(|(r, depth)| t.depth > *depth && b[0] <= r[2] && r[0] <= b[2] && b[1] <= r[3] && r[1] <= b[3])
        }));
        draw(items)
    }
}

/// Screen bounds `[x_lo, y_lo, x_hi, y_hi]`.
fn bounds(points: &[(f64, f64)]) -> [f64; 4] {
    points.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| [b[0].min(p.0), b[1].min(p.1), b[2].max(p.0), b[3].max(p.1)])
}

fn tip_link(robot: &Robot) -> usize {
    robot.links.iter().position(|l| l.body == robot.dof()).unwrap_or(usize::MAX)
}

struct Item {
    points: Vec<(f64, f64)>,
    depth: f64,
    fill: String,
    /// A hole's dot (radius px, ringed) instead of a polygon.
    dot: Option<(f64, bool)>,
    /// Attributes added to the element.
    tag: Option<String>,
    /// The obstacle a polygon belongs to.
    owner: Option<usize>,
}

fn push_triangles(camera: &Camera, triangles: &[Triangle], items: &mut Vec<Item>) {
    let light = (camera.toward_eye * 0.6 + camera.up * 0.7 + camera.right * 0.3).normalize();
    for t in triangles {
        let [a, b, c] = t.points;
        let n = (b - a).cross(&(c - a));
        if n.norm() < 1e-12 {
            continue;
        }
        let n = n.normalize();
        let facing = n.dot(&camera.toward_eye);
        if t.closed && facing <= 0.0 {
            continue;
        }
        let lit = 0.35 + 0.65 * n.dot(&light).abs();
        let [r, g, b] = t.color.map(|c| (c * lit * 255.0).round().clamp(0.0, 255.0) as u8);
        let projected: Vec<(f64, f64, f64)> = t.points.iter().map(|p| camera.project(p)).collect();
        items.push(Item {
            depth: projected.iter().map(|p| p.2).sum::<f64>() / 3.0,
            points: projected.iter().map(|p| (p.0, p.1)).collect(),
            fill: format!("#{r:02x}{g:02x}{b:02x}"),
            dot: None,
            tag: None,
            owner: t.owner,
        });
    }
}

/// m toward the viewer by which a hole facing the camera is drawn over the surface it lies on
/// (a large face's triangles are sorted by their centres, which may lie nearer than the hole).
const HOLE_LIFT: f64 = 0.05;

fn push_dots(camera: &Camera, dots: &[Dot], highlight: Option<usize>, items: &mut Vec<Item>) {
    for (i, d) in dots.iter().enumerate() {
        let (x, y, depth) = camera.project(&(d.position + d.normal * 0.004));
        let depth = if d.normal.dot(&camera.toward_eye) > 0.0 { depth + HOLE_LIFT } else { depth };
        let dot = if highlight == Some(i) { (7.0, true) } else { (3.5, false) };
        items.push(Item { points: vec![(x, y)], depth, fill: d.color.to_string(), dot: Some(dot), tag: None, owner: None });
    }
}

fn draw(mut items: Vec<Item>) -> String {
    items.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    let mut out = String::new();
    for item in items {
        if let Some((radius, ringed)) = item.dot {
            let (x, y) = item.points[0];
            let ring = if ringed { " stroke=\"#000\" stroke-width=\"2.5\"" } else { "" };
            let _ = write!(out, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{radius}\" fill=\"{}\"{ring}{}/>", item.fill, item.tag.as_deref().unwrap_or(""));
        } else {
            let points: Vec<String> = item.points.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            let _ = write!(out, "<polygon points=\"{}\" fill=\"{}\" stroke=\"{}\" stroke-width=\"0.3\"{}/>", points.join(" "), item.fill, item.fill, item.tag.as_deref().unwrap_or(""));
        }
    }
    out
}
