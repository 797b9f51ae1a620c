//! The library of configurations per hole, and its JSON form (`LIBRARY.json`).

use serde_json::{json, Value};

/// A configuration at a hole and its displacement `d` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub q: Vec<f64>,
    pub d: f64,
}

/// An optimised configuration, with the Before entry it came from.
#[derive(Clone, Debug, PartialEq)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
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

    /// Reads one entry of `holes`; `Err(field, message)` names what is wrong.
    pub fn from_json(v: &Value) -> Result<HoleResult, (String, String)> {
        let text = |k: &str| v.get(k).and_then(Value::as_str).map(str::to_string).ok_or((k.to_string(), "expected a string".to_string()));
        let id = text("id")?;
        let floats = |x: &Value, at: &str| -> Result<Vec<f64>, (String, String)> {
            x.as_array()
                .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<_>>>())
                .ok_or((at.to_string(), "expected an array of numbers".to_string()))
        };
        let number = |x: &Value, k: &str, at: &str| x.get(k).and_then(Value::as_f64).ok_or((format!("{at}.{k}"), "expected a number".to_string()));
        let mut solutions = Vec::new();
        if let Some(map) = v.get("solutions").and_then(Value::as_object) {
            for (key, s) in map {
                let omega: f64 = key.parse().map_err(|_| (format!("solutions.{key}"), "expected ω as the key".to_string()))?;
                let at = format!("solutions.{key}");
                let list = |k: &str| s.get(k).and_then(Value::as_array).cloned().ok_or((format!("{at}.{k}"), "expected an array".to_string()));
                let before = list("before")?
                    .iter()
                    .enumerate()
                    .map(|(i, b)| {
                        let at = format!("{at}.before[{i}]");
                        Ok(Solution { q: floats(&b["q"], &format!("{at}.q"))?, d: number(b, "d", &at)? })
                    })
                    .collect::<Result<Vec<_>, (String, String)>>()?;
                let after = list("after")?
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        let at = format!("{at}.after[{i}]");
                        Ok(After {
                            q: floats(&a["q"], &format!("{at}.q"))?,
                            d: number(a, "d", &at)?,
                            before_index: a.get("before_index").and_then(Value::as_u64).ok_or((format!("{at}.before_index"), "expected an index".to_string()))? as usize,
                            position_error: number(a, "position_error", &at)?,
                            axis_error: number(a, "axis_error", &at)?,
                            clearance: number(a, "clearance", &at)?,
                        })
                    })
                    .collect::<Result<Vec<_>, (String, String)>>()?;
                solutions.push(OmegaSolutions { omega, before, after });
            }
        }
        solutions.sort_by(|a, b| a.omega.total_cmp(&b.omega));
        let count = |k: &str| v["dropped"].get(k).and_then(Value::as_u64).unwrap_or(0) as usize;
        Ok(HoleResult {
            id,
            group: text("group").unwrap_or_default(),
            cluster: text("cluster").unwrap_or_default(),
            status: text("status")?,
            solutions,
            dropped: Dropped { collision: count("collision"), joint_limits: count("joint_limits"), not_converged: count("not_converged"), duplicate: count("duplicate") },
            evaluations: v.get("evaluations").and_then(Value::as_u64).unwrap_or(0),
            seconds: v.get("seconds").and_then(Value::as_f64).unwrap_or(0.0),
        })
    }
}
