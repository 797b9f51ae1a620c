//! `Plan`: a tour as `PLAN.json` holds it, typed, read and written here; the requests that
//! make one (plan, replan) and what they share (order, selector, planner settings).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::Error;
use crate::ik::{omega_key, HoleResult};
use crate::kinematics::forward_kinematics_from;
use crate::plan::{FailureKind, SegmentPart, Selector, SelectorKind, Tour};
use crate::sequence::{open_tour, EdgeCostKind};
use crate::task::{Order, Task};

/// A hole of the request that the tour does not visit, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkippedHole {
    pub hole: String,
    pub reason: String,
}

/// The configuration chosen at a hole: its index in the hole's After list at ω, and its `d` (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelectedConfiguration {
    pub hole: String,
    pub index: usize,
    pub q: Vec<f64>,
    pub d: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentStatus {
    Ok,
    Failed,
}

/// Why a segment has no motion, with the ends it was asked to join.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentFailureDoc {
    pub reason: FailureKind,
    pub message: String,
    pub from_q: Vec<f64>,
    pub to_q: Vec<f64>,
}

/// Where the final validation rejected a segment: the part, the edge, the fraction along it and
/// the pair of shapes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InvalidAt {
    pub part: SegmentPart,
    pub edge: usize,
    pub fraction: f64,
    pub pair: [String; 2],
}

/// One leg of a plan: out of the hole it starts at, the joint-space motion, into the next hole.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanSegment {
    pub from: String,
    pub to: String,
    /// Waypoints of the joint-space motion.
    pub waypoints: usize,
    /// rad, retreat, motion and approach.
    pub length: f64,
    pub retreat: Vec<Vec<f64>>,
    pub motion: Vec<Vec<f64>>,
    pub approach: Vec<Vec<f64>>,
    pub planning_s: f64,
    pub shortcut_s: f64,
    pub status: SegmentStatus,
    pub failure: Option<SegmentFailureDoc>,
    pub valid: bool,
    pub repaired: bool,
    pub invalid_at: Option<InvalidAt>,
    pub validation_checks: usize,
}

/// A plan's figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanMetrics {
    pub trajectory_length: f64,
    pub mean_displacement: f64,
    pub selection_length: f64,
    pub selection_s: f64,
    pub planning_s: f64,
    pub shortcut_s: f64,
    pub validation_s: f64,
    pub validation_checks: usize,
    pub unapproachable: usize,
    pub valid: bool,
}

impl PlanMetrics {
    pub fn of(tour: &Tour) -> PlanMetrics {
        PlanMetrics {
            trajectory_length: tour.trajectory_length,
            mean_displacement: tour.mean_displacement,
            selection_length: tour.selection_length,
            selection_s: tour.selection_s,
            planning_s: tour.planning_s,
            shortcut_s: tour.shortcut_s,
            validation_s: tour.validation_s,
            validation_checks: tour.segments.iter().map(|s| s.validation_checks).sum(),
            unapproachable: tour.unapproachable,
            valid: tour.valid,
        }
    }
}

/// Where a replanned tour starts, and how long the replanning took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplanInfo {
    pub at: String,
    pub replan_s: f64,
}

/// A planned tour (`PLAN.json`), with the settings it was made with, so that a replan uses them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub selector: SelectorKind,
    pub edge_cost: EdgeCostKind,
    pub lambda: f64,
    /// rad/s of the library's configurations.
    pub omega: f64,
    pub seed: u64,
    /// m beyond the contact on each hole's axis.
    pub standoff: f64,
    /// The task file it was planned for.
    #[serde(default)]
    pub task: String,
    /// Where the tour starts and ends (absent: at its first and last hole).
    #[serde(default)]
    pub start: Option<Vec<f64>>,
    #[serde(default)]
    pub finish: Option<Vec<f64>>,
    /// The visited holes in order.
    pub order: Vec<String>,
    #[serde(default)]
    pub skipped: Vec<SkippedHole>,
    pub selected: Vec<SelectedConfiguration>,
    /// Every waypoint, start to end.
    #[serde(default)]
    pub path: Vec<Vec<f64>>,
    /// Per waypoint, the hole it is in contact with.
    #[serde(default)]
    pub path_holes: Vec<Option<String>>,
    #[serde(default)]
    pub segments: Vec<PlanSegment>,
    #[serde(default)]
    pub metrics: PlanMetrics,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replan: Option<ReplanInfo>,
    /// Seconds per hole and of the tour, once timed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<super::timing::PlanTiming>,
    /// With `[[cell.station]]`: the tour's part at each station, in the order worked. Each
    /// starts and ends at the plan's start; the base moves between them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stations: Vec<StationVisit>,
}

