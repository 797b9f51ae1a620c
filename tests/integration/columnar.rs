//! The columnar library (Arrow IPC, chosen by the file's extension): written and read back it
//! is the JSON library bit for bit, the commands take it wherever they take a library, and a
//! truncated or foreign file is refused by name.

use crate::common;

use std::path::PathBuf;

use common::{panel_holes_csv, rivet, scratch, without_timings};
use rivet::Library;
use serde_json::Value;

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn task() -> String {
    let ids = ["R-T02", "R-M05", "R-B03", "L-M05", "L-T07"];
    let csv = scratch("col-holes.csv", &panel_holes_csv(&ids));
    scratch("col-task.toml", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 6\nseed = 2\n", csv.display())).to_str().unwrap().to_string()
}

fn fresh(name: &str) -> PathBuf {
    let p = scratch(name, "");
    std::fs::remove_file(&p).unwrap();
    p
}

#[test]
fn an_arrow_library_is_the_json_library_bit_for_bit() {
    let t = task();
    let json = fresh("col-lib.json");
    let arrow = fresh("col-lib.arrow");
    ok(&rivet(&["optimize", "--task", &t, "--omega", "70,150", "--out", json.to_str().unwrap()]));
    let library = Library::load(&json).unwrap();
    assert!(library.holes.iter().any(|h| h.solutions.iter().any(|s| !s.before.is_empty() && !s.after.is_empty())));
    library.save(&arrow).unwrap();
    assert!(std::fs::read(&arrow).unwrap().starts_with(b"ARROW1"), "the extension chooses Arrow IPC");
    let back = Library::load(&arrow).unwrap();
    assert_eq!(back.settings, library.settings);
    assert_eq!(back.holes, library.holes, "every configuration and field, bit for bit");
    assert_eq!(back.timing, library.timing);
    assert_eq!(back.to_json(), library.to_json());
    // The file, written one hole at a time, is the whole document laid out.
    assert_eq!(library.to_json_text(), rivet::output::to_json_lines(&library.to_json()));
    assert_eq!(std::fs::read_to_string(&json).unwrap(), library.to_json_text());

    // The planner's read of either form is the same sub-library.
    let dof = 7;
    let (a, b) = (Library::load_for_planning(&json, Some(3), dof).unwrap(), Library::load_for_planning(&arrow, Some(3), dof).unwrap());
    assert_eq!(a.holes, b.holes);
    assert!(b.holes.iter().all(|h| h.solutions.iter().all(|s| s.before.is_empty() && s.after.len() <= 3)));
    assert!(Library::load_for_planning(&arrow, Some(3), 6).unwrap_err().to_string().contains("the robot has 6 joints"));

    // Commands: `optimize --out x.arrow` writes the same library; `plan` and `table` read it.
    let direct = fresh("col-direct.arrow");
    ok(&rivet(&["optimize", "--task", &t, "--omega", "70,150", "--out", direct.to_str().unwrap()]));
    let mut direct_doc = Library::load(&direct).unwrap().to_json();
    let mut json_doc = library.to_json();
    without_timings(&mut direct_doc);
    without_timings(&mut json_doc);
    assert_eq!(direct_doc, json_doc);
    let plans = [&json, &direct].map(|l| {
        let out = fresh(&format!("{}.plan.json", l.file_name().unwrap().to_str().unwrap()));
        ok(&rivet(&["plan", "--task", &t, "--library", l.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        without_timings(&mut doc);
        doc
    });
    assert_eq!(plans[0]["path"], plans[1]["path"]);
    let table = rivet(&["table", direct.to_str().unwrap()]);
    ok(&table);
    assert_eq!(String::from_utf8_lossy(&table.stdout), String::from_utf8_lossy(&rivet(&["table", json.to_str().unwrap()]).stdout));

    // Shards in Arrow merge like JSON ones.
    let shard = |i: usize| {
        let p = fresh(&format!("col-shard-{i}.arrow"));
        ok(&rivet(&["optimize", "--task", &t, "--omega", "70,150", "--shard", &format!("{i}/2"), "--out", p.to_str().unwrap()]));
        p
    };
    let (s0, s1) = (shard(0), shard(1));
    let merged = fresh("col-merged.arrow");
    ok(&rivet(&["library", "merge", s1.to_str().unwrap(), s0.to_str().unwrap(), "--out", merged.to_str().unwrap()]));
    let mut merged_doc = Library::load(&merged).unwrap().to_json();
    without_timings(&mut merged_doc);
    assert_eq!(merged_doc, json_doc, "the one run's library, timings aside");
}

#[test]
fn truncated_and_foreign_arrow_files_are_refused_by_name() {
    let t = task();
    let arrow = fresh("col-trunc-src.arrow");
    ok(&rivet(&["optimize", "--task", &t, "--out", arrow.to_str().unwrap()]));
    let bytes = std::fs::read(&arrow).unwrap();
    for (name, cut) in [("col-half.arrow", bytes.len() / 2), ("col-head.arrow", 40), ("col-tail.arrow", bytes.len() - 3)] {
        let p = scratch(name, "");
        std::fs::write(&p, &bytes[..cut]).unwrap();
        let e = Library::load(&p).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("Arrow"), "{name}: {e}");
        let o = rivet(&["plan", "--task", &t, "--library", p.to_str().unwrap(), "--out", fresh("col-never.json").to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        assert!(String::from_utf8_lossy(&o.stderr).contains(name));
    }
    // An Arrow file that is not a library: no metadata.
    let foreign = scratch("col-foreign.arrow", "");
    {
        use std::sync::Arc;
        let schema = Arc::new(arrow_schema::Schema::new(vec![arrow_schema::Field::new("x", arrow_schema::DataType::Float64, false)]));
        let batch = arrow_array::RecordBatch::try_new(schema.clone(), vec![Arc::new(arrow_array::Float64Array::from(vec![1.0, 2.0]))]).unwrap();
        let mut file = std::fs::File::create(&foreign).unwrap();
        let mut w = arrow_ipc::writer::FileWriter::try_new(&mut file, &schema).unwrap();
        w.write(&batch).unwrap();
        w.finish().unwrap();
    }
    let e = Library::load(&foreign).unwrap_err().to_string();
    assert!(e.contains("col-foreign.arrow") && e.contains("rivet.library") && e.contains("not a rivet library"), "{e}");
}
