//! SRDF reader: MoveIt's semantic description of a robot. Two parts of it matter here: the link
//! pairs never checked for self-collision (`<disable_collisions>`), and the named joint
//! configurations (`<group_state>`), one of which serves as the planner's hub.
//!
//! Groups, end effectors, virtual and passive joints are read past: the chain is the URDF's
//! from its root to the tip frame.

use std::path::Path;

use roxmltree::{Document, Node};

use super::{ModelError, Robot};

/// What an SRDF says about a robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Semantics {
    /// The file it was read from (or `embedded:<name>`).
    pub source: String,
    /// Link pairs never checked against each other, as written.
    pub disabled_collisions: Vec<(String, String)>,
    pub states: Vec<GroupState>,
}

/// A `<group_state>`: joint values by joint name.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupState {
    pub name: String,
    pub group: String,
    pub joints: Vec<(String, f64)>,
    /// Its line in the SRDF, for errors.
    pub line: u32,
}

/// Reads an SRDF file.
pub fn load_srdf_file(path: &Path) -> Result<Semantics, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.display().to_string(), source })?;
    parse_srdf(&text, &path.display().to_string())
}

/// Reads an SRDF from text; `file` names it in errors.
pub fn parse_srdf(text: &str, file: &str) -> Result<Semantics, ModelError> {
    let doc = Document::parse(text).map_err(|e| ModelError::Xml { file: file.to_string(), line: e.pos().row, column: e.pos().col, message: e.to_string() })?;
    let line = |node: Node| doc.text_pos_at(node.range().start).row;
    let invalid = |node: Node, element: &str, message: String| ModelError::Invalid { file: file.to_string(), line: line(node), element: element.to_string(), message };
    let root = doc.root_element();
    if !root.has_tag_name("robot") {
        return Err(invalid(root, root.tag_name().name(), "expected the root element <robot>".into()));
    }
    let attribute = |node: Node<'_, '_>, element: &str, name: &str| -> Result<String, ModelError> {
        match node.attribute(name) {
            Some(v) if !v.trim().is_empty() => Ok(v.to_string()),
            _ => Err(invalid(node, element, format!("missing attribute `{name}`"))),
        }
    };
    let mut disabled_collisions = Vec::new();
    let mut states = Vec::new();
    for node in root.children().filter(Node::is_element) {
        match node.tag_name().name() {
            "disable_collisions" => {
                let a = attribute(node, "<disable_collisions>", "link1")?;
                let b = attribute(node, "<disable_collisions>", "link2")?;
                disabled_collisions.push((a, b));
            }
            "group_state" => {
                let name = attribute(node, "<group_state>", "name")?;
                let here = format!("group_state `{name}`");
                let group = attribute(node, &here, "group")?;
                let mut joints = Vec::new();
                for j in node.children().filter(|n| n.has_tag_name("joint")) {
                    let joint = attribute(j, &format!("{here} > joint"), "name")?;
                    let element = format!("{here} > joint `{joint}`");
                    let text = attribute(j, &element, "value")?;
                    // A multi-DOF joint's value is a list; a chain joint has exactly one.
                    let value = match text.split_whitespace().collect::<Vec<_>>().as_slice() {
                        [one] => one.parse::<f64>().ok().filter(|v| v.is_finite()),
                        _ => None,
                    };
                    let Some(value) = value else {
                        return Err(invalid(j, &element, format!("value \"{text}\": expected one finite number (rad or m)")));
                    };
                    if joints.iter().any(|(n, _)| *n == joint) {
                        return Err(invalid(j, &element, "joint given twice".into()));
                    }
                    joints.push((joint, value));
                }
                states.push(GroupState { name, group, joints, line: line(node) });
            }
            _ => {}
        }
    }
    Ok(Semantics { source: file.to_string(), disabled_collisions, states })
}

impl Robot {
    /// Applies an SRDF: its `disable_collisions` pairs replace the default rule (every pair of
    /// links on bodies not joined by one joint) and its group states become the robot's.
    /// Every link it names must be a link of the URDF; pairs naming links that the chain leaves
    /// out (behind a movable joint off the chain) change nothing.
    pub fn apply_srdf(&mut self, semantics: Semantics) -> Result<(), ModelError> {
        let structure = |message: String| ModelError::Structure { file: semantics.source.clone(), message };
        for (a, b) in &semantics.disabled_collisions {
            for name in [a, b] {
                if self.link(name).is_none() && !self.left_out_links.contains(name) {
                    return Err(structure(format!("disable_collisions `{a}` / `{b}`: `{name}` is not a link of {} (links: {})", self.source, self.link_names().join(", "))));
                }
            }
        }
        for state in &semantics.states {
            for (joint, _) in &state.joints {
                if !self.joints.iter().any(|j| &j.name == joint) && !self.left_out_joints.contains(joint) {
                    return Err(ModelError::Invalid {
                        file: semantics.source.clone(),
                        line: state.line,
                        element: format!("group_state `{}`", state.name),
                        message: format!("`{joint}` is not a joint of {} (movable joints of the chain: {})", self.source, self.joint_names().join(", ")),
                    });
                }
            }
        }
        let present = |n: &String| self.link(n).is_some();
        self.disabled_collisions = Some(semantics.disabled_collisions.iter().filter(|(a, b)| present(a) && present(b)).cloned().collect());
        self.srdf = Some(semantics.source);
        self.states = semantics.states;
        Ok(())
    }

    /// The configuration of the SRDF's group state `name`: one value per movable joint of the
    /// chain, within the limits. Of several states with that name (one per group), the first
    /// that gives every joint of the chain.
    pub fn named_state(&self, name: &str) -> Result<Vec<f64>, ModelError> {
        let source = self.srdf.clone().unwrap_or_else(|| self.source.clone());
        let candidates: Vec<&GroupState> = self.states.iter().filter(|s| s.name == name).collect();
        if candidates.is_empty() {
            let names: Vec<&str> = self.states.iter().map(|s| s.name.as_str()).collect();
            let known = if names.is_empty() { "it has none".to_string() } else { format!("it has {}", names.join(", ")) };
            let what = if self.srdf.is_some() { "the SRDF has no group_state".to_string() } else { "the robot has no SRDF, so no group_state".to_string() };
            return Err(ModelError::Structure { file: source, message: format!("{what} `{name}` ({known})") });
        }
        let mut first_error = None;
        for state in candidates {
            let value = |joint: &str| state.joints.iter().find(|(n, _)| n == joint).map(|(_, v)| *v);
            let missing: Vec<&str> = self.joints.iter().map(|j| j.name.as_str()).filter(|j| value(j).is_none()).collect();
            let invalid = |message: String| ModelError::Invalid { file: source.clone(), line: state.line, element: format!("group_state `{name}` (group `{}`)", state.group), message };
            let error = if !missing.is_empty() {
                let given = state.joints.iter().filter(|(n, _)| self.joints.iter().any(|j| &j.name == n)).count();
                invalid(format!("gives {given} of the chain's {} joint values; missing: {}", self.dof(), missing.join(", ")))
            } else {
                let q: Vec<f64> = self.joints.iter().map(|j| value(&j.name).expect("checked above")).collect();
                match self.check_within_limits(&q) {
                    Ok(()) => return Ok(q),
                    Err(e) => invalid(e.to_string()),
                }
            };
            first_error.get_or_insert(error);
        }
        Err(first_error.expect("one candidate at least"))
    }

    fn link_names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }
}