/// The part of a plan worked from one station.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StationVisit {
    /// The station's name in the task.
    pub station: String,
    /// Its holes in visiting order.
    pub order: Vec<String>,
    /// The first of its segments in the plan's `segments`, and how many.
    pub first_segment: usize,
    pub segments: usize,
    /// The first of its waypoints in the plan's `path`, and how many.
    pub first_waypoint: usize,
    pub waypoints: usize,
}

impl Plan {
    /// The index of the station whose part holds segment `index`, if the plan has stations.
    pub fn station_of_segment(&self, index: usize) -> Option<usize> {
        self.stations.iter().position(|s| (s.first_segment..s.first_segment + s.segments).contains(&index))
    }
}

/// The settings a plan is made with.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanSettingsRecord {
    pub selector: SelectorKind,
    pub edge_cost: EdgeCostKind,
    pub lambda: f64,
    pub omega: f64,
    pub seed: u64,
    pub standoff: f64,
    pub task: String,
    pub start: Option<Vec<f64>>,
    pub finish: Option<Vec<f64>>,
}

impl Plan {
    /// The document of `tour`; `skipped`: holes without configurations at ω, left out before
    /// planning (the tour's own are added after them).
    pub fn from_tour(tour: &Tour, record: &PlanSettingsRecord, skipped: &[String]) -> Plan {
        let mut all: Vec<SkippedHole> = skipped.iter().map(|id| SkippedHole { hole: id.clone(), reason: NO_CONFIGURATION.into() }).collect();
        all.extend(tour.skipped.iter().map(|(id, reason)| SkippedHole { hole: id.clone(), reason: reason.clone() }));
        Plan {
            selector: record.selector,
            edge_cost: record.edge_cost,
            lambda: record.lambda,
            omega: record.omega,
            seed: record.seed,
            standoff: record.standoff,
            task: record.task.clone(),
            start: record.start.clone(),
            finish: record.finish.clone(),
            order: tour.selected.iter().map(|s| s.hole.clone()).collect(),
            skipped: all,
            selected: tour.selected.iter().map(|s| SelectedConfiguration { hole: s.hole.clone(), index: s.index, q: s.q.clone(), d: s.d }).collect(),
            path: tour.path.clone(),
            path_holes: tour.path_holes.clone(),
            segments: tour
                .segments
                .iter()
                .map(|s| PlanSegment {
                    from: s.from.clone(),
                    to: s.to.clone(),
                    waypoints: s.path.len(),
                    length: s.length,
                    retreat: s.retreat.clone(),
                    motion: s.path.clone(),
                    approach: s.approach.clone(),
                    planning_s: s.planning_s,
                    shortcut_s: s.shortcut_s,
                    status: if s.failure.is_some() { SegmentStatus::Failed } else { SegmentStatus::Ok },
                    failure: s.failure.as_ref().map(|f| SegmentFailureDoc { reason: f.kind, message: f.message.clone(), from_q: s.from_q.clone(), to_q: s.to_q.clone() }),
                    valid: s.valid,
                    repaired: s.repaired,
                    invalid_at: s.invalid_at.as_ref().map(|(part, edge, t, pair)| InvalidAt { part: *part, edge: *edge, fraction: *t, pair: pair.clone() }),
                    validation_checks: s.validation_checks,
                })
                .collect(),
            metrics: PlanMetrics::of(tour),
            replan: None,
            timing: None,
            stations: Vec::new(),
        }
    }

    /// Some segment has no motion.
    pub fn partial(&self) -> bool {
        self.segments.iter().any(|s| s.status == SegmentStatus::Failed)
    }

    /// Every segment solved and every motion certified.
    pub fn valid(&self) -> bool {
        self.metrics.valid
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a plan serialises")
    }

    /// Written atomically, one configuration per line.
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        crate::output::write_atomically(path, crate::output::to_json_lines(&self.to_json()).as_bytes()).map_err(|e| Error::io(path, "write", &e))
    }

    /// Parses a plan document; `file` names it in errors (with the field).
    pub fn parse(text: &str, file: &str) -> Result<Plan, Error> {
        let plan: Plan = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(|e| {
            let path = e.path().to_string();
            if path == "." { Error::Format(format!("{file}: not a plan: {}", e.inner())) } else { Error::Format(format!("{file}: {path}: {}", e.inner())) }
        })?;
        let bad = |field: &str, expected: &str| Error::Format(format!("{file}: {field}: expected {expected}"));
        if !(plan.omega.is_finite() && plan.omega > 0.0) {
            return Err(bad("omega", "a positive number"));
        }
        if !(plan.lambda.is_finite() && plan.lambda >= 0.0) {
            return Err(bad("lambda", "a non-negative number"));
        }
        if !(plan.standoff.is_finite() && plan.standoff >= 0.0) {
            return Err(bad("standoff", "a non-negative length in m"));
        }
        Ok(plan)
    }

    pub fn load(path: &Path) -> Result<Plan, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read plan", &e))?;
        Plan::parse(&text, &path.display().to_string())
    }
}

