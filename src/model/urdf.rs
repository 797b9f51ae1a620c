//! URDF reader: XML → a serial chain from the root link to a named tip frame.
//!
//! Written on `roxmltree` rather than `urdf-rs` so that every error carries the line and the
//! element it is about (`urdf-rs` reports serde paths without positions), and so that an absent
//! `<inertial>` and a zero mass both make a massless link.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use roxmltree::{Document, Node};

use super::{BodyInertia, Geometry, Joint, JointKind, Link, MeshSource, ModelError, Robot, Shape};
use crate::math::Pose;

/// Reads a URDF file and builds the chain from its root link to `tip`.
pub fn load_urdf_file(path: &Path, tip: &str) -> Result<Robot, ModelError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ModelError::Io { path: path.display().to_string(), source })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let resolver = |filename: &str| MeshSource::File(resolve_mesh_path(&base, filename));
    load(&text, &path.display().to_string(), tip, &resolver)
}

/// Reads a URDF from text. `file` names it in errors; mesh paths resolve against `base_dir`.
pub fn load_urdf_str(text: &str, file: &str, tip: &str, base_dir: &Path) -> Result<Robot, ModelError> {
    let resolver = |filename: &str| MeshSource::File(resolve_mesh_path(base_dir, filename));
    load(text, file, tip, &resolver)
}

pub(super) fn load(
    text: &str,
    file: &str,
    tip: &str,
    resolve_mesh: &dyn Fn(&str) -> MeshSource,
) -> Result<Robot, ModelError> {
    let doc = Document::parse(text).map_err(|e| ModelError::Xml { file: file.to_string(), line: e.pos().row, column: e.pos().col, message: e.to_string() })?;
    let reader = Reader { file, doc: &doc, resolve_mesh };
    let description = reader.read()?;
    build_chain(description, file, tip)
}

/// `package://name/rest` is looked for in the URDF's folder and its ancestors (as `rest`,
/// or as `name/rest`); `file://` is a plain path; anything else is relative to the URDF.
fn resolve_mesh_path(base: &Path, filename: &str) -> PathBuf {
    if let Some(rest) = filename.strip_prefix("file://") {
        return PathBuf::from(rest);
    }
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        for dir in base.ancestors() {
            for candidate in [dir.join(inner), dir.join(package).join(inner)] {
                if candidate.is_file() {
                    return candidate;
                }
            }
            if dir.file_name().is_some_and(|n| n == package) && dir.join(inner).is_file() {
                return dir.join(inner);
            }
        }
        return base.join(inner);
    }
    base.join(filename)
}

struct UrdfLink {
    name: String,
    line: u32,
    inertia: BodyInertia,
    collision: Vec<Shape>,
    visual: Vec<Shape>,
}

struct UrdfJoint {
    name: String,
    line: u32,
    kind: String,
    origin: Pose,
    parent: String,
    child: String,
    axis: Vector3<f64>,
    limits: Option<(f64, f64, f64, f64)>,
}

struct Description {
    name: String,
    links: Vec<UrdfLink>,
    joints: Vec<UrdfJoint>,
}

struct Reader<'a, 'input> {
    file: &'a str,
    doc: &'a Document<'input>,
    resolve_mesh: &'a dyn Fn(&str) -> MeshSource,
}

impl Reader<'_, '_> {
    fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    fn invalid(&self, node: Node, element: &str, message: impl Into<String>) -> ModelError {
        ModelError::Invalid { file: self.file.into(), line: self.line(node), element: element.into(), message: message.into() }
    }

    fn read(&self) -> Result<Description, ModelError> {
        let root = self.doc.root_element();
        if !root.has_tag_name("robot") {
            return Err(self.invalid(root, root.tag_name().name(), "expected the root element <robot>"));
        }
        let name = root.attribute("name").unwrap_or("robot").to_string();
        let mut links = Vec::new();
        let mut joints = Vec::new();
        for node in root.children().filter(Node::is_element) {
            match node.tag_name().name() {
                "link" => links.push(self.read_link(node)?),
                "joint" => joints.push(self.read_joint(node)?),
                _ => {}
            }
        }
        Ok(Description { name, links, joints })
    }

