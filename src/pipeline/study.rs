//! `Study`: the paper end to end (what `rivet run` does): libraries at every ω, Table I,
//! RoboTSP against the baseline, the sweep over M, one replanning, and the report, written
//! into a folder as each stage ends, so that an interruption keeps what was finished.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::Serialize;

use super::cell::{Cell, OptimizeRequest};
use super::library::{at_omega, Library, LibrarySettings};
use super::plan::{ordered, problems, trajectory_csv, Plan, PlanMetrics, PlanSettingsRecord, ReplanInfo};
use super::sweep::LambdaSweep;
use super::Error;
use crate::ik::{omega_key, paper_reduction, table_one, HoleResult, Mode, TableCell};
use crate::plan::{SegmentCache, SelectorKind, Tour};
use crate::report::{self, Animation, Picture, Report, SweepRow};

/// What a study is asked for; `None` takes the task's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StudySettings {
    /// M [default: the task's; 50 with `quick`].
    pub configs_per_hole: Option<usize>,
    pub mode: Option<Mode>,
    /// Seed of optimisation and planning [default: the task's `[optimize] seed` and `[plan] seed`].
    pub seed: Option<u64>,
    /// M = 50 and the sweep over M ∈ {1, 10, 50}.
    pub quick: bool,
    /// Keep the holes of the libraries already in the folder (an interrupted study).
    pub resume: bool,
}

/// Told of a study's progress. Every method has a default that does nothing.
pub trait Observer: Sync {
    /// Stage `index` of `count` begins.
    fn begin(&self, _index: usize, _count: usize, _name: &str) {}
    /// The stage ended after `seconds`.
    fn end(&self, _name: &str, _seconds: f64) {}
    /// `done` of `total` items of the current stage (`what`: holes, tours).
    fn progress(&self, _what: &str, _done: usize, _total: usize) {}
    /// A line about the study (e.g. a tour's summary, a problem of a tour).
    fn note(&self, _text: &str) {}
    /// Table I, as printed.
    fn table(&self, _text: &str) {}
}

/// An observer that ignores everything.
pub struct Quiet;

impl Observer for Quiet {}

/// One cell of Table I, as `results.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableRow {
    pub omega: f64,
    pub group: String,
    pub before_median: Option<f64>,
    pub after_median: Option<f64>,
    pub reduction_percent: Option<f64>,
    /// The paper's figure (the default panel only).
    pub paper_percent: Option<f64>,
    pub before_count: usize,
    pub after_count: usize,
    pub worse_than_origin: usize,
    pub with_origin: usize,
    /// Median sensitivity of the After entries (d at the band's worst ω' over d at ω, at the
    /// library's `sensitivity_band`).
    pub median_sensitivity: Option<f64>,
}

/// Table I of a second library made with another band (`b = 0.05` beside `b = 0`), in
/// `results.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BandTable {
    /// `b` of the main library's `d`.
    pub omega_band: f64,
    /// `b` of this library's `d`.
    pub other_omega_band: f64,
    pub table_one: Vec<TableRow>,
    pub libraries: Vec<String>,
}

/// A tour's figures in `results.json`: the plan's, with its failed segments.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TourMetrics {
    #[serde(flatten)]
    pub metrics: PlanMetrics,
    pub failed_segments: usize,
}

impl TourMetrics {
    fn of(tour: &Tour) -> TourMetrics {
        TourMetrics { metrics: PlanMetrics::of(tour), failed_segments: tour.segments.iter().filter(|s| s.failure.is_some()).count() }
    }
}