/// A path as CSV: joint names and `hole` as header, one waypoint per row (full precision), the
/// hole it is in contact with (empty between holes).
pub fn trajectory_csv(joint_names: &[&str], path: &[Vec<f64>], holes: &[Option<String>]) -> String {
    let mut csv = joint_names.join(",") + ",hole\n";
    for (q, hole) in path.iter().zip(holes) {
        csv += &q.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",");
        csv += ",";
        csv += hole.as_deref().unwrap_or("");
        csv += "\n";
    }
    csv
}

/// Why a hole of the order is left out before planning.
pub const NO_CONFIGURATION: &str = "no configuration at this ω in the library";

/// The library's holes in the requested order, and the ids left out because they have no
/// configuration at ω.
pub fn ordered<'a>(holes: &'a [HoleResult], ids: &[String], omega: f64) -> Result<(Vec<&'a HoleResult>, Vec<String>), Error> {
    let key = omega_key(omega);
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    for id in ids {
        let h = holes.iter().find(|h| &h.id == id).ok_or_else(|| Error::invalid("order", format!("unknown hole id `{id}`")))?;
        match h.solutions.iter().find(|s| omega_key(s.omega) == key) {
            Some(s) if !s.after.is_empty() => out.push(h),
            _ => skipped.push(id.clone()),
        }
    }
    Ok((out, skipped))
}

/// The library's holes in the order asked for: the task's, the TSP's through the hole positions
/// (from the hole nearest to the start's tip, when there is a start), or the listed ids.
pub fn visit_order(task: &Task, holes: &[HoleResult], order: &Order, start: Option<&[f64]>) -> Vec<String> {
    let known: std::collections::HashSet<&str> = holes.iter().map(|h| h.id.as_str()).collect();
    visit_order_among(task, &|id| known.contains(id), order, start)
}

/// [`visit_order`] over the task's holes that `keep` keeps (a listed order is returned as listed).
pub fn visit_order_among(task: &Task, keep: &dyn Fn(&str) -> bool, order: &Order, start: Option<&[f64]>) -> Vec<String> {
    let library_ids: Vec<String> = task.scene.holes.iter().filter(|h| keep(&h.id)).map(|h| h.id.clone()).collect();
    match order {
        Order::Task => library_ids,
        Order::Ids(ids) => ids.clone(),
        Order::Tsp => {
            let points: Vec<_> = library_ids.iter().map(|id| task.scene.holes.iter().find(|h| &h.id == id).expect("a hole of the task").position).collect();
            let first = start.filter(|_| !points.is_empty()).map(|q| {
                let tip = forward_kinematics_from(&task.robot, q, &task.scene.world_from_base).tip_position();
                (0..points.len()).min_by(|&a, &b| (points[a] - tip).norm().total_cmp(&(points[b] - tip).norm())).expect("some hole")
            });
            open_tour(&points, first, 200, task.plan.seed).into_iter().map(|i| library_ids[i].clone()).collect()
        }
    }
}

/// Hole ids, each once: an error names `field` and the repeated id.
pub fn unique_ids(field: &str, ids: &[String]) -> Result<(), Error> {
    for (k, id) in ids.iter().enumerate() {
        if ids[..k].contains(id) {
            return Err(Error::invalid(field, format!("hole `{id}` is listed twice")));
        }
    }
    Ok(())
}

/// The selector of a kind, with the edge cost and λ.
pub fn selector(kind: SelectorKind, edge_cost: EdgeCostKind, lambda: f64) -> Selector {
    match kind {
        SelectorKind::RoboTsp => Selector::RoboTsp(edge_cost.with_lambda(lambda)),
        SelectorKind::MinDisplacement => Selector::MinDisplacement,
    }
}

/// A tour's problems in words, one line each: failed segments, motions the final validation
/// rejects, holes left out.
pub fn problems(tour: &Tour) -> Vec<String> {
    let mut out = Vec::new();
    for s in &tour.segments {
        if let Some(f) = &s.failure {
            out.push(format!("segment {} → {} failed: {f}", s.from, s.to));
        } else if let Some((part, edge, t, pair)) = &s.invalid_at {
            out.push(format!("segment {} → {}: the final validation rejects its {} at edge {edge}, {:.1} % along ({} against {})", s.from, s.to, part.name(), t * 100.0, pair[0], pair[1]));
        }
    }
    for (id, reason) in &tour.skipped {
        out.push(format!("hole {id} left out: {reason}"));
    }
    out
}
