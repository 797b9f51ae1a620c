//! The station's progress (what is done, where the robot is, the order of what remains) and the
//! operator's actions on it.

use serde::{Deserialize, Serialize};

use crate::pipeline::{Error, Plan};
use crate::plan::SelectorKind;

/// Where the work stands. `order` holds the remaining holes, the current one (the next the
/// robot goes to) first; `q` is where the robot is, in contact with hole `at` (none before the
/// first hole is done). `version` counts the actions applied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    pub version: u64,
    /// Riveted, in the order they were done.
    pub done: Vec<String>,
    /// Left out by the operator, or without any configuration at ω.
    pub skipped: Vec<String>,
    pub order: Vec<String>,
    pub q: Vec<f64>,
    pub at: Option<String>,
    pub selector: SelectorKind,
    pub lambda: f64,
}

impl Progress {
    /// The hole the robot goes to next.
    pub fn current(&self) -> Option<&str> {
        self.order.first().map(String::as_str)
    }
}

/// What the operator does. JSON: `{"action": "next", "hole": "R-M05"}`, `{"action": "order",
/// "order": [...]}`, `{"action": "done"}` (the current hole is riveted; `hole`, when given, must
/// be the current one), `{"action": "skip"}`, `{"action": "settings", "selector": "robotsp",
/// "lambda": 10}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "action", rename_all = "lowercase", deny_unknown_fields)]
pub enum Action {
    /// Make a remaining hole the current one; the others keep their order.
    Next { hole: String },
    /// A new order of every remaining hole, the current one included.
    Order { order: Vec<String> },
    /// The current hole is riveted: the robot is now in contact there, at the plan's
    /// configuration.
    Done {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        hole: Option<String>,
    },
    /// Leave the current hole out; the robot stays where it is.
    Skip {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        hole: Option<String>,
    },
    /// Switch the selector or λ.
    Settings {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        selector: Option<SelectorKind>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lambda: Option<f64>,
    },
}

impl Action {
    /// `done` moves the robot to the configuration the current plan chose: it needs that plan.
    pub fn needs_plan(&self) -> bool {
        matches!(self, Action::Done { .. })
    }

    pub fn name(&self) -> &'static str {
        match self {
            Action::Next { .. } => "next",
            Action::Order { .. } => "order",
            Action::Done { .. } => "done",
            Action::Skip { .. } => "skip",
            Action::Settings { .. } => "settings",
        }
    }

    /// The progress after this action; `plan`: the plan of `p` (needed by `done`). An action
    /// that does not apply (an unknown hole, a hole already done, a wrong order, a negative λ)
    /// is an [`Error::Invalid`] naming the field, and `p` is left as it was.
    pub fn apply(&self, p: &Progress, plan: Option<&Plan>) -> Result<Progress, Error> {
        let mut next = p.clone();
        next.version += 1;
        let current = |field: &str, given: &Option<String>| -> Result<String, Error> {
            let Some(c) = p.current() else { return Err(Error::invalid(field, "no hole remains: every hole is done or skipped")) };
            if let Some(h) = given {
                if h != c {
                    return Err(Error::invalid(field, format!("hole `{h}` is not the current hole (`{c}` is)")));
                }
            }
            Ok(c.to_string())
        };
        match self {
            Action::Next { hole } => {
                let k = remaining(p, "hole", hole)?;
                let h = next.order.remove(k);
                next.order.insert(0, h);
            }
            Action::Order { order } => {
                for (k, id) in order.iter().enumerate() {
                    if order[..k].contains(id) {
                        return Err(Error::invalid("order", format!("hole `{id}` is listed twice")));
                    }
                    remaining(p, "order", id)?;
                }
                if let Some(missing) = p.order.iter().find(|id| !order.contains(id)) {
                    return Err(Error::invalid("order", format!("hole `{missing}` remains but is not listed: give every remaining hole ({} holes)", p.order.len())));
                }
                next.order = order.clone();
            }
            Action::Done { hole } => {
                let c = current("hole", hole)?;
                let plan = plan.ok_or_else(|| Error::Failed("`done` needs the plan of the current progress".into()))?;
                if plan.start.as_deref() != Some(p.q.as_slice()) {
                    return Err(Error::Failed("`done` was given a plan of another progress".into()));
                }
                let Some(selected) = plan.selected.iter().find(|s| s.hole == c) else {
                    let why = plan.skipped.iter().find(|s| s.hole == c).map(|s| s.reason.clone()).unwrap_or_else(|| "not in the plan".into());
                    return Err(Error::invalid("hole", format!("the current hole `{c}` is not visited by the plan ({why}): skip it")));
                };
                if plan.segments.first().is_some_and(|s| s.status == crate::pipeline::SegmentStatus::Failed || !s.valid) || !plan.order.first().is_some_and(|h| h == &c) {
                    return Err(Error::invalid("hole", format!("the plan has no valid motion to the current hole `{c}`: skip it or choose another")));
                }
                next.q = selected.q.clone();
                next.at = Some(c.clone());
                next.order.remove(0);
                next.done.push(c);
            }
            Action::Skip { hole } => {
                let c = current("hole", hole)?;
                next.order.remove(0);
                next.skipped.push(c);
            }
            Action::Settings { selector, lambda } => {
                if selector.is_none() && lambda.is_none() {
                    return Err(Error::invalid("settings", "give `selector` or `lambda`"));
                }
                if let Some(l) = lambda {
                    if !(l.is_finite() && *l >= 0.0) {
                        return Err(Error::invalid("lambda", format!("expected a finite number ≥ 0, found {l}")));
                    }
                    next.lambda = *l;
                }
                if let Some(s) = selector {
                    next.selector = *s;
                }
            }
        }
        Ok(next)
    }
}

