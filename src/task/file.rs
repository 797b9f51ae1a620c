//! The TOML task file.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::holes::load_holes_csv;
use super::scene::{load_scene_file, panel64, pose_si, RawPose, Scene};
use crate::math::Pose;
use super::TaskError;
use crate::collision::CollisionSettings;
use crate::ik::Mode;
use crate::model::{load_urdf_file, panda, Robot, PANDA_TIP};
use crate::plan::SelectorKind;
use crate::sequence::EdgeCostKind;
use crate::vibration::{Gains, Metric, VibrationSettings};

/// The embedded default task: the Panda with bar and the 64-hole panel.
pub const DEFAULT_TASK_TOML: &str = r#"# The default task: the embedded Panda with bucking bar and the embedded 64-hole panel.
tip = "bar_tip"

[collision]
# panda_link1 stands on the floor's plane (scenes/README.md: it is exempt).
ignore_pairs = [["panda_link1", "floor"]]
"#;

/// A resolved task: everything read, checked and defaulted.
#[derive(Clone, Debug)]
pub struct Task {
    /// The task file, or `embedded:default`.
    pub source: String,
    pub robot: Robot,
    pub scene: Scene,
    pub vibration: VibrationSettings,
    /// `[vibration] omegas`, when the task names them (each command has its own default).
    pub omegas: Option<Vec<f64>>,
    pub optimize: OptimizeSettings,
    pub collision: CollisionSettings,
    pub plan: PlanSettings,
    pub cell: CellSettings,
    pub limits: LimitSettings,
    pub timing: TimingSettings,
    /// What was read but deserves a word (e.g. a deprecated field), each naming file and field.
    pub warnings: Vec<String>,
}

/// `[cell]`: how the robot visits a hole.
#[derive(Clone, Debug, PartialEq)]
pub struct CellSettings {
    /// m beyond the rivet's tail, on the hole's axis, where every visit starts and ends: the
    /// joint-space motions join these standoff poses, and a straight line along the axis leads
    /// to contact and back. Default 0.02.
    pub standoff: f64,
    /// m/s of the tip along the hole's axis, in and out. Default 0.05.
    pub approach_speed: f64,
    /// s in contact at each hole (the riveting). Default 2.
    pub dwell_s: f64,
    /// `[[cell.station]]`: where the robot's base stands for each cluster of holes (on a track,
    /// a mobile base). Empty: the scene's `robot_base` for every hole.
    pub stations: Vec<Station>,
}

impl Default for CellSettings {
    fn default() -> Self {
        CellSettings { standoff: 0.02, approach_speed: 0.05, dwell_s: 2.0, stations: Vec::new() }
    }
}

/// One base placement and the holes worked from it. The stations partition the task's holes;
/// the tour works them station by station, in the file's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    /// `name`, default `station <k>` (from 1).
    pub name: String,
    /// `base`: where the robot's root link stands in the world (as the scene's `robot_base`,
    /// in m and rad).
    pub world_from_base: Pose,
    /// `holes`: indices into the task's holes, in the task's order.
    pub holes: Vec<usize>,
}

impl Task {
    /// Per hole of the task, the index of its station (all 0 without stations).
    pub fn station_of_holes(&self) -> Vec<usize> {
        let mut of = vec![0; self.scene.holes.len()];
        for (k, s) in self.cell.stations.iter().enumerate() {
            for &i in &s.holes {
                of[i] = k;
            }
        }
        of
    }

    /// The index of the station named `name`, else a message naming the task's stations.
    pub fn station_index(&self, name: &str) -> Result<usize, String> {
        self.cell.stations.iter().position(|s| s.name == name).ok_or_else(|| {
            let names: Vec<String> = self.cell.stations.iter().map(|s| format!("`{}`", s.name)).collect();
            let known = if names.is_empty() { "the task has no stations".to_string() } else { format!("the task's stations are {}", names.join(", ")) };
            format!("no station named `{name}`: {known}")
        })
    }

