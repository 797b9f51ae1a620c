//! The library as an Arrow IPC file (`.arrow`, `.feather`, `.ipc`), for libraries too large for
//! JSON (a fuselage section: 10 000 holes × 100 configurations). One row per configuration,
//! readable as it is by pyarrow (`pyarrow.ipc.open_file`) and polars (`polars.read_ipc`):
//!
//! `hole` (utf8), `omega` (f64, rad/s), `set` (`"before"` or `"after"`), `q` (fixed-size list of
//! n f64), `d` (f64, m), and for After rows `before_index`, `origin_kind`, `origin_index`,
//! `origin_d`, `origin_chain`, `position_error`, `axis_error`, `clearance`, `sensitivity`,
//! `worst_omega`, `resonance_margin` (null where the JSON form has null, and on Before rows).
//!
//! What is not a configuration (the task and settings, each hole's group, status, reason,
//! counts and time, the timing) is the JSON document with empty configuration lists, in the
//! schema's metadata under `rivet.library`. Reading gives the library JSON gives, bit for bit.

use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, StringBuilder, UInt64Builder};
use arrow_array::{Array, ArrayRef, FixedSizeListArray, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_ipc::reader::FileReader;
use arrow_ipc::writer::FileWriter;
use arrow_schema::{DataType, Field, Schema};

use super::{Error, Library};
use crate::ik::{omega_key, parse_library, After, HoleResult, OmegaSolutions, Origin, OriginKind, Solution};

/// The metadata key of the rest of the document.
const KEY: &str = "rivet.library";
/// Rows per record batch.
const BATCH: usize = 65_536;

/// Whether `path` names a columnar library (by its extension).
pub fn is_columnar(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "arrow" | "feather" | "ipc"))
}

/// Whether `bytes` begin as an Arrow IPC file.
pub fn looks_columnar(bytes: &[u8]) -> bool {
    bytes.starts_with(b"ARROW1")
}

fn schema(n: usize, metadata: String) -> Schema {
    let f = |name: &str, t: DataType, nullable: bool| Field::new(name, t, nullable);
    let item = Arc::new(Field::new("item", DataType::Float64, false));
    Schema::new_with_metadata(
        vec![
            f("hole", DataType::Utf8, false),
            f("omega", DataType::Float64, false),
            f("set", DataType::Utf8, false),
            f("q", DataType::FixedSizeList(item, n as i32), false),
            f("d", DataType::Float64, false),
            f("before_index", DataType::UInt64, true),
            f("origin_kind", DataType::Utf8, true),
            f("origin_index", DataType::UInt64, true),
            f("origin_d", DataType::Float64, true),
            f("origin_chain", DataType::UInt64, true),
            f("position_error", DataType::Float64, true),
            f("axis_error", DataType::Float64, true),
            f("clearance", DataType::Float64, true),
            f("sensitivity", DataType::Float64, true),
            f("worst_omega", DataType::Float64, true),
            f("resonance_margin", DataType::Float64, true),
        ],
        HashMap::from([(KEY.to_string(), metadata)]),
    )
}

