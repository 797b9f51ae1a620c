//! `Cell`: the robot, the structure with its holes, the collision world, the vibration model
//! and every setting, and the stages called on it.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::library::{has_omega, Library, LibrarySettings};
use super::plan::{ordered, selector, unique_ids, visit_order, Plan, PlanSettingsRecord, ReplanInfo, StationVisit};
use super::shard::{HoleRange, HoleSelection};
use super::Error;
use crate::collision::{links_without_geometry, Clearance, CollisionWorld, ConfigurationCheck};
use crate::ik::{optimize_holes, optimize_holes_for, reachability, HoleResult, HoleStatus, Mode, Problem, RunSettings};
use crate::plan::{plan_tour, PlannerSettings, SegmentCache, SelectorKind, Tour, TourRequest};
use crate::sequence::EdgeCostKind;
use crate::task::{default_task, load_task_file, Order, Task};
use crate::vibration::{Metric, VibrationModel};

/// A riveting cell, ready for every stage.
pub struct Cell {
    pub task: Task,
    pub world: CollisionWorld,
    pub model: VibrationModel,
    /// Per `[[cell.station]]`, the cell with the robot's base at that station (its task without
    /// stations, this cell's collision world placed there); empty without stations.
    pub stations: Vec<Cell>,
    /// Per hole of the task, the index of its station.
    station_of: Vec<usize>,
}

/// One configuration against the structure and the robot itself.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckResult {
    pub check: ConfigurationCheck,
    pub clearance: Clearance,
}

impl CheckResult {
    pub fn valid(&self) -> bool {
        self.check.valid()
    }
}

/// What an optimisation is asked for; [`OptimizeRequest::of_task`] gives the task's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeRequest {
    /// M, ≥ 1.
    pub configs_per_hole: usize,
    pub mode: Mode,
    pub metric: Metric,
    /// `b` of the band metric, `0 ≤ b < 1` (0: `d` at ω).
    pub omega_band: f64,
    /// Faithful mode's After without the final projection (the authors' poses, with their
    /// pose error). Such a library is for Table I, not for planning.
    pub soft_poses: bool,
    /// rad: `d` is the largest over the hole's manifold within this distance (0: off).
    pub robust_radius: f64,
    pub seed: u64,
    /// rad/s, each > 0.
    pub omegas: Vec<f64>,
    /// A part of the task's holes (a shard); `None`: all.
    pub holes: Option<HoleSelection>,
}

impl OptimizeRequest {
    /// The task's M, mode, metric and seed; its ω, else 70 rad/s.
    pub fn of_task(task: &Task) -> OptimizeRequest {
        OptimizeRequest {
            configs_per_hole: task.optimize.configs_per_hole,
            mode: task.optimize.mode,
            metric: task.vibration.metric,
            omega_band: task.vibration.omega_band,
            soft_poses: false,
            robust_radius: task.optimize.robust_radius,
            seed: task.optimize.seed,
            omegas: task.omegas.clone().unwrap_or(vec![70.0]),
            holes: None,
        }
    }

    fn check(&self) -> Result<(), Error> {
        if self.configs_per_hole == 0 {
            return Err(Error::invalid("configs_per_hole", "expected at least 1, found 0"));
        }
        if self.soft_poses && self.mode != Mode::Faithful {
            return Err(Error::invalid("soft_poses", "soft poses are faithful mode's (the authors' Adam without the final projection): use mode faithful"));
        }
        crate::ik::check_radius(self.robust_radius).map_err(|m| Error::invalid("robust_radius", m))?;
        crate::vibration::check_band(self.omega_band).map_err(|m| Error::invalid("omega_band", m))?;
        if self.omegas.is_empty() {
            return Err(Error::invalid("omega", "expected at least one frequency"));
        }
        if let Some(w) = self.omegas.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return Err(Error::invalid("omega", format!("expected positive frequencies in rad/s, found {w}")));
        }
        Ok(())
    }
}

/// What a plan is asked for; [`PlanRequest::of_task`] gives the task's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanRequest {
    /// rad/s of the library's configurations to plan with.
    pub omega: f64,
    pub selector: SelectorKind,
    pub edge_cost: EdgeCostKind,
    /// ≥ 0.
    pub lambda: f64,
    pub order: Order,
    /// The robot's configuration before the first hole (layer 0 of the selection).
    pub start: Option<Vec<f64>>,
    pub seed: u64,
}

