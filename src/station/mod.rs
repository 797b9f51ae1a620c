//! The operator's station: a cell and its library held in memory, the progress of the work
//! (holes done, where the robot is, the order of what remains), the operator's actions on it,
//! and the tour replanned from the robot's position after each action. Segments already
//! planned and validated are kept between replans, so an action that changes the tour locally
//! replans locally. The progress is written to a state directory after every action and read
//! back on start. The HTTP server (`rivet serve`) is a door onto this module.

mod progress;

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use progress::{Action, Progress};

use crate::ik::{median, omega_key, HoleResult};
use crate::pipeline::{has_omega, ordered, Cell, Error, Library, Plan, PlanSettingsRecord, ReplanInfo, SegmentStatus};
use crate::plan::{SegmentCache, Tour};
use crate::report::draw::{Camera, Stage};
use crate::timing::{StepKind, Trajectory};

/// A hole's place in the work.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HoleState {
    Done,
    /// The hole the robot goes to next.
    Current,
    /// Remaining, visited by the plan.
    Planned,
    /// Left out by the operator, without a configuration, or not visited by the plan.
    Skipped,
}

/// The `d` of a hole's configurations at ω: how many, the least, the median, the largest (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Alternatives {
    pub count: usize,
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

/// One hole as the station shows it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoleView {
    pub id: String,
    pub group: String,
    pub state: HoleState,
    /// 1 for the current hole, then the plan's order.
    pub rank: Option<usize>,
    /// `d` of the configuration the plan chose (m).
    pub d: Option<f64>,
    pub alternatives: Option<Alternatives>,
    /// Why a remaining hole is not visited.
    pub reason: Option<String>,
}

/// The tour's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TourFigures {
    /// Of the progress this tour was planned for.
    pub version: u64,
    pub holes: usize,
    /// rad.
    pub trajectory_length: f64,
    /// Over the visited holes, m.
    pub mean_displacement: f64,
    pub valid: bool,
    pub partial: bool,
    pub replan_s: f64,
}

/// Where each hole is drawn: the station's front view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DrawnHole {
    pub id: String,
    pub group: String,
    pub color: String,
    pub x: f64,
    pub y: f64,
    /// Faces the viewer.
    pub facing: bool,
}

/// The front view: the structure (SVG content), each hole's place in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Drawing {
    pub width: f64,
    pub height: f64,
    pub background: String,
    pub holes: Vec<DrawnHole>,
}

const VIEW_WIDTH: f64 = 760.0;
const VIEW_HEIGHT: f64 = 560.0;

/// The cell, its library at one ω, and what replans share.
pub struct Station {
    pub cell: Cell,
    pub library: Library,
    pub omega: f64,
    /// Where the robot starts (the task's `[plan] start`, else the Panda's ready pose), a hub
    /// of every replan, and where the tour ends with `[plan] return`.
    pub home: Vec<f64>,
    cache: SegmentCache,
    alternatives: HashMap<String, Alternatives>,
    drawing: Drawing,
    toward_eye: Vector3<f64>,
    frame: Vec<Vector3<f64>>,
}

/// The state directory's files.
pub const STATE_FILE: &str = "state.json";
pub const JOURNAL_FILE: &str = "actions.jsonl";