/// One configuration, as a row.
enum Row<'a> {
    Before(&'a Solution),
    After(&'a After),
}

/// The file's bytes.
pub(super) fn encode(library: &Library) -> Result<Vec<u8>, Error> {
    // The document without its configurations: each hole's solutions emptied.
    let holes = library
        .holes
        .iter()
        .map(|h| HoleResult {
            id: h.id.clone(),
            group: h.group.clone(),
            cluster: h.cluster.clone(),
            status: h.status,
            reason: h.reason.clone(),
            solutions: h.solutions.iter().map(|s| OmegaSolutions { omega: s.omega, before: Vec::new(), after: Vec::new() }).collect(),
            dropped: h.dropped,
            evaluations: h.evaluations,
            seconds: h.seconds,
        })
        .collect();
    let doc = Library { settings: library.settings.clone(), holes, timing: library.timing.clone(), file: None }.to_json();
    let n = library.holes.iter().flat_map(|h| &h.solutions).flat_map(|s| s.before.iter().map(|b| b.q.len()).chain(s.after.iter().map(|a| a.q.len()))).next().unwrap_or(library.settings.vibration.stiffness.len());
    let schema = Arc::new(schema(n, doc.to_string()));
    let rows: Vec<(&str, f64, Row)> = library
        .holes
        .iter()
        .flat_map(|h| h.solutions.iter().flat_map(move |s| s.before.iter().map(move |b| (h.id.as_str(), s.omega, Row::Before(b))).chain(s.after.iter().map(move |a| (h.id.as_str(), s.omega, Row::After(a))))))
        .collect();
    let failed = |e: arrow_schema::ArrowError| Error::Failed(format!("writing the Arrow library: {e}"));
    let mut bytes = Vec::new();
    {
        let mut writer = FileWriter::try_new(&mut bytes, &schema).map_err(failed)?;
        for chunk in rows.chunks(BATCH) {
            writer.write(&batch(&schema, n, chunk)?).map_err(failed)?;
        }
        writer.finish().map_err(failed)?;
    }
    Ok(bytes)
}

fn batch(schema: &Arc<Schema>, n: usize, rows: &[(&str, f64, Row)]) -> Result<RecordBatch, Error> {
    let len = rows.len();
    let mut hole = StringBuilder::with_capacity(len, len * 8);
    let mut set = StringBuilder::with_capacity(len, len * 6);
    let mut omega = Float64Builder::with_capacity(len);
    let mut q = Vec::with_capacity(len * n);
    let mut d = Float64Builder::with_capacity(len);
    let mut before_index = UInt64Builder::with_capacity(len);
    let mut origin_kind = StringBuilder::with_capacity(len, len * 6);
    let (mut origin_index, mut origin_chain) = (UInt64Builder::with_capacity(len), UInt64Builder::with_capacity(len));
    let mut floats: Vec<Float64Builder> = (0..7).map(|_| Float64Builder::with_capacity(len)).collect();
    for (id, w, row) in rows {
        hole.append_value(id);
        omega.append_value(*w);
        let (values, value) = match row {
            Row::Before(b) => (&b.q, b.d),
            Row::After(a) => (&a.q, a.d),
        };
        if values.len() != n {
            return Err(Error::Failed(format!("writing the Arrow library: hole `{id}` has a configuration of {} values where the others have {n}", values.len())));
        }
        q.extend_from_slice(values);
        d.append_value(value);
        match row {
            Row::Before(_) => {
                set.append_value("before");
                before_index.append_null();
                origin_kind.append_null();
                origin_index.append_null();
                origin_chain.append_null();
                floats.iter_mut().for_each(|f| f.append_null());
            }
            Row::After(a) => {
                set.append_value("after");
                before_index.append_option(a.before_index.map(|i| i as u64));
                origin_kind.append_option(a.origin.map(|o| match o.kind {
                    OriginKind::Before => "before",
                    OriginKind::Cover => "cover",
                }));
                origin_index.append_option(a.origin.map(|o| o.index as u64));
                origin_chain.append_option(a.origin.map(|o| o.chain as u64));
                let values = [a.origin.map(|o| o.d), Some(a.position_error), Some(a.axis_error), Some(a.clearance), a.sensitivity, a.worst_omega, a.resonance_margin];
                for (f, v) in floats.iter_mut().zip(values) {
                    f.append_option(v);
                }
            }
        }
    }
    let item = Arc::new(Field::new("item", DataType::Float64, false));
    let q = FixedSizeListArray::try_new(item, n as i32, Arc::new(Float64Array::from(q)), None).map_err(|e| Error::Failed(format!("writing the Arrow library: {e}")))?;
    let mut floats = floats.into_iter().map(|mut f| Arc::new(f.finish()) as ArrayRef);
    let mut next = || floats.next().expect("seven float columns");
    let columns: Vec<ArrayRef> = vec![
        Arc::new(hole.finish()),
        Arc::new(omega.finish()),
        Arc::new(set.finish()),
        Arc::new(q),
        Arc::new(d.finish()),
        Arc::new(before_index.finish()),
        Arc::new(origin_kind.finish()),
        Arc::new(origin_index.finish()),
        next(),
        Arc::new(origin_chain.finish()),
        next(),
        next(),
        next(),
        next(),
        next(),
        next(),
    ];
    RecordBatch::try_new(schema.clone(), columns).map_err(|e| Error::Failed(format!("writing the Arrow library: {e}")))
}

/// A column of the batch, of the type expected, or an error naming it.
fn column<'a, T: 'static>(batch: &'a RecordBatch, name: &str, file: &str) -> Result<&'a T, Error> {
    batch
        .column_by_name(name)
        .ok_or_else(|| Error::Format(format!("{file}: column `{name}` is missing: not a rivet library")))?
        .as_any()
        .downcast_ref::<T>()
        .ok_or_else(|| Error::Format(format!("{file}: column `{name}` has the type {}, not the library's", batch.column_by_name(name).map(|c| c.data_type().to_string()).unwrap_or_default())))
}

/// The library in `bytes`; `file` names it in errors. `m`: keep at most the first `m` After
/// entries per hole and ω and no Before (what planning reads); `dof`: every configuration must
/// have that many values (0: not checked).
pub(super) fn decode(bytes: Vec<u8>, file: &str, m: Option<usize>, dof: usize) -> Result<Library, Error> {
    let reader = FileReader::try_new(Cursor::new(bytes), None).map_err(|e| Error::Format(format!("{file}: not a complete Arrow IPC library (truncated?): {e}")))?;
    let text = reader.schema().metadata().get(KEY).cloned().ok_or_else(|| Error::Format(format!("{file}: no `{KEY}` entry in the Arrow schema's metadata: not a rivet library")))?;
    let mut parsed = parse_library(&text).map_err(|e| Error::Format(format!("{file}: {KEY}: {e}")))?;
    let index: HashMap<String, usize> = parsed.holes.iter().enumerate().map(|(i, h)| (h.id.clone(), i)).collect();
    let planning = m.is_some();
    let keep = m.unwrap_or(usize::MAX);
    for batch in reader {
        let batch = batch.map_err(|e| Error::Format(format!("{file}: a record batch cannot be read (truncated?): {e}")))?;
        let hole = column::<StringArray>(&batch, "hole", file)?;
        let omega = column::<Float64Array>(&batch, "omega", file)?;
        let set = column::<StringArray>(&batch, "set", file)?;
        let q = column::<FixedSizeListArray>(&batch, "q", file)?;
        let d = column::<Float64Array>(&batch, "d", file)?;
        let before_index = column::<UInt64Array>(&batch, "before_index", file)?;
        let origin_kind = column::<StringArray>(&batch, "origin_kind", file)?;
        let origin_index = column::<UInt64Array>(&batch, "origin_index", file)?;
        let origin_d = column::<Float64Array>(&batch, "origin_d", file)?;
        let origin_chain = column::<UInt64Array>(&batch, "origin_chain", file)?;
        let floats: Vec<&Float64Array> =
            ["position_error", "axis_error", "clearance", "sensitivity", "worst_omega", "resonance_margin"].iter().map(|c| column::<Float64Array>(&batch, c, file)).collect::<Result<_, _>>()?;
        let values = q.values().as_any().downcast_ref::<Float64Array>().ok_or_else(|| Error::Format(format!("{file}: column `q` does not hold f64 values")))?;
        let n = q.value_length() as usize;
        if dof != 0 && n != dof {
            return Err(Error::Format(format!("{file}: column `q` holds {n} joint values per configuration; the robot has {dof} joints")));
        }
        let option = |a: &Float64Array, r: usize| (!a.is_null(r)).then(|| a.value(r));
        for r in 0..batch.num_rows() {
            let id = hole.value(r);
            let &h = index.get(id).ok_or_else(|| Error::Format(format!("{file}: row {r}: hole `{id}` is not among the library's holes")))?;
            let key = omega_key(omega.value(r));
            let solutions = &mut parsed.holes[h].solutions;
            let s = solutions.iter_mut().find(|s| omega_key(s.omega) == key).ok_or_else(|| Error::Format(format!("{file}: row {r}: hole `{id}` has no solutions at ω = {key}")))?;
            let start = r * n;
            let config = || values.values()[start..start + n].to_vec();
            match set.value(r) {
                "before" if planning => {}
                "before" => s.before.push(Solution { q: config(), d: d.value(r) }),
                "after" if s.after.len() >= keep => {}
                "after" => {
                    let origin = if origin_kind.is_null(r) {
                        None
                    } else {
                        let kind = match origin_kind.value(r) {
                            "before" => OriginKind::Before,
                            "cover" => OriginKind::Cover,
                            other => return Err(Error::Format(format!("{file}: row {r}: origin_kind \"{other}\": expected \"before\" or \"cover\""))),
                        };
                        Some(Origin { kind, index: origin_index.value(r) as usize, d: origin_d.value(r), chain: origin_chain.value(r) as usize })
                    };
                    s.after.push(After {
                        q: config(),
                        d: d.value(r),
                        before_index: (!before_index.is_null(r)).then(|| before_index.value(r) as usize),
                        origin,
                        position_error: floats[0].value(r),
                        axis_error: floats[1].value(r),
                        clearance: floats[2].value(r),
                        sensitivity: option(floats[3], r),
                        worst_omega: option(floats[4], r),
                        resonance_margin: option(floats[5], r),
                    });
                }
                other => return Err(Error::Format(format!("{file}: row {r}: set \"{other}\": expected \"before\" or \"after\""))),
            }
        }
    }
    Library::assemble(parsed, file)
}
