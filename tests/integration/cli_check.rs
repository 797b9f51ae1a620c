//! `rivet check` end to end.

use crate::common;


use common::{rivet, scratch};

use serde_json::Value;


const READY: &str = "[0,-0.785398,0,-2.356194,0,1.570796,0.785398]";
const INTO_RIB: &str = "[0,0,0,-1.5,0,1.5,0]";

#[test]
fn configurations_report_validity_pairs_and_clearance() {
    let file = scratch("configs.json", &format!("[{READY}, {INTO_RIB}, [0,0,0,0,0,0,0]]"));
    let out = rivet(&["check", "--configs", file.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(5), "something invalid: exit 5; {}", String::from_utf8_lossy(&out.stderr));
    let valid_only = scratch("configs-valid.json", &format!("[{READY}]"));
    assert!(rivet(&["check", "--configs", valid_only.to_str().unwrap()]).status.success(), "all valid: exit 0");
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["valid"], false);
    let c = doc["configurations"].as_array().unwrap();
    assert_eq!(c[0]["valid"], true);
    assert_eq!(c[0]["within_limits"], true);
    assert!(c[0]["collisions"].as_array().unwrap().is_empty());
    assert!(c[0]["clearance"].as_f64().unwrap() > 0.0);
    assert_eq!(c[0]["closest"].as_array().unwrap().len(), 2);
    assert_eq!(c[1]["valid"], false);
    assert!(c[1]["collisions"].as_array().unwrap().iter().any(|p| p[1] == "rib_az0"), "{}", c[1]);
    assert!(c[1]["clearance"].as_f64().unwrap() < 0.0, "penetration is negative");
    assert_eq!(c[2]["within_limits"], false, "q = 0 is outside joint 4's limits");
    assert_eq!(c[2]["valid"], false);
}

#[test]
fn a_path_reports_each_motion() {
    let mut near = READY.to_string();
    near = near.replacen("[0,", "[0.05,", 1);
    let file = scratch("path.json", &format!("[{READY}, {near}, {INTO_RIB}]"));
    let out = rivet(&["check", "--path", file.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(5), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["valid"], false);
    let m = doc["motions"].as_array().unwrap();
    assert_eq!(m.len(), 2);
    assert_eq!((m[0]["from"].as_u64(), m[0]["to"].as_u64(), m[0]["valid"].as_bool()), (Some(0), Some(1), Some(true)));
    assert!(m[0]["collision"].is_null());
    assert_eq!(m[1]["valid"], false);
    let f = m[1]["collision"]["fraction"].as_f64().unwrap();
    assert!(f > 0.0 && f <= 1.0);
    assert!(!m[1]["collision"]["collisions"].as_array().unwrap().is_empty());
    let table = rivet(&["check", "--path", file.to_str().unwrap()]);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("motion 1 → 2: INVALID"), "{text}");
}

#[test]
fn bad_check_inputs_are_refused() {
    let out = rivet(&["check"]);
    assert_eq!(out.status.code(), Some(2));
    let bad_task = scratch("bad.toml", "[collision]\nmargn = 0.1\n");
    let out = rivet(&["check", "--task", bad_task.to_str().unwrap(), "--configs", scratch("ok.json", &format!("[{READY}]")).to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("bad.toml") && stderr.contains("margn") && !stderr.contains("panicked"), "{stderr}");
    let short = scratch("short.json", "[[0, 1, 2]]");
    let out = rivet(&["check", "--configs", short.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("short.json") && stderr.contains("configuration 0") && stderr.contains("expected 7"), "{stderr}");
    let one = scratch("one.json", &format!("[{READY}]"));
    let out = rivet(&["check", "--path", one.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("at least two waypoints"));
}