impl Station {
    /// A station on `library` (made for this cell) at `omega`.
    pub fn new(cell: Cell, library: Library, omega: f64) -> Result<Station, Error> {
        library.check_against(&cell.task)?;
        if !cell.task.cell.stations.is_empty() {
            return Err(Error::invalid("cell.station", "the operator's station replans from one base: a task with base stations is planned with `rivet plan`"));
        }
        if !(omega.is_finite() && omega > 0.0) {
            return Err(Error::invalid("omega", format!("expected a positive frequency in rad/s, found {omega}")));
        }
        let key = omega_key(omega);
        if !has_omega(&library.holes, omega) {
            return Err(Error::Format(format!("{}: no configurations at ω = {key} rad/s", library.name())));
        }
        let home = match &cell.task.plan.start {
            Some(q) => q.clone(),
            None => cell.planner(None).hubs.first().cloned().ok_or_else(|| {
                Error::invalid("start", format!("{}: the station needs the robot's configuration at start: give `[plan] start = [...]` in the task", cell.task.source))
            })?,
        };
        // The start comes from the task (or is the ready pose): its error names the task's field.
        cell.check_start(&home).map_err(|e| match e {
            Error::Invalid { message, .. } => Error::Format(format!("{}: plan.start: {message}", cell.task.source)),
            other => other,
        })?;
        let mut alternatives = HashMap::new();
        for h in &library.holes {
            if let Some(s) = h.solutions.iter().find(|s| omega_key(s.omega) == key).filter(|s| !s.after.is_empty()) {
                let mut d: Vec<f64> = s.after.iter().map(|a| a.d).collect();
                let median = median(&mut d).expect("some configuration");
                alternatives.insert(h.id.clone(), Alternatives { count: d.len(), min: d[0], median, max: d[d.len() - 1] });
            }
        }
        let toward_eye = Vector3::from(crate::report::show::VIEWS[0].1);
        let stage = Stage::new(&cell.task.robot, &cell.task.scene).map_err(|e| Error::Failed(format!("{}: drawing the cell: {e}", cell.task.source)))?;
        let frame = stage.frame_points(std::slice::from_ref(&home));
        let camera = Camera::framing(toward_eye, &frame, VIEW_WIDTH, VIEW_HEIGHT);
        let holes = stage
            .dots
            .iter()
            .zip(&cell.task.scene.holes)
            .map(|(d, h)| {
                let (x, y, _) = camera.project(&d.position);
                DrawnHole { id: d.id.clone(), group: h.group.clone(), color: d.color.to_string(), x, y, facing: d.normal.dot(&toward_eye) > 0.0 }
            })
            .collect();
        let drawing = Drawing { width: VIEW_WIDTH, height: VIEW_HEIGHT, background: stage.structure_picture(&camera), holes };
        Ok(Station { cell, library, omega, home, cache: SegmentCache::default(), alternatives, drawing, toward_eye, frame })
    }

    /// The progress before any action: the robot at home, every hole remaining in the task's
    /// `[plan] order` from home (holes without a configuration at ω skipped).
    pub fn initial(&self) -> Progress {
        let task = &self.cell.task;
        let ids = self.cell.visit_order(&self.library, &task.plan.order, Some(&self.home));
        let (order, skipped): (Vec<String>, Vec<String>) = ids.into_iter().partition(|id| self.alternatives.contains_key(id));
        Progress { version: 0, done: Vec::new(), skipped, order, q: self.home.clone(), at: None, selector: task.plan.selector, lambda: task.plan.lambda }
    }

    /// The front view of the structure and its holes.
    pub fn drawing(&self) -> &Drawing {
        &self.drawing
    }

