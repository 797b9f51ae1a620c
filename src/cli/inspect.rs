//! `rivet inspect`: kinematics, dynamics and vibration of given configurations.

use std::path::PathBuf;

use anyhow::{anyhow, Context};
use clap::Args;
use serde_json::{json, Value};

use super::args::{finite, float_list, vector3, FloatList};
use super::json::{float_or_null, rows};
use super::Failure;
use rivet::inspect::{inspect, Inspection};
use rivet::model::{Robot, PANDA_TIP};
use rivet::task::load_robot;
use rivet::vibration::{Gains, VibrationModel, VibrationSettings};

#[derive(Args)]
#[command(group = clap::ArgGroup::new("input").required(true).args(["q", "configs"]))]
pub struct InspectArgs {
    /// Task file (TOML): its robot, tip, vibration settings and ω, each overridden by a flag.
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// Robot URDF file [default: the task's, else the embedded Panda with bucking bar].
    #[arg(long, value_name = "URDF")]
    robot: Option<PathBuf>,
    /// The robot's SRDF (MoveIt): its self-collision pairs and named states [default: the
    /// task's, else the embedded Panda's].
    #[arg(long, value_name = "FILE")]
    srdf: Option<PathBuf>,
    /// Tip frame (a link of the URDF) [default: the task's, else bar_tip].
    #[arg(long, value_name = "FRAME")]
    tip: Option<String>,
    /// One configuration: joint values, comma-separated (rad, or m for prismatic joints).
    #[arg(long, value_name = "a,b,…", value_parser = float_list, allow_hyphen_values = true)]
    q: Option<FloatList>,
    /// A JSON file holding an array of joint vectors.
    #[arg(long, value_name = "FILE.json")]
    configs: Option<PathBuf>,
    /// Fundamental frequencies of the hammer, rad/s [default: the task's, else 70,100,150].
    #[arg(long, value_name = "w,…", value_parser = float_list, allow_hyphen_values = true)]
    omega: Option<FloatList>,
    /// Joint stiffness, N·m/rad: one value per joint, or one for all [default: the task's, 1e5].
    #[arg(long, value_name = "k1,…|k", value_parser = float_list, allow_hyphen_values = true)]
    stiffness: Option<FloatList>,
    /// Joint damping, N·m·s/rad: one value per joint, or one for all [default: the task's, 0.06].
    #[arg(long, value_name = "c1,…|c", value_parser = float_list, allow_hyphen_values = true)]
    damping: Option<FloatList>,
    /// Pulse amplitude Fm, N [default: the task's, 550].
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    amplitude: Option<f64>,
    /// Duty cycle of the pulse train, in (0, 1); 0.5 is a square wave [default: the task's, 0.08].
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    duty: Option<f64>,
    /// Number of harmonics of the force [default: the task's, 9].
    #[arg(long, allow_negative_numbers = true)]
    harmonics: Option<usize>,
    /// Response rows: 3 = tip position, 6 = position and rotation [default: the task's, 3].
    #[arg(long, value_parser = rows_parser, allow_negative_numbers = true)]
    rows: Option<usize>,
    /// Force direction in world axes [default: the task's, else the tip frame's +z, the tool axis].
    #[arg(long, value_name = "x,y,z", value_parser = vector3, allow_hyphen_values = true)]
    force_direction: Option<[f64; 3]>,
    /// Relative band b of the hammer's frequency: the worst d over ω' ∈ [ω(1 − b), ω(1 + b)]
    /// and its ratio to d(ω) (the sensitivity) [default: the task's omega_band, else 0.05].
    #[arg(long, value_name = "b", value_parser = finite, allow_hyphen_values = true)]
    omega_band: Option<f64>,
    /// With a task of `[[cell.station]]`s: the station whose base the force direction is turned
    /// from (world axes into the robot's) [default: the scene's `robot_base`].
    #[arg(long, value_name = "NAME", requires = "task")]
    station: Option<String>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    json: bool,
}

fn rows_parser(text: &str) -> Result<usize, String> {
    match text.trim() {
        "3" => Ok(3),
        "6" => Ok(6),
        other => Err(format!("expected 3 (position) or 6 (position and rotation), found `{other}`")),
    }
}

fn gains(values: Option<FloatList>, default: Gains) -> Gains {
    match values.map(|l| l.0) {
        None => default,
        Some(v) if v.len() == 1 => Gains::Uniform(v[0]),
        Some(v) => Gains::PerJoint(v),
    }
}