impl PlanRequest {
    /// The task's selector, edge cost, λ, order, start and seed; its first ω, else 70 rad/s.
    pub fn of_task(task: &Task) -> PlanRequest {
        PlanRequest {
            omega: task.omegas.as_ref().map(|w| w[0]).unwrap_or(70.0),
            selector: task.plan.selector,
            edge_cost: task.plan.edge_cost,
            lambda: task.plan.lambda,
            order: task.plan.order.clone(),
            start: task.plan.start.clone(),
            seed: task.plan.seed,
        }
    }
}

impl Cell {
    /// The cell of a task; the task's vibration settings resolved for its robot and its
    /// collision world built.
    pub fn new(task: Task) -> Result<Cell, Error> {
        let model = task.vibration.resolve(task.robot.dof()).map_err(|e| Error::Format(format!("{}: vibration.{e}", task.source)))?;
        let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).map_err(|e| Error::Failed(format!("{}: collision model: {e}", task.source)))?;
        let mut stations = Vec::with_capacity(task.cell.stations.len());
        for s in &task.cell.stations {
            let mut placed = task.clone();
            placed.scene.world_from_base = s.world_from_base;
            placed.cell.stations.clear();
            let world = world.placed_at(s.world_from_base);
            stations.push(Cell { task: placed, world, model: model.clone(), stations: Vec::new(), station_of: vec![0; task.scene.holes.len()] });
        }
        let station_of = task.station_of_holes();
        Ok(Cell { task, world, model, stations, station_of })
    }

    /// The cell hole `index` of the task is worked in: its station's, else this one.
    pub fn for_hole(&self, index: usize) -> &Cell {
        self.stations.get(self.station_of[index]).unwrap_or(self)
    }

    /// The cell of a task file.
    pub fn load(path: &Path) -> Result<Cell, Error> {
        Cell::new(load_task_file(path)?)
    }

    /// The embedded default: the Panda with its bucking bar before the 64-hole panel.
    pub fn embedded() -> Cell {
        Cell::new(default_task()).expect("the embedded task builds")
    }

    /// What deserves a word: the task's warnings, and links with mass but no collision
    /// geometry (never checked).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = self.task.warnings.clone();
        let missing = links_without_geometry(&self.task.robot);
        if !missing.is_empty() {
            out.push(format!("{}: links with mass but no collision geometry, never checked: {}", self.task.robot.source, missing.join(", ")));
        }
        out
    }

    /// A configuration against the joint limits, the structure and the robot itself, with its
    /// clearance (m) and closest pair.
    pub fn check(&self, q: &[f64]) -> Result<CheckResult, Error> {
        self.task.robot.check_configuration(q).map_err(|e| Error::invalid("q", e.to_string()))?;
        Ok(CheckResult { check: self.world.check(&self.task.robot, q), clearance: self.world.clearance(&self.task.robot, q) })
    }

    /// The vibration model with its force direction in the robot's base frame (as the
    /// optimisation evaluates `d`).
    pub fn model_in_base(&self) -> VibrationModel {
        self.model.in_base(&self.task.scene.world_from_base)
    }

    /// The library's settings for an optimisation of this cell.
    pub fn library_settings(&self, request: &OptimizeRequest) -> LibrarySettings {
        let mut settings = LibrarySettings::new(&self.task, &self.model, &run_settings(&self.task, request), request.metric, request.omega_band);
        let total = self.task.scene.holes.len();
        settings.shard = self.hole_range(request).ok().filter(|r| r.len() != total);
        settings
    }

    /// The holes `request` covers.
    pub fn hole_range(&self, request: &OptimizeRequest) -> Result<HoleRange, Error> {
        let total = self.task.scene.holes.len();
        match &request.holes {
            None => Ok(HoleRange { start: 0, end: total }),
            Some(selection) => selection.resolve(total),
        }
    }

    /// Vibration-optimal configurations for every hole, in parallel (in the ambient rayon pool;
    /// the result does not depend on its size). `resume`: a library of an interrupted run with
    /// the same settings, whose holes are kept. `progress(done, total)` is told of every hole;
    /// `stop` keeps holes not yet begun from beginning: the library then holds fewer holes
    /// than the task (see [`Cell::missing_holes`]).
    pub fn optimize(&self, request: &OptimizeRequest, resume: Option<&Library>, progress: &(dyn Fn(usize, usize) + Sync), stop: &AtomicBool) -> Result<Library, Error> {
        request.check()?;
        let range = self.hole_range(request)?;
        let settings = self.library_settings(request);
        let known = match resume {
            None => vec![None; self.task.scene.holes.len()],
            Some(library) => self.resumable(library, &settings)?,
        };
        let run = run_settings(&self.task, request);
        let problems: Vec<Problem> = self.placements().iter().map(|c| c.problem(request)).collect();
        let total = range.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let started = Instant::now();
        let holes = &self.task.scene.holes[range.start..range.end];
        let results = optimize_holes(&|k| &problems[self.station_of[k]], holes, range.start, &run, &|i| known[range.start + i].clone(), stop, &|_| {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(n, total);
        });
        let holes: Vec<HoleResult> = results.into_iter().flatten().collect();
        Ok(Library::new(settings, holes, started.elapsed().as_secs_f64(), rayon::current_num_threads()))
    }

    /// [`Cell::optimize`] of `request` and of the same request with each band of `bands`, the
    /// holes' Before population and cover drawn once: the libraries, in that order, are those
    /// the separate optimisations give (timings aside).
    pub fn optimize_bands(&self, request: &OptimizeRequest, bands: &[f64], progress: &(dyn Fn(usize, usize) + Sync), stop: &AtomicBool) -> Result<Vec<Library>, Error> {
        let requests: Vec<OptimizeRequest> = std::iter::once(request.clone()).chain(bands.iter().map(|&b| OptimizeRequest { omega_band: b, ..request.clone() })).collect();
        for r in &requests {
            r.check()?;
        }
        let range = self.hole_range(request)?;
        let run = run_settings(&self.task, request);
        let placements = self.placements();
        let problems: Vec<Vec<Problem>> = placements.iter().map(|c| requests.iter().map(|r| c.problem(r)).collect()).collect();
        let refs: Vec<Vec<&Problem>> = problems.iter().map(|p| p.iter().collect()).collect();
        let total = range.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let started = Instant::now();
        let results = optimize_holes_for(&|k| &refs[self.station_of[k]], &self.task.scene.holes[range.start..range.end], range.start, &run, stop, &|_| {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(n, total);
        });
        let seconds = started.elapsed().as_secs_f64();
        let finished: Vec<Vec<HoleResult>> = results.into_iter().flatten().collect();
        Ok(requests
            .iter()
            .enumerate()
            .map(|(k, r)| Library::new(self.library_settings(r), finished.iter().map(|per| per[k].clone()).collect(), seconds, rayon::current_num_threads()))
            .collect())
    }

    /// The cell of the station named `name` (`Error::Invalid` on `station` naming the others).
    pub fn station(&self, name: &str) -> Result<&Cell, Error> {
        let k = self.task.station_index(name).map_err(|m| Error::invalid("station", m))?;
        Ok(&self.stations[k])
    }

    /// The reachability pre-check of every hole from where it is worked (its station's base), in
    /// parallel; each hole its own stream (the result does not depend on the thread count).
    pub fn reachability_of_holes(&self, starts: usize) -> Vec<crate::ik::Reachability> {
        use rayon::prelude::*;
        let task = &self.task;
        task.scene
            .holes
            .par_iter()
            .enumerate()
            .map(|(i, h)| {
                let at = self.for_hole(i);
                reachability(&task.robot, &at.world, &at.task.scene.world_from_base, h, task.collision.rivet_tail, starts, task.optimize.seed, i as u64)
            })
            .collect()
    }

    /// The cells holes are worked in: one per station, else this one.
    fn placements(&self) -> Vec<&Cell> {
        if self.stations.is_empty() { vec![self] } else { self.stations.iter().collect() }
    }

    /// The optimisation problem of `request`: this cell's robot, world and task with the
    /// request's measure of `d` (metric, band, robust radius).
    fn problem(&self, request: &OptimizeRequest) -> Problem<'_> {
        let mut problem = Problem::new(&self.task.robot, &self.world, self.task.scene.world_from_base, &self.model, request.metric, request.omega_band, self.task.collision.rivet_tail);
        problem.robust_radius = request.robust_radius;
        problem
    }

    /// The holes of an earlier library of the same settings, by the task's hole index.
    fn resumable(&self, library: &Library, settings: &LibrarySettings) -> Result<Vec<Option<HoleResult>>, Error> {
        let file = library.name();
        if let Some(differs) = library.settings.mismatch(&self.task) {
            return Err(Error::Format(format!("{file}: {differs}: resume needs the same task and settings")));
        }
        if &library.settings != settings {
            return Err(Error::Format(format!("{file}: the library was made with other settings or another task; resume needs the same task, M, mode, metric, seed and ω")));
        }
        let ids = &settings.hole_ids;
        let mut known = vec![None; ids.len()];
        for (i, hole) in library.holes.iter().enumerate() {
            let index = ids.iter().position(|id| id == &hole.id).ok_or_else(|| Error::Format(format!("{file}: holes[{i}]: unknown hole id `{}`", hole.id)))?;
            known[index] = Some(hole.clone());
        }
        Ok(known)
    }

    /// The holes of the library's range (all the task's, or its shard's) that it does not
    /// hold (an interrupted optimisation).
    pub fn missing_holes(&self, library: &Library) -> Vec<String> {
        let range = library.range();
        let holes = self.task.scene.holes.get(range.start..range.end).unwrap_or(&self.task.scene.holes);
        holes.iter().filter(|h| library.hole(&h.id).is_none()).map(|h| h.id.clone()).collect()
    }

    /// The library's holes without any configuration, each with its reason and the
    /// reachability pre-check's explanation (`starts` seeded projections).
    pub fn explain_unreachable(&self, library: &Library, starts: usize) -> Vec<(String, String)> {
        library
            .holes
            .iter()
            .filter(|h| h.status != HoleStatus::Ok)
            .map(|h| {
                let (index, hole) = self.task.scene.holes.iter().enumerate().find(|(_, x)| x.id == h.id).expect("a hole of the task");
                let at = self.for_hole(index);
                let reach = reachability(&self.task.robot, &at.world, &at.task.scene.world_from_base, hole, self.task.collision.rivet_tail, starts, library.settings.optimize.seed, index as u64);
                (h.id.clone(), format!("{}: {}; pre-check: {}", h.status.name(), h.reason, reach.explanation()))
            })
            .collect()
    }

    /// Planner settings; hubs: the start configuration, and the SRDF's group state named by
    /// `[plan] hub_state` (the embedded Panda's `ready` pose: retracted, clear of the panel).
    pub fn planner(&self, start: Option<&[f64]>) -> PlannerSettings {
        let mut hubs: Vec<Vec<f64>> = start.into_iter().map(<[f64]>::to_vec).collect();
        hubs.extend(self.task.plan.hub.clone());
        PlannerSettings {
            time_budget: self.task.plan.segment_time_budget,
            iterations: self.task.plan.iterations.unwrap_or(PlannerSettings::default().iterations),
            hubs,
            ..Default::default()
        }
    }

    /// Where a tour from `start` ends: back at it with `[plan] return`.
    pub fn finish(&self, start: Option<&[f64]>) -> Option<Vec<f64>> {
        start.filter(|_| self.task.plan.return_to_start).map(<[f64]>::to_vec)
    }

    /// The visiting order of `request` over the library's holes.
    pub fn visit_order(&self, library: &Library, order: &Order, start: Option<&[f64]>) -> Vec<String> {
        visit_order(&self.task, &library.holes, order, start)
    }

    /// A start configuration within the limits and free (`Error::Invalid` on `start`).
    pub(crate) fn check_start(&self, start: &[f64]) -> Result<(), Error> {
        self.task.robot.check_configuration(start).map_err(|e| Error::invalid("start", e.to_string()))?;
        if !self.world.is_valid(&self.task.robot, start) {
            return Err(Error::invalid("start", "the start configuration is in collision or outside the joint limits"));
        }
        Ok(())
    }

    /// The tour through `holes` (in visiting order, each with configurations at the record's
    /// ω) with the settings of `record`: selector, edge cost, λ, seed, standoff, start and
    /// finish. `start_hole`: the hole the start configuration is in contact with; the planner's
    /// hubs are those of [`Cell::planner`] for `hub`.
    pub fn tour(&self, record: &PlanSettingsRecord, holes: Vec<&HoleResult>, start_hole: Option<String>, hub: Option<&[f64]>, cache: Option<&SegmentCache>, stop: Option<&AtomicBool>) -> Tour {
        plan_tour(
            &self.task.robot,
            &self.world,
            &TourRequest {
                holes,
                omega_key: crate::ik::omega_key(record.omega),
                selector: selector(record.selector, record.edge_cost, record.lambda),
                start: record.start.clone(),
                start_hole,
                finish: record.finish.clone(),
                standoff: record.standoff,
                planner: self.planner(hub),
                seed: record.seed,
                cache,
                stop,
            },
        )
    }

    /// Order, configuration per hole and collision-free motion through them, at one ω of a
    /// library made for this cell. Holes without configurations at ω are left out (listed in
    /// the plan's `skipped` with the holes none of whose configurations can be approached).
    pub fn plan(&self, library: &Library, request: &PlanRequest, cache: Option<&SegmentCache>, stop: Option<&AtomicBool>) -> Result<Plan, Error> {
        Ok(self.plan_with_tour(library, request, cache, stop)?.0)
    }

    /// [`Cell::plan`], with the tour it was made from.
    pub fn plan_with_tour(&self, library: &Library, request: &PlanRequest, cache: Option<&SegmentCache>, stop: Option<&AtomicBool>) -> Result<(Plan, Tour), Error> {
        library.check_against(&self.task)?;
        if !(request.omega.is_finite() && request.omega > 0.0) {
            return Err(Error::invalid("omega", format!("expected a positive frequency in rad/s, found {}", request.omega)));
        }
        if !(request.lambda.is_finite() && request.lambda >= 0.0) {
            return Err(Error::invalid("lambda", format!("expected a finite number ≥ 0, found {}", request.lambda)));
        }
        if !has_omega(&library.holes, request.omega) {
            return Err(Error::Format(format!("{}: no configurations at ω = {} rad/s", library.name(), crate::ik::omega_key(request.omega))));
        }
        if let Order::Ids(ids) = &request.order {
            unique_ids("order", ids)?;
        }
        if !self.stations.is_empty() {
            return self.plan_stations(library, request, stop);
        }
        if let Some(q) = &request.start {
            self.check_start(q)?;
        }
        let ids = self.visit_order(library, &request.order, request.start.as_deref());
        let (visit, skipped) = ordered(&library.holes, &ids, request.omega)?;
        let finish = self.finish(request.start.as_deref());
        let record = self.record(request, request.start.clone(), finish);
        let tour = self.tour(&record, visit, None, request.start.as_deref(), cache, stop);
        Ok((Plan::from_tour(&tour, &record, &skipped), tour))
    }

    /// The settings `request` plans with in this cell, from `start` to `finish`.
    fn record(&self, request: &PlanRequest, start: Option<Vec<f64>>, finish: Option<Vec<f64>>) -> PlanSettingsRecord {
        PlanSettingsRecord {
            selector: request.selector,
            edge_cost: request.edge_cost,
            lambda: request.lambda,
            omega: request.omega,
            seed: request.seed,
            standoff: self.task.cell.standoff,
            task: self.task.source.clone(),
            start,
            finish,
        }
    }

    /// [`Cell::plan_with_tour`] of a task with stations: station by station in the task's
    /// order, each station's holes in the requested order (the TSP's within the station), from
    /// the start (else the hub state) back to it, planned in the station's cell; the base is
    /// moved between stations with the arm there. No segment cache: a motion free at one
    /// station need not be at another.
    fn plan_stations(&self, library: &Library, request: &PlanRequest, stop: Option<&AtomicBool>) -> Result<(Plan, Tour), Error> {
        let start = match (&request.start, &self.task.plan.hub) {
            (Some(q), _) | (None, Some(q)) => q.clone(),
            (None, None) => {
                return Err(Error::invalid(
                    "start",
                    "a task with stations needs a start configuration (`[plan] start`, --start) or an SRDF hub state (`[plan] hub_state`): the arm waits in it while the base moves between stations",
                ))
            }
        };
        for (station, cell) in self.task.cell.stations.iter().zip(&self.stations) {
            cell.check_start(&start).map_err(|e| match e {
                Error::Invalid { field, message } => Error::Invalid { field, message: format!("at {}: {message}", station.name) },
                other => other,
            })?;
        }
        let index: std::collections::HashMap<&str, usize> = self.task.scene.holes.iter().enumerate().map(|(i, h)| (h.id.as_str(), i)).collect();
        if let Order::Ids(ids) = &request.order {
            if let Some(id) = ids.iter().find(|id| !index.contains_key(id.as_str()) || library.hole(id).is_none()) {
                return Err(Error::invalid("order", format!("unknown hole id `{id}`")));
            }
        }
        let in_library: std::collections::HashSet<&str> = library.holes.iter().map(|h| h.id.as_str()).collect();
        let record = self.record(request, Some(start.clone()), Some(start.clone()));
        let mut parts = Vec::with_capacity(self.stations.len());
        let mut skipped = Vec::new();
        for (k, cell) in self.stations.iter().enumerate() {
            let here = |id: &str| index.get(id).is_some_and(|&i| self.station_of[i] == k) && in_library.contains(id);
            let ids = match &request.order {
                Order::Ids(ids) => ids.iter().filter(|id| here(id)).cloned().collect(),
                order => super::plan::visit_order_among(&cell.task, &here, order, Some(&start)),
            };
            let (visit, left_out) = ordered(&library.holes, &ids, request.omega)?;
            skipped.extend(left_out);
            parts.push(StationPart { station: k, holes: visit, start: start.clone(), start_hole: None });
        }
        let (tour, visits) = self.tour_stations(&record, parts, stop);
        let mut plan = Plan::from_tour(&tour, &record, &skipped);
        plan.stations = visits;
        Ok((plan, tour))
    }

    /// The tours of `parts`, one station after the other, each in its station's cell from its
    /// part's start to `record.finish`, joined; with each part's place in the whole.
    fn tour_stations(&self, record: &PlanSettingsRecord, parts: Vec<StationPart>, stop: Option<&AtomicBool>) -> (Tour, Vec<StationVisit>) {
        use rayon::prelude::*;
        // The stations' tours are independent: planned side by side, joined in order.
        let planned: Vec<(usize, Tour)> = parts
            .into_par_iter()
            .map(|part| {
                let here = PlanSettingsRecord { start: Some(part.start.clone()), ..record.clone() };
                (part.station, self.stations[part.station].tour(&here, part.holes, part.start_hole, Some(&part.start), None, stop))
            })
            .collect();
        let mut tours = Vec::with_capacity(planned.len());
        let mut visits = Vec::with_capacity(planned.len());
        let (mut segments, mut waypoints) = (0, 0);
        for (station, tour) in planned {
            visits.push(StationVisit {
                station: self.task.cell.stations[station].name.clone(),
                order: tour.selected.iter().map(|s| s.hole.clone()).collect(),
                first_segment: segments,
                segments: tour.segments.len(),
                first_waypoint: waypoints,
                waypoints: tour.path.len(),
            });
            segments += tour.segments.len();
            waypoints += tour.path.len();
            tours.push(tour);
        }
        (Tour::joined(tours), visits)
    }

    /// The remaining holes replanned from hole `at` of `plan` (the robot in contact there, at
    /// the plan's configuration), in the operator's new `order` (without `at`, without holes
    /// visited before it), with the plan's settings.
    pub fn replan(&self, plan: &Plan, library: &Library, at: &str, order: &[String], stop: Option<&AtomicBool>) -> Result<Plan, Error> {
        Ok(self.replan_with_tour(plan, library, at, order, stop)?.0)
    }

    /// [`Cell::replan`], with the tour it was made from.
    pub fn replan_with_tour(&self, plan: &Plan, library: &Library, at: &str, order: &[String], stop: Option<&AtomicBool>) -> Result<(Plan, Tour), Error> {
        let started = Instant::now();
        library.check_against(&self.task)?;
        let done_count = plan.order.iter().position(|id| id == at).ok_or_else(|| Error::invalid("at", format!("hole `{at}` is not in the plan")))?;
        let q = &plan.selected.iter().find(|s| s.hole == at).ok_or_else(|| Error::Format(format!("the plan: selected: no entry for hole `{at}` of its order")))?.q;
        self.task.robot.check_configuration(q).map_err(|e| Error::Format(format!("the plan: selected `{at}`.q: {e}")))?;
        if let Some(finish) = &plan.finish {
            self.task.robot.check_within_limits(finish).map_err(|e| Error::Format(format!("the plan: finish: {e}")))?;
        }
        unique_ids("order", order)?;
        if order.iter().any(|id| id == at) {
            return Err(Error::invalid("order", format!("lists the at hole `{at}`; give the remaining holes only")));
        }
        if let Some(done) = order.iter().find(|id| plan.order[..done_count].contains(id)) {
            return Err(Error::invalid("order", format!("hole `{done}` was visited before `{at}` in the plan: give the remaining holes only")));
        }
        let record = PlanSettingsRecord {
            selector: plan.selector,
            edge_cost: plan.edge_cost,
            lambda: plan.lambda,
            omega: plan.omega,
            seed: plan.seed,
            standoff: plan.standoff,
            task: self.task.source.clone(),
            start: Some(q.clone()),
            finish: plan.finish.clone(),
        };
        let (tour, skipped, visits) = if self.stations.is_empty() {
            let (visit, skipped) = ordered(&library.holes, order, plan.omega)?;
            (self.tour(&record, visit, Some(at.to_string()), Some(q), None, stop), skipped, Vec::new())
        } else {
            self.replan_stations(plan, library, at, q, order, &record, stop)?
        };
        let mut out = Plan::from_tour(&tour, &record, &skipped);
        out.stations = visits;
        out.replan = Some(ReplanInfo { at: at.to_string(), replan_s: started.elapsed().as_secs_f64() });
        Ok((out, tour))
    }
}

