//! The operator's station as a library: actions change the progress as they say, every tour is
//! planned from where the robot is and holds up under a check of its own, the kept segments
//! change no result, and the saved progress reads back whole.

use std::sync::atomic::AtomicBool;

use rivet::pipeline::{OptimizeRequest, SegmentStatus};
use rivet::station::{Action, HoleState, Progress, Station};
use rivet::{Cell, Error, Plan};

/// The default panel with a small library (M = 12), 16 of its holes.
fn station() -> Station {
    let cell = Cell::embedded();
    let mut request = OptimizeRequest::of_task(&cell.task);
    request.configs_per_hole = 12;
    let library = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    Station::new(cell, library, 70.0).unwrap()
}

/// Every edge of the plan's path sampled 0.002 rad apart and each sample checked as a single
/// configuration (not the planner's continuous validation); the path starts at the progress's
/// configuration.
fn assert_sound(station: &Station, p: &Progress, plan: &Plan) {
    let robot = &station.cell.task.robot;
    assert_eq!(plan.start.as_deref(), Some(p.q.as_slice()));
    assert_eq!(plan.path.first(), Some(&p.q));
    assert!(plan.valid() && !plan.partial(), "the plan is not valid: {:?}", plan.segments.iter().find(|s| !s.valid).map(|s| (&s.from, &s.to, &s.invalid_at)));
    for w in plan.path.windows(2) {
        let d: f64 = w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        let n = (d / 0.002).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let q: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * t).collect();
            assert!(station.cell.world.is_valid(robot, &q), "a configuration of the path collides: {q:?}");
        }
    }
    let remaining: Vec<&String> = p.order.iter().filter(|h| !plan.skipped.iter().any(|s| &&s.hole == h)).collect();
    assert_eq!(plan.order.iter().collect::<Vec<_>>(), remaining, "the plan visits the remaining holes in the progress's order");
}

#[test]
fn a_session_of_actions_replans_from_where_the_robot_is() {
    let station = station();
    let mut p = station.initial();
    assert_eq!(p.q, station.home);
    assert_eq!(p.order.len() + p.skipped.len(), 64);
    let mut plan = station.plan(&p, None).unwrap();
    assert_sound(&station, &p, &plan);
    let fourth = p.order[3].clone();
    let script = vec![
        Action::Done { hole: Some(p.order[0].clone()) },
        Action::Next { hole: fourth.clone() },
        Action::Done { hole: None },
        Action::Settings { selector: None, lambda: Some(2.0) },
        Action::Skip { hole: None },
        // Filled in below: the remaining holes reversed.
        Action::Order { order: Vec::new() },
        Action::Done { hole: None },
    ];
    for mut a in script {
        let before = p.clone();
        if let Action::Order { order } = &mut a {
            *order = before.order.iter().rev().cloned().collect();
        }
        p = a.apply(&before, Some(&plan)).unwrap_or_else(|e| panic!("{a:?}: {e}"));
        assert_eq!(p.version, before.version + 1);
        match &a {
            Action::Done { .. } => {
                let at = before.current().unwrap();
                assert_eq!(p.at.as_deref(), Some(at));
                assert_eq!(p.q, plan.selected.iter().find(|s| s.hole == at).unwrap().q, "the robot is at the configuration the plan chose");
            }
            Action::Next { hole } => assert_eq!(p.current(), Some(hole.as_str())),
            _ => {}
        }
        plan = station.plan(&p, None).unwrap();
        assert_sound(&station, &p, &plan);
        if p.at.is_some() {
            assert_eq!(plan.segments[0].from, *p.at.as_ref().unwrap(), "the tour begins by backing out of the hole the robot is at");
        }
        assert_eq!(plan.order.first().map(String::as_str), p.current());
        assert_eq!(plan.lambda, p.lambda);
    }
    assert_eq!(p.done.len(), 3);
    assert_eq!(p.done[1], fourth);
    let views = station.holes(&p, Some(&plan));
    assert_eq!(views.iter().filter(|v| v.state == HoleState::Done).count(), 3);
    assert_eq!(views.iter().filter(|v| v.state == HoleState::Current).count(), 1);
    for v in views.iter().filter(|v| v.state == HoleState::Planned) {
        let a = v.alternatives.as_ref().unwrap();
        let d = v.d.unwrap();
        assert!(a.min <= d && d <= a.max && a.min <= a.median && a.median <= a.max, "{}: {d} outside {a:?}", v.id);
    }
}

#[test]
fn kept_segments_change_no_tour_and_a_stop_cancels() {
    let warm = station();
    let p0 = warm.initial();
    let plan0 = warm.plan(&p0, None).unwrap();
    let p1 = Action::Next { hole: p0.order[7].clone() }.apply(&p0, Some(&plan0)).unwrap();
    let p2 = Action::Done { hole: None }.apply(&p1, Some(&warm.plan(&p1, None).unwrap())).unwrap();
    let with_cache = warm.plan(&p2, None).unwrap();
    let cold = station().plan(&p2, None).unwrap();
    assert_eq!(with_cache.path, cold.path);
    assert_eq!(with_cache.selected, cold.selected);
    assert_eq!(with_cache.metrics.trajectory_length, cold.metrics.trajectory_length);
    assert!(matches!(warm.plan(&p2, Some(&AtomicBool::new(true))), Err(Error::Interrupted)));
    // The motion to the current hole alone: the whole tour's first leg, to its configuration.
    let leg = station().next_leg(&p2).unwrap();
    assert_eq!(leg.selected[0], cold.selected[0]);
    assert_eq!(leg.segments[0].motion, cold.segments[0].motion);
    assert!(leg.segments[0].valid && leg.order == cold.order[..1]);
    // The selection alone: the whole tour's order and configurations, no motion planned.
    let preview = station().preview(&p2).unwrap();
    assert_eq!(preview.selected, cold.selected);
    assert!(preview.segments.iter().all(|s| s.status == SegmentStatus::Failed));
    assert!(with_cache.segments.iter().all(|s| s.status == SegmentStatus::Ok));
}

#[test]
fn the_progress_reads_back_and_a_wrong_state_file_is_named() {
    let station = station();
    let dir = std::env::temp_dir().join(format!("rivet-station-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    assert_eq!(station.resume(&dir).unwrap(), None);
    let p0 = station.initial();
    let a = Action::Skip { hole: None };
    let p1 = a.apply(&p0, None).unwrap();
    station.save(&dir, &p1, Some(&a)).unwrap();
    assert_eq!(station.resume(&dir).unwrap(), Some(p1.clone()));
    let journal = std::fs::read_to_string(dir.join("actions.jsonl")).unwrap();
    assert_eq!(journal.lines().count(), 1);
    let text = std::fs::read_to_string(dir.join("state.json")).unwrap();
    let state = dir.join("state.json");
    for (from, to, field) in [
        ("\"version\"", "\"versio\"", "progress"),
        (&format!("\"{}\"", p1.skipped[p1.skipped.len() - 1]), "\"nowhere\"", "progress.order"),
        ("\"lambda\": 10.0", "\"lambda\": -1.0", "progress.lambda"),
    ] {
        std::fs::write(&state, text.replacen(from, to, 1)).unwrap();
        let e = station.resume(&dir).unwrap_err().to_string();
        assert!(e.contains("state.json") && e.contains(field), "{from} → {to}: {e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
