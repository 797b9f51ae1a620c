//! Timed trajectories: closed-form optimal times, limits checked at 1 kHz by an independent
//! differentiation, blends within their deviation, rest at both ends, the approach on the axis.

use crate::common;

use rivet::timing::{parametrize, Limits, TimingOptions};

fn limits(v: &[f64], a: &[f64], j: f64) -> Limits {
    Limits { velocity: v.to_vec(), acceleration: a.to_vec(), jerk: vec![j; v.len()] }
}

/// Time of a rest-to-rest move of length `d` under speed `v` and acceleration `a` (bang-bang,
/// with a cruise when it is reached).
fn bang_bang(d: f64, v: f64, a: f64) -> f64 {
    if d >= v * v / a { d / v + v / a } else { 2.0 * (d / a).sqrt() }
}

#[test]
fn straight_moves_take_the_closed_form_time() {
    let options = TimingOptions::default();
    // One joint: with a cruise and without.
    for (d, v, a) in [(1.5, 2.0, 10.0), (0.1, 2.0, 10.0), (2.0, 1.0, 0.5)] {
        let l = limits(&[v, 3.0], &[a, 9.0], f64::INFINITY);
        let t = parametrize(&[vec![0.0, 0.0], vec![d, 0.0]], &l, &options).unwrap();
        assert!((t.duration() - bang_bang(d, v, a)).abs() < 1e-6, "{d} {v} {a}: {} against {}", t.duration(), bang_bang(d, v, a));
    }
    // Several joints on one straight line: the path speed is bounded by the tightest joint.
    let (v, a) = ([2.0, 1.0, 3.0], [10.0, 4.0, 30.0]);
    let (from, to) = (vec![0.0, 0.0, 0.0], vec![0.8, -1.2, 0.3]);
    let d: f64 = from.iter().zip(&to).map(|(x, y): (&f64, &f64)| (y - x).powi(2)).sum::<f64>().sqrt();
    let dir: Vec<f64> = from.iter().zip(&to).map(|(x, y)| (y - x) / d).collect();
    let vs = (0..3).map(|j| v[j] / dir[j].abs()).fold(f64::INFINITY, f64::min);
    let as_ = (0..3).map(|j| a[j] / dir[j].abs()).fold(f64::INFINITY, f64::min);
    let t = parametrize(&[from, to], &limits(&v, &a, f64::INFINITY), &options).unwrap();
    assert!((t.duration() - bang_bang(d, vs, as_)).abs() < 1e-6, "{} against {}", t.duration(), bang_bang(d, vs, as_));
}

/// Backward differences at 1 ms of positions, as libfranka forms them: the largest |v|, |a|,
/// |j| per joint (written here apart from the library's own check).
fn differences(q: &[Vec<f64>]) -> [Vec<f64>; 3] {
    let n = q[0].len();
    let mut padded = vec![q[0].clone(); 3];
    padded.extend(q.iter().cloned());
    padded.extend(std::iter::repeat_n(q.last().unwrap().clone(), 3));
    let h = 1e-3;
    let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    for w in padded.windows(4) {
        for j in 0..n {
            let v1 = (w[3][j] - w[2][j]) / h;
            let v0 = (w[2][j] - w[1][j]) / h;
            let vm = (w[1][j] - w[0][j]) / h;
            let a1 = (v1 - v0) / h;
            let a0 = (v0 - vm) / h;
            out[0][j] = f64::max(out[0][j], v1.abs());
            out[1][j] = f64::max(out[1][j], a1.abs());
            out[2][j] = f64::max(out[2][j], ((a1 - a0) / h).abs());
        }
    }
    out
}

fn panda_limits() -> Limits {
    let cell = rivet::Cell::embedded();
    cell.limits().unwrap()
}

