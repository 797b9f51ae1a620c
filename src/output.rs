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

/// The one-line form of `value` if it is at most [`LINE`] long. Serialisation stops at the
/// limit: a large document is not written out whole at every level of its nesting.
fn within_line<T: serde::Serialize + ?Sized>(value: &T) -> Option<String> {
    struct Bounded(Vec<u8>);
    impl Write for Bounded {
        fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
            if self.0.len() + data.len() > LINE {
                return Err(std::io::Error::other("longer than a line"));
            }
            self.0.extend_from_slice(data);
            Ok(data.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut bounded = Bounded(Vec::with_capacity(LINE));
    serde_json::to_writer(&mut bounded, value).ok()?;
    String::from_utf8(bounded.0).ok()
}

/// [`to_json_lines`] of the object `head` with its field `key` (a placeholder in `head`) the
/// array of `items`, objects each already laid out as [`write_value`] lays out an item of that
/// array (at depth 2): the same text, without the whole document held as one tree (a library
/// of many holes, written in parallel).
pub(crate) fn to_json_lines_with_laid_out_objects(head: &serde_json::Value, key: &str, items: &[String]) -> String {
    use serde_json::Value;
    let Value::Object(map) = head else { panic!("the head of a document is an object") };
    if items.is_empty() {
        let mut whole = head.clone();
        whole[key] = Value::Array(Vec::new());
        return to_json_lines(&whole);
    }
    let mut out = String::with_capacity(items.iter().map(|i| i.len() + 6).sum::<usize>() + 4096);
    out.push_str("{\n");
    for (k, (name, value)) in map.iter().enumerate() {
        out.push_str("  ");
        out.push_str(&Value::String(name.clone()).to_string());
        out.push_str(": ");
        if name == key {
            out.push_str("[\n");
            for (n, item) in items.iter().enumerate() {
                out.push_str("    ");
                out.push_str(item);
                out.push_str(if n + 1 < items.len() { ",\n" } else { "\n" });
            }
            out.push_str("  ]");
        } else {
            write_value(&mut out, value, 1);
        }
        out.push_str(if k + 1 < map.len() { ",\n" } else { "\n" });
    }
    out.push_str("}\n");
    out
}

/// An object written as [`write_value`] writes it at `indent`, without building its value: each
/// field serialised once (or laid out already, [`FlatObject::piece`]), then the pieces joined on
/// one line when every one is a line and the whole fits, else one field per line.
pub(crate) struct FlatObject {
    indent: usize,
    /// Per field: its quoted name, and its one-line form (`Ok`) or its layout over lines at the
    /// fields' depth (`Err`).
    fields: Vec<(String, Piece)>,
}

/// A field's value: its one-line form (`Ok`), or its layout over lines (`Err`: longer than a
/// line, or holding a list of objects).
pub(crate) type Piece = Result<String, String>;

impl FlatObject {
    pub(crate) fn new(indent: usize) -> FlatObject {
        FlatObject { indent, fields: Vec::new() }
    }

    /// The next field, `value` holding no list of objects.
    pub(crate) fn field<T: serde::Serialize + ?Sized>(&mut self, name: &str, value: &T) {
        let piece = within_line(value).ok_or_else(|| {
            let mut laid_out = String::new();
            write_value(&mut laid_out, &serde_json::to_value(value).expect("a field serialises"), self.indent + 1);
            laid_out
        });
        self.piece(name, piece);
    }

    /// The next field, its value already written for the fields' depth (`indent + 1`).
    pub(crate) fn piece(&mut self, name: &str, piece: Piece) {
        self.fields.push((serde_json::Value::from(name).to_string(), piece));
    }

    /// The object's one-line form, or its layout over lines.
    pub(crate) fn finish(self) -> Piece {
        // The compact form: `{"a":1,"b":2}`.
        let compact: Option<usize> = self.fields.iter().try_fold(1 + self.fields.len().max(1), |n, (name, piece)| piece.as_ref().ok().map(|p| n + name.len() + 1 + p.len()));
        let mut out = String::new();
        if let Some(length) = compact.filter(|&n| n <= LINE) {
            out.reserve(length);
            out.push('{');
            for (k, (name, piece)) in self.fields.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                out.push_str(name);
                out.push(':');
                out.push_str(piece.as_ref().expect("every field fits a line"));
            }
            out.push('}');
            return Ok(out);
        }
        let pad = "  ".repeat(self.indent + 1);
        out.push_str("{\n");
        for (k, (name, piece)) in self.fields.iter().enumerate() {
            out.push_str(&pad);
            out.push_str(name);
            out.push_str(": ");
            out.push_str(match piece {
                Ok(p) | Err(p) => p,
            });
            out.push_str(if k + 1 < self.fields.len() { ",\n" } else { "\n" });
        }
        out.push_str(&"  ".repeat(self.indent));
        out.push('}');
        Err(out)
    }

    pub(crate) fn write(self, out: &mut String) {
        out.push_str(match &self.finish() {
            Ok(p) | Err(p) => p,
        });
    }
}

fn holds_list_of_objects(value: &serde_json::Value) -> bool {
    use serde_json::Value;
    match value {
        Value::Array(items) => items.iter().any(|v| v.is_object() || holds_list_of_objects(v)),
        Value::Object(map) => map.values().any(holds_list_of_objects),
        _ => false,
    }
}

pub(crate) fn write_value(out: &mut String, value: &serde_json::Value, indent: usize) {
    use serde_json::Value;
    let nested = matches!(value, Value::Array(_) | Value::Object(_));
    if !nested {
        out.push_str(&value.to_string());
        return;
    }
    if let Some(one_line) = within_line(value)
        && !holds_list_of_objects(value) {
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
    /// The layout as first written: the whole one-line form at every level, then its length.
    fn reference(out: &mut String, value: &serde_json::Value, indent: usize) {
        use serde_json::Value;
        let one_line = value.to_string();
        let nested = matches!(value, Value::Array(_) | Value::Object(_));
        if !nested || (one_line.len() <= LINE && !holds_list_of_objects(value)) {
            out.push_str(&one_line);
            return;
        }
        let pad = "  ".repeat(indent + 1);
        let (open, close) = if value.is_array() { ("[\n", ']') } else { ("{\n", '}') };
        out.push_str(open);
        let items: Vec<(Option<&String>, &Value)> = match value {
            Value::Array(items) => items.iter().map(|v| (None, v)).collect(),
            Value::Object(map) => map.iter().map(|(k, v)| (Some(k), v)).collect(),
            _ => unreachable!(),
        };
        for (k, (key, item)) in items.iter().enumerate() {
            out.push_str(&pad);
            if let Some(key) = key {
                out.push_str(&Value::String((*key).clone()).to_string());
                out.push_str(": ");
            }
            reference(out, item, indent + 1);
            out.push_str(if k + 1 < items.len() { ",\n" } else { "\n" });
        }
        out.push_str(&"  ".repeat(indent));
        out.push(close);
    }

    #[test]
    fn the_line_layout_is_the_reference_layout_at_every_length() {
        // Arrays and objects of every length around the line limit, nested, with long strings.
        let mut holes = Vec::new();
        for n in 0..60usize {
            let q: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() / 3.0).collect();
            holes.push(serde_json::json!({
                "id": "x".repeat(n * 7), "q": q, "nested": {"a": [q.clone(), q.clone()], "b": {"c": n}},
                "list": (0..n % 4).map(|k| serde_json::json!({"k": k})).collect::<Vec<_>>(),
            }));
        }
        let value = serde_json::json!({"holes": holes, "long": "y".repeat(900), "n": 1});
        let mut expected = String::new();
        reference(&mut expected, &value, 0);
        expected.push('\n');
        assert_eq!(to_json_lines(&value), expected);
    }
    #[test]
    fn items_laid_out_apart_give_the_whole_document_s_layout() {
        let item = |n: usize| serde_json::json!({"id": n, "q": vec![0.5; n * 20], "after": (0..n % 3).map(|k| serde_json::json!({"d": k})).collect::<Vec<_>>()});
        for count in [0, 1, 2, 7] {
            let head = serde_json::json!({"software": {"name": "rivet"}, "holes": null, "timing": {"total_s": 1.5}});
            let mut whole = head.clone();
            whole["holes"] = serde_json::Value::Array((0..count).map(item).collect());
            let laid_out: Vec<String> = (0..count)
                .map(|n| {
                    let mut text = String::new();
                    write_value(&mut text, &item(n), 2);
                    text
                })
                .collect();
            assert_eq!(to_json_lines_with_laid_out_objects(&head, "holes", &laid_out), to_json_lines(&whole), "{count} items");
        }
    }
}
