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

/// Where the chain of descent and expansion that reached an After configuration started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OriginKind {
    /// A Before configuration (`index` into the hole's `before` list for the same ω).
    Before,
    /// A point of fast mode's extra manifold cover (`index` into the cover, which the library
    /// does not keep).
    Cover,
}

/// An After configuration's origin: the configuration its chain started from, that one's `d`,
/// and the chain's length (accepted descent steps plus expansion steps; for faithful mode the
/// Adam iterations, 0 when the Before itself was kept).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct Origin {
    pub kind: OriginKind,
    pub index: usize,
    pub d: f64,
    pub chain: usize,
}

/// An optimised configuration, with where it came from.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct After {
    pub q: Vec<f64>,
    pub d: f64,
    /// Index into the hole's `before` list for the same ω of the Before from which the chain
    /// that reached this configuration started; `None` when it started at a cover point.
    pub before_index: Option<usize>,
    /// `None` in libraries written before origins were recorded.
    #[serde(default)]
    pub origin: Option<Origin>,
    /// m.
    pub position_error: f64,
    /// rad.
    pub axis_error: f64,
    /// m (negative: penetration; never for a reported configuration).
    pub clearance: f64,
    /// `d` at the worst ω' of the band `[ω(1 − b), ω(1 + b)]` over `d` at ω, with `b` the
    /// library's `sensitivity_band`; `None` in libraries of earlier versions.
    #[serde(default)]
    pub sensitivity: Option<f64>,
    /// That worst ω', rad/s.
    #[serde(default)]
    pub worst_omega: Option<f64>,
    /// `min_{k,i} |kω − ω_i| / ω_i` (SPEC §2).
    #[serde(default)]
    pub resonance_margin: Option<f64>,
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
    /// Configurations whose displacement cannot be computed (a singular frequency response).
    pub no_displacement: usize,
}

/// Whether a hole has configurations, and if not, why.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HoleStatus {
    Ok,
    /// No start reached the hole within the tolerances inside the joint limits.
    Unreachable,
    /// Every configuration that reaches the hole collides.
    InCollision,
    /// No configuration that reaches it has a displacement that can be computed.
    NoDisplacement,
}

impl HoleStatus {
    pub fn name(self) -> &'static str {
        match self {
            HoleStatus::Ok => "ok",
            HoleStatus::Unreachable => "unreachable",
            HoleStatus::InCollision => "in-collision",
            HoleStatus::NoDisplacement => "no-displacement",
        }
    }
}

/// The result for one hole.
#[derive(Clone, Debug, PartialEq)]
pub struct HoleResult {
    pub id: String,
    pub group: String,
    pub cluster: String,
    pub status: HoleStatus,
    /// Why the hole has no configuration, in words (empty when it has).
    pub reason: String,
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

impl Solution {
    fn to_json(&self) -> Value {
        json!({"q": self.q, "d": self.d})
    }
}

impl After {
    fn to_json(&self) -> Value {
        json!({
            "q": self.q, "d": self.d, "before_index": self.before_index,
            "origin": self.origin.map(|o| json!({"kind": o.kind, "index": o.index, "d": o.d, "chain": o.chain})),
            "position_error": self.position_error, "axis_error": self.axis_error, "clearance": self.clearance,
            "sensitivity": self.sensitivity, "worst_omega": self.worst_omega, "resonance_margin": self.resonance_margin,
        })
    }
}

impl Solution {
    /// Writes what [`crate::output::write_value`] writes for [`Solution::to_json`].
    fn write_lines(&self, out: &mut String, indent: usize) {
        let mut o = crate::output::FlatObject::new(indent);
        o.field("q", &self.q);
        o.field("d", &self.d);
        o.write(out);
    }
}

impl After {
    /// Writes what [`crate::output::write_value`] writes for [`After::to_json`].
    fn write_lines(&self, out: &mut String, indent: usize) {
        let mut o = crate::output::FlatObject::new(indent);
        o.field("q", &self.q);
        o.field("d", &self.d);
        o.field("before_index", &self.before_index);
        o.field("origin", &self.origin.map(|o| json!({"kind": o.kind, "index": o.index, "d": o.d, "chain": o.chain})));
        o.field("position_error", &self.position_error);
        o.field("axis_error", &self.axis_error);
        o.field("clearance", &self.clearance);
        o.field("sensitivity", &self.sensitivity);
        o.field("worst_omega", &self.worst_omega);
        o.field("resonance_margin", &self.resonance_margin);
        o.write(out);
    }
}

impl HoleResult {
    pub fn to_json(&self) -> Value {
        let mut solutions = serde_json::Map::new();
        for s in &self.solutions {
            solutions.insert(
                omega_key(s.omega),
                json!({
                    "before": s.before.iter().map(Solution::to_json).collect::<Vec<_>>(),
                    "after": s.after.iter().map(After::to_json).collect::<Vec<_>>(),
                }),
            );
        }
        json!({
            "id": self.id, "group": self.group, "cluster": self.cluster, "status": self.status, "reason": self.reason,
            "solutions": solutions,
            "dropped": self.dropped_json(),
            "evaluations": self.evaluations,
            "seconds": self.seconds,
        })
    }