    /// The tour of the remaining holes from where the robot is, in the progress's order, with
    /// its selector and λ. Segments planned or validated before are reused. `stop` (a newer
    /// action) ends the replan early: [`Error::Interrupted`].
    pub fn plan(&self, p: &Progress, stop: Option<&AtomicBool>) -> Result<Plan, Error> {
        let plan = self.tour(p, stop)?;
        if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            return Err(Error::Interrupted);
        }
        Ok(plan)
    }

    /// The tour's selection (order, configuration per hole, `d`) without planning any motion:
    /// the segments kept from earlier replans are in it, the others come back failed as
    /// `interrupted`. What the page shows while [`Station::plan`] plans the motions.
    pub fn preview(&self, p: &Progress) -> Result<Plan, Error> {
        self.tour(p, Some(&AtomicBool::new(true)))
    }

    /// The motion to the current hole alone, to the configuration the tour's selection chose
    /// there, planned and validated: what `done` needs when the whole tour is not planned yet.
    pub fn next_leg(&self, p: &Progress) -> Result<Plan, Error> {
        let preview = self.preview(p)?;
        let Some(current) = p.current() else { return Ok(preview) };
        let Some(chosen) = preview.selected.iter().find(|s| s.hole == current) else { return Ok(preview) };
        let key = omega_key(self.omega);
        let hole = self.library.holes.iter().find(|h| h.id == current).ok_or_else(|| Error::invalid("hole", format!("hole `{current}` is not in the library")))?;
        let mut only = hole.clone();
        for s in only.solutions.iter_mut().filter(|s| omega_key(s.omega) == key) {
            s.after = vec![s.after[chosen.index].clone()];
        }
        let mut plan = self.tour_of(p, vec![&only], Vec::new(), None, false)?;
        // The chosen configuration's index in the hole's own list.
        for s in plan.selected.iter_mut() {
            s.index = chosen.index;
        }
        Ok(plan)
    }

    fn tour(&self, p: &Progress, stop: Option<&AtomicBool>) -> Result<Plan, Error> {
        let (visit, skipped) = ordered(&self.library.holes, &p.order, self.omega)?;
        self.tour_of(p, visit, skipped, stop, true)
    }

    /// The tour through `visit` from the progress's configuration; `finish`: end where
    /// `[plan] return` says.
    fn tour_of(&self, p: &Progress, visit: Vec<&HoleResult>, skipped: Vec<String>, stop: Option<&AtomicBool>, finish: bool) -> Result<Plan, Error> {
        let started = Instant::now();
        let task = &self.cell.task;
        let finish = if finish { self.cell.finish(Some(&self.home)) } else { None };
        let record = PlanSettingsRecord {
            selector: p.selector,
            edge_cost: task.plan.edge_cost,
            lambda: p.lambda,
            omega: self.omega,
            seed: task.plan.seed,
            standoff: task.cell.standoff,
            task: task.source.clone(),
            start: Some(p.q.clone()),
            finish,
        };
        let tour = if visit.is_empty() && record.finish.as_deref().is_none_or(|f| f == p.q.as_slice()) {
            Tour { selected: vec![], segments: vec![], path: vec![p.q.clone()], path_holes: vec![p.at.clone()], skipped: vec![], unapproachable: 0, selection_s: 0.0, planning_s: 0.0, shortcut_s: 0.0, validation_s: 0.0, trajectory_length: 0.0, mean_displacement: 0.0, selection_length: 0.0, valid: true }
        } else {
            self.cell.tour(&record, visit, p.at.clone(), Some(&self.home), Some(&self.cache), stop)
        };
        let mut plan = Plan::from_tour(&tour, &record, &skipped);
        plan.replan = Some(ReplanInfo { at: p.at.clone().unwrap_or_else(|| "start".into()), replan_s: started.elapsed().as_secs_f64() });
        Ok(plan)
    }

    /// Every configuration's standoff line, computed ahead (in the ambient rayon pool), so that
    /// a selection after an action only looks them up.
    pub fn warm(&self) {
        let key = omega_key(self.omega);
        let configurations: Vec<&[f64]> = self.library.holes.iter().flat_map(|h| h.solutions.iter().filter(|s| omega_key(s.omega) == key)).flat_map(|s| s.after.iter().map(|a| a.q.as_slice())).collect();
        self.cache.standoff_lines(&self.cell.task.robot, &self.cell.world, &configurations, self.cell.task.cell.standoff);
    }

    /// Every hole's state, rank, chosen `d` and spread, under `plan` (of `p`, if known).
    pub fn holes(&self, p: &Progress, plan: Option<&Plan>) -> Vec<HoleView> {
        self.cell
            .task
            .scene
            .holes
            .iter()
            .map(|h| {
                let id = &h.id;
                let rank = plan.and_then(|pl| pl.order.iter().position(|x| x == id)).map(|k| k + 1);
                let planned_out = plan.and_then(|pl| pl.skipped.iter().find(|s| &s.hole == id)).map(|s| s.reason.clone());
                let (state, reason) = if p.done.contains(id) {
                    (HoleState::Done, None)
                } else if p.skipped.contains(id) {
                    let why = if self.alternatives.contains_key(id) { "skipped by the operator".to_string() } else { crate::pipeline::NO_CONFIGURATION.to_string() };
                    (HoleState::Skipped, Some(why))
                } else if !p.order.contains(id) {
                    (HoleState::Skipped, Some("not in the library".to_string()))
                } else if planned_out.is_some() {
                    (HoleState::Skipped, planned_out)
                } else if p.current() == Some(id.as_str()) {
                    (HoleState::Current, None)
                } else {
                    (HoleState::Planned, None)
                };
                let d = plan.and_then(|pl| pl.selected.iter().find(|s| &s.hole == id)).map(|s| s.d);
                HoleView { id: id.clone(), group: h.group.clone(), state, rank, d, alternatives: self.alternatives.get(id).cloned(), reason }
            })
            .collect()
    }

    /// The figures of a plan made for progress `version`.
    pub fn figures(version: u64, plan: &Plan) -> TourFigures {
        TourFigures {
            version,
            holes: plan.order.len(),
            trajectory_length: plan.metrics.trajectory_length,
            mean_displacement: plan.metrics.mean_displacement,
            valid: plan.valid(),
            partial: plan.partial(),
            replan_s: plan.replan.as_ref().map_or(0.0, |r| r.replan_s),
        }
    }

    /// The plan timed (seconds of the whole tour), and the trajectory of the next motion alone:
    /// out of the hole the robot is at, to the current hole, the approach and the dwell there.
    pub fn time(&self, plan: &Plan) -> Result<(f64, Trajectory), Error> {
        if plan.segments.is_empty() {
            return Err(Error::Failed("no motion remains".into()));
        }
        let (whole, timing) = self.cell.time_plan(plan)?;
        let end = whole.steps.iter().position(|s| s.kind == StepKind::Dwell).map_or(whole.steps.len(), |k| k + 1);
        let next = Trajectory { limits: whole.limits.clone(), steps: whole.steps[..end].to_vec() };
        Ok((timing.total_s, next))
    }

    /// The robot at `q` in the front view (SVG content, drawn over the background).
    pub fn robot_picture(&self, q: &[f64]) -> Result<String, Error> {
        self.cell.task.robot.check_configuration(q).map_err(|e| Error::invalid("q", e.to_string()))?;
        let stage = self.stage()?;
        Ok(stage.robot_layer(&self.camera(), q))
    }

    /// The next motion of `plan` (retreat, motion, approach), `frames` pictures of the robot
    /// evenly spaced along it in joint space.
    pub fn motion_pictures(&self, plan: &Plan, frames: usize) -> Result<Vec<String>, Error> {
        let Some(s) = plan.segments.first() else { return Ok(Vec::new()) };
        if s.status == SegmentStatus::Failed {
            return Err(Error::Failed(format!("segment {} → {} has no motion", s.from, s.to)));
        }
        let path: Vec<&Vec<f64>> = s.retreat.iter().chain(&s.motion).chain(&s.approach).collect();
        let stage = self.stage()?;
        let camera = self.camera();
        Ok(resample(&path, frames.max(2)).iter().map(|q| stage.robot_layer(&camera, q)).collect())
    }

    fn stage(&self) -> Result<Stage<'_>, Error> {
        Stage::new(&self.cell.task.robot, &self.cell.task.scene).map_err(|e| Error::Failed(format!("drawing the cell: {e}")))
    }

    fn camera(&self) -> Camera {
        Camera::framing(self.toward_eye, &self.frame, VIEW_WIDTH, VIEW_HEIGHT)
    }

    /// The progress saved in `dir`, if any, checked against this station's holes.
    pub fn resume(&self, dir: &Path) -> Result<Option<Progress>, Error> {
        let path = dir.join(STATE_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io(&path, "read state", &e)),
        };
        let file = path.display().to_string();
        let saved: Saved = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text)).map_err(|e| Error::Format(format!("{file}: {}: {}", e.path(), e.inner())))?;
        let p = saved.progress;
        let bad = |field: &str, message: String| Error::Format(format!("{file}: progress.{field}: {message}"));
        if saved.omega != self.omega {
            return Err(Error::Format(format!("{file}: omega: the state was saved at ω = {} rad/s, the station runs at {}", saved.omega, self.omega)));
        }
        let mut expected: Vec<&String> = self.library.holes.iter().map(|h| &h.id).collect();
        let mut found: Vec<&String> = p.done.iter().chain(&p.skipped).chain(&p.order).collect();
        expected.sort();
        found.sort();
        if expected != found {
            return Err(bad("order", format!("done, skipped and order together must hold each hole of the library once ({} holes), found {} entries", expected.len(), found.len())));
        }
        self.cell.task.robot.check_configuration(&p.q).map_err(|e| bad("q", e.to_string()))?;
        if let Some(at) = &p.at {
            if !p.done.contains(at) {
                return Err(bad("at", format!("hole `{at}` is not among the done holes")));
            }
        }
        if !(p.lambda.is_finite() && p.lambda >= 0.0) {
            return Err(bad("lambda", format!("expected a finite number ≥ 0, found {}", p.lambda)));
        }
        Ok(Some(p))
    }

    /// Writes the progress to `dir` atomically (`state.json`), then appends the action to the
    /// journal (`actions.jsonl`), both synced to disk.
    pub fn save(&self, dir: &Path, p: &Progress, action: Option<&Action>) -> Result<(), Error> {
        let state = dir.join(STATE_FILE);
        let saved = Saved { omega: self.omega, task: self.cell.task.source.clone(), progress: p.clone() };
        let text = serde_json::to_string_pretty(&saved).expect("a progress serialises");
        crate::output::write_atomically(&state, text.as_bytes()).map_err(|e| Error::io(&state, "write state", &e))?;
        if let Some(a) = action {
            let journal = dir.join(JOURNAL_FILE);
            let line = serde_json::json!({"version": p.version, "action": a});
            let write = || -> std::io::Result<()> {
                let mut f = std::fs::OpenOptions::new().create(true).append(true).open(&journal)?;
                writeln!(f, "{line}")?;
                f.sync_all()
            };
            write().map_err(|e| Error::io(&journal, "append to", &e))?;
        }
        Ok(())
    }
}

/// `state.json`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Saved {
    omega: f64,
    task: String,
    progress: Progress,
}

/// `n` configurations evenly spaced by joint-space arc length along a polyline.
fn resample(path: &[&Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    if path.len() < 2 {
        return path.iter().map(|q| q.to_vec()).collect();
    }
    let lengths: Vec<f64> = path.windows(2).map(|w| w[0].iter().zip(w[1].iter()).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt()).collect();
    let total: f64 = lengths.iter().sum();
    let mut out = Vec::with_capacity(n);
    let (mut edge, mut before) = (0, 0.0);
    for k in 0..n {
        let s = total * k as f64 / (n - 1) as f64;
        while edge + 1 < lengths.len() && before + lengths[edge] < s {
            before += lengths[edge];
            edge += 1;
        }
        let t = if lengths[edge] > 0.0 { ((s - before) / lengths[edge]).clamp(0.0, 1.0) } else { 1.0 };
        out.push(path[edge].iter().zip(path[edge + 1].iter()).map(|(a, b)| a + (b - a) * t).collect());
    }
    out
}