    fn required_name(&self, node: Node, what: &str) -> Result<String, ModelError> {
        match node.attribute("name") {
            Some(n) if !n.trim().is_empty() => Ok(n.to_string()),
            _ => Err(self.invalid(node, what, "missing attribute `name`")),
        }
    }

    fn read_link(&self, node: Node) -> Result<UrdfLink, ModelError> {
        let name = self.required_name(node, "<link>")?;
        let here = format!("link `{name}`");
        let mut inertia = BodyInertia::MASSLESS;
        let mut collision = Vec::new();
        let mut visual = Vec::new();
        for child in node.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "inertial" => inertia = self.read_inertial(child, &format!("{here} > inertial"))?,
                "collision" => collision.push(self.read_shape(child, &format!("{here} > collision"))?),
                "visual" => visual.push(self.read_shape(child, &format!("{here} > visual"))?),
                _ => {}
            }
        }
        Ok(UrdfLink { name, line: self.line(node), inertia, collision, visual })
    }

    fn read_inertial(&self, node: Node, here: &str) -> Result<BodyInertia, ModelError> {
        let origin = self.read_origin(node, here)?;
        let mass_node = self.child(node, "mass", here)?;
        let mass = self.number(mass_node, "value", &format!("{here} > mass"))?;
        // A zero mass is a massless frame link (vendors write them so), as Pinocchio reads it.
        if mass < 0.0 {
            return Err(self.invalid(mass_node, &format!("{here} > mass @value"), format!("expected a non-negative mass in kg, found {mass}")));
        }
        let i_node = self.child(node, "inertia", here)?;
        let at = format!("{here} > inertia");
        let get = |a: &str| self.number(i_node, a, &at);
        let (ixx, ixy, ixz, iyy, iyz, izz) = (get("ixx")?, get("ixy")?, get("ixz")?, get("iyy")?, get("iyz")?, get("izz")?);
        let inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        // Physical: positive semi-definite, and its principal moments obey the triangle
        // inequality (each at most the sum of the other two), both to rounding.
        let mut moments: Vec<f64> = SymmetricEigen::new(inertia).eigenvalues.iter().copied().collect();
        moments.sort_by(f64::total_cmp);
        let tolerance = 1e-6 * moments[2].abs().max(1e-12);
        if moments[0] < -tolerance {
            return Err(self.invalid(
                i_node,
                &at,
                format!("expected a positive semi-definite inertia matrix (kg m^2), found principal moment {:e}", moments[0]),
            ));
        }
        if moments[2] > moments[0] + moments[1] + tolerance {
            return Err(self.invalid(
                i_node,
                &at,
                format!(
                    "expected principal moments that obey the triangle inequality (each at most the sum of the others), found {:e}, {:e}, {:e}",
                    moments[0], moments[1], moments[2]
                ),
            ));
        }
        let in_link = BodyInertia { mass, com: Vector3::zeros(), inertia_com: inertia };
        Ok(in_link.transformed(&origin))
    }

    fn read_shape(&self, node: Node, here: &str) -> Result<Shape, ModelError> {
        let link_from_shape = self.read_origin(node, here)?;
        let g = self.child(node, "geometry", here)?;
        let here = format!("{here} > geometry");
        let Some(shape) = g.children().find(Node::is_element) else {
            return Err(self.invalid(g, &here, "expected one of <box>, <cylinder>, <sphere>, <capsule>, <mesh>"));
        };
        let at = format!("{here} > {}", shape.tag_name().name());
        let positive = |attr: &str| -> Result<f64, ModelError> {
            let v = self.number(shape, attr, &at)?;
            if v > 0.0 { Ok(v) } else { Err(self.invalid(shape, &format!("{at} @{attr}"), format!("expected a positive length in m, found {v}"))) }
        };
        let geometry = match shape.tag_name().name() {
            "box" => {
                let size = self.vector(shape, "size", &at)?.ok_or_else(|| self.invalid(shape, &at, "missing attribute `size`"))?;
                if size.iter().any(|&s| s <= 0.0) {
                    return Err(self.invalid(shape, &format!("{at} @size"), "expected three positive lengths in m"));
                }
                Geometry::Box { size }
            }
            "cylinder" => Geometry::Cylinder { radius: positive("radius")?, length: positive("length")? },
            "capsule" => Geometry::Capsule { radius: positive("radius")?, length: positive("length")? },
            "sphere" => Geometry::Sphere { radius: positive("radius")? },
            "mesh" => {
                let filename = shape
                    .attribute("filename")
                    .ok_or_else(|| self.invalid(shape, &at, "missing attribute `filename`"))?
                    .to_string();
                let scale = self.vector(shape, "scale", &at)?.unwrap_or([1.0; 3]);
                Geometry::Mesh { source: (self.resolve_mesh)(&filename), filename, scale }
            }
            other => return Err(self.invalid(shape, &at, format!("unknown geometry <{other}>; expected box, cylinder, sphere, capsule or mesh"))),
        };
        Ok(Shape { link_from_shape, geometry })
    }

    fn read_joint(&self, node: Node) -> Result<UrdfJoint, ModelError> {
        let name = self.required_name(node, "<joint>")?;
        let here = format!("joint `{name}`");
        let kind = node.attribute("type").ok_or_else(|| self.invalid(node, &here, "missing attribute `type`"))?.to_string();
        let link_of = |tag: &str| -> Result<String, ModelError> {
            let c = self.child(node, tag, &here)?;
            c.attribute("link")
                .map(str::to_string)
                .ok_or_else(|| self.invalid(c, &format!("{here} > {tag}"), "missing attribute `link`"))
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        let origin = self.read_origin(node, &here)?;
        let axis_node = node.children().find(|c| c.has_tag_name("axis"));
        let axis = match axis_node {
            // A fixed joint's axis means nothing (franka_description writes `0 0 0`).
            Some(_) if kind == "fixed" => Vector3::x(),
            Some(a) => {
                let v = Vector3::from(self.vector(a, "xyz", &format!("{here} > axis"))?.unwrap_or([1.0, 0.0, 0.0]));
                if v.norm() < 1e-12 {
                    return Err(self.invalid(a, &format!("{here} > axis @xyz"), "expected a non-zero axis"));
                }
                v.normalize()
            }
            None => Vector3::x(),
        };
        let limits = match node.children().find(|c| c.has_tag_name("limit")) {
            Some(l) => {
                let at = format!("{here} > limit");
                let opt = |a: &str, default: f64| -> Result<f64, ModelError> {
                    if l.attribute(a).is_some() { self.number(l, a, &at) } else { Ok(default) }
                };
                Some((opt("lower", 0.0)?, opt("upper", 0.0)?, opt("effort", f64::INFINITY)?, opt("velocity", f64::INFINITY)?))
            }
            None => None,
        };
        Ok(UrdfJoint { name, line: self.line(node), kind, origin, parent, child, axis, limits })
    }

    fn child<'a>(&self, node: Node<'a, 'a>, tag: &str, here: &str) -> Result<Node<'a, 'a>, ModelError> {
        node.children()
            .find(|c| c.has_tag_name(tag))
            .ok_or_else(|| self.invalid(node, here, format!("missing element <{tag}>")))
    }

    fn read_origin(&self, node: Node, here: &str) -> Result<Pose, ModelError> {
        match node.children().find(|c| c.has_tag_name("origin")) {
            None => Ok(Pose::IDENTITY),
            Some(o) => {
                let at = format!("{here} > origin");
                let xyz = self.vector(o, "xyz", &at)?.unwrap_or([0.0; 3]);
                let rpy = self.vector(o, "rpy", &at)?.unwrap_or([0.0; 3]);
                Ok(Pose::from_xyz_rpy(xyz, rpy))
            }
        }
    }

    fn number(&self, node: Node, attr: &str, here: &str) -> Result<f64, ModelError> {
        let text = node.attribute(attr).ok_or_else(|| self.invalid(node, here, format!("missing attribute `{attr}`")))?;
        match text.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.invalid(node, &format!("{here} @{attr}"), format!("expected a finite number, found `{text}`"))),
        }
    }

    fn vector(&self, node: Node, attr: &str, here: &str) -> Result<Option<[f64; 3]>, ModelError> {
        let Some(text) = node.attribute(attr) else { return Ok(None) };
        let values: Vec<Option<f64>> = text.split_whitespace().map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite())).collect();
        match values.as_slice() {
            [Some(a), Some(b), Some(c)] => Ok(Some([*a, *b, *c])),
            _ => Err(self.invalid(node, &format!("{here} @{attr}"), format!("expected three finite numbers, found `{text}`"))),
        }
    }
}