/// Reads a JSON array of joint vectors, each checked against the robot.
pub fn read_configurations(path: &PathBuf, robot: &Robot) -> anyhow::Result<Vec<Vec<f64>>> {
    let file = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read configurations file `{file}`"))?;
    let configs: Vec<Vec<f64>> =
        serde_json::from_str(&text).with_context(|| format!("{file}: expected a JSON array of joint vectors (arrays of numbers)"))?;
    if configs.is_empty() {
        return Err(anyhow!("{file}: expected at least one joint vector, found an empty array"));
    }
    for (i, q) in configs.iter().enumerate() {
        robot.check_configuration(q).with_context(|| format!("{file}: configuration {i}"))?;
    }
    Ok(configs)
}

pub fn run(args: InspectArgs) -> Result<(), Failure> {
    let task = match &args.task {
        Some(path) => Some(super::check::load_task(Some(path))?),
        None => None,
    };
    let tip = args.tip.clone().or(task.as_ref().map(|t| t.robot.tip_frame.clone())).unwrap_or_else(|| PANDA_TIP.to_string());
    let robot = match (&args.robot, &task) {
        (None, Some(t)) if args.tip.is_none() && args.srdf.is_none() => t.robot.clone(),
        (None, Some(t)) => {
            let urdf = (!t.robot.source.starts_with("embedded:")).then(|| PathBuf::from(&t.robot.source));
            let srdf = args.srdf.clone().or_else(|| t.robot.srdf.as_ref().filter(|s| !s.starts_with("embedded:")).map(PathBuf::from));
            load_robot(urdf.as_deref(), &tip, srdf.as_deref())?
        }
        _ => load_robot(args.robot.as_deref(), &tip, args.srdf.as_deref())?,
    };
    let base = task.as_ref().map(|t| t.vibration.clone()).unwrap_or_default();
    let settings = VibrationSettings {
        stiffness: gains(args.stiffness, base.stiffness.clone()),
        damping: gains(args.damping, base.damping.clone()),
        amplitude: args.amplitude.unwrap_or(base.amplitude),
        duty: args.duty.unwrap_or(base.duty),
        harmonics: args.harmonics.unwrap_or(base.harmonics),
        rows: args.rows.unwrap_or(base.rows),
        force_direction: args.force_direction.or(base.force_direction),
        ..base
    };
    let omegas: Vec<f64> = args.omega.clone().map(|l| l.0).or(task.as_ref().and_then(|t| t.omegas.clone())).unwrap_or(vec![70.0, 100.0, 150.0]);
    let model = settings.resolve(robot.dof()).map_err(|e| Failure::Usage(anyhow!("--{}", e.to_string().replace('_', "-"))))?;
    // The force direction is given in world axes; `d` is evaluated in the robot's base frame,
    // as the optimiser evaluates it: from the station's base, else the scene's.
    let evaluated = match &task {
        Some(t) => {
            let base = match &args.station {
                Some(name) => t.cell.stations[t.station_index(name).map_err(|m| Failure::Usage(anyhow!("--station: {m} ({})", t.source)))?].world_from_base,
                None => t.scene.world_from_base,
            };
            model.in_base(&base)
        }
        None => model.clone(),
    };
    if let Some(&w) = omegas.iter().find(|w| **w <= 0.0) {
        return Err(Failure::Usage(anyhow!("--omega: expected positive frequencies in rad/s, found {w}")));
    }
    let band = args.omega_band.unwrap_or(rivet::ik::sensitivity_band(base.omega_band));
    rivet::vibration::check_band(band).map_err(|m| Failure::Usage(anyhow!("--omega-band: {m}")))?;
    let configs = match (&args.q, &args.configs) {
        (Some(FloatList(q)), _) => {
            robot.check_configuration(q).map_err(|e| Failure::Usage(anyhow!("--q: {e}")))?;
            vec![q.clone()]
        }
        (None, Some(path)) => read_configurations(path, &robot)?,
        (None, None) => unreachable!("clap requires --q or --configs"),
    };
    let reports = configs
        .iter()
        .enumerate()
        .map(|(i, q)| inspect(&robot, &evaluated, q, &omegas, band).with_context(|| format!("configuration {i}")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if args.json {
        let doc = document(&robot, &model, &reports);
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{}", table(&robot, &model, &reports));
    }
    Ok(())
}

fn settings_json(model: &VibrationModel) -> Value {
    json!({
        "stiffness": model.stiffness.as_slice(),
        "damping": model.damping.as_slice(),
        "amplitude": model.settings.amplitude,
        "duty": model.settings.duty,
        "harmonics": model.settings.harmonics,
        "rows": model.rows,
        "metric": model.metric.name(),
        "force_direction": model.force_direction.map(|u| vec![u.x, u.y, u.z]),
    })
}

fn document(robot: &Robot, model: &VibrationModel, reports: &[Inspection]) -> Value {
    let configurations: Vec<Value> = reports
        .iter()
        .map(|r| {
            json!({
                "q": r.q,
                "within_limits": r.within_limits,
                "tip_position": r.tip_position.as_slice(),
                "tip_rotation": rows(&r.tip_rotation),
                "jacobian": rows(&r.jacobian),
                "mass_matrix": rows(&r.mass_matrix),
                "natural_frequencies": r.natural_frequencies,
                "displacement": r.displacement.iter().map(|d| json!({
                    "omega": d.omega,
                    "impact": d.response.impact,
                    "peak": d.response.peak,
                    "impact_vector": d.response.impact_vector.as_slice(),
                    "resonance_margin": d.resonance_margin,
                    "peak_phase": d.response.peak_phase,
                    "band": {
                        "omega_band": d.band.band,
                        "impact": d.band.impact.value,
                        "impact_worst_omega": d.band.impact.worst_omega,
                        "sensitivity": d.band.impact.sensitivity(),
                        "peak": d.band.peak.value,
                        "peak_worst_omega": d.band.peak.worst_omega,
                        "peak_sensitivity": d.band.peak.sensitivity(),
                    },
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "robot": robot.source,
        "robot_name": robot.name,
        "tip": robot.tip_frame,
        "root": robot.root_link,
        "joint_names": robot.joint_names(),
        "lower_limits": robot.joints.iter().map(|j| float_or_null(j.lower)).collect::<Vec<_>>(),
        "upper_limits": robot.joints.iter().map(|j| float_or_null(j.upper)).collect::<Vec<_>>(),
        "settings": settings_json(model),
        "configurations": configurations,
    })
}

fn table(robot: &Robot, model: &VibrationModel, reports: &[Inspection]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let s = &model.settings;
    let _ = writeln!(out, "robot {} ({}), tip {}, {} joints", robot.name, robot.source, robot.tip_frame, robot.dof());
    let direction = match model.force_direction {
        None => "along the tool axis".to_string(),
        Some(u) => format!("along ({:.4}, {:.4}, {:.4})", u.x, u.y, u.z),
    };
    let _ = writeln!(
        out,
        "force: pulse train {} N, duty {}, {} harmonics, {direction}; response rows {}",
        s.amplitude, s.duty, s.harmonics, model.rows
    );
    for (i, r) in reports.iter().enumerate() {
        let _ = writeln!(out, "\nconfiguration {i}{}", if r.within_limits { "" } else { "  (outside the joint limits)" });
        let q: Vec<String> = r.q.iter().map(|v| format!("{v:.4}")).collect();
        let _ = writeln!(out, "  q [rad]            {}", q.join(" "));
        let p = r.tip_position;
        let z = r.tip_rotation.column(2);
        let _ = writeln!(out, "  tip position [m]   {:.4} {:.4} {:.4}", p.x, p.y, p.z);
        let _ = writeln!(out, "  tool axis          {:.4} {:.4} {:.4}", z[0], z[1], z[2]);
        let f: Vec<String> = r.natural_frequencies.iter().map(|w| format!("{w:.1}")).collect();
        let hz: Vec<String> = r.natural_frequencies.iter().map(|w| format!("{:.2}", w / std::f64::consts::TAU)).collect();
        let _ = writeln!(out, "  modes [rad/s]      {}", f.join(" "));
        let _ = writeln!(out, "  modes [Hz]         {}", hz.join(" "));
        let b = r.displacement.first().map_or(0.0, |d| d.band.band);
        let band_head = format!("band ±{}%: worst impact [mm] at ω'", b * 100.0);
        let _ = writeln!(out, "  {:>10} {:>12} {:>12} {:>17}  {band_head}, sensitivity", "ω [rad/s]", "impact [mm]", "peak [mm]", "resonance margin");
        for d in &r.displacement {
            let _ = writeln!(
                out,
                "  {:>10} {:>12.4} {:>12.4} {:>16.2}%  {:.4} at {:.3}, ×{:.2}",
                d.omega,
                d.response.impact * 1e3,
                d.response.peak * 1e3,
                d.resonance_margin * 100.0,
                d.band.impact.value * 1e3,
                d.band.impact.worst_omega,
                d.band.impact.sensitivity()
            );
        }
    }
    out
}