/// The index of `id` among the remaining holes, else why it is not there.
fn remaining(p: &Progress, field: &str, id: &str) -> Result<usize, Error> {
    if let Some(k) = p.order.iter().position(|h| h == id) {
        return Ok(k);
    }
    let why = if p.done.iter().any(|h| h == id) {
        "is already done"
    } else if p.skipped.iter().any(|h| h == id) {
        "was skipped"
    } else {
        "is not a hole of this station"
    };
    Err(Error::invalid(field, format!("hole `{id}` {why}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn progress() -> Progress {
        Progress { version: 3, done: vec!["a".into()], skipped: vec!["b".into()], order: vec!["c".into(), "d".into(), "e".into()], q: vec![0.0; 2], at: Some("a".into()), selector: SelectorKind::RoboTsp, lambda: 10.0 }
    }

    fn invalid(r: Result<Progress, Error>) -> String {
        match r {
            Err(Error::Invalid { field, message }) => format!("{field}: {message}"),
            other => panic!("expected an invalid action, got {other:?}"),
        }
    }

    #[test]
    fn actions_change_what_they_name_and_count_one_version() {
        let p = progress();
        let n = Action::Next { hole: "e".into() }.apply(&p, None).unwrap();
        assert_eq!(n.order, ["e", "c", "d"]);
        assert_eq!(n.version, 4);
        let o = Action::Order { order: vec!["d".into(), "e".into(), "c".into()] }.apply(&p, None).unwrap();
        assert_eq!(o.order, ["d", "e", "c"]);
        let s = Action::Skip { hole: None }.apply(&p, None).unwrap();
        assert_eq!((s.order.clone(), s.skipped.clone(), s.q.clone(), s.at.clone()), (vec!["d".to_string(), "e".into()], vec!["b".to_string(), "c".into()], p.q.clone(), p.at.clone()));
        let t = Action::Settings { selector: Some(SelectorKind::MinDisplacement), lambda: Some(2.0) }.apply(&p, None).unwrap();
        assert_eq!((t.selector, t.lambda, t.order.clone()), (SelectorKind::MinDisplacement, 2.0, p.order.clone()));
    }

    #[test]
    fn wrong_actions_name_the_field_and_why() {
        let p = progress();
        assert_eq!(invalid(Action::Next { hole: "a".into() }.apply(&p, None)), "hole: hole `a` is already done");
        assert_eq!(invalid(Action::Next { hole: "b".into() }.apply(&p, None)), "hole: hole `b` was skipped");
        assert_eq!(invalid(Action::Next { hole: "zz".into() }.apply(&p, None)), "hole: hole `zz` is not a hole of this station");
        assert!(invalid(Action::Order { order: vec!["d".into(), "c".into()] }.apply(&p, None)).contains("`e` remains but is not listed"));
        assert!(invalid(Action::Order { order: vec!["d".into(), "d".into(), "e".into(), "c".into()] }.apply(&p, None)).contains("listed twice"));
        assert!(invalid(Action::Order { order: vec!["d".into(), "e".into(), "c".into(), "a".into()] }.apply(&p, None)).contains("already done"));
        assert!(invalid(Action::Skip { hole: Some("d".into()) }.apply(&p, None)).contains("not the current hole (`c` is)"));
        assert!(invalid(Action::Settings { selector: None, lambda: Some(-1.0) }.apply(&p, None)).starts_with("lambda:"));
        assert!(invalid(Action::Settings { selector: None, lambda: None }.apply(&p, None)).starts_with("settings:"));
        let empty = Progress { order: vec![], ..p.clone() };
        assert!(invalid(Action::Skip { hole: None }.apply(&empty, None)).contains("no hole remains"));
    }

    #[test]
    fn actions_read_as_the_api_writes_them() {
        let a: Action = serde_json::from_str(r#"{"action": "next", "hole": "R-T01"}"#).unwrap();
        assert_eq!(a, Action::Next { hole: "R-T01".into() });
        let a: Action = serde_json::from_str(r#"{"action": "settings", "selector": "min-displacement"}"#).unwrap();
        assert_eq!(a, Action::Settings { selector: Some(SelectorKind::MinDisplacement), lambda: None });
        let a: Action = serde_json::from_str(r#"{"action": "done"}"#).unwrap();
        assert_eq!(a, Action::Done { hole: None });
        assert!(serde_json::from_str::<Action>(r#"{"action": "next", "hole": "x", "extra": 1}"#).is_err());
        assert!(serde_json::from_str::<Action>(r#"{"action": "jump"}"#).is_err());
        assert!(serde_json::from_str::<Action>(r#"{"action": "next"}"#).is_err());
    }
}