/// Walks from the tip up to the root and folds fixed joints into bodies.
fn build_chain(d: Description, file: &str, tip: &str) -> Result<Robot, ModelError> {
    let structure = |message: String| ModelError::Structure { file: file.to_string(), message };
    let invalid = |line: u32, element: String, message: String| ModelError::Invalid { file: file.to_string(), line, element, message };

    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in d.links.iter().enumerate() {
        if link_index.insert(&l.name, i).is_some() {
            return Err(invalid(l.line, format!("link `{}`", l.name), "duplicate link name".into()));
        }
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; d.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); d.links.len()];
    for (ji, j) in d.joints.iter().enumerate() {
        let here = format!("joint `{}`", j.name);
        if joint_names.insert(&j.name, ()).is_some() {
            return Err(invalid(j.line, here, "duplicate joint name".into()));
        }
        let Some(&p) = link_index.get(j.parent.as_str()) else {
            return Err(invalid(j.line, format!("{here} > parent"), format!("unknown link `{}`", j.parent)));
        };
        let Some(&c) = link_index.get(j.child.as_str()) else {
            return Err(invalid(j.line, format!("{here} > child"), format!("unknown link `{}`", j.child)));
        };
        if let Some(other) = parent_joint[c] {
            return Err(invalid(j.line, format!("{here} > child"), format!("link `{}` is already the child of joint `{}`", j.child, d.joints[other].name)));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<&str> = d.links.iter().zip(&parent_joint).filter(|(_, p)| p.is_none()).map(|(l, _)| l.name.as_str()).collect();
    if roots.is_empty() {
        return Err(structure("the joints form a cycle: no link is without a parent".into()));
    }
    if roots.len() > 1 {
        return Err(structure(format!("expected one root link, found {}: {}", roots.len(), roots.join(", "))));
    }

    let Some(&tip_link) = link_index.get(tip) else {
        let names: Vec<&str> = d.links.iter().map(|l| l.name.as_str()).collect();
        return Err(structure(format!("tip frame `{tip}` is not a link of the URDF; links: {}", names.join(", "))));
    };
    // Joints from the root down to the tip.
    let mut chain = Vec::new();
    let mut at = tip_link;
    while let Some(ji) = parent_joint[at] {
        chain.push(ji);
        at = link_index[d.joints[ji].parent.as_str()];
        if chain.len() > d.joints.len() {
            return Err(structure("the joints form a cycle".into()));
        }
    }
    chain.reverse();
    let root = at;

    let mut joints = Vec::new();
    // For each chain link: (body, body_from_link).
    let mut placement: HashMap<usize, (usize, Pose)> = HashMap::new();
    placement.insert(root, (0, Pose::IDENTITY));
    let mut body_from_current = Pose::IDENTITY;
    for &ji in &chain {
        let j = &d.joints[ji];
        let here = format!("joint `{}`", j.name);
        let child = link_index[j.child.as_str()];
        let kind = match j.kind.as_str() {
            "fixed" => None,
            "revolute" => Some(JointKind::Revolute),
            "continuous" => Some(JointKind::Continuous),
            "prismatic" => Some(JointKind::Prismatic),
            other => {
                return Err(invalid(j.line, format!("{here} @type"), format!("`{other}` joints are not supported on the chain; expected revolute, continuous, prismatic or fixed")));
            }
        };
        let body_from_joint = body_from_current.compose(&j.origin);
        match kind {
            None => {
                body_from_current = body_from_joint;
                placement.insert(child, (joints.len(), body_from_current));
            }
            Some(kind) => {
                let (lower, upper, effort, velocity) = match (kind, j.limits) {
                    (JointKind::Continuous, l) => {
                        let (_, _, e, v) = l.unwrap_or((0.0, 0.0, f64::INFINITY, f64::INFINITY));
                        (f64::NEG_INFINITY, f64::INFINITY, e, v)
                    }
                    (_, Some(l)) => l,
                    (_, None) => return Err(invalid(j.line, here, "missing element <limit> (required for revolute and prismatic joints)".into())),
                };
                if lower > upper {
                    return Err(invalid(j.line, format!("{here} > limit"), format!("expected lower <= upper, found lower {lower} > upper {upper}")));
                }
                joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    parent_from_joint: body_from_joint,
                    axis: j.axis,
                    lower,
                    upper,
                    velocity_limit: velocity,
                    effort_limit: effort,
                });
                body_from_current = Pose::IDENTITY;
                placement.insert(child, (joints.len(), Pose::IDENTITY));
            }
        }
    }
    if joints.is_empty() {
        return Err(structure(format!("no movable joint between the root link `{}` and the tip `{tip}`", d.links[root].name)));
    }

    // Fixed subtrees hanging off chain links (tools, frames, the tip's descendants) join
    // the body they are fixed to; subtrees behind off-chain movable joints are left out.
    let on_chain: Vec<usize> = {
        let mut v = vec![root];
        v.extend(chain.iter().map(|&ji| link_index[d.joints[ji].child.as_str()]));
        v
    };
    let mut stack: Vec<usize> = on_chain.clone();
    while let Some(l) = stack.pop() {
        let (body, body_from_link) = placement[&l];
        for &ji in &children[l] {
            let j = &d.joints[ji];
            let c = link_index[j.child.as_str()];
            if placement.contains_key(&c) || j.kind != "fixed" {
                continue;
            }
            placement.insert(c, (body, body_from_link.compose(&j.origin)));
            stack.push(c);
        }
    }

    let mut bodies = vec![BodyInertia::MASSLESS; joints.len() + 1];
    let mut links = Vec::new();
    let mut placed: Vec<(usize, (usize, Pose))> = placement.into_iter().collect();
    placed.sort_by_key(|(l, _)| *l);
    for (l, (body, body_from_link)) in placed {
        let link = &d.links[l];
        bodies[body] = bodies[body].merge(&link.inertia.transformed(&body_from_link));
        links.push(Link {
            name: link.name.clone(),
            body,
            body_from_link,
            collision: link.collision.clone(),
            visual: link.visual.clone(),
        });
    }
    // Keep links in chain order (root first), fixed attachments after their body.
    links.sort_by_key(|l| l.body);
    let left_out_links = d.links.iter().map(|l| l.name.clone()).filter(|n| !links.iter().any(|l| &l.name == n)).collect();
    let left_out_joints = d.joints.iter().map(|j| j.name.clone()).filter(|n| !joints.iter().any(|j| &j.name == n)).collect();
    Ok(Robot {
        name: d.name,
        source: file.to_string(),
        root_link: d.links[root].name.clone(),
        tip_frame: tip.to_string(),
        joints,
        bodies,
        links,
        body_from_tip: body_from_current,
        disabled_collisions: None,
        srdf: None,
        states: Vec::new(),
        left_out_links,
        left_out_joints,
    })
}
