//! Optimising a task in parts on several machines: a shard is a range of the task's holes, and
//! merging the shards' libraries gives the library of one run, bit for bit (each hole's random
//! stream depends only on the seed and the hole's index in the task).

use std::fmt;

use serde::{Deserialize, Serialize};

use super::{Error, Library, LibrarySettings};

/// Holes `start..end` (0-based, end excluded) of the task's hole list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HoleRange {
    pub start: usize,
    pub end: usize,
}

impl HoleRange {
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

impl fmt::Display for HoleRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

/// Which holes an optimisation covers (`--holes A..B`, `--shard i/n`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HoleSelection {
    /// Holes `start..end`.
    Range(HoleRange),
    /// Part `index` (0-based) of `count` near-equal contiguous parts: holes
    /// `⌊index·N/count⌋..⌊(index + 1)·N/count⌋`.
    Shard { index: usize, count: usize },
}

impl HoleSelection {
    /// The range of holes among `total` (`Error::Invalid` on `holes` or `shard` when out of
    /// bounds or empty).
    pub fn resolve(&self, total: usize) -> Result<HoleRange, Error> {
        match *self {
            HoleSelection::Range(r) => {
                if r.start >= r.end {
                    return Err(Error::invalid("holes", format!("{r} is empty: expected A..B with A < B")));
                }
                if r.end > total {
                    return Err(Error::invalid("holes", format!("{r} is out of bounds: the task has {total} holes (0..{total})")));
                }
                Ok(r)
            }
            HoleSelection::Shard { index, count } => {
                if count == 0 || index >= count {
                    return Err(Error::invalid("shard", format!("{index}/{count}: expected i/n with 0 ≤ i < n")));
                }
                if count > total {
                    return Err(Error::invalid("shard", format!("{index}/{count}: the task has {total} holes, fewer than {count} shards")));
                }
                Ok(HoleRange { start: index * total / count, end: (index + 1) * total / count })
            }
        }
    }
}

impl std::str::FromStr for HoleSelection {
    type Err = String;

    /// `A..B` (a range) or `i/n` (a shard).
    fn from_str(text: &str) -> Result<HoleSelection, String> {
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| format!("`{s}` is not a whole number"));
        if let Some((a, b)) = text.split_once("..") {
            return Ok(HoleSelection::Range(HoleRange { start: number(a)?, end: number(b)? }));
        }
        if let Some((i, n)) = text.split_once('/') {
            return Ok(HoleSelection::Shard { index: number(i)?, count: number(n)? });
        }
        Err(format!("`{text}`: expected A..B (holes A to B − 1, 0-based) or i/n (shard i of n)"))
    }
}

/// `settings` without what differs between machines running the same task (the paths of the
/// task, robot and scene files) and without the shard: what the parts of one run share.
fn shared(settings: &LibrarySettings) -> LibrarySettings {
    LibrarySettings { source: String::new(), robot: String::new(), scene: String::new(), shard: None, ..settings.clone() }
}

impl Library {
    /// The holes of the task this library covers.
    pub fn range(&self) -> HoleRange {
        self.settings.shard.unwrap_or(HoleRange { start: 0, end: self.settings.hole_ids.len() })
    }

    /// The library of one run from the libraries of its shards: the same task (fingerprints,
    /// holes) and settings, each shard complete, no hole twice, together a contiguous range.
    /// The holes come in the task's order; the timing adds the shards' times and evaluations.
    pub fn merge(parts: &[Library]) -> Result<Library, Error> {
        let Some(first) = parts.first() else {
            return Err(Error::invalid("libraries", "nothing to merge: expected at least one library"));
        };
        if first.settings.fingerprint.is_none() {
            return Err(Error::Format(format!("{}: task.fingerprint: the library records no fingerprint of its task (made by an earlier rivet); it cannot be merged", first.name())));
        }
        let reference = shared(&first.settings);
        let ids = &first.settings.hole_ids;
        let mut owner: Vec<Option<usize>> = vec![None; ids.len()];
        let mut ranges: Vec<(HoleRange, usize)> = Vec::new();
        for (k, part) in parts.iter().enumerate() {
            let file = part.name();
            let ours = shared(&part.settings);
            if ours != reference {
                return Err(Error::Format(format!("{file}: task.{}: differs from {}'s; the shards of one run share the task and every setting", differing_field(&reference, &ours), first.name())));
            }
            let range = part.range();
            if range.end > ids.len() || range.is_empty() {
                return Err(Error::Format(format!("{file}: task.shard: {range} is not a range of the task's {} holes", ids.len())));
            }
            if part.holes.len() != range.len() {
                return Err(Error::Format(format!(
                    "{file}: holds {} of the {} holes of its range {range} (an interrupted optimisation?): finish it with `rivet optimize --resume` first",
                    part.holes.len(),
                    range.len()
                )));
            }
            for (i, hole) in part.holes.iter().enumerate() {
                let index = range.start + i;
                if ids[index] != hole.id {
                    return Err(Error::Format(format!("{file}: holes[{i}]: `{}` where the task's hole {index} is `{}`", hole.id, ids[index])));
                }
                if let Some(other) = owner[index] {
                    return Err(Error::Format(format!("{file}: hole `{}` (index {index}) is also in {}: the shards overlap", hole.id, parts[other].name())));
                }
                owner[index] = Some(k);
            }
            ranges.push((range, k));
        }
        ranges.sort_by_key(|(r, _)| r.start);
        for pair in ranges.windows(2) {
            let ((a, _), (b, k)) = (pair[0], pair[1]);
            if a.end != b.start {
                return Err(Error::Format(format!("{}: holes {}..{} are in no shard between {a} and {b}: the merged shards must be contiguous", parts[k].name(), a.end, b.start)));
            }
        }
        let whole = HoleRange { start: ranges[0].0.start, end: ranges.last().expect("one at least").0.end };
        let mut settings = first.settings.clone();
        settings.shard = (whole.len() != ids.len()).then_some(whole);
        let holes = ranges.iter().flat_map(|&(_, k)| parts[k].holes.iter().cloned()).collect();
        let seconds = parts.iter().map(|p| p.timing.total_s).sum();
        let threads = parts.iter().map(|p| p.timing.threads).max().unwrap_or(0);
        Ok(Library::new(settings, holes, seconds, threads))
    }
}

/// The first field (dotted path) in which two settings records differ.
fn differing_field(a: &LibrarySettings, b: &LibrarySettings) -> String {
    fn walk(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Option<String> {
        match (a, b) {
            (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                x.iter().find_map(|(k, v)| walk(v, y.get(k).unwrap_or(&serde_json::Value::Null), &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }))
            }
            _ if a != b => Some(path.to_string()),
            _ => None,
        }
    }
    let (a, b) = (serde_json::to_value(a).unwrap_or_default(), serde_json::to_value(b).unwrap_or_default());
    walk(&a, &b, "").unwrap_or_else(|| "settings".into())
}
