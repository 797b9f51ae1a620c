//! Writing output files atomically: a temporary file beside the target, then a rename, so that a
//! reader (or an interruption) never sees half a file.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into());
    let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// Checks, before any work, that a file can be created at `path` (its folder exists and is
/// writable), leaving nothing behind.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let probe = dir.join(format!(".rivet-write-check.{}", std::process::id()));
    std::fs::File::create(&probe)?;
    std::fs::remove_file(&probe)
}

/// Values whose one-line form is at most this long are written on one line.
const LINE: usize = 400;

/// JSON laid out for people and for line-based tools: objects and arrays indented, except a
/// value that fits on one line and holds no list of objects (a configuration with its `d`, a
/// joint vector, a settings block), which is written on one line. Numbers as serde_json writes
/// them (the shortest form that reads back to the same float).
pub fn to_json_lines(value: &serde_json::Value) -> String {
    let mut out = String::new();
    write_value(&mut out, value, 0);
    out.push('\n');
    out
}

fn holds_list_of_objects(value: &serde_json::Value) -> bool {
    use serde_json::Value;
    match value {
        Value::Array(items) => items.iter().any(|v| v.is_object() || holds_list_of_objects(v)),
        Value::Object(map) => map.values().any(holds_list_of_objects),
        _ => false,
    }
}

fn write_value(out: &mut String, value: &serde_json::Value, indent: usize) {
    use serde_json::Value;
    let one_line = value.to_string();
    let nested = matches!(value, Value::Array(_) | Value::Object(_));
    if !nested || (one_line.len() <= LINE && !holds_list_of_objects(value)) {
        out.push_str(&one_line);
        return;
    }
    let pad = "  ".repeat(indent + 1);
    match value {
        Value::Array(items) => {
            out.push_str("[\n");
            for (k, item) in items.iter().enumerate() {
                out.push_str(&pad);
                write_value(out, item, indent + 1);
                out.push_str(if k + 1 < items.len() { ",\n" } else { "\n" });
            }
        }
        Value::Object(map) => {
            out.push_str("{\n");
            for (k, (key, item)) in map.iter().enumerate() {
                out.push_str(&pad);
                out.push_str(&Value::String(key.clone()).to_string());
                out.push_str(": ");
                write_value(out, item, indent + 1);
                out.push_str(if k + 1 < map.len() { ",\n" } else { "\n" });
            }
        }
        _ => unreachable!("scalars are written on one line"),
    }
    out.push_str(&"  ".repeat(indent));
    out.push(if value.is_array() { ']' } else { '}' });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_layout_reads_back_to_the_same_value() {
        let value = serde_json::json!({
            "task": {"a": 1, "b": [0.1, -2e-300, 1.0000000000000002]},
            "holes": [{"id": "h", "after": [{"q": [0.1, 0.2, std::f64::consts::PI], "d": 1e-3}, {"q": [0.3], "d": 2.5}]}],
            "empty": [], "none": null
        });
        let text = to_json_lines(&value);
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, value);
        // One configuration per line.
        assert!(text.lines().any(|l| l.trim() == r#"{"q":[0.1,0.2,3.141592653589793],"d":0.001},"#), "{text}");
    }
}
