//! Value parsers shared by the commands.

/// A comma-separated list of numbers, one argument (a newtype, so that clap does not take it
/// for a repeated argument).
#[derive(Clone, Debug, PartialEq)]
pub struct FloatList(pub Vec<f64>);

/// A comma-separated list of finite numbers: `0.1,-2,3e-3`.
pub fn float_list(text: &str) -> Result<FloatList, String> {
    parse_floats(text).map(FloatList)
}

/// A λ list: numbers ≥ 0 and `inf`.
pub fn lambda_list(text: &str) -> Result<FloatList, String> {
    rivet::pipeline::parse_lambdas(text).map(FloatList)
}

fn parse_floats(text: &str) -> Result<Vec<f64>, String> {
    let values: Result<Vec<f64>, String> = text
        .split(',')
        .map(|t| {
            let t = t.trim();
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("expected comma-separated finite numbers, found `{t}`")),
            }
        })
        .collect();
    let values = values?;
    if values.is_empty() {
        return Err("expected at least one number".into());
    }
    Ok(values)
}

/// A finite number.
pub fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected a finite number, found `{text}`")),
    }
}

/// A finite number ≥ 0.
pub fn non_negative(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a finite number ≥ 0, found `{text}`")),
    }
}

/// Three finite numbers `x,y,z`.
pub fn vector3(text: &str) -> Result<[f64; 3], String> {
    match parse_floats(text)?.as_slice() {
        &[x, y, z] => Ok([x, y, z]),
        other => Err(format!("expected three numbers x,y,z, found {}", other.len())),
    }
}

/// `--threads` (default: all cores), at least 1.
pub fn thread_count(threads: Option<usize>) -> Result<usize, super::Failure> {
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    if threads == 0 {
        return Err(super::Failure::Usage(anyhow::anyhow!("--threads: expected at least 1, found 0")));
    }
    Ok(threads)
}

/// A pool of `--threads` workers (default: all cores) and its size.
pub fn thread_pool(threads: Option<usize>) -> Result<(rayon::ThreadPool, usize), super::Failure> {
    let threads = thread_count(threads)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| super::Failure::Failed(anyhow::anyhow!("thread pool: {e}")))?;
    Ok((pool, threads))
}
