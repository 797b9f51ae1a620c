//! Sharded optimisation: shards of a task merged in any order give the one run's library bit for
//! bit; bad ranges, mismatched or overlapping shards and truncated files are refused by name.

use crate::common;

use std::path::PathBuf;

use common::{panel_holes_csv, rivet, scratch, without_timings};
use serde_json::Value;

const IDS: [&str; 10] = ["R-T01", "R-T04", "R-M02", "R-M07", "R-B05", "L-T03", "L-M01", "L-M06", "L-B02", "L-B09"];

fn task(name: &str, extra: &str) -> String {
    let csv = scratch(&format!("{name}.csv"), &panel_holes_csv(&IDS));
    let task = scratch(&format!("{name}.toml"), &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 5\nseed = 11\n{extra}", csv.display()));
    task.to_str().unwrap().to_string()
}

fn optimize(task: &str, out: &str, extra: &[&str]) -> (PathBuf, std::process::Output) {
    let path = scratch(out, "");
    std::fs::remove_file(&path).unwrap();
    let mut args = vec!["optimize", "--task", task, "--omega", "70,150", "--threads", "2", "--out", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = rivet(&args);
    (path, o)
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn merge(parts: &[&PathBuf], out: &str) -> (PathBuf, std::process::Output) {
    let path = scratch(out, "");
    std::fs::remove_file(&path).unwrap();
    let mut args: Vec<&str> = vec!["library", "merge"];
    args.extend(parts.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--out", path.to_str().unwrap()]);
    let o = rivet(&args);
    (path, o)
}

fn document(path: &PathBuf) -> Value {
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    without_timings(&mut doc);
    doc
}

#[test]
fn merged_shards_are_the_one_run_bit_for_bit() {
    let t = task("shard", "");
    let (whole, o) = optimize(&t, "shard-whole.json", &[]);
    ok(&o);
    let shards: Vec<PathBuf> = (0..3)
        .map(|i| {
            let (path, o) = optimize(&t, &format!("shard-{i}.json"), &["--shard", &format!("{i}/3")]);
            ok(&o);
            path
        })
        .collect();
    // ⌊i·10/3⌋: 0..3, 3..6, 6..10.
    let ranges: Vec<Value> = shards.iter().map(|p| document(p)["task"]["shard"].clone()).collect();
    assert_eq!(ranges, [serde_json::json!({"start": 0, "end": 3}), serde_json::json!({"start": 3, "end": 6}), serde_json::json!({"start": 6, "end": 10})]);
    assert_eq!(document(&shards[2])["holes"].as_array().unwrap().len(), 4);

    let (merged, o) = merge(&[&shards[2], &shards[0], &shards[1]], "shard-merged.json");
    ok(&o);
    let one_run = document(&whole);
    assert!(one_run["task"].get("shard").is_none(), "a whole run records no shard");
    assert_eq!(document(&merged), one_run, "merged shards, in any order, against one run");

    // Merging in steps: two shards, then with the third; and `--holes` is the same as `--shard`.
    let (first_two, o) = merge(&[&shards[0], &shards[1]], "shard-01.json");
    ok(&o);
    assert_eq!(document(&first_two)["task"]["shard"], serde_json::json!({"start": 0, "end": 6}));
    let (last, o) = optimize(&t, "shard-holes.json", &["--holes", "6..10"]);
    ok(&o);
    assert_eq!(document(&last), document(&shards[2]));
    let (merged, o) = merge(&[&last, &first_two], "shard-merged-2.json");
    ok(&o);
    assert_eq!(document(&merged), one_run);

    // The merged library plans like the one run's.
    let plan = |library: &PathBuf, out: &str| {
        let path = scratch(out, "");
        ok(&rivet(&["plan", "--task", &t, "--library", library.to_str().unwrap(), "--out", path.to_str().unwrap()]));
        document(&path)
    };
    assert_eq!(plan(&merged, "shard-plan-merged.json")["path"], plan(&whole, "shard-plan-whole.json")["path"]);

    // Bad merges, each named.
    let err = |(path, o): (PathBuf, std::process::Output)| {
        assert!(!o.status.success());
        assert!(!path.exists(), "nothing written");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = err(merge(&[&shards[0], &first_two], "shard-bad.json"));
    assert!(e.contains("also in") && e.contains("overlap"), "{e}");
    let e = err(merge(&[&shards[0], &shards[2]], "shard-bad.json"));
    assert!(e.contains("holes 3..6 are in no shard"), "{e}");
    let (other_seed, o) = optimize(&t, "shard-seed.json", &["--shard", "1/3", "--seed", "12"]);
    ok(&o);
    let e = err(merge(&[&shards[0], &other_seed], "shard-bad.json"));
    assert!(e.contains("shard-seed.json") && e.contains("task.optimize.seed"), "{e}");
    let other_task = task("shard-other", "[collision]\nmargin = 0.001\n");
    let (other, o) = optimize(&other_task, "shard-other.json", &["--shard", "1/3"]);
    ok(&o);
    let e = err(merge(&[&shards[0], &other], "shard-bad.json"));
    assert!(e.contains("task.collision.margin"), "{e}");
    let text = std::fs::read_to_string(&shards[1]).unwrap();
    let truncated = scratch("shard-truncated.json", &text[..text.len() / 2]);
    let e = err(merge(&[&shards[0], &truncated], "shard-bad.json"));
    assert!(e.contains("shard-truncated.json"), "{e}");
}

#[test]
fn bad_shard_ranges_are_refused_naming_the_flag() {
    let t = task("shard-bad-range", "");
    for (flag, value, says) in [
        ("--holes", "8..20", "8..20 is out of bounds: the task has 10 holes (0..10)"),
        ("--holes", "5..5", "5..5 is empty"),
        ("--holes", "a..3", "`a` is not a whole number"),
        ("--holes", "1/2", "use --shard"),
        ("--shard", "4/4", "expected i/n with 0 ≤ i < n"),
        ("--shard", "0/11", "fewer than 11 shards"),
        ("--shard", "0..2", "use --holes"),
    ] {
        let (path, o) = optimize(&t, "shard-never.json", &[flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(flag) && e.contains(says), "{flag} {value}: {e}");
        assert!(!path.exists(), "nothing written");
    }
}
