//! The library of configurations per hole, and its JSON form (`LIBRARY.json`).

use std::collections::BTreeMap;

use serde::Deserialize;
use serde_json::{json, Value};

/// A configuration at a hole and its displacement `d` (m).
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Solution {
    pub q: Vec<f64>,
    pub d: f64,
}

/// An optimised configuration, with the Before entry it came from.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct After {
    pub q: Vec<f64>,
    pub d: f64,
    /// Index into the hole's `before` list for the same ω.
    pub before_index: usize,
    /// m.
    pub position_error: f64,
    /// rad.
    pub axis_error: f64,
    /// m (negative: penetration; never for a reported configuration).
    pub clearance: f64,
}

/// Before and After at one ω.
#[derive(Clone, Debug, PartialEq)]
pub struct OmegaSolutions {
    pub omega: f64,
    pub before: Vec<Solution>,
    pub after: Vec<After>,
}

/// What was left out, per reason, all ω together.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(default)]
pub struct Dropped {
    pub collision: usize,
    pub joint_limits: usize,
    pub not_converged: usize,
    pub duplicate: usize,
}

/// The result for one hole.
#[derive(Clone, Debug, PartialEq)]
pub struct HoleResult {
    pub id: String,
    pub group: String,
    pub cluster: String,
    /// `ok`, or why the hole has no configuration.
    pub status: String,
    pub solutions: Vec<OmegaSolutions>,
    pub dropped: Dropped,
    /// Evaluations of `d` (with or without its gradient), all ω.
    pub evaluations: u64,
    pub seconds: f64,
}

/// ω in its shortest decimal form: `70`, `72.5`.
pub fn omega_key(omega: f64) -> String {
    let s = format!("{omega}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

impl HoleResult {
    pub fn to_json(&self) -> Value {
        let mut solutions = serde_json::Map::new();
        for s in &self.solutions {
            solutions.insert(
                omega_key(s.omega),
                json!({
                    "before": s.before.iter().map(|b| json!({"q": b.q, "d": b.d})).collect::<Vec<_>>(),
                    "after": s.after.iter().map(|a| json!({
                        "q": a.q, "d": a.d, "before_index": a.before_index, "position_error": a.position_error,
                        "axis_error": a.axis_error, "clearance": a.clearance,
                    })).collect::<Vec<_>>(),
                }),
            );
        }
        json!({
            "id": self.id, "group": self.group, "cluster": self.cluster, "status": self.status,
            "solutions": solutions,
            "dropped": {"collision": self.dropped.collision, "joint_limits": self.dropped.joint_limits,
                        "not_converged": self.dropped.not_converged, "duplicate": self.dropped.duplicate},
            "evaluations": self.evaluations,
            "seconds": self.seconds,
        })
    }
}

/// A hole as `LIBRARY.json` holds it.
#[derive(Deserialize)]
struct HoleJson {
    id: String,
    #[serde(default)]
    group: String,
    #[serde(default)]
    cluster: String,
    status: String,
    #[serde(default)]
    solutions: BTreeMap<String, SolutionsJson>,
    #[serde(default)]
    dropped: Dropped,
    #[serde(default)]
    evaluations: u64,
    #[serde(default)]
    seconds: f64,
}

#[derive(Deserialize)]
struct SolutionsJson {
    before: Vec<Solution>,
    after: Vec<After>,
}

#[derive(Deserialize)]
struct LibraryJson {
    #[serde(default)]
    task: Value,
    holes: Vec<HoleJson>,
}

/// What is wrong in a library: where (`holes[3].solutions.70.after[2].q`) and what.
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryError {
    pub path: String,
    pub message: String,
}

impl std::fmt::Display for LibraryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.path.is_empty() { write!(f, "{}", self.message) } else { write!(f, "{}: {}", self.path, self.message) }
    }
}

/// A library's recorded settings (`task`) and holes, read straight into their types (no
/// intermediate JSON tree: a 64 × 500 × 3 ω library is tens of megabytes).
pub fn parse_library(text: &str) -> Result<(Value, Vec<HoleResult>), LibraryError> {
    if !text.trim_start().starts_with('{') {
        return Err(LibraryError { path: String::new(), message: "expected a library: a JSON object with `task` and `holes`".into() });
    }
    let raw: LibraryJson = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().to_string();
        if path == "." {
            LibraryError { path: String::new(), message: format!("{message}; expected a library: an object with `task` and `holes`") }
        } else {
            LibraryError { path, message }
        }
    })?;
    let mut holes = Vec::with_capacity(raw.holes.len());
    for (i, h) in raw.holes.into_iter().enumerate() {
        let mut solutions = Vec::with_capacity(h.solutions.len());
        for (key, s) in h.solutions {
            let omega: f64 = key.parse().map_err(|_| LibraryError { path: format!("holes[{i}].solutions.{key}"), message: "expected ω (rad/s) as the key".into() })?;
            solutions.push(OmegaSolutions { omega, before: s.before, after: s.after });
        }
        solutions.sort_by(|a, b| a.omega.total_cmp(&b.omega));
        holes.push(HoleResult { id: h.id, group: h.group, cluster: h.cluster, status: h.status, solutions, dropped: h.dropped, evaluations: h.evaluations, seconds: h.seconds });
    }
    Ok((raw.task, holes))
}