    fn dropped_json(&self) -> Value {
        let d = &self.dropped;
        json!({"collision": d.collision, "joint_limits": d.joint_limits, "not_converged": d.not_converged, "duplicate": d.duplicate, "no_displacement": d.no_displacement})
    }

    /// Writes what [`crate::output::write_value`] writes for [`HoleResult::to_json`] at
    /// `indent`, without building the entries' values: each entry is serialised once, straight
    /// to its line.
    pub(crate) fn write_lines(&self, out: &mut String, indent: usize) {
        use crate::output::FlatObject;
        let keys: Vec<String> = self.solutions.iter().map(|s| omega_key(s.omega)).collect();
        // Two solutions at one ω (the value's map keeps the last): the general layout.
        if keys.iter().enumerate().any(|(k, key)| keys[..k].contains(key)) {
            return crate::output::write_value(out, &self.to_json(), indent);
        }
        let mut hole = FlatObject::new(indent);
        hole.field("id", &self.id);
        hole.field("group", &self.group);
        hole.field("cluster", &self.cluster);
        hole.field("status", &self.status);
        hole.field("reason", &self.reason);
        let mut solutions = FlatObject::new(indent + 1);
        for (s, key) in self.solutions.iter().zip(&keys) {
            let mut at = FlatObject::new(indent + 2);
            at.piece("before", entries(&s.before, indent + 3, Solution::write_lines));
            at.piece("after", entries(&s.after, indent + 3, After::write_lines));
            solutions.piece(key, at.finish());
        }
        hole.piece("solutions", solutions.finish());
        hole.field("dropped", &self.dropped_json());
        hole.field("evaluations", &self.evaluations);
        hole.field("seconds", &self.seconds);
        hole.write(out);
    }
}

/// A list of entries (objects) at `indent`: `[]` on its line, or laid out one entry per line
/// (a list of objects always is), each written by `entry` at the depth below.
fn entries<T>(list: &[T], indent: usize, entry: impl Fn(&T, &mut String, usize)) -> crate::output::Piece {
    if list.is_empty() {
        return Ok("[]".into());
    }
    let pad = "  ".repeat(indent + 1);
    let mut out = String::from("[\n");
    for (k, e) in list.iter().enumerate() {
        out.push_str(&pad);
        entry(e, &mut out, indent + 1);
        out.push_str(if k + 1 < list.len() { ",\n" } else { "\n" });
    }
    out.push_str(&"  ".repeat(indent));
    out.push(']');
    Err(out)
}

/// A hole as `LIBRARY.json` holds it; `S`: what is read of its solutions at each ω.
#[derive(Deserialize)]
#[serde(bound = "S: Deserialize<'de>")]
struct HoleJson<S> {
    id: String,
    #[serde(default)]
    group: String,
    #[serde(default)]
    cluster: String,
    status: HoleStatus,
    #[serde(default)]
    reason: String,
    #[serde(default = "BTreeMap::new")]
    solutions: BTreeMap<String, S>,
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

/// What planning reads of one ω: the first [`PlanningRead::afters`] After entries; of the rest
/// and of the Before list only the shape (each entry has `q` with the robot's number of values,
/// and `d`), without converting numbers.
#[derive(Deserialize)]
struct PlanningSolutionsJson {
    #[serde(rename = "before")]
    _before: Vec<EntryShape>,
    #[serde(deserialize_with = "first_afters")]
    after: Vec<After>,
}

/// How a planning read goes: After entries kept per hole and ω, and the robot's joint count
/// (0: not checked).
#[derive(Clone, Copy)]
struct PlanningRead {
    afters: usize,
    dof: usize,
}

thread_local! {
    /// Set by [`parse_library_for_planning`] for the deserialisers below.
    static PLANNING_READ: std::cell::Cell<PlanningRead> = const { std::cell::Cell::new(PlanningRead { afters: usize::MAX, dof: 0 }) };
}

/// An entry read for its shape only.
#[derive(Deserialize)]
struct EntryShape {
    #[serde(rename = "q", deserialize_with = "joint_count")]
    _q: (),
    #[serde(rename = "d")]
    _d: serde::de::IgnoredAny,
}

/// A list of numbers, counted against the robot's joint count; the numbers are not converted.
fn joint_count<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<(), D::Error> {
    struct Count(usize);
    impl<'de> serde::de::Visitor<'de> for Count {
        type Value = ();
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a list of joint values")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            let mut n = 0;
            while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                n += 1;
            }
            joints_of_the_robot(n, self.0)
        }
    }
    deserializer.deserialize_seq(Count(PLANNING_READ.with(|r| r.get().dof)))
}