/// One station's part of a tour: its holes in order, where it starts, and the hole that start is
/// in contact with.
struct StationPart<'a> {
    station: usize,
    holes: Vec<&'a HoleResult>,
    start: Vec<f64>,
    start_hole: Option<String>,
}

impl Cell {
    /// [`Cell::replan_with_tour`] of a task with stations: the rest of `at`'s station from the
    /// contact at `at` back to the plan's start, then each station of the remaining holes (in
    /// the order they first come in `order`) from the start back to it.
    #[allow(clippy::too_many_arguments)]
    fn replan_stations(&self, plan: &Plan, library: &Library, at: &str, q: &[f64], order: &[String], record: &PlanSettingsRecord, stop: Option<&AtomicBool>) -> Result<(Tour, Vec<String>, Vec<StationVisit>), Error> {
        let travel = plan.finish.clone().ok_or_else(|| Error::Format("the plan: finish: a plan of stations ends back at its start, and this one has none".into()))?;
        let index: std::collections::HashMap<&str, usize> = self.task.scene.holes.iter().enumerate().map(|(i, h)| (h.id.as_str(), self.station_of[i])).collect();
        let station_of = |id: &str| index.get(id).copied();
        let first = station_of(at).ok_or_else(|| Error::invalid("at", format!("unknown hole id `{at}`")))?;
        let mut stations = vec![first];
        for id in order {
            let k = station_of(id).ok_or_else(|| Error::invalid("order", format!("unknown hole id `{id}`")))?;
            if !stations.contains(&k) {
                stations.push(k);
            }
        }
        let mut parts = Vec::with_capacity(stations.len());
        let mut skipped = Vec::new();
        for (n, &k) in stations.iter().enumerate() {
            let ids: Vec<String> = order.iter().filter(|id| station_of(id) == Some(k)).cloned().collect();
            let (visit, left_out) = ordered(&library.holes, &ids, record.omega)?;
            skipped.extend(left_out);
            let (start, start_hole) = if n == 0 { (q.to_vec(), Some(at.to_string())) } else { (travel.clone(), None) };
            parts.push(StationPart { station: k, holes: visit, start, start_hole });
        }
        let (tour, visits) = self.tour_stations(record, parts, stop);
        Ok((tour, skipped, visits))
    }
}

/// The optimiser's settings of a request on a task.
fn run_settings(task: &Task, request: &OptimizeRequest) -> RunSettings {
    RunSettings {
        configs_per_hole: request.configs_per_hole,
        mode: request.mode,
        seed: request.seed,
        distinct: task.optimize.distinct,
        omegas: request.omegas.clone(),
        starts_per_config: 30,
        soft_poses: request.soft_poses,
        robust_radius: request.robust_radius,
    }
}