    /// Where the robot's base stands for hole `index`: its station's base, else the scene's.
    pub fn base_of_hole(&self, index: usize) -> Pose {
        match self.cell.stations.iter().find(|s| s.holes.contains(&index)) {
            Some(s) => s.world_from_base,
            None => self.scene.world_from_base,
        }
    }
}

/// One value for every joint, or one per joint.
#[derive(Clone, Debug, PartialEq)]
pub enum JointValues {
    All(f64),
    Each(Vec<f64>),
}

impl JointValues {
    pub fn values(&self, dof: usize) -> Vec<f64> {
        match self {
            JointValues::All(v) => vec![*v; dof],
            JointValues::Each(v) => v.clone(),
        }
    }
}

/// `[limits]`: joint limits of timed trajectories; absent values come from the URDF
/// (velocity) or, for the embedded Panda, Franka's published values. `scale` multiplies all
/// three. Default scale 0.9.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitSettings {
    pub velocity: Option<JointValues>,
    pub acceleration: Option<JointValues>,
    pub jerk: Option<JointValues>,
    pub scale: f64,
}

impl Default for LimitSettings {
    fn default() -> Self {
        LimitSettings { velocity: None, acceleration: None, jerk: None, scale: 0.9 }
    }
}

/// `[timing]`.
#[derive(Clone, Debug, PartialEq)]
pub struct TimingSettings {
    /// rad (joint space): how far a blend may leave the checked path at a corner. Default 0.02.
    pub blend_deviation: f64,
}

impl Default for TimingSettings {
    fn default() -> Self {
        TimingSettings { blend_deviation: 0.02 }
    }
}

/// `[optimize]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSettings {
    /// M, configurations kept per hole. Default 500.
    pub configs_per_hole: usize,
    /// `fast` (default) or `faithful`.
    pub mode: Mode,
    /// Default 0.
    pub seed: u64,
    /// Joint-space distance (rad) below which two configurations are the same. Default 0.1.
    pub distinct: f64,
    /// rad: `d` is the largest over the hole's manifold within this distance (0: at the
    /// configuration itself). Default 0.
    pub robust_radius: f64,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        OptimizeSettings { configs_per_hole: 500, mode: Mode::Fast, seed: 0, distinct: 0.1, robust_radius: 0.0 }
    }
}

/// `[plan]`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanSettings {
    /// `robotsp` (default) or `min-displacement`.
    pub selector: SelectorKind,
    /// Default 10.
    pub lambda: f64,
    /// `task` (default), `tsp`, or hole ids.
    pub order: Order,
    /// `paper` (default) or `authors`.
    pub edge_cost: EdgeCostKind,
    pub seed: u64,
    pub start: Option<Vec<f64>>,
    /// s per segment; default 5.
    pub segment_time_budget: f64,
    pub iterations: Option<usize>,
    /// `[plan] return`: with a start configuration, the tour ends back at it. Default true.
    pub return_to_start: bool,
    /// `[plan] hub_state`: the SRDF `group_state` the planner uses as its hub (default `ready`
    /// when the SRDF has one; `none`: no hub but the start).
    pub hub_state: Option<String>,
    /// That state's configuration, resolved against the robot.
    pub hub: Option<Vec<f64>>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Order {
    Task,
    Tsp,
    Ids(Vec<String>),
}