/// A configuration's number of values against the robot's (0: not checked).
fn joints_of_the_robot<E: serde::de::Error>(n: usize, dof: usize) -> Result<(), E> {
    if dof != 0 && n != dof {
        return Err(E::custom(format!("a configuration has {n} joint values, the robot {dof}")));
    }
    Ok(())
}

/// The first [`PlanningRead::afters`] entries of a list of After entries; the rest by shape.
fn first_afters<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Vec<After>, D::Error> {
    struct Afters(PlanningRead);
    impl<'de> serde::de::Visitor<'de> for Afters {
        type Value = Vec<After>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a list of After entries")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<After>, A::Error> {
            let mut out: Vec<After> = Vec::new();
            while out.len() < self.0.afters {
                match seq.next_element::<After>()? {
                    Some(a) => {
                        joints_of_the_robot::<A::Error>(a.q.len(), self.0.dof).map_err(|e| serde::de::Error::custom(format!("entry {}: {e}", out.len())))?;
                        out.push(a);
                    }
                    None => return Ok(out),
                }
            }
            while seq.next_element::<EntryShape>()?.is_some() {}
            Ok(out)
        }
    }
    deserializer.deserialize_seq(Afters(PLANNING_READ.with(|r| r.get())))
}

#[derive(Deserialize)]
#[serde(bound = "S: Deserialize<'de>")]
struct LibraryJson<S> {
    #[serde(default)]
    task: Value,
    holes: Vec<HoleJson<S>>,
    #[serde(default)]
    timing: Value,
}

/// A library as read: its recorded settings (`task`) and `timing` as JSON, its holes typed.
#[derive(Clone, Debug, PartialEq)]
pub struct ParsedLibrary {
    pub task: Value,
    pub timing: Value,
    pub holes: Vec<HoleResult>,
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
pub fn parse_library(text: &str) -> Result<ParsedLibrary, LibraryError> {
    let raw: LibraryJson<SolutionsJson> = deserialize(text)?;
    assemble(raw, |s| (s.before, s.after))
}

/// What planning needs of a library: at most the first `m` After entries per hole and ω
/// §7's sub-library), and no Before entries (their lists are left empty). Every configuration
/// is checked to have `dof` values (0: not checked); beyond the entries kept only the shape is
/// checked and numbers are not converted, so a large library is read several times faster.
pub fn parse_library_for_planning(text: &str, m: Option<usize>, dof: usize) -> Result<ParsedLibrary, LibraryError> {
    let previous = PLANNING_READ.with(|r| r.replace(PlanningRead { afters: m.unwrap_or(usize::MAX), dof }));
    let raw: Result<LibraryJson<PlanningSolutionsJson>, _> = deserialize(text);
    PLANNING_READ.with(|r| r.set(previous));
    assemble(raw?, |s| (Vec::new(), s.after))
}

fn deserialize<'a, T: Deserialize<'a>>(text: &'a str) -> Result<T, LibraryError> {
    if !text.trim_start().starts_with('{') {
        return Err(LibraryError { path: String::new(), message: "expected a library: a JSON object with `task` and `holes`".into() });
    }
    // Tracking the path costs time on every value: only a failed read is read again with it.
    if let Ok(value) = serde_json::from_str(text) {
        return Ok(value);
    }
    serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().to_string();
        if path == "." {
            LibraryError { path: String::new(), message: format!("{message}; expected a library: an object with `task` and `holes`") }
        } else {
            LibraryError { path, message }
        }
    })
}