/// Distance from `p` to the polyline through `points`.
fn to_polyline(p: &[f64], points: &[Vec<f64>]) -> f64 {
    points
        .windows(2)
        .map(|w| {
            let d: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| b - a).collect();
            let len2: f64 = d.iter().map(|x| x * x).sum();
            let t = if len2 > 0.0 { (p.iter().zip(&w[0]).zip(&d).map(|((p, a), d)| (p - a) * d).sum::<f64>() / len2).clamp(0.0, 1.0) } else { 0.0 };
            p.iter().zip(&w[0]).zip(&d).map(|((p, a), d)| (p - a - t * d).powi(2)).sum::<f64>().sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_blended_motion_stays_within_every_limit_at_1_khz_and_near_its_path() {
    let limits = panda_limits();
    let waypoints = vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.6, -0.3, 0.2, -2.0, 0.3, 1.9, 0.5],
        vec![0.9, 0.1, -0.3, -1.6, -0.2, 2.2, 1.2],
        vec![0.2, 0.3, 0.4, -1.2, 0.1, 1.4, 0.3],
    ];
    let options = rivet::timing::TimingOptions { blend_deviation: 0.05, ..Default::default() };
    let t = rivet::timing::parametrize(&waypoints, &limits, &options).unwrap();
    assert_eq!(t.steps.len(), 1, "one motion, not stopping at its corners");
    let samples = t.sampled(1000.0);
    let q: Vec<Vec<f64>> = samples.iter().map(|s| s.q.clone()).collect();
    let [v, a, j] = differences(&q);
    for k in 0..7 {
        assert!(v[k] <= limits.velocity[k] * (1.0 + 1e-6), "joint {k}: velocity {} > {}", v[k], limits.velocity[k]);
        assert!(a[k] <= limits.acceleration[k] * (1.0 + 1e-6), "joint {k}: acceleration {} > {}", a[k], limits.acceleration[k]);
        assert!(j[k] <= limits.jerk[k] * (1.0 + 1e-6), "joint {k}: jerk {} > {}", j[k], limits.jerk[k]);
    }
    // Some joint works near its limits: the motion is not timid.
    assert!((0..7).any(|k| v[k] > 0.9 * limits.velocity[k] || a[k] > 0.9 * limits.acceleration[k]));
    // At rest at both ends; the end reached.
    let (first, last) = (&samples[0], samples.last().unwrap());
    assert!(first.qd.iter().chain(&first.qdd).chain(&last.qd).chain(&last.qdd).all(|x| x.abs() < 1e-9));
    assert!(last.q.iter().zip(&waypoints[3]).all(|(a, b)| (a - b).abs() < 1e-12));
    // Within the blend deviation of the checked path, and through its straight parts.
    for s in &samples {
        assert!(to_polyline(&s.q, &waypoints) <= 0.05 + 1e-12);
    }
    // The velocity is the derivative of the position (central differences at 1 ms).
    for w in samples.windows(3).step_by(37) {
        for k in 0..7 {
            let fd = (w[2].q[k] - w[0].q[k]) / 2e-3;
            assert!((fd - w[1].qd[k]).abs() < 2e-3 * limits.acceleration[k], "q̇ against differences");
        }
    }
    // Re-sampled from its JSON, the same trajectory.
    let again: rivet::timing::Trajectory = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
    for time in [0.0, 0.0123, t.duration() / 3.0, t.duration() * 0.77, t.duration()] {
        assert_eq!(again.sample(time), t.sample(time));
    }
}