impl Default for PlanSettings {
    fn default() -> Self {
        PlanSettings {
            selector: SelectorKind::RoboTsp,
            lambda: 10.0,
            order: Order::Task,
            edge_cost: EdgeCostKind::Paper,
            seed: 0,
            start: None,
            segment_time_budget: 5.0,
            iterations: None,
            return_to_start: true,
            hub_state: None,
            hub: None,
        }
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawTask {
    robot: Option<String>,
    srdf: Option<String>,
    tip: Option<String>,
    scene: Option<String>,
    holes: Option<String>,
    #[serde(default)]
    vibration: RawVibration,
    #[serde(default)]
    optimize: RawOptimize,
    #[serde(default)]
    collision: RawCollision,
    #[serde(default)]
    plan: RawPlan,
    #[serde(default)]
    cell: RawCell,
    #[serde(default)]
    limits: RawLimits,
    #[serde(default)]
    timing: RawTiming,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCell {
    standoff: Option<f64>,
    approach_speed: Option<f64>,
    dwell_s: Option<f64>,
    #[serde(default)]
    station: Vec<RawStation>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStation {
    name: Option<String>,
    base: Option<RawPose>,
    holes: Option<Vec<String>>,
}

/// `[[cell.station]]`: each named, placed and with holes of the scene, every hole in exactly one.
fn stations(raw: &[RawStation], scene: &Scene) -> Result<Vec<Station>, (String, String)> {
    let mut owner: Vec<Option<usize>> = vec![None; scene.holes.len()];
    let mut out: Vec<Station> = Vec::new();
    for (k, r) in raw.iter().enumerate() {
        let at = format!("cell.station[{k}]");
        let name = r.name.clone().unwrap_or_else(|| format!("station {}", k + 1));
        if let Some(j) = out.iter().position(|s| s.name == name) {
            return Err((format!("{at}.name"), format!("`{name}` is also the name of cell.station[{j}]")));
        }
        let base = r.base.as_ref().ok_or_else(|| (format!("{at}.base"), "missing: expected the base's pose, e.g. base = { position = [x, y, z], rpy = [r, p, y] } (m, rad)".to_string()))?;
        let world_from_base = pose_si(base, &format!("{at}.base"))?;
        let ids = r.holes.as_ref().ok_or_else(|| (format!("{at}.holes"), "missing: expected the ids of the holes worked from this station".to_string()))?;
        if ids.is_empty() {
            return Err((format!("{at}.holes"), "expected at least one hole id, found none".into()));
        }
        let mut holes = Vec::with_capacity(ids.len());
        for (j, id) in ids.iter().enumerate() {
            let i = scene.holes.iter().position(|h| &h.id == id).ok_or_else(|| (format!("{at}.holes[{j}]"), format!("unknown hole id `{id}` (not in the scene `{}`)", scene.source)))?;
            if let Some(other) = owner[i] {
                let place = if other == k { "earlier in this station".to_string() } else { format!("in cell.station[{other}]") };
                return Err((format!("{at}.holes[{j}]"), format!("hole `{id}` is also {place}: each hole belongs to one station")));
            }
            owner[i] = Some(k);
            holes.push(i);
        }
        holes.sort_unstable();
        out.push(Station { name, world_from_base, holes });
    }
    if !out.is_empty() {
        let missing: Vec<&str> = scene.holes.iter().zip(&owner).filter(|(_, o)| o.is_none()).map(|(h, _)| h.id.as_str()).collect();
        if let Some(first) = missing.first() {
            let more = if missing.len() > 1 { format!(" and {} more", missing.len() - 1) } else { String::new() };
            return Err(("cell.station".into(), format!("hole `{first}`{more} in no station: with stations, every hole of the task belongs to one")));
        }
    }
    Ok(out)
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    velocity: Option<NumberOrList>,
    acceleration: Option<NumberOrList>,
    jerk: Option<NumberOrList>,
    scale: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawTiming {
    blend_deviation: Option<f64>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum NumberOrList {
    Number(f64),
    List(Vec<f64>),
}

#[derive(Deserialize)]
#[serde(untagged)]
enum OrderSpec {
    Name(String),
    Ids(Vec<String>),
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawVibration {
    stiffness: Option<NumberOrList>,
    damping: Option<NumberOrList>,
    amplitude: Option<f64>,
    duty: Option<f64>,
    harmonics: Option<usize>,
    rows: Option<usize>,
    metric: Option<String>,
    omegas: Option<Vec<f64>>,
    force_direction: Option<[f64; 3]>,
    omega_band: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOptimize {
    configs_per_hole: Option<usize>,
    mode: Option<String>,
    seed: Option<u64>,
    distinct: Option<f64>,
    robust_radius: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCollision {
    rivet_tail: Option<f64>,
    /// The earlier name of `rivet_tail` (read as it, with a warning).
    tip_allowance: Option<f64>,
    margin: Option<f64>,
    ignore_pairs: Option<Vec<[String; 2]>>,
    motion_resolution: Option<f64>,
    allow_missing: Option<bool>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlan {
    selector: Option<String>,
    lambda: Option<f64>,
    order: Option<OrderSpec>,
    edge_cost: Option<String>,
    seed: Option<u64>,
    start: Option<Vec<f64>>,
    segment_time_budget: Option<f64>,
    iterations: Option<usize>,
    #[serde(rename = "return")]
    return_to_start: Option<bool>,
    hub_state: Option<String>,
}

/// Holes the robot cannot possibly work: farther from its base than its reach (millimetres
/// read as metres?); or normals that point away from the base (signs flipped: the bar would come
/// through the structure): one within 25° of straight away, or most of them facing away.
/// With stations, each hole against its station's base.
fn check_holes_against_robot(robot: &Robot, scene: &Scene, stations: &[Station]) -> Result<(), (String, String)> {
    let mut bases = vec![(scene.world_from_base.translation, String::new()); scene.holes.len()];
    for s in stations {
        for &i in &s.holes {
            bases[i] = (s.world_from_base.translation, format!(" at {}", s.name));
        }
    }
    let reach = robot.reach();
    let facing = |i: usize, h: &crate::task::Hole| {
        let to_base = bases[i].0 - h.position;
        if to_base.norm() > 0.0 { h.normal.dot(&to_base) / to_base.norm() } else { 1.0 }
    };
    for (i, h) in scene.holes.iter().enumerate() {
        let (base, station) = &bases[i];
        let distance = (base - h.position).norm();
        if distance > reach {
            let hint = if stations.is_empty() { "are the holes in millimetres?" } else { "is the hole in the right station, the base where it should be (or the holes in millimetres)?" };
            return Err((format!("holes: hole {}", h.id), format!("{distance:.3} m from the robot's base{station}; the arm reaches at most {reach:.3} m: {hint}")));
        }
    }
    let away: Vec<&crate::task::Hole> = scene.holes.iter().enumerate().filter(|(i, h)| facing(*i, h) < 0.0).map(|(_, h)| h).collect();
    let straight_away = scene.holes.iter().enumerate().find(|(i, h)| facing(*i, h) < -(25f64.to_radians().cos())).map(|(_, h)| h);
    if let Some(h) = straight_away.or_else(|| (2 * away.len() > scene.holes.len()).then(|| away[0])) {
        return Err((
            format!("holes: hole {}", h.id),
            format!(
                "its normal {:?} points away from the robot's base ({} of {} holes face away); a normal points out of the surface, toward the robot: are the signs flipped?",
                h.normal.as_slice(),
                away.len(),
                scene.holes.len()
            ),
        ));
    }
    Ok(())
}

/// The embedded default task.
/// The robot of a task: the URDF at `urdf` (the embedded Panda without one) with the SRDF at
/// `srdf` applied (the embedded Panda's own without one).
pub fn load_robot(urdf: Option<&Path>, tip: &str, srdf: Option<&Path>) -> Result<Robot, crate::model::ModelError> {
    let mut robot = match urdf {
        None => panda(tip)?,
        Some(p) => load_urdf_file(p, tip)?,
    };
    if let Some(s) = srdf {
        robot.apply_srdf(crate::model::load_srdf_file(s)?)?;
    }
    Ok(robot)
}

/// The planner's hub: the group state named by `[plan] hub_state`; without that field, the
/// SRDF's `ready` state when it has one; `none`: no hub.
fn hub_state(robot: &Robot, name: Option<&str>) -> Result<Option<Vec<f64>>, crate::model::ModelError> {
    match name {
        Some("none") => Ok(None),
        Some(name) => robot.named_state(name).map(Some),
        None if robot.states.iter().any(|s| s.name == "ready") => robot.named_state("ready").map(Some),
        None => Ok(None),
    }
}

pub fn default_task() -> Task {
    parse_task(DEFAULT_TASK_TOML, "embedded:default", Path::new(".")).expect("the embedded task is valid")
}

pub fn load_task_file(path: &Path) -> Result<Task, TaskError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| TaskError::Read { file: file.clone(), kind: e.kind(), message: e.to_string() })?;
    parse_task(&text, &file, path.parent().unwrap_or(Path::new(".")))
}

/// Parses a task; relative paths resolve against `base_dir`.
pub fn parse_task(text: &str, file: &str, base_dir: &Path) -> Result<Task, TaskError> {
    let raw: RawTask = toml::from_str(text).map_err(|e| TaskError::Parse { file: file.into(), message: e.to_string().trim_end().to_string() })?;
    let invalid = |field: &str, message: String| TaskError::Invalid { file: file.into(), field: field.into(), message };
    let path = |p: &str| -> PathBuf { base_dir.join(p) };

    let tip = raw.tip.clone().unwrap_or_else(|| PANDA_TIP.to_string());
    let robot = load_robot(raw.robot.as_deref().map(path).as_deref(), &tip, raw.srdf.as_deref().map(path).as_deref()).map_err(|source| TaskError::Model { file: file.into(), source })?;
    let mut scene = match &raw.scene {
        None => panel64(),
        Some(p) => load_scene_file(&path(p))?,
    };
    if let Some(p) = &raw.holes {
        scene.holes = load_holes_csv(&path(p))?;
    }
    if scene.holes.is_empty() {
        let message = match &raw.holes {
            Some(p) => format!("the hole list `{}` has no holes", path(p).display()),
            None => format!("the scene `{}` has no holes and the task names no `holes` CSV", scene.source),
        };
        return Err(invalid("holes", message));
    }

    let v = raw.vibration;
    let gains = |g: Option<NumberOrList>, default: f64| match g {
        None => Gains::Uniform(default),
        Some(NumberOrList::Number(x)) => Gains::Uniform(x),
        Some(NumberOrList::List(l)) => Gains::PerJoint(l),
    };
    let defaults = VibrationSettings::default();
    let metric = match v.metric.as_deref() {
        None | Some("impact") => Metric::Impact,
        Some("peak") => Metric::Peak,
        Some(other) => return Err(invalid("vibration.metric", format!("expected \"impact\" or \"peak\", found \"{other}\""))),
    };
    let vibration = VibrationSettings {
        stiffness: gains(v.stiffness, 1e5),
        damping: gains(v.damping, 0.06),
        amplitude: v.amplitude.unwrap_or(defaults.amplitude),
        duty: v.duty.unwrap_or(defaults.duty),
        harmonics: v.harmonics.unwrap_or(defaults.harmonics),
        rows: v.rows.unwrap_or(defaults.rows),
        metric,
        force_direction: v.force_direction,
        omega_band: v.omega_band.unwrap_or(defaults.omega_band),
    };
    vibration.resolve(robot.dof()).map_err(|e| invalid(&format!("vibration.{}", e.field), e.message))?;
    if let Some(omegas) = &v.omegas
        && (omegas.is_empty() || omegas.iter().any(|w| !(w.is_finite() && *w > 0.0))) {
            return Err(invalid("vibration.omegas", format!("expected a non-empty list of positive frequencies in rad/s, found {omegas:?}")));
        }

    let o = raw.optimize;
    let od = OptimizeSettings::default();
    let mode = match o.mode.as_deref() {
        None => od.mode,
        Some(name) => name.parse::<Mode>().map_err(|m| invalid("optimize.mode", m))?,
    };
    let optimize = OptimizeSettings {
        configs_per_hole: o.configs_per_hole.unwrap_or(od.configs_per_hole),
        mode,
        seed: o.seed.unwrap_or(od.seed),
        distinct: o.distinct.unwrap_or(od.distinct),
        robust_radius: o.robust_radius.unwrap_or(od.robust_radius),
    };
    crate::ik::check_radius(optimize.robust_radius).map_err(|m| invalid("optimize.robust_radius", m))?;
    if optimize.configs_per_hole == 0 {
        return Err(invalid("optimize.configs_per_hole", "expected at least 1, found 0".into()));
    }
    if !(optimize.distinct.is_finite() && optimize.distinct >= 0.0) {
        return Err(invalid("optimize.distinct", format!("expected a non-negative distance in rad, found {}", optimize.distinct)));
    }

    let c = raw.collision;
    let cd = CollisionSettings::default();
    let mut warnings = Vec::new();
    let rivet_tail = match (c.rivet_tail, c.tip_allowance) {
        (Some(_), Some(_)) => return Err(invalid("collision.tip_allowance", "the earlier name of `rivet_tail`, given beside it: keep `rivet_tail` only".into())),
        (Some(t), None) => t,
        (None, Some(t)) => {
            warnings.push(format!(
                "{file}: collision.tip_allowance: read as `rivet_tail` = {t} m (the tip now stands on the rivet's tail and the whole bar is checked); rename the field"
            ));
            t
        }
        (None, None) => cd.rivet_tail,
    };
    let collision = CollisionSettings {
        rivet_tail,
        margin: c.margin.unwrap_or(cd.margin),
        ignore_pairs: c.ignore_pairs.unwrap_or_default().into_iter().map(|[a, b]| (a, b)).collect(),
        motion_resolution: c.motion_resolution.unwrap_or(cd.motion_resolution),
        allow_missing: c.allow_missing.unwrap_or(cd.allow_missing),
    };
    collision.check(&robot, &scene).map_err(|(field, message)| invalid(&format!("collision.{field}"), message))?;

    let p = raw.plan;
    let pd = PlanSettings::default();
    let order = match p.order {
        None => Order::Task,
        Some(OrderSpec::Name(n)) if n == "task" => Order::Task,
        Some(OrderSpec::Name(n)) if n == "tsp" => Order::Tsp,
        Some(OrderSpec::Name(n)) => return Err(invalid("plan.order", format!("expected \"task\", \"tsp\" or a list of hole ids, found \"{n}\""))),
        Some(OrderSpec::Ids(ids)) => {
            if let Some(bad) = ids.iter().find(|id| !scene.holes.iter().any(|h| &h.id == *id)) {
                return Err(invalid("plan.order", format!("unknown hole id \"{bad}\"")));
            }
            if let Some(twice) = ids.iter().enumerate().find(|(k, id)| ids[..*k].contains(id)).map(|(_, id)| id) {
                return Err(invalid("plan.order", format!("hole id \"{twice}\" is listed twice")));
            }
            Order::Ids(ids)
        }
    };
    let selector = match p.selector.as_deref() {
        None => pd.selector,
        Some(name) => name.parse::<SelectorKind>().map_err(|m| invalid("plan.selector", m))?,
    };
    let edge_cost = match p.edge_cost.as_deref() {
        None => pd.edge_cost,
        Some(name) => name.parse::<EdgeCostKind>().map_err(|m| invalid("plan.edge_cost", m))?,
    };
    let plan = PlanSettings {
        selector,
        lambda: p.lambda.unwrap_or(pd.lambda),
        order,
        edge_cost,
        seed: p.seed.unwrap_or(pd.seed),
        start: p.start,
        segment_time_budget: p.segment_time_budget.unwrap_or(pd.segment_time_budget),
        iterations: p.iterations,
        return_to_start: p.return_to_start.unwrap_or(pd.return_to_start),
        hub: hub_state(&robot, p.hub_state.as_deref()).map_err(|e| invalid("plan.hub_state", e.to_string()))?,
        hub_state: p.hub_state,
    };
    if !(plan.lambda.is_finite() && plan.lambda >= 0.0) {
        return Err(invalid("plan.lambda", format!("expected a non-negative number, found {}", plan.lambda)));
    }
    if !(plan.segment_time_budget.is_finite() && plan.segment_time_budget > 0.0) {
        return Err(invalid("plan.segment_time_budget", format!("expected a positive time in s, found {}", plan.segment_time_budget)));
    }
    if let Some(start) = &plan.start {
        robot.check_within_limits(start).map_err(|e| invalid("plan.start", e.to_string()))?;
    }
    let cd = CellSettings::default();
    let cell = CellSettings {
        standoff: raw.cell.standoff.unwrap_or(cd.standoff),
        approach_speed: raw.cell.approach_speed.unwrap_or(cd.approach_speed),
        dwell_s: raw.cell.dwell_s.unwrap_or(cd.dwell_s),
        stations: stations(&raw.cell.station, &scene).map_err(|(field, message)| invalid(&field, message))?,
    };
    check_holes_against_robot(&robot, &scene, &cell.stations).map_err(|(field, message)| invalid(&field, message))?;
    if !(cell.standoff.is_finite() && cell.standoff >= 0.0) {
        return Err(invalid("cell.standoff", format!("expected a non-negative length in m, found {}", cell.standoff)));
    }
    if !(cell.approach_speed.is_finite() && cell.approach_speed > 0.0) {
        return Err(invalid("cell.approach_speed", format!("expected a positive speed in m/s, found {}", cell.approach_speed)));
    }
    if !(cell.dwell_s.is_finite() && cell.dwell_s >= 0.0) {
        return Err(invalid("cell.dwell_s", format!("expected a non-negative time in s, found {}", cell.dwell_s)));
    }
    let l = raw.limits;
    let per_joint = |v: Option<NumberOrList>, field: &str| -> Result<Option<JointValues>, TaskError> {
        let values = match v {
            None => return Ok(None),
            Some(NumberOrList::Number(x)) => JointValues::All(x),
            Some(NumberOrList::List(l)) => JointValues::Each(l),
        };
        let list = values.values(robot.dof());
        if list.len() != robot.dof() {
            return Err(invalid(field, format!("expected one value or {} (one per joint), found {}", robot.dof(), list.len())));
        }
        if let Some((j, bad)) = list.iter().enumerate().find(|(_, x)| !(x.is_finite() && **x > 0.0)) {
            return Err(invalid(field, format!("expected positive finite limits, found {bad} for joint `{}`", robot.joints[j].name)));
        }
        Ok(Some(values))
    };
    let limits = LimitSettings {
        velocity: per_joint(l.velocity, "limits.velocity")?,
        acceleration: per_joint(l.acceleration, "limits.acceleration")?,
        jerk: per_joint(l.jerk, "limits.jerk")?,
        scale: l.scale.unwrap_or(LimitSettings::default().scale),
    };
    if !(limits.scale.is_finite() && limits.scale > 0.0 && limits.scale <= 1.0) {
        return Err(invalid("limits.scale", format!("expected a factor in (0, 1], found {}", limits.scale)));
    }
    let timing = TimingSettings { blend_deviation: raw.timing.blend_deviation.unwrap_or(TimingSettings::default().blend_deviation) };
    if !(timing.blend_deviation.is_finite() && timing.blend_deviation >= 0.0) {
        return Err(invalid("timing.blend_deviation", format!("expected a non-negative distance in rad, found {}", timing.blend_deviation)));
    }
    Ok(Task { source: file.to_string(), robot, scene, vibration, omegas: v.omegas, optimize, collision, plan, cell, limits, timing, warnings })
}