fn assemble<S>(raw: LibraryJson<S>, lists: impl Fn(S) -> (Vec<Solution>, Vec<After>)) -> Result<ParsedLibrary, LibraryError> {
    let mut holes = Vec::with_capacity(raw.holes.len());
    for (i, h) in raw.holes.into_iter().enumerate() {
        let mut solutions = Vec::with_capacity(h.solutions.len());
        for (key, s) in h.solutions {
            let omega: f64 = key.parse().map_err(|_| LibraryError { path: format!("holes[{i}].solutions.{key}"), message: "expected ω (rad/s) as the key".into() })?;
            let (before, after) = lists(s);
            solutions.push(OmegaSolutions { omega, before, after });
        }
        solutions.sort_by(|a, b| a.omega.total_cmp(&b.omega));
        holes.push(HoleResult { id: h.id, group: h.group, cluster: h.cluster, status: h.status, reason: h.reason, solutions, dropped: h.dropped, evaluations: h.evaluations, seconds: h.seconds });
    }
    Ok(ParsedLibrary { task: raw.task, timing: raw.timing, holes })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hole(id: &str, entries: usize, dof: usize) -> HoleResult {
        let q = |k: usize| (0..dof).map(|j| 0.1 * (k * dof + j) as f64 + 1.0 / 3.0).collect::<Vec<f64>>();
        let before: Vec<Solution> = (0..entries).map(|k| Solution { q: q(k), d: 1e-3 * (k + 1) as f64 }).collect();
        let after = (0..entries)
            .map(|k| After { q: q(k + 100), d: 1e-4 * (k + 1) as f64, before_index: Some(k), origin: Some(Origin { kind: OriginKind::Before, index: k, d: 1e-3 * (k + 1) as f64, chain: k }), position_error: 1e-6, axis_error: 1e-5, clearance: 0.01, sensitivity: Some(1.5 + k as f64), worst_omega: Some(71.0), resonance_margin: Some(0.25) })
            .collect();
        let solutions = vec![OmegaSolutions { omega: 70.0, before: before.clone(), after }, OmegaSolutions { omega: 72.5, before, after: Vec::new() }];
        HoleResult { id: id.into(), group: "top".into(), cluster: "left".into(), status: HoleStatus::Ok, reason: String::new(), solutions, dropped: Dropped::default(), evaluations: 7, seconds: 0.5 }
    }

    fn library(holes: &[HoleResult]) -> String {
        serde_json::to_string_pretty(&json!({"task": {"hole_ids": ["a", "b"]}, "holes": holes.iter().map(HoleResult::to_json).collect::<Vec<_>>()})).unwrap()
    }

    #[test]
    fn a_hole_written_straight_to_its_lines_is_its_value_laid_out() {
        let mut holes = Vec::new();
        // Short and long entries (40 joints: an entry over the line's 400 characters).
        for (entries, dof) in [(0, 7), (1, 7), (5, 3), (3, 40)] {
            holes.push(hole("h", entries, dof));
        }
        // Entries without origin, before index or sensitivity; non-finite numbers.
        let mut odd = hole("odd", 4, 7);
        let after = &mut odd.solutions[0].after;
        after[0].origin = None;
        after[0].before_index = None;
        after[1].sensitivity = None;
        after[1].worst_omega = None;
        after[2].d = f64::NAN;
        after[3].clearance = f64::INFINITY;
        odd.solutions[0].before[1].q[2] = -0.0;
        odd.seconds = f64::NAN;
        holes.push(odd);
        // Before entries only; After entries only; an ω with neither beside one with both.
        let mut befores = hole("befores", 3, 7);
        befores.solutions.truncate(1);
        befores.solutions[0].after.clear();
        let mut afters = hole("afters", 3, 7);
        afters.solutions[0].before.clear();
        let mut mixed = hole("mixed", 2, 7);
        mixed.solutions[1].before.clear();
        holes.extend([befores, afters, mixed]);
        // An unreachable hole (no solutions; one line); one whose ω lists are all empty; two
        // solutions at one ω (the value keeps the last).
        let mut unreachable = hole("unreachable", 0, 7);
        unreachable.solutions.clear();
        unreachable.status = HoleStatus::Unreachable;
        unreachable.reason = "no start reached \"it\"".into();
        let mut twice = hole("twice", 2, 7);
        twice.solutions[1].omega = 70.0;
        holes.extend([unreachable, hole("empty", 0, 7), twice]);
        let mut texts = Vec::new();
        for h in &holes {
            for indent in [0, 2, 5] {
                let (mut straight, mut general) = (String::new(), String::new());
                h.write_lines(&mut straight, indent);
                crate::output::write_value(&mut general, &h.to_json(), indent);
                assert_eq!(straight, general, "hole {}, indent {indent}", h.id);
                texts.push(straight);
            }
        }
        // The layouts include a hole on one line and entries laid out over lines.
        assert!(texts.iter().any(|t| !t.contains('\n')));
        assert!(texts.iter().any(|t| t.contains("\"q\": [\n")));
    }

    #[test]
    fn the_planning_read_is_the_full_read_cut_to_m_after_entries_without_befores() {
        let holes = vec![hole("a", 9, 3), hole("b", 4, 3)];
        let text = library(&holes);
        let ParsedLibrary { task, holes: full, .. } = parse_library(&text).unwrap();
        assert_eq!(full, holes);
        for m in [None, Some(1), Some(5), Some(20)] {
            let ParsedLibrary { task: planning_task, holes: planning, .. } = parse_library_for_planning(&text, m, 3).unwrap();
            assert_eq!(planning_task, task);
            let mut expected = holes.clone();
            for s in expected.iter_mut().flat_map(|h| h.solutions.iter_mut()) {
                s.before.clear();
                s.after.truncate(m.unwrap_or(usize::MAX));
            }
            assert_eq!(planning, expected);
        }
    }

    #[test]
    fn the_planning_read_checks_the_entries_it_does_not_convert() {
        let mut holes = vec![hole("a", 9, 3), hole("b", 4, 3)];
        // A Before entry and an After entry beyond the first two, each one joint short.
        holes[1].solutions[0].before[2].q.pop();
        let e = parse_library_for_planning(&library(&holes), Some(2), 3).unwrap_err();
        assert_eq!(e.path, "holes[1].solutions.70.before[2].q");
        assert!(e.message.contains("2 joint values, the robot 3"), "{e}");
        let mut holes = vec![hole("a", 9, 3)];
        holes[0].solutions[0].after[6].q.pop();
        let e = parse_library_for_planning(&library(&holes), Some(2), 3).unwrap_err();
        assert_eq!(e.path, "holes[0].solutions.70.after[6].q");
        // And one of the entries it keeps.
        let mut holes = vec![hole("a", 9, 3)];
        holes[0].solutions[0].after[1].q.push(0.5);
        let e = parse_library_for_planning(&library(&holes), Some(2), 3).unwrap_err();
        assert_eq!(e.path, "holes[0].solutions.70.after");
        assert!(e.message.contains("entry 1: a configuration has 4 joint values, the robot 3"), "{e}");
        // Not JSON beyond the first entries: refused too.
        let good = library(&[hole("a", 9, 3)]);
        let at = good.rfind("\"d\": ").unwrap();
        let text = format!("{}\"d\": 9e{}", &good[..at], &good[at + 6..]);
        assert!(parse_library(&good).is_ok() && parse_library_for_planning(&text, Some(2), 3).is_err());
    }
}