#[test]
fn a_timed_plan_follows_the_holes_axes_and_stays_free_and_within_limits() {
    use common::{rivet, scratch};
    let task = "tests/data/golden/task.toml";
    let dir = std::env::temp_dir().join(format!("rivet-timed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("library.json");
    let plan = dir.join("plan.json");
    let o = rivet(&["optimize", "--task", task, "--omega", "70", "--configs-per-hole", "4", "--out", library.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = rivet(&["plan", "--task", task, "--library", library.to_str().unwrap(), "--timed", "--rate", "1000", "--start", "0,-0.785398,0,-2.356194,0,1.570796,0.785398", "--out", plan.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let timing = &doc["timing"];
    let holes = timing["holes"].as_array().unwrap();
    assert_eq!(holes.len(), doc["order"].as_array().unwrap().len());
    let sum: f64 = holes.iter().map(|h| ["move_s", "approach_s", "dwell_s", "retreat_s"].iter().map(|k| h[*k].as_f64().unwrap()).sum::<f64>()).sum::<f64>() + timing["final_move_s"].as_f64().unwrap();
    assert!((sum - timing["total_s"].as_f64().unwrap()).abs() < 1e-9, "the holes' times add up to the tour's");
    let t = rivet::task::load_task_file(std::path::Path::new(task)).unwrap();
    for h in holes {
        assert_eq!(h["dwell_s"], 2.0);
        // 20 mm of standoff at 50 mm/s, and the ramps.
        assert!(h["approach_s"].as_f64().unwrap() >= t.cell.standoff / t.cell.approach_speed);
    }
    // The 1 kHz samples, read back from the CSV.
    let csv = std::fs::read_to_string(dir.join("plan_trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "t");
    assert_eq!(header[header.len() - 3..], ["step", "step_hole", "hole"]);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let q: Vec<Vec<f64>> = rows.iter().map(|r| r[1..8].iter().map(|x| x.parse().unwrap()).collect()).collect();
    let times: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(times.windows(2).all(|w| (w[1] - w[0] - 1e-3).abs() < 1e-9), "1 kHz");
    let limits = rivet::Cell::new(t.clone()).unwrap().limits().unwrap();
    let [v, a, j] = differences(&q);
    for k in 0..7 {
        assert!(v[k] <= limits.velocity[k] * (1.0 + 1e-6) && a[k] <= limits.acceleration[k] * (1.0 + 1e-6) && j[k] <= limits.jerk[k] * (1.0 + 1e-6), "joint {k}: {} {} {}", v[k], a[k], j[k]);
    }
    assert!(q.iter().all(|q| t.robot.within_limits(q)));
    // Along the holes' axes within 0.1 mm in approach and retreat.
    for (row, q) in rows.iter().zip(&q) {
        let (kind, hole) = (row[row.len() - 3], row[row.len() - 2]);
        if kind == "approach" || kind == "retreat" {
            let h = t.scene.holes.iter().find(|x| x.id == hole).unwrap();
            let tip = rivet::kinematics::forward_kinematics_from(&t.robot, q, &t.scene.world_from_base).tip_position();
            let off = (tip - h.position).cross(&h.normal).norm();
            assert!(off < 1e-4, "{kind} at {hole}: {off} m off the axis");
        }
    }
    // Free of collision between consecutive samples by the planner's own sampled check (not
    // the validation that certified the blends).
    let world = common::world(&t);
    for w in q.windows(2).step_by(3) {
        assert!(world.motion_valid(&t.robot, &w[0], &w[1]));
    }
    let _ = scratch("unused", "");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_robot_without_limits_is_refused_by_name_when_timing_is_asked() {
    let text = std::fs::read_to_string("robots/panda_bucking_bar.urdf").unwrap();
    // Joint 3 without its velocity limit.
    let joint = text.find("name=\"panda_joint3\"").unwrap();
    let at = joint + text[joint..].find("<limit").unwrap();
    let end = at + text[at..].find("/>").unwrap();
    let stripped = text[at..end].replace("velocity=\"2.175\"", "");
    assert_ne!(stripped, text[at..end], "the URDF gives joint 3 a velocity limit");
    let text = format!("{}{}{}", &text[..at], stripped, &text[end..]);
    let mut task = rivet::task::default_task();
    task.robot = rivet::model::load_urdf_str(&text, "own.urdf", "bar_tip", std::path::Path::new("robots")).unwrap();
    let cell = rivet::Cell::new(task.clone()).unwrap();
    let e = cell.limits().unwrap_err().to_string();
    assert!(e.contains("panda_joint3") && e.contains("velocity"), "{e}");
    // With velocities given, a robot without Franka's velocity limits is not taken for a Panda:
    // it still needs its acceleration and jerk.
    task.limits.velocity = Some(rivet::task::JointValues::All(2.0));
    let e = rivet::Cell::new(task).unwrap().limits().unwrap_err().to_string();
    assert!(e.contains("limits.acceleration"), "{e}");
}

#[test]
fn a_panda_loaded_from_its_file_is_timed_with_franka_limits_and_a_renamed_arm_is_not() {
    let embedded = panda_limits();
    let mut task = rivet::task::default_task();
    task.robot = rivet::model::load_urdf_file(std::path::Path::new("robots/panda_bucking_bar.urdf"), "bar_tip").unwrap();
    assert!(!task.robot.source.starts_with("embedded:"), "{}", task.robot.source);
    assert_eq!(rivet::Cell::new(task).unwrap().limits().unwrap(), embedded);
    // The same arm under other joint names is another robot: no datasheet to default to.
    let text = std::fs::read_to_string("robots/panda_bucking_bar.urdf").unwrap().replace("panda_joint", "arm_joint");
    let mut task = rivet::task::default_task();
    task.robot = rivet::model::load_urdf_str(&text, "renamed.urdf", "bar_tip", std::path::Path::new("robots")).unwrap();
    assert_eq!(task.robot.joints[0].name, "arm_joint1");
    let e = rivet::Cell::new(task).unwrap().limits().unwrap_err().to_string();
    assert!(e.contains("limits.acceleration") && e.contains("arm_joint1") && e.contains("give `[limits] acceleration` in the task"), "{e}");
}

#[test]
fn a_limit_too_small_for_a_day_says_so() {
    let l = limits(&[1e-9, 1e-9], &[1e-9, 1e-9], f64::INFINITY);
    let e = parametrize(&[vec![0.0, 0.0], vec![1.0, 1.0]], &l, &TimingOptions::default()).unwrap_err();
    assert!(e.contains("day"), "{e}");
}