/// RoboTSP against the baseline (the paper's Fig. 6).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub omega: f64,
    pub lambda: f64,
    pub robotsp: TourMetrics,
    pub baseline: TourMetrics,
    pub trajectory_ratio: f64,
    pub displacement_ratio: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplanSummary {
    pub at: String,
    pub remaining: usize,
    pub replan_s: f64,
    pub metrics: TourMetrics,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Software {
    pub name: String,
    pub version: String,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outputs {
    pub libraries: Vec<String>,
    pub plans: Vec<String>,
    pub trajectory: String,
    /// The timed trajectory's parametrisation, when the tour is timed.
    pub trajectory_json: Option<String>,
    pub report: String,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StageTime {
    pub name: String,
    pub seconds: f64,
}

/// A timed tour's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingSummary {
    pub total_s: f64,
    pub move_s: f64,
    pub approach_s: f64,
    pub dwell_s: f64,
    pub retreat_s: f64,
    pub jerk_cost_s: f64,
    /// The largest ratio to any limit at 1 kHz.
    pub worst_ratio: f64,
}

impl TimingSummary {
    fn of(t: &super::timing::PlanTiming) -> TimingSummary {
        TimingSummary { total_s: t.total_s, move_s: t.move_s, approach_s: t.approach_s, dwell_s: t.dwell_s, retreat_s: t.retreat_s, jerk_cost_s: t.jerk_cost_s, worst_ratio: t.check.worst() }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingResults {
    pub robotsp: Option<TimingSummary>,
    pub baseline: Option<TimingSummary>,
}

/// Samples per second of `trajectory.csv`.
pub const TRAJECTORY_RATE: f64 = 100.0;

/// The report's figure of a timed tour: its steps on the timeline, and the largest ratios of
/// |q̇| and |q̈| to their limits over the joints, at most 1500 points (the maximum per bucket).
fn timing_figure(trajectory: &crate::timing::Trajectory, timing: &super::timing::PlanTiming) -> report::TimingFigure {
    use crate::timing::StepKind;
    let mut items = Vec::new();
    let mut start = 0.0;
    for step in &trajectory.steps {
        let lane = match step.kind {
            StepKind::Move => 0,
            StepKind::Approach => 1,
            StepKind::Dwell => 2,
            StepKind::Retreat => 3,
        };
        let d = step.duration();
        items.push((lane, start, d));
        start += d;
    }
    let samples = trajectory.sampled(TRAJECTORY_RATE);
    let bucket = samples.len().div_ceil(1500).max(1);
    let l = &trajectory.limits;
    let ratio = |values: &[f64], limits: &[f64]| values.iter().zip(limits).map(|(v, m)| v.abs() / m).fold(0.0, f64::max);
    let mut velocity = Vec::new();
    let mut acceleration = Vec::new();
    for chunk in samples.chunks(bucket) {
        let t = chunk[0].t;
        velocity.push((t, chunk.iter().map(|s| ratio(&s.qd, &l.velocity)).fold(0.0, f64::max)));
        acceleration.push((t, chunk.iter().map(|s| ratio(&s.qdd, &l.acceleration)).fold(0.0, f64::max)));
    }
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    report::TimingFigure {
        total_s: timing.total_s,
        per_kind: [timing.move_s, timing.approach_s, timing.dwell_s, timing.retreat_s],
        jerk_cost_s: timing.jerk_cost_s,
        items,
        velocity,
        acceleration,
        worst: [max(&timing.check.velocity), max(&timing.check.acceleration), max(&timing.check.jerk)],
    }
}

/// `results.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyResults {
    pub software: Software,
    pub task: LibrarySettings,
    pub seed: u64,
    pub plan_seed: u64,
    pub mode: Mode,
    pub order: Vec<String>,
    pub quick: bool,
    pub configs_per_hole: usize,
    pub threads: usize,
    pub table_one: Vec<TableRow>,
    /// Table I of the library with the other band.
    pub table_one_band: Option<BandTable>,
    pub fig6: Comparison,
    /// robotsp at each λ (the baseline as λ = ∞), the Pareto front of trajectory length
    /// against mean d.
    pub lambda_sweep: Option<LambdaSweep>,
    pub fig7: Vec<SweepRow>,
    /// The tours' cycle times (absent where a tour cannot be timed).
    pub timing: TimingResults,
    pub replan: Option<ReplanSummary>,
    pub outputs: Outputs,
    pub stages: Vec<StageTime>,
    pub total_s: f64,
}

/// A finished study: its results, and whether some tour has failed segments or motions the
/// final validation rejects.
#[derive(Clone, Debug)]
pub struct Study {
    pub results: StudyResults,
    pub partial: bool,
    /// The folder written.
    pub out: PathBuf,
}

/// The sweep of the paper's Fig. 7.
const SWEEP: [usize; 6] = [1, 10, 50, 100, 200, 500];
const QUICK_SWEEP: [usize; 3] = [1, 10, 50];
const STAGES: usize = 8;
/// λ of the study's sweep (∞: the baseline).
const LAMBDAS: [f64; 9] = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, f64::INFINITY];
/// The band of the study's second library when the task's is 0.
const OTHER_BAND: f64 = 0.05;

struct Stages<'a> {
    observer: &'a dyn Observer,
    done: Vec<(String, f64)>,
    started: Instant,
}

impl Stages<'_> {
    fn begin(&mut self, name: &str) {
        self.started = Instant::now();
        self.observer.begin(self.done.len() + 1, STAGES, name);
        self.done.push((name.to_string(), 0.0));
    }

    fn end(&mut self) {
        let s = self.started.elapsed().as_secs_f64();
        if let Some(last) = self.done.last_mut() {
            last.1 = s;
            self.observer.end(&last.0, s);
        }
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    crate::output::write_atomically(path, bytes).map_err(|e| Error::io(path, "write", &e))
}

/// A tour's summary line.
pub fn summary(name: &str, tour: &Tour) -> String {
    format!(
        "{name:<18} trajectory {:>8.2} rad  selection {:>7.2} rad  mean d {:>7.4} mm  selection {:.3} s  planning {:.2} s  shortcut {:.2} s{}",
        tour.trajectory_length,
        tour.selection_length,
        tour.mean_displacement * 1e3,
        tour.selection_s,
        tour.planning_s,
        tour.shortcut_s,
        if tour.partial() { "  (PARTIAL)" } else { "" }
    )
}

/// Table I as printed; `paper`: with the paper's column (the default panel only). The After
/// entries' median sensitivity is shown when the library records it.
pub fn render_table(holes: &[HoleResult], paper: bool) -> String {
    let cells = table_one(holes);
    let sensitivity = cells.iter().any(|c| c.median_sensitivity.is_some());
    let mut out = String::from("Table I: median d (mm) of every configuration per group, Before → After, and the reduction\n");
    let paper_header = if paper { format!(" {:>8}", "paper") } else { String::new() };
    let sensitivity_header = if sensitivity { format!(" {:>12}", "sensitivity") } else { String::new() };
    out += &format!("{:>8}  {:<10} {:>12} {:>12} {:>10}{paper_header}{sensitivity_header}  {}\n", "ω rad/s", "group", "before [mm]", "after [mm]", "reduction", "After worse than its origin");
    let mm = |m: Option<f64>| m.map(|v| format!("{:.3}", v * 1e3)).unwrap_or_else(|| "—".into());
    for c in cells {
        let paper_cell = if paper { format!(" {:>8}", paper_reduction(&c.group, c.omega).map(|p| format!("{p:.1} %")).unwrap_or_else(|| "—".into())) } else { String::new() };
        let sensitivity_cell = if sensitivity { format!(" {:>12}", c.median_sensitivity.map(|v| format!("{v:.2}")).unwrap_or_else(|| "—".into())) } else { String::new() };
        let worse = if c.with_origin == 0 { "(not recorded)".to_string() } else { format!("{} of {}", c.worse_than_origin, c.with_origin) };
        out += &format!(
            "{:>8}  {:<10} {:>12} {:>12} {:>10}{paper_cell}{sensitivity_cell}  {worse}\n",
            omega_key(c.omega),
            if c.group.is_empty() { "(none)" } else { &c.group },
            mm(c.before_median),
            mm(c.after_median),
            c.reduction_percent.map(|r| format!("{r:.1} %")).unwrap_or_else(|| "—".into()),
        );
    }
    out
}

/// The After entries' pose errors per group and ω (median and largest): what soft poses miss
/// their holes by.
pub fn render_pose_errors(holes: &[HoleResult]) -> String {
    let mut out = String::from("pose error of the After configurations (soft poses: no final projection)\n");
    out += &format!("{:>8}  {:<10} {:>18} {:>18} {:>16} {:>16} {:>14}\n", "ω rad/s", "group", "median position mm", "largest position mm", "median axis deg", "largest axis deg", "within 0.1 mm, 0.1°");
    for c in table_one(holes) {
        let entries: Vec<&crate::ik::After> = holes.iter().filter(|h| h.group == c.group).flat_map(|h| h.solutions.iter().filter(|s| s.omega == c.omega).flat_map(|s| s.after.iter())).collect();
        let mut position: Vec<f64> = entries.iter().map(|a| a.position_error * 1e3).collect();
        let mut axis: Vec<f64> = entries.iter().map(|a| a.axis_error.to_degrees()).collect();
        let within = entries.iter().filter(|a| a.position_error <= 1e-4 && a.axis_error <= 0.1f64.to_radians()).count();
        let largest = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let (lp, la) = (largest(&position), largest(&axis));
        out += &format!(
            "{:>8}  {:<10} {:>18.3} {:>18.3} {:>16.3} {:>16.3} {:>14}\n",
            omega_key(c.omega),
            if c.group.is_empty() { "(none)" } else { &c.group },
            crate::ik::median(&mut position).unwrap_or(f64::NAN),
            lp,
            crate::ik::median(&mut axis).unwrap_or(f64::NAN),
            la,
            format!("{within} of {}", entries.len())
        );
    }
    out
}

fn table_rows(cells: &[TableCell], paper: bool) -> Vec<TableRow> {
    cells
        .iter()
        .map(|c| TableRow {
            omega: c.omega,
            group: c.group.clone(),
            before_median: c.before_median,
            after_median: c.after_median,
            reduction_percent: c.reduction_percent,
            paper_percent: if paper { paper_reduction(&c.group, c.omega) } else { None },
            before_count: c.before_count,
            after_count: c.after_count,
            worse_than_origin: c.worse_than_origin,
            with_origin: c.with_origin,
            median_sensitivity: c.median_sensitivity,
        })
        .collect()
}

fn sweep_row(m: usize, selector: &str, tour: &Tour) -> SweepRow {
    SweepRow {
        configs_per_hole: m,
        selector: selector.to_string(),
        selection_s: tour.selection_s,
        planning_s: tour.planning_s,
        shortcut_s: tour.shortcut_s,
        trajectory_length: tour.trajectory_length,
        selection_length: tour.selection_length,
        mean_displacement: tour.mean_displacement,
        valid: tour.valid,
        segments: tour.segments.len(),
        reused_segments: tour.segments.iter().filter(|s| s.reused).count(),
    }
}

/// The library file of one ω in a study's folder.
pub fn library_file(omega: f64) -> String {
    format!("library_{}.json", omega_key(omega))
}

/// The file of the library made with band `b` at one ω.
pub fn band_library_file(omega: f64, band: f64) -> String {
    format!("library_{}_band_{}.json", omega_key(omega), omega_key(band))
}

/// The library of each ω saved in `out` under `name(ω)`, the files written in parallel; the
/// names in the order of `omegas`.
fn save_per_omega(library: &Library, omegas: &[f64], out: &Path, name: impl Fn(f64) -> String + Sync) -> Result<Vec<String>, Error> {
    use rayon::prelude::*;
    omegas
        .par_iter()
        .map(|&omega| {
            let file = name(omega);
            library.at_omega(omega, usize::MAX).save(&out.join(&file))?;
            Ok(file)
        })
        .collect()
}

/// Table I of two libraries side by side: reductions and median sensitivities.
pub fn render_band_table(main: &[TableCell], band: f64, other: &[TableCell], other_band: f64) -> String {
    let mut out = format!("Table I with d over a band of ω: b = {} beside b = {} (sensitivity: d at the worst ω' of ±{} % over d at ω)\n", omega_key(band), omega_key(other_band), omega_key(100.0 * band.max(other_band)));
    out += &format!("{:>8}  {:<10} {:>14} {:>14} {:>16} {:>16}\n", "ω rad/s", "group", format!("red. b={}", omega_key(band)), format!("red. b={}", omega_key(other_band)), format!("sens. b={}", omega_key(band)), format!("sens. b={}", omega_key(other_band)));
    let pct = |v: Option<f64>| v.map(|r| format!("{r:.1} %")).unwrap_or_else(|| "—".into());
    let num = |v: Option<f64>| v.map(|r| format!("{r:.2}")).unwrap_or_else(|| "—".into());
    for c in main {
        let o = other.iter().find(|x| x.group == c.group && x.omega == c.omega);
        out += &format!(
            "{:>8}  {:<10} {:>14} {:>14} {:>16} {:>16}\n",
            omega_key(c.omega),
            if c.group.is_empty() { "(none)" } else { &c.group },
            pct(c.reduction_percent),
            pct(o.and_then(|o| o.reduction_percent)),
            num(c.median_sensitivity),
            num(o.and_then(|o| o.median_sensitivity))
        );
    }
    out
}

impl Study {
    /// Runs the study of `cell` into the folder `out` (which must exist and be writable), in
    /// the ambient rayon pool. On `stop`, what is finished is written and the call returns
    /// [`Error::Interrupted`].
    pub fn run(cell: &Cell, settings: &StudySettings, out: &Path, observer: &dyn Observer, stop: &AtomicBool) -> Result<Study, Error> {
        let total = Instant::now();
        let task = &cell.task;
        if !task.cell.stations.is_empty() {
            return Err(Error::invalid("cell.station", "the study is made from one base: a task with stations is run stage by stage (`rivet optimize`, then `rivet plan`)"));
        }
        let configs_per_hole = settings.configs_per_hole.unwrap_or(if settings.quick { 50 } else { task.optimize.configs_per_hole });
        if configs_per_hole == 0 {
            return Err(Error::invalid("configs_per_hole", "expected at least 1, found 0"));
        }
        let threads = rayon::current_num_threads();
        let omegas = task.omegas.clone().unwrap_or(vec![70.0, 100.0, 150.0]);
        let plan_omega = omegas[0];
        let seed = settings.seed.unwrap_or(task.optimize.seed);
        let plan_seed = settings.seed.unwrap_or(task.plan.seed);
        let mode = settings.mode.unwrap_or(task.optimize.mode);
        let metric = task.vibration.metric;
        let mut stages = Stages { observer, done: Vec::new(), started: Instant::now() };

        // 1. The libraries.
        stages.begin(&format!("optimize {} holes, M = {configs_per_hole}, ω = {}", task.scene.holes.len(), omegas.iter().map(|w| omega_key(*w)).collect::<Vec<_>>().join(", ")));
        let request = OptimizeRequest { configs_per_hole, mode, metric, omega_band: task.vibration.omega_band, soft_poses: false, robust_radius: task.optimize.robust_radius, seed, omegas: omegas.clone(), holes: None };
        let resume = if settings.resume { Some(saved_library(cell, out, &request)?) } else { None };
        if let Some(saved) = &resume {
            observer.note(&format!("resuming: {} of {} holes from the saved libraries", saved.holes.len(), task.scene.holes.len()));
        }
        // Without a resume, the second library of stage 2b (the other band) is made here too,
        // from the same Before populations and covers.
        let other_band = if request.omega_band > 0.0 { 0.0 } else { OTHER_BAND };
        let (library, shared_band_library) = match &resume {
            Some(saved) => (cell.optimize(&request, Some(saved), &|done, total| observer.progress("optimize", done, total), stop)?, None),
            None => {
                let mut both = cell.optimize_bands(&request, &[other_band], &|done, total| observer.progress("optimize", done, total), stop)?;
                let band = both.pop();
                (both.pop().expect("the main library"), band)
            }
        };
        let holes = &library.holes;
        let library_files = save_per_omega(&library, &omegas, out, library_file)?;
        stages.end();
        if holes.len() < task.scene.holes.len() {
            observer.note(&format!("interrupted: {} of {} holes saved in {}", holes.len(), task.scene.holes.len(), out.display()));
            return Err(Error::Interrupted);
        }

        // 2. Table I.
        stages.begin("Table I");
        let default_panel = crate::task::is_default_panel(&crate::task::fingerprint(task));
        observer.table(&render_table(holes, default_panel));
        let cells = table_one(holes);
        stages.end();
        interrupted(stop, observer, out, "the libraries")?;

        // 2b. Table I again with d over a band of ω (b = 0.05 beside the task's b = 0).
        stages.begin(&format!("Table I with d over ω(1 ± {}) beside it", omega_key(other_band.max(request.omega_band))));
        let band_library = match shared_band_library {
            Some(l) => l,
            None => {
                let band_request = OptimizeRequest { omega_band: other_band, ..request.clone() };
                cell.optimize(&band_request, None, &|done, total| observer.progress("optimize (band)", done, total), stop)?
            }
        };
        if band_library.holes.len() < task.scene.holes.len() {
            observer.note(&format!("interrupted: the libraries are saved in {}", out.display()));
            return Err(Error::Interrupted);
        }
        let band_files = save_per_omega(&band_library, &omegas, out, |omega| band_library_file(omega, other_band))?;
        let band_cells = table_one(&band_library.holes);
        observer.table(&render_band_table(&cells, request.omega_band, &band_cells, other_band));
        let band_table = BandTable { omega_band: request.omega_band, other_omega_band: other_band, table_one: table_rows(&band_cells, default_panel), libraries: band_files.clone() };
        stages.end();

        // 3. RoboTSP against the baseline (Fig. 6), in the task's order.
        stages.begin(&format!("plan at ω = {}, λ = {}: robotsp and the min-displacement baseline", omega_key(plan_omega), task.plan.lambda));
        let plan_library = at_omega(holes, plan_omega, usize::MAX);
        let lambda = task.plan.lambda;
        let start = task.plan.start.clone();
        let order = super::plan::visit_order(task, &plan_library, &task.plan.order, start.as_deref());
        let cache = SegmentCache::default();
        let finish = cell.finish(start.as_deref());
        let record = |kind: SelectorKind, start: Option<Vec<f64>>| PlanSettingsRecord {
            selector: kind,
            edge_cost: task.plan.edge_cost,
            lambda,
            omega: plan_omega,
            seed: plan_seed,
            standoff: task.cell.standoff,
            task: task.source.clone(),
            start,
            finish: finish.clone(),
        };
        // Every tour of the study with the planner's hubs of the task's start.
        let make = |holes: Vec<&'_ HoleResult>, kind: SelectorKind, cache: Option<&'_ SegmentCache>, start: Option<Vec<f64>>, start_hole: Option<String>| {
            cell.tour(&record(kind, start), holes, start_hole, task.plan.start.as_deref(), cache, Some(stop))
        };
        let (visit, skipped) = ordered(&plan_library, &order, plan_omega)?;
        observer.progress("plans (tours)", 0, 2);
        let plan_tsp = make(visit.clone(), SelectorKind::RoboTsp, Some(&cache), start.clone(), None);
        observer.progress("plans (tours)", 1, 2);
        let plan_base = make(visit, SelectorKind::MinDisplacement, Some(&cache), start.clone(), None);
        observer.progress("plans (tours)", 2, 2);
        observer.note(&summary("robotsp", &plan_tsp));
        observer.note(&summary("min-displacement", &plan_base));
        note_problems(observer, "robotsp", &plan_tsp);
        note_problems(observer, "min-displacement", &plan_base);
        let mut doc_tsp = Plan::from_tour(&plan_tsp, &record(SelectorKind::RoboTsp, start.clone()), &skipped);
        let mut doc_base = Plan::from_tour(&plan_base, &record(SelectorKind::MinDisplacement, start.clone()), &skipped);
        // Both tours timed, side by side (when the robot's limits are known and every segment
        // is solved).
        let mut timed = None;
        let (timed_tsp, timed_base) = rayon::join(|| cell.time_plan(&doc_tsp), || cell.time_plan(&doc_base));
        for (name, doc, result) in [("robotsp", &mut doc_tsp, timed_tsp), ("min-displacement", &mut doc_base, timed_base)] {
            match result {
                Ok((trajectory, timing)) => {
                    observer.note(&format!("{name} timed: {:.1} s (moves {:.1} s)", timing.total_s, timing.move_s));
                    doc.timing = Some(timing);
                    if name == "robotsp" {
                        timed = Some(trajectory);
                    }
                }
                Err(e) => observer.note(&format!("{name} not timed: {e}")),
            }
        }
        doc_tsp.save(&out.join("plan_robotsp.json"))?;
        doc_base.save(&out.join("plan_baseline.json"))?;
        match &timed {
            Some(trajectory) => {
                write(&out.join("trajectory.csv"), super::timing::timed_csv(&task.robot, trajectory, TRAJECTORY_RATE).as_bytes())?;
                write(&out.join("trajectory.json"), serde_json::to_string(trajectory).expect("serialises").as_bytes())?;
            }
            None => write(&out.join("trajectory.csv"), trajectory_csv(&task.robot.joint_names(), &plan_tsp.path, &plan_tsp.path_holes).as_bytes())?,
        }
        let timing_results = TimingResults { robotsp: doc_tsp.timing.as_ref().map(TimingSummary::of), baseline: doc_base.timing.as_ref().map(TimingSummary::of) };
        let timing_figure = timed.as_ref().zip(doc_tsp.timing.as_ref()).map(|(t, timing)| timing_figure(t, timing));
        stages.end();
        interrupted(stop, observer, out, "the libraries and the plans so far")?;

        // 3b. The λ trade-off (robotsp at each λ, the baseline as λ = ∞), segments shared.
        stages.begin(&format!("λ sweep: {}", LAMBDAS.iter().map(|l| super::sweep::lambda_label(*l)).collect::<Vec<_>>().join(", ")));
        let sweep_request = super::cell::PlanRequest {
            omega: plan_omega,
            selector: SelectorKind::RoboTsp,
            edge_cost: task.plan.edge_cost,
            lambda,
            order: crate::task::Order::Ids(order.clone()),
            start: start.clone(),
            seed: plan_seed,
        };
        let lambda_sweep = cell.lambda_sweep(&library, &sweep_request, &LAMBDAS, Some(&cache), Some(stop), &|k, tour| {
            observer.progress("λ sweep (tours)", k + 1, LAMBDAS.len());
            note_problems(observer, &format!("λ = {}", super::sweep::lambda_label(LAMBDAS[k])), tour);
        })?;
        observer.note(super::sweep::render_lambda_sweep(&lambda_sweep).trim_end());
        stages.end();
        interrupted(stop, observer, out, "the libraries and the plans so far")?;

        // 4. The sweep over M (Fig. 7); segments already planned are reused, with their timings.
        let sweep: Vec<usize> = {
            let base: &[usize] = if settings.quick { &QUICK_SWEEP } else { &SWEEP };
            let mut m: Vec<usize> = base.iter().copied().filter(|m| *m < configs_per_hole).collect();
            m.push(configs_per_hole);
            m
        };
        stages.begin(&format!("sweep over M = {}", sweep.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")));
        let mut rows = Vec::new();
        let mut partial = plan_tsp.partial() || plan_base.partial() || !plan_tsp.valid || !plan_base.valid;
        for (k, &m) in sweep.iter().enumerate() {
            let sub = at_omega(holes, plan_omega, m);
            let visit = ordered(&sub, &order, plan_omega)?.0;
            for (j, (name, kind)) in [("robotsp", SelectorKind::RoboTsp), ("min-displacement", SelectorKind::MinDisplacement)].into_iter().enumerate() {
                let tour = if m == configs_per_hole {
                    if name == "robotsp" { plan_tsp.clone() } else { plan_base.clone() }
                } else {
                    make(visit.clone(), kind, Some(&cache), start.clone(), None)
                };
                note_problems(observer, &format!("sweep M = {m}, {name}"), &tour);
                partial |= tour.partial() || !tour.valid;
                rows.push(sweep_row(m, name, &tour));
                observer.progress("sweep (tours)", 2 * k + j + 1, 2 * sweep.len());
            }
            if stop.load(Ordering::SeqCst) {
                break;
            }
            let last = &rows[rows.len() - 2..];
            observer.note(&format!("M = {m:>3}: robotsp {:.1} rad, baseline {:.1} rad", last[0].trajectory_length, last[1].trajectory_length));
        }
        stages.end();
        interrupted(stop, observer, out, "the libraries and the plans")?;

        // 5. Replanning: halfway through the tour, the operator reverses the remaining holes.
        stages.begin("replan halfway, remaining holes reversed");
        let half = plan_tsp.selected.len() / 2;
        let replan = plan_tsp.selected.get(half).map(|at| {
            let remaining: Vec<&HoleResult> = plan_tsp.selected[half + 1..].iter().rev().map(|s| plan_library.iter().find(|h| h.id == s.hole).expect("a planned hole")).collect();
            let started = Instant::now();
            let tour = make(remaining, SelectorKind::RoboTsp, None, Some(at.q.clone()), Some(at.hole.clone()));
            (at.hole.clone(), at.q.clone(), tour, started.elapsed().as_secs_f64())
        });
        if let Some((at, q, tour, seconds)) = &replan {
            note_problems(observer, "replan", tour);
            partial |= tour.partial() || !tour.valid;
            let mut doc = Plan::from_tour(tour, &record(SelectorKind::RoboTsp, Some(q.clone())), &[]);
            doc.replan = Some(ReplanInfo { at: at.clone(), replan_s: *seconds });
            doc.save(&out.join("plan_replan.json"))?;
            observer.note(&format!("at {at}, {} holes: {seconds:.3} s", tour.selected.len()));
        }
        stages.end();
        interrupted(stop, observer, out, "the libraries and the plans")?;

        // 6. results.json and the report.
        stages.begin("report");
        let fig6 = Comparison {
            omega: plan_omega,
            lambda,
            robotsp: TourMetrics::of(&plan_tsp),
            baseline: TourMetrics::of(&plan_base),
            trajectory_ratio: plan_tsp.trajectory_length / plan_base.trajectory_length,
            displacement_ratio: plan_tsp.mean_displacement / plan_base.mean_displacement,
        };
        let stage_times: Vec<(String, f64)> = stages.done.iter().filter(|s| s.0 != "report").cloned().collect();
        let responses = frequency_responses(cell, &plan_tsp, plan_omega, crate::ik::sensitivity_band(request.omega_band.max(other_band)));
        let report = Report {
            title: format!("rivet run — {} with {}", task.scene.name, task.robot.name),
            settings: vec![
                ("task".into(), task.source.clone()),
                ("robot".into(), format!("{} ({})", task.robot.name, task.robot.source)),
                ("scene".into(), format!("{} ({} holes)", task.scene.name, task.scene.holes.len())),
                ("M (configurations per hole)".into(), configs_per_hole.to_string()),
                ("ω (rad/s)".into(), omegas.iter().map(|w| omega_key(*w)).collect::<Vec<_>>().join(", ")),
                ("metric".into(), metric.name().into()),
                ("seed".into(), seed.to_string()),
                ("threads".into(), threads.to_string()),
                ("version".into(), env!("CARGO_PKG_VERSION").into()),
            ],
            holes,
            cells: &cells,
            robotsp: &plan_tsp,
            baseline: &plan_base,
            sweep: &rows,
            replan: replan.as_ref().map(|(at, _, tour, s)| (at.as_str(), tour.selected.len(), *s)),
            stages: &stage_times,
            paper: default_panel,
            timing: timing_figure.as_ref(),
            band: Some((request.omega_band, other_band, &band_cells)),
            responses: &responses,
            lambda_sweep: Some(&lambda_sweep),
        };
        let stage = report::draw::Stage::new(&task.robot, &task.scene).map_err(|e| Error::Failed(format!("{}: geometry for the pictures: {e}", task.source)))?;
        let pictures = pictures(&stage, cell, &plan_tsp);
        let animation = animation(&stage, &plan_tsp);
        interrupted(stop, observer, out, "the libraries and the plans")?;
        write(&out.join("report.html"), report::html(&report, &pictures, animation.as_ref()).as_bytes())?;
        stages.end();
        let results = StudyResults {
            software: Software { name: "rivet".into(), version: env!("CARGO_PKG_VERSION").into() },
            task: cell.library_settings(&request),
            seed,
            plan_seed,
            mode,
            order,
            quick: settings.quick,
            configs_per_hole,
            threads,
            table_one: table_rows(&cells, default_panel),
            table_one_band: Some(band_table.clone()),
            fig6,
            lambda_sweep: Some(lambda_sweep.clone()),
            fig7: rows,
            timing: timing_results,
            replan: replan.as_ref().map(|(at, _, tour, seconds)| ReplanSummary { at: at.clone(), remaining: tour.selected.len(), replan_s: *seconds, metrics: TourMetrics::of(tour) }),
            outputs: Outputs {
                libraries: library_files.into_iter().chain(band_files).collect(),
                plans: vec!["plan_robotsp.json".into(), "plan_baseline.json".into(), "plan_replan.json".into()],
                trajectory: "trajectory.csv".into(),
                trajectory_json: timed.as_ref().map(|_| "trajectory.json".into()),
                report: "report.html".into(),
            },
            stages: stages.done.iter().map(|(name, seconds)| StageTime { name: name.clone(), seconds: *seconds }).collect(),
            total_s: total.elapsed().as_secs_f64(),
        };
        let doc = serde_json::to_value(&results).expect("results serialise");
        write(&out.join("results.json"), crate::output::to_json_lines(&doc).as_bytes())?;
        Ok(Study { results, partial, out: out.to_path_buf() })
    }
}

fn note_problems(observer: &dyn Observer, name: &str, tour: &Tour) {
    for p in problems(tour) {
        observer.note(&format!("{name}: {p}"));
    }
}

/// On `stop`: what is complete is written; the study ends.
fn interrupted(stop: &AtomicBool, observer: &dyn Observer, out: &Path, kept: &str) -> Result<(), Error> {
    if stop.load(Ordering::SeqCst) {
        observer.note(&format!("interrupted: {kept} are saved in {}", out.display()));
        return Err(Error::Interrupted);
    }
    Ok(())
}

/// The holes an earlier study saved in `dir`: those in every ω's library, their solutions
/// joined, as one library of the request's settings. Each library must have been made for this
/// cell with these settings.
fn saved_library(cell: &Cell, dir: &Path, request: &OptimizeRequest) -> Result<Library, Error> {
    let resume = |e: Error| Error::Format(format!("resume: {e}"));
    let mut per_omega: Vec<Library> = Vec::new();
    for &omega in &request.omegas {
        let path = dir.join(library_file(omega));
        let library = Library::load(&path).map_err(resume)?;
        if let Some(differs) = library.settings.mismatch(&cell.task) {
            return Err(resume(Error::Format(format!("{}: {differs}", path.display()))));
        }
        let one = OptimizeRequest { omegas: vec![omega], ..request.clone() };
        if library.settings != cell.library_settings(&one) {
            return Err(resume(Error::Format(format!("{}: made with other settings (M, mode, seed, distinct or metric); resume needs the same", path.display()))));
        }
        per_omega.push(library);
    }
    let holes: Vec<HoleResult> = cell
        .task
        .scene
        .holes
        .iter()
        .filter_map(|hole| {
            let found: Vec<&HoleResult> = per_omega.iter().filter_map(|l| l.hole(&hole.id)).collect();
            if found.len() < per_omega.len() {
                return None;
            }
            let mut merged = found[0].clone();
            merged.solutions = found.iter().flat_map(|h| h.solutions.iter().cloned()).collect();
            Some(merged)
        })
        .collect();
    let mut library = Library::new(cell.library_settings(request), holes, 0.0, 1);
    library.file = Some(dir.to_path_buf());
    Ok(library)
}

/// The frequency response of the chosen configuration at the first hole of each group on the
/// tour: `d(ω')` from 0.5ω to 1.5ω, with the band `±b` marked.
fn frequency_responses(cell: &Cell, tour: &Tour, omega: f64, band: f64) -> Vec<report::ResponseFigure> {
    let model = cell.model_in_base();
    let robot = &cell.task.robot;
    let mut seen: Vec<&str> = Vec::new();
    let mut out = Vec::new();
    for s in &tour.selected {
        let Some(hole) = cell.task.scene.holes.iter().find(|h| h.id == s.hole) else { continue };
        if seen.contains(&hole.group.as_str()) {
            continue;
        }
        seen.push(hole.group.as_str());
        let omegas = crate::vibration::response_frequencies(robot, &model, &s.q, 0.5 * omega, 1.5 * omega, 1500);
        let d = crate::vibration::response_curve(robot, &model, &s.q, &omegas, model.metric);
        let worst = crate::vibration::band_value(robot, &model, &s.q, omega, band, model.metric).ok();
        out.push(report::ResponseFigure {
            hole: s.hole.clone(),
            group: hole.group.clone(),
            omega,
            band,
            points: omegas.into_iter().zip(d).collect(),
            d: s.d,
            worst: worst.map(|w| (w.worst_omega, w.value)),
        });
    }
    out
}

/// Views of the robot at the first hole of each group on the planned tour.
fn pictures(stage: &report::draw::Stage, cell: &Cell, tour: &Tour) -> Vec<Picture> {
    let configurations: Vec<Vec<f64>> = tour.selected.iter().map(|s| s.q.clone()).collect();
    let camera = view(stage, &configurations);
    let mut seen: Vec<&str> = Vec::new();
    let mut out = Vec::new();
    for s in &tour.selected {
        let Some(index) = cell.task.scene.holes.iter().position(|h| h.id == s.hole) else { continue };
        let group = cell.task.scene.holes[index].group.as_str();
        if seen.contains(&group) {
            continue;
        }
        seen.push(group);
        out.push(Picture {
            caption: format!("hole {} ({}), d = {:.3} mm", s.hole, if group.is_empty() { "no group" } else { group }, s.d * 1e3),
            svg: stage.picture(&camera, Some(&s.q), Some(index)),
            width: camera.width,
            height: camera.height,
        });
    }
    out
}

fn view(stage: &report::draw::Stage, configurations: &[Vec<f64>]) -> report::draw::Camera {
    report::draw::Camera::framing(nalgebra::Vector3::new(-1.0, -0.35, 0.7), &stage.frame_points(configurations), 560.0, 420.0)
}

/// Frames of the animation, evenly spaced along the planned path in joint space.
const FRAMES: usize = 90;

/// The planned path, resampled at `FRAMES + 1` evenly spaced points of its joint-space length.
fn animation(stage: &report::draw::Stage, tour: &Tour) -> Option<Animation> {
    if tour.path.len() < 2 {
        return None;
    }
    let lengths: Vec<f64> = tour.path.windows(2).map(|w| crate::ik::distance(&w[0], &w[1])).collect();
    let total: f64 = lengths.iter().sum();
    let (mut edge, mut before) = (0, 0.0);
    let mut frames = Vec::with_capacity(FRAMES + 1);
    for k in 0..=FRAMES {
        let s = total * k as f64 / FRAMES as f64;
        while edge + 1 < lengths.len() && before + lengths[edge] < s {
            before += lengths[edge];
            edge += 1;
        }
        let t = if lengths[edge] > 0.0 { ((s - before) / lengths[edge]).clamp(0.0, 1.0) } else { 0.0 };
        let (a, b) = (&tour.path[edge], &tour.path[edge + 1]);
        frames.push(a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect::<Vec<f64>>());
    }
    let camera = view(stage, &tour.selected.iter().map(|s| s.q.clone()).collect::<Vec<_>>());
    Some(Animation {
        background: stage.background(&camera),
        // Each frame drawn on its own (in parallel), in order.
        frames: {
            use rayon::prelude::*;
            frames.par_iter().map(|q| stage.robot_layer(&camera, q)).collect()
        },
        width: camera.width,
        height: camera.height,
    })
}
