//! What the Table I twins share outside their scans: the command line (a library, M) and the
//! median by the library's own rule.

/// A Table I twin's command line: `LIBRARY.json [M [more…]]`.
#[allow(dead_code)]
pub struct Args {
    pub library: serde_json::Value,
    /// Configurations per hole; 500 when not given.
    pub m: usize,
    /// The library's ω keys in its order, and their values.
    pub keys: Vec<String>,
    pub omegas: Vec<f64>,
    /// The arguments after M.
    pub rest: Vec<String>,
}

#[allow(dead_code)]
pub fn args() -> Args {
    let args: Vec<String> = std::env::args().collect();
    let library: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&args[1]).expect("library")).expect("json");
    let m = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(500);
    let keys: Vec<String> = library["holes"][0]["solutions"].as_object().unwrap().keys().cloned().collect();
    let omegas = keys.iter().map(|k| k.parse().unwrap()).collect();
    Args { library, m, keys, omegas, rest: args.into_iter().skip(3).collect() }
}

/// [`rivet::ik::median`] of a list; NaN when it is empty.
pub fn median(mut v: Vec<f64>) -> f64 {
    rivet::ik::median(&mut v).unwrap_or(f64::NAN)
}
