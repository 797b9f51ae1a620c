//! `rivet._rivet`: the Python door onto the rivet library. Arrays in and out are numpy float64;
//! batch calls run in parallel with the interpreter released; long calls (optimise, plan,
//! replan) end within a second of Ctrl-C with `KeyboardInterrupt`, keeping what was finished.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyType};
use rayon::prelude::*;

use rivet::dynamics::{composite_inertias, mass_matrix_from_composites};
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::pipeline::{HoleRange, HoleSelection, OptimizeRequest, PlanRequest};
use rivet::vibration::{displacement, displacement_gradient, impact, natural_frequencies, Gains, ImpactKernel, Metric, VibrationSettings};

/// mimalloc, as in the binary: the model's hot paths make many small short-lived allocations.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

// ---------------------------------------------------------------------------------------------
// Errors

/// An exception of `rivet._errors` (defined in Python, so that each is also the built-in
/// exception it is a kind of: `InvalidInputError` a `ValueError`, `NotFoundError` a
/// `FileNotFoundError`, …).
fn error(py: Python<'_>, kind: &str, message: impl Into<String>) -> PyErr {
    let message = message.into();
    match py.import("rivet._errors").and_then(|m| m.getattr(kind)) {
        Ok(class) => match class.cast_into::<PyType>() {
            Ok(class) => PyErr::from_type(class, message),
            Err(e) => PyErr::from(e),
        },
        Err(e) => e,
    }
}

fn invalid(py: Python<'_>, message: impl Into<String>) -> PyErr {
    error(py, "InvalidInputError", message)
}

/// rivet's error as a Python exception with rivet's message.
fn raise(py: Python<'_>, e: rivet::Error) -> PyErr {
    use rivet::task::TaskError;
    let message = e.to_string();
    match e {
        rivet::Error::Invalid { .. } => error(py, "InvalidInputError", message),
        rivet::Error::Io { kind: std::io::ErrorKind::NotFound, .. } | rivet::Error::Task(TaskError::Read { kind: std::io::ErrorKind::NotFound, .. }) => error(py, "NotFoundError", message),
        rivet::Error::Io { .. } | rivet::Error::Task(TaskError::Read { .. }) => error(py, "FileError", message),
        rivet::Error::Format(_) | rivet::Error::Task(_) => error(py, "FormatError", message),
        rivet::Error::Failed(_) => error(py, "PlanningError", message),
        rivet::Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
    }
}

// ---------------------------------------------------------------------------------------------
// Arrays

/// Joint vectors from Python: one (`single`) or a batch, row-major.
struct Configurations {
    values: Vec<f64>,
    rows: usize,
    single: bool,
}

impl Configurations {
    fn row(&self, i: usize, n: usize) -> &[f64] {
        &self.values[i * n..(i + 1) * n]
    }
}

/// `q` as float64 joint vectors of length `n`: shape `(n,)` or `(N, n)`; any array-like that
/// numpy turns into float64 is taken; every value finite.
fn configurations(py: Python<'_>, name: &str, q: &Bound<'_, PyAny>, n: usize) -> PyResult<Configurations> {
    let array: PyReadonlyArrayDyn<'_, f64> = match q.extract() {
        Ok(a) => a,
        Err(_) => {
            let numpy = py.import("numpy")?;
            let converted = numpy.call_method1("asarray", (q, "float64")).map_err(|e| {
                let found = q.get_type().name().map(|t| t.to_string()).unwrap_or_default();
                invalid(py, format!("{name}: expected an array of joint values (float64), found {found}: {}", e.value(py)))
            })?;
            converted.extract().map_err(|_| invalid(py, format!("{name}: expected an array of joint values (float64)")))?
        }
    };
    let shape = array.shape().to_vec();
    let (rows, single) = match shape.as_slice() {
        [m] if *m == n => (1, true),
        [rows, m] if *m == n => (*rows, false),
        _ => return Err(invalid(py, format!("{name}: expected shape ({n},) or (N, {n}), found {shape:?}"))),
    };
    let values: Vec<f64> = match array.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    };
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        let (row, col) = (k / n, k % n);
        let at = if single { format!("{name}[{col}]") } else { format!("{name}[{row}, {col}]") };
        return Err(invalid(py, format!("{at}: expected a finite number, found {}", values[k])));
    }
    Ok(Configurations { values, rows, single })
}

/// `values` (row-major, `rows` × `shape`) as an array of shape `shape` or `(rows, *shape)`.
fn array<'py>(py: Python<'py>, values: Vec<f64>, rows: usize, single: bool, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let mut dims: Vec<usize> = if single { Vec::new() } else { vec![rows] };
    dims.extend_from_slice(shape);
    let flat = PyArray1::from_vec(py, values);
    if dims.len() == 1 {
        return Ok(flat.into_any());
    }
    Ok(flat.reshape(dims)?.into_any())
}

/// Runs `f` on every row in parallel (the interpreter released), each giving `width` values.
fn per_row(py: Python<'_>, q: &Configurations, n: usize, width: usize, f: impl Fn(&[f64]) -> Result<Vec<f64>, String> + Sync + Send) -> PyResult<Vec<f64>> {
    let out: Result<Vec<Vec<f64>>, (usize, String)> = py.detach(|| {
        if q.rows == 1 {
            return f(q.row(0, n)).map(|v| vec![v]).map_err(|e| (0, e));
        }
        (0..q.rows).into_par_iter().map(|i| f(q.row(i, n)).map_err(|e| (i, e))).collect()
    });
    match out {
        Ok(rows) => {
            let mut flat = Vec::with_capacity(q.rows * width);
            rows.into_iter().for_each(|r| flat.extend(r));
            Ok(flat)
        }
        Err((i, e)) => Err(error(py, "ModelError", if q.single { e } else { format!("q[{i}]: {e}") })),
    }
}

/// [`per_row`] for the impact metric through `kernel`'s batch: `width` values per row (`d`, then
/// `∂d/∂q` when `gradient`), each equal to the bit to what `general` gives for that row, which
/// decides the rows the kernel hands back.
#[allow(clippy::too_many_arguments)]
fn kernel_rows(
    py: Python<'_>,
    q: &Configurations,
    n: usize,
    width: usize,
    kernel: &ImpactKernel,
    omega: f64,
    gradient: bool,
    general: impl Fn(&[f64]) -> Result<Vec<f64>, String> + Sync + Send,
) -> PyResult<Vec<f64>> {
    const CHUNK: usize = 64;
    let out: Result<Vec<Vec<f64>>, (usize, String)> = py.detach(|| {
        q.values
            .par_chunks(CHUNK * n)
            .enumerate()
            .map(|(c, rows)| {
                let mut flat = Vec::with_capacity(rows.len() / n * width);
                let (mut full, mut values) = (Vec::new(), Vec::new());
                if gradient {
                    kernel.evaluate_batch(rows, omega, &mut full);
                } else {
                    kernel.value_batch(rows, omega, &mut values);
                }
                for (i, row) in rows.chunks_exact(n).enumerate() {
                    let done = if gradient {
                        full[i].map(|e| {
                            flat.push(e.value);
                            flat.extend_from_slice(&e.gradient[..n]);
                        })
                    } else {
                        values[i].map(|d| flat.push(d))
                    };
                    if done.is_none() {
                        flat.extend(general(row).map_err(|m| (c * CHUNK + i, m))?);
                    }
                }
                Ok(flat)
            })
            .collect()
    });
    match out {
        Ok(chunks) => Ok(chunks.concat()),
        Err((i, e)) => Err(error(py, "ModelError", format!("q[{i}]: {e}"))),
    }
}

/// Runs `work` on another thread with a stop flag, the interpreter released, checking for
/// Ctrl-C every 50 ms: on it the flag is set and, once `work` returns what it finished,
/// `KeyboardInterrupt` is raised with that as its `partial` attribute (made by `keep`).
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce(&AtomicBool) -> T + Send, keep: impl FnOnce(Python<'_>, T) -> PyResult<Py<PyAny>>) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let slot: (Mutex<Option<T>>, Condvar) = (Mutex::new(None), Condvar::new());
    let (result, interrupt) = std::thread::scope(|scope| {
        let (stop, slot) = (&stop, &slot);
        scope.spawn(move || {
            let value = work(stop);
            *slot.0.lock().unwrap() = Some(value);
            slot.1.notify_all();
        });
        let mut interrupt: Option<PyErr> = None;
        loop {
            let done = py.detach(|| {
                let guard = slot.0.lock().unwrap();
                let (mut guard, _) = slot.1.wait_timeout_while(guard, Duration::from_millis(50), |v| v.is_none()).unwrap();
                guard.take()
            });
            if let Some(value) = done {
                return (value, interrupt);
            }
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::SeqCst);
                    interrupt = Some(e);
                }
            }
        }
    });
    match interrupt {
        None => Ok(result),
        Some(e) => {
            let partial = keep(py, result)?;
            e.value(py).setattr("partial", partial)?;
            Err(e)
        }
    }
}

/// A rayon pool of `threads` workers, or `None` for the global pool.
fn pool(py: Python<'_>, threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(invalid(py, "threads: expected at least 1, found 0")),
        Some(n) => rayon::ThreadPoolBuilder::new().num_threads(n).build().map(Some).map_err(|e| error(py, "Error", format!("thread pool: {e}"))),
    }
}

/// `f` in `pool`, or in the global pool.
fn install<T: Send>(pool: &Option<rayon::ThreadPool>, f: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

fn json_to_python<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (value.to_string(),))
}

fn metric_of(py: Python<'_>, name: Option<&str>, default: Metric) -> PyResult<Metric> {
    match name {
        None => Ok(default),
        Some("impact") => Ok(Metric::Impact),
        Some("peak") => Ok(Metric::Peak),
        Some(other) => Err(invalid(py, format!("metric: expected \"impact\" or \"peak\", found \"{other}\""))),
    }
}

// ---------------------------------------------------------------------------------------------
// Robot

/// A serial robot: its chain, inertias, limits and collision geometry.
#[pyclass(module = "rivet", name = "Robot", frozen)]
struct Robot {
    robot: rivet::model::Robot,
}

#[pymethods]
impl Robot {
    /// The embedded Franka Panda with its bucking bar (tip frame `bar_tip`).
    #[staticmethod]
    #[pyo3(signature = (tip = "bar_tip"))]
    fn panda(py: Python<'_>, tip: &str) -> PyResult<Robot> {
        rivet::model::panda(tip).map(|robot| Robot { robot }).map_err(|e| invalid(py, e.to_string()))
    }

    /// A robot from a URDF file, its chain from the root link to the link `tip`; with `srdf`,
    /// MoveIt's semantic description applied (self-collision pairs, named states).
    #[staticmethod]
    #[pyo3(signature = (path, tip, srdf = None))]
    fn from_urdf(py: Python<'_>, path: PathBuf, tip: &str, srdf: Option<PathBuf>) -> PyResult<Robot> {
        rivet::task::load_robot(Some(&path), tip, srdf.as_deref()).map(|robot| Robot { robot }).map_err(|e| match &e {
            rivet::model::ModelError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => error(py, "NotFoundError", e.to_string()),
            rivet::model::ModelError::Io { .. } => error(py, "FileError", e.to_string()),
            _ => error(py, "FormatError", e.to_string()),
        })
    }

    /// Number of movable joints.
    #[getter]
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    #[getter]
    fn name(&self) -> String {
        self.robot.name.clone()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot.joint_names().into_iter().map(str::to_string).collect()
    }

    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.robot.lower_limits())
    }

    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.robot.upper_limits())
    }

    /// The SRDF's group state `name` (e.g. `ready`) as a joint vector.
    fn named_state<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.robot.named_state(name).map(|q| PyArray1::from_vec(py, q)).map_err(|e| invalid(py, e.to_string()))
    }

    /// The tip's pose in the base frame, 4 × 4 (or N × 4 × 4 for a batch).
    fn forward_kinematics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.dof();
        let q = configurations(py, "q", q, n)?;
        let values = per_row(py, &q, n, 16, |q| {
            let pose = forward_kinematics(&self.robot, q).world_from_tip;
            let mut m = vec![0.0; 16];
            for i in 0..3 {
                for j in 0..3 {
                    m[4 * i + j] = pose.rotation[(i, j)];
                }
                m[4 * i + 3] = pose.translation[i];
            }
            m[15] = 1.0;
            Ok(m)
        })?;
        array(py, values, q.rows, q.single, &[4, 4])
    }

    /// The tip's Jacobian in the base frame's axes, linear rows first: 6 × n (or N × 6 × n).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.dof();
        let q = configurations(py, "q", q, n)?;
        let values = per_row(py, &q, n, 6 * n, |q| {
            let j = tip_jacobian(&forward_kinematics(&self.robot, q));
            Ok((0..6).flat_map(|r| (0..n).map(move |c| (r, c))).map(|(r, c)| j[(r, c)]).collect())
        })?;
        array(py, values, q.rows, q.single, &[6, n])
    }

    /// The joint-space mass matrix M(q): n × n (or N × n × n).
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.dof();
        let q = configurations(py, "q", q, n)?;
        let values = per_row(py, &q, n, n * n, |q| {
            let kin = forward_kinematics(&self.robot, q);
            let m = mass_matrix_from_composites(&kin, &composite_inertias(&self.robot, &kin));
            Ok((0..n).flat_map(|r| (0..n).map(move |c| (r, c))).map(|(r, c)| m[(r, c)]).collect())
        })?;
        array(py, values, q.rows, q.single, &[n, n])
    }

    /// Undamped natural frequencies (rad/s, ascending) of M(q) with joint stiffness K (N·m/rad;
    /// one value for all joints or one per joint): n (or N × n).
    #[pyo3(signature = (q, stiffness = None))]
    fn natural_frequencies<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, stiffness: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.dof();
        let k = gains(py, "stiffness", stiffness, 1e5)?;
        let settings = VibrationSettings { stiffness: k, ..Default::default() };
        let model = settings.resolve(n).map_err(|e| invalid(py, e.to_string()))?;
        let q = configurations(py, "q", q, n)?;
        let values = per_row(py, &q, n, n, |q| {
            let kin = forward_kinematics(&self.robot, q);
            let m = mass_matrix_from_composites(&kin, &composite_inertias(&self.robot, &kin));
            natural_frequencies(&m, &model.stiffness).map_err(|e| e.to_string())
        })?;
        array(py, values, q.rows, q.single, &[n])
    }

    fn __repr__(&self) -> String {
        format!("rivet.Robot({:?}, {} joints, tip {:?})", self.robot.name, self.robot.dof(), self.robot.tip_frame)
    }
}

/// Joint gains from Python: a number for every joint, or a sequence of one per joint.
fn gains(py: Python<'_>, name: &str, value: Option<&Bound<'_, PyAny>>, default: f64) -> PyResult<Gains> {
    let Some(value) = value else { return Ok(Gains::Uniform(default)) };
    if let Ok(v) = value.extract::<f64>() {
        return Ok(Gains::Uniform(v));
    }
    value.extract::<Vec<f64>>().map(Gains::PerJoint).map_err(|_| invalid(py, format!("{name}: expected a number or a sequence of numbers, one per joint")))
}

// ---------------------------------------------------------------------------------------------
// Vibration

/// The vibration model of a robot under a hammer: joint stiffness and damping, the pulse train
/// of the force (amplitude, duty, harmonics), the response rows and the metric of `d`.
#[pyclass(module = "rivet", name = "VibrationModel", frozen)]
struct VibrationModel {
    robot: rivet::model::Robot,
    model: rivet::vibration::VibrationModel,
    /// The fixed-size kernel of the `impact` metric, where it covers the model.
    kernel: Option<ImpactKernel>,
}

#[pymethods]
impl VibrationModel {
    #[new]
    #[pyo3(signature = (robot, stiffness = None, damping = None, amplitude = 550.0, duty = 0.08, harmonics = 9, rows = 3, metric = "impact", force_direction = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &Robot,
        stiffness: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        amplitude: f64,
        duty: f64,
        harmonics: usize,
        rows: usize,
        metric: &str,
        force_direction: Option<[f64; 3]>,
    ) -> PyResult<VibrationModel> {
        let settings = VibrationSettings {
            stiffness: gains(py, "stiffness", stiffness, 1e5)?,
            damping: gains(py, "damping", damping, 0.06)?,
            amplitude,
            duty,
            harmonics,
            rows,
            metric: metric_of(py, Some(metric), Metric::Impact)?,
            force_direction,
            omega_band: 0.0,
        };
        let model = settings.resolve(robot.robot.dof()).map_err(|e| invalid(py, e.to_string()))?;
        let kernel = ImpactKernel::new(&robot.robot, &model);
        Ok(VibrationModel { robot: robot.robot.clone(), model, kernel })
    }

    /// The tip displacement `d` (m) under the hammer at fundamental ω (rad/s), `metric`
    /// `impact` or `peak` (default: the model's); with `gradient`, also ∂d/∂q. A batch (N × n)
    /// gives arrays (N,) and (N, n).
    #[pyo3(signature = (q, omega, metric = None, gradient = false))]
    fn displacement<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, omega: f64, metric: Option<&str>, gradient: bool) -> PyResult<Bound<'py, PyAny>> {
        if !(omega.is_finite() && omega > 0.0) {
            return Err(invalid(py, format!("omega: expected a positive frequency in rad/s, found {omega}")));
        }
        let metric = metric_of(py, metric, self.model.metric)?;
        let n = self.robot.dof();
        let q = configurations(py, "q", q, n)?;
        let width = if gradient { 1 + n } else { 1 };
        // A batch of the impact metric goes through the kernel's SIMD lanes, 64 rows per task;
        // a row the kernel hands back, by the general path as a single row would.
        let kernel = self.kernel.as_ref().filter(|_| metric == Metric::Impact && q.rows > 1);
        let values = if let Some(kernel) = kernel {
            kernel_rows(py, &q, n, width, kernel, omega, gradient, |q| {
                if gradient {
                    let g = displacement_gradient(&self.robot, &self.model, q, omega, metric).map_err(|e| e.to_string())?;
                    Ok(std::iter::once(g.value).chain(g.gradient.iter().copied()).collect())
                } else {
                    value(&self.robot, &self.model, q, omega, metric).map(|d| vec![d])
                }
            })?
        } else { per_row(py, &q, n, width, |q| {
            if gradient {
                let g = displacement_gradient(&self.robot, &self.model, q, omega, metric).map_err(|e| e.to_string())?;
                Ok(std::iter::once(g.value).chain(g.gradient.iter().copied()).collect())
            } else {
                value(&self.robot, &self.model, q, omega, metric).map(|d| vec![d])
            }
        })? };
        if !gradient {
            if q.single {
                return Ok(values[0].into_pyobject(py)?.into_any());
            }
            return array(py, values, q.rows, false, &[]);
        }
        let d: Vec<f64> = values.chunks(width).map(|c| c[0]).collect();
        let g: Vec<f64> = values.chunks(width).flat_map(|c| c[1..].iter().copied()).collect();
        let d = if q.single { d[0].into_pyobject(py)?.into_any() } else { array(py, d, q.rows, false, &[])? };
        let g = array(py, g, q.rows, q.single, &[n])?;
        Ok(pyo3::types::PyTuple::new(py, [d, g])?.into_any())
    }

    /// Seconds per native call of `displacement` for one configuration, over `calls` calls
    /// (no Python in between): the benchmark's measure of the bindings' own cost.
    #[pyo3(signature = (q, omega, calls, gradient = true))]
    fn _native_seconds_per_call(&self, py: Python<'_>, q: Vec<f64>, omega: f64, calls: usize, gradient: bool) -> PyResult<f64> {
        let metric = self.model.metric;
        let started = std::time::Instant::now();
        let mut sink = 0.0;
        for _ in 0..calls.max(1) {
            sink += if gradient {
                displacement_gradient(&self.robot, &self.model, std::hint::black_box(&q), omega, metric).map(|g| g.value).map_err(|e| invalid(py, e.to_string()))?
            } else {
                value(&self.robot, &self.model, std::hint::black_box(&q), omega, metric).map_err(|e| invalid(py, e))?
            };
        }
        std::hint::black_box(sink);
        Ok(started.elapsed().as_secs_f64() / calls.max(1) as f64)
    }

    /// Undamped natural frequencies (rad/s) with the model's stiffness.
    fn natural_frequencies<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.dof();
        let q = configurations(py, "q", q, n)?;
        let values = per_row(py, &q, n, n, |q| {
            let kin = forward_kinematics(&self.robot, q);
            let m = mass_matrix_from_composites(&kin, &composite_inertias(&self.robot, &kin));
            natural_frequencies(&m, &self.model.stiffness).map_err(|e| e.to_string())
        })?;
        array(py, values, q.rows, q.single, &[n])
    }
}

/// `d` at one configuration: `impact` by the cheap path (no peak search), `peak` by the full
/// response.
fn value(robot: &rivet::model::Robot, model: &rivet::vibration::VibrationModel, q: &[f64], omega: f64, metric: Metric) -> Result<f64, String> {
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix_from_composites(&kin, &composite_inertias(robot, &kin));
    match metric {
        Metric::Impact => impact(model, &kin, &jac, &mass, omega).map(|(d, _)| d).map_err(|e| e.to_string()),
        Metric::Peak => displacement(model, &kin, &jac, &mass, omega).map(|r| r.metric(metric)).map_err(|e| e.to_string()),
    }
}

// ---------------------------------------------------------------------------------------------
// Library and Plan

/// Configurations per hole and ω, with what they were made for (`LIBRARY.json`).
#[pyclass(module = "rivet", name = "Library", frozen)]
struct Library {
    library: rivet::Library,
}

#[pymethods]
impl Library {
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Library> {
        let library = py.detach(|| rivet::Library::load(&path)).map_err(|e| raise(py, e))?;
        Ok(Library { library })
    }

    /// Written atomically.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.library.save(&path)).map_err(|e| raise(py, e))
    }

    /// A library from its JSON text (`to_json()`); `name` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<json>"))]
    fn from_json(py: Python<'_>, text: &str, name: &str) -> PyResult<Library> {
        let library = py.detach(|| rivet::Library::parse(text, name)).map_err(|e| raise(py, e))?;
        Ok(Library { library })
    }

    /// The library of one run from its shards' libraries (`Cell.optimize(shard=…)`), in any
    /// order: the same as optimising every hole at once, bit for bit.
    #[staticmethod]
    fn merge(py: Python<'_>, libraries: Vec<PyRef<'_, Library>>) -> PyResult<Library> {
        let parts: Vec<rivet::Library> = libraries.iter().map(|l| l.library.clone()).collect();
        let library = py.detach(|| rivet::Library::merge(&parts)).map_err(|e| raise(py, e))?;
        Ok(Library { library })
    }

    /// The holes of the task this library covers, `(start, end)` (end excluded).
    #[getter]
    fn range(&self) -> (usize, usize) {
        let r = self.library.range();
        (r.start, r.end)
    }

    /// Whether it is a shard (part of the task's holes) rather than a whole run.
    #[getter]
    fn is_shard(&self) -> bool {
        self.library.settings.shard.is_some()
    }

    #[getter]
    fn hole_ids(&self) -> Vec<String> {
        self.library.holes.iter().map(|h| h.id.clone()).collect()
    }

    #[getter]
    fn omegas(&self) -> Vec<f64> {
        self.library.settings.optimize.omegas.clone()
    }

    /// What the library was made for and with (its `task` field).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &serde_json::to_value(&self.library.settings).expect("settings serialise"))
    }

    fn __len__(&self) -> usize {
        self.library.holes.len()
    }

    /// The After configurations of a hole at ω (default: the library's first), in the library's order: M × n.
    #[pyo3(signature = (hole, omega = None))]
    fn configurations<'py>(&self, py: Python<'py>, hole: &str, omega: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let after = self.after(py, hole, omega)?;
        let n = after.first().map(|a| a.q.len()).unwrap_or(0);
        array(py, after.iter().flat_map(|a| a.q.iter().copied()).collect(), after.len(), false, &[n])
    }

    /// Their displacements `d` (m): M.
    #[pyo3(signature = (hole, omega = None))]
    fn displacements<'py>(&self, py: Python<'py>, hole: &str, omega: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let after = self.after(py, hole, omega)?;
        array(py, after.iter().map(|a| a.d).collect(), after.len(), false, &[])
    }

    /// The document as JSON text.
    fn to_json(&self) -> String {
        self.library.to_json_text()
    }

    /// Pickled as its JSON text (every float round-trips), so that a library travels between
    /// the processes of a cluster engine (Dask, Ray, multiprocessing).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((py.import("rivet")?.getattr("_library_from_json")?, (self.to_json(),)))
    }

    fn __eq__(&self, other: &Library) -> bool {
        self.library.settings == other.library.settings && self.library.holes.iter().zip(&other.library.holes).all(|(a, b)| a.id == b.id && a.solutions == b.solutions) && self.library.holes.len() == other.library.holes.len()
    }

    fn __repr__(&self) -> String {
        format!("rivet.Library({} holes, ω = {:?})", self.library.holes.len(), self.library.settings.optimize.omegas)
    }
}

impl Library {
    fn after(&self, py: Python<'_>, hole: &str, omega: Option<f64>) -> PyResult<&[rivet::ik::After]> {
        let h = self.library.hole(hole).ok_or_else(|| invalid(py, format!("hole: unknown hole id `{hole}`")))?;
        let key = rivet::ik::omega_key(omega.unwrap_or_else(|| h.solutions.first().map(|s| s.omega).unwrap_or(0.0)));
        let s = h.solutions.iter().find(|s| rivet::ik::omega_key(s.omega) == key).ok_or_else(|| invalid(py, format!("omega: hole `{hole}` has no configurations at ω = {key} rad/s")))?;
        Ok(&s.after)
    }
}

/// A planned tour (`PLAN.json`).
#[pyclass(module = "rivet", name = "Plan", frozen)]
struct Plan {
    plan: rivet::Plan,
}

#[pymethods]
impl Plan {
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Plan> {
        rivet::Plan::load(&path).map(|plan| Plan { plan }).map_err(|e| raise(py, e))
    }

    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        self.plan.save(&path).map_err(|e| raise(py, e))
    }

    /// Every waypoint, start to end: N × n.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.plan.path.first().map(Vec::len).unwrap_or(0);
        array(py, self.plan.path.iter().flatten().copied().collect(), self.plan.path.len(), false, &[n])
    }

    /// Per waypoint, the hole it is in contact with (None between holes).
    #[getter]
    fn path_holes(&self) -> Vec<Option<String>> {
        self.plan.path_holes.clone()
    }

    /// The visited holes in order.
    #[getter]
    fn order(&self) -> Vec<String> {
        self.plan.order.clone()
    }

    /// Per visited hole: `hole`, `index`, `q`, `d`.
    #[getter]
    fn selected<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &serde_json::to_value(&self.plan.selected).expect("serialises"))
    }

    /// Holes left out, with the reason.
    #[getter]
    fn skipped<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &serde_json::to_value(&self.plan.skipped).expect("serialises"))
    }

    /// trajectory_length (rad), mean_displacement (m), timings, valid, ….
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &serde_json::to_value(&self.plan.metrics).expect("serialises"))
    }

    /// Every segment solved and every motion certified collision-free.
    #[getter]
    fn valid(&self) -> bool {
        self.plan.valid()
    }

    /// Some segment has no motion.
    #[getter]
    fn partial(&self) -> bool {
        self.plan.partial()
    }

    /// The document as JSON text.
    fn to_json(&self) -> String {
        rivet::output::to_json_lines(&self.plan.to_json())
    }

    /// With `[[cell.station]]`, the tour's part at each station: `station`, `order`,
    /// `first_segment`, `segments`, `first_waypoint`, `waypoints`; empty without stations.
    #[getter]
    fn stations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &serde_json::to_value(&self.plan.stations).expect("serialises"))
    }

    /// Seconds per hole and of the tour (`None` until timed: `Cell.time_plan`).
    #[getter]
    fn timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.plan.timing {
            Some(t) => json_to_python(py, &serde_json::to_value(t).expect("serialises")),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The document as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.plan.to_json())
    }

    fn __repr__(&self) -> String {
        format!("rivet.Plan({} holes, {:.3} rad, valid = {})", self.plan.order.len(), self.plan.metrics.trajectory_length, self.plan.valid())
    }
}

// ---------------------------------------------------------------------------------------------
// Trajectory

/// A timed trajectory: steps (move, approach, dwell, retreat) one after another, each from rest
/// to rest, within the joints' velocity, acceleration and jerk limits at 1 kHz.
#[pyclass(module = "rivet", name = "Trajectory", frozen)]
struct Trajectory {
    trajectory: rivet::timing::Trajectory,
}

#[pymethods]
impl Trajectory {
    /// The trajectory of its JSON form (`trajectory.json`), re-sampled exactly.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Trajectory> {
        serde_json::from_str(text).map(|trajectory| Trajectory { trajectory }).map_err(|e| error(py, "FormatError", format!("trajectory: {e}")))
    }

    fn to_json(&self) -> String {
        serde_json::to_string(&self.trajectory).expect("serialises")
    }

    /// Seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.trajectory.duration()
    }

    /// The steps' kinds, holes and durations.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let steps: Vec<serde_json::Value> = self.trajectory.steps.iter().map(|s| serde_json::json!({"kind": s.kind, "hole": s.hole, "duration": s.duration()})).collect();
        json_to_python(py, &serde_json::Value::Array(steps))
    }

    /// `(q, q̇, q̈)` at `t` s, each (n,).
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyAny>> {
        if !t.is_finite() {
            return Err(invalid(py, format!("t: expected a finite time in s, found {t}")));
        }
        let (q, qd, qdd) = self.trajectory.sample(t);
        Ok(pyo3::types::PyTuple::new(py, [PyArray1::from_vec(py, q), PyArray1::from_vec(py, qd), PyArray1::from_vec(py, qdd)])?.into_any())
    }

    /// Every `1/rate` s: a dict of `t` (N,), `q`, `qd`, `qdd` (N, n) and `step` (N,).
    fn sampled<'py>(&self, py: Python<'py>, rate: f64) -> PyResult<Bound<'py, PyDict>> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(invalid(py, format!("rate: expected a positive number of samples per second, found {rate}")));
        }
        let samples = py.detach(|| self.trajectory.sampled(rate));
        let n = self.trajectory.limits.velocity.len();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, samples.iter().map(|s| s.t).collect()))?;
        for (name, pick) in [("q", 0usize), ("qd", 1), ("qdd", 2)] {
            let values: Vec<f64> = samples.iter().flat_map(|s| [&s.q, &s.qd, &s.qdd][pick].iter().copied()).collect();
            d.set_item(name, array(py, values, samples.len(), false, &[n])?)?;
        }
        d.set_item("step", samples.iter().map(|s| s.step).collect::<Vec<usize>>())?;
        Ok(d)
    }

    /// The joint limits it keeps: `velocity`, `acceleration`, `jerk`.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &serde_json::to_value(&self.trajectory.limits).expect("serialises"))
    }
}

// ---------------------------------------------------------------------------------------------
// Cell

/// A riveting cell: robot, structure and holes, collision world, vibration model and settings.
#[pyclass(module = "rivet", name = "Cell", frozen)]
struct Cell {
    cell: rivet::Cell,
}

fn order_of(py: Python<'_>, order: Option<&Bound<'_, PyAny>>) -> PyResult<Option<rivet::task::Order>> {
    let Some(order) = order else { return Ok(None) };
    if let Ok(s) = order.extract::<String>() {
        return match s.as_str() {
            "task" => Ok(Some(rivet::task::Order::Task)),
            "tsp" => Ok(Some(rivet::task::Order::Tsp)),
            other => Err(invalid(py, format!("order: expected \"task\", \"tsp\" or a list of hole ids, found \"{other}\""))),
        };
    }
    order.extract::<Vec<String>>().map(|ids| Some(rivet::task::Order::Ids(ids))).map_err(|_| invalid(py, "order: expected \"task\", \"tsp\" or a list of hole ids"))
}

#[pymethods]
impl Cell {
    /// The cell of a task file (TOML).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Cell> {
        let cell = py.detach(|| rivet::Cell::load(&path)).map_err(|e| raise(py, e))?;
        warn(py, &cell)?;
        Ok(Cell { cell })
    }

    /// The embedded default: the Panda with its bucking bar before the 64-hole panel.
    #[staticmethod]
    fn default(py: Python<'_>) -> Cell {
        Cell { cell: py.detach(rivet::Cell::embedded) }
    }

    #[getter]
    fn robot(&self) -> Robot {
        Robot { robot: self.cell.task.robot.clone() }
    }

    #[getter]
    fn hole_ids(&self) -> Vec<String> {
        self.cell.task.scene.holes.iter().map(|h| h.id.clone()).collect()
    }

    /// The task file, or `embedded:default`.
    #[getter]
    fn source(&self) -> String {
        self.cell.task.source.clone()
    }

    /// Warnings of the task (also issued as Python warnings when it is loaded).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.cell.warnings()
    }

    /// The names of the task's `[[cell.station]]`s, in the order they are worked.
    #[getter]
    fn stations(&self) -> Vec<String> {
        self.cell.task.cell.stations.iter().map(|s| s.name.clone()).collect()
    }

    /// One configuration against the joint limits, the structure and the robot itself: `valid`,
    /// `within_limits`, `collisions` (pairs of names), `clearance` (m) and `closest` (a pair);
    /// from the named station's base with `station`, else from the scene's.
    #[pyo3(signature = (q, station = None))]
    fn check<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, station: Option<&str>) -> PyResult<Bound<'py, PyDict>> {
        let q = configurations(py, "q", q, self.cell.task.robot.dof())?;
        if !q.single {
            return Err(invalid(py, format!("q: expected one configuration of shape ({},)", self.cell.task.robot.dof())));
        }
        let at = match station {
            Some(name) => self.cell.station(name).map_err(|e| raise(py, e))?,
            None => &self.cell,
        };
        let r = at.check(&q.values).map_err(|e| raise(py, e))?;
        let d = PyDict::new(py);
        d.set_item("valid", r.valid())?;
        d.set_item("within_limits", r.check.within_limits)?;
        d.set_item("collisions", PyList::new(py, r.check.collisions.iter().map(|p| (p[0].clone(), p[1].clone())))?)?;
        d.set_item("clearance", r.clearance.distance)?;
        d.set_item("closest", r.clearance.pair.map(|p| (p[0].clone(), p[1].clone())))?;
        Ok(d)
    }

    /// Vibration-optimal configurations for every hole (the task's settings unless given).
    /// Ctrl-C raises KeyboardInterrupt with the finished holes as its `partial` Library;
    /// `resume` continues from such a library. `omega_band` = b makes d the worst over
    /// ω(1 ± b); `soft_poses` (faithful mode) keeps Adam's After without the final projection.
    /// `holes = (a, b)` (holes a..b − 1 of the task) or `shard = (i, n)` (shard i of n, 0-based)
    /// optimise a part of the task; `Library.merge` joins the parts into the one run's library.
    #[pyo3(signature = (configs_per_hole = None, omega = None, mode = None, metric = None, seed = None, resume = None, threads = None, omega_band = None, soft_poses = false, holes = None, shard = None))]
    #[allow(clippy::too_many_arguments)]
    fn optimize(
        &self,
        py: Python<'_>,
        configs_per_hole: Option<usize>,
        omega: Option<Vec<f64>>,
        mode: Option<&str>,
        metric: Option<&str>,
        seed: Option<u64>,
        resume: Option<&Library>,
        threads: Option<usize>,
        omega_band: Option<f64>,
        soft_poses: bool,
        holes: Option<(usize, usize)>,
        shard: Option<(usize, usize)>,
    ) -> PyResult<Library> {
        let mut request = OptimizeRequest::of_task(&self.cell.task);
        request.holes = match (holes, shard) {
            (Some(_), Some(_)) => return Err(invalid(py, "holes, shard: give one of them, not both")),
            (Some((start, end)), None) => Some(HoleSelection::Range(HoleRange { start, end })),
            (None, Some((index, count))) => Some(HoleSelection::Shard { index, count }),
            (None, None) => None,
        };
        if let Some(b) = omega_band {
            request.omega_band = b;
        }
        request.soft_poses = soft_poses;
        if let Some(m) = configs_per_hole {
            request.configs_per_hole = m;
        }
        if let Some(w) = omega {
            request.omegas = w;
        }
        if let Some(name) = mode {
            request.mode = name.parse().map_err(|m: String| invalid(py, format!("mode: {m}")))?;
        }
        request.metric = metric_of(py, metric, request.metric)?;
        if let Some(s) = seed {
            request.seed = s;
        }
        let resume = resume.map(|l| &l.library);
        let cell = &self.cell;
        let pool = pool(py, threads)?;
        let library = interruptible(
            py,
            |stop| install(&pool, || cell.optimize(&request, resume, &|_, _| {}, stop)),
            |py, partial| match partial {
                Ok(library) => Ok(Py::new(py, Library { library })?.into_any()),
                Err(_) => Ok(py.None()),
            },
        )?;
        let library = library.map_err(|e| raise(py, e))?;
        Ok(Library { library })
    }

    /// Order, configuration per hole and collision-free motion through them, at ω of a library
    /// made for this cell (the task's settings unless given; `order` is "task", "tsp" or a
    /// list of hole ids; `lambda_` weighs displacement against joint motion).
    #[pyo3(signature = (library, omega = None, selector = None, lambda_ = None, order = None, start = None, seed = None, threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        py: Python<'_>,
        library: &Library,
        omega: Option<f64>,
        selector: Option<&str>,
        lambda_: Option<f64>,
        order: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
        seed: Option<u64>,
        threads: Option<usize>,
    ) -> PyResult<Plan> {
        let mut request = PlanRequest::of_task(&self.cell.task);
        if let Some(w) = omega {
            request.omega = w;
        }
        if let Some(name) = selector {
            request.selector = name.parse().map_err(|m: String| invalid(py, format!("selector: {m}")))?;
        }
        if let Some(l) = lambda_ {
            request.lambda = l;
        }
        if let Some(o) = order_of(py, order)? {
            request.order = o;
        }
        if let Some(q) = start {
            let q = configurations(py, "start", q, self.cell.task.robot.dof())?;
            if !q.single {
                return Err(invalid(py, "start: expected one configuration"));
            }
            request.start = Some(q.values);
        }
        if let Some(s) = seed {
            request.seed = s;
        }
        let cell = &self.cell;
        let pool = pool(py, threads)?;
        let plan = interruptible(py, |stop| install(&pool, || cell.plan(&library.library, &request, None, Some(stop))), |py, _| Ok(py.None()))?;
        let plan = plan.map_err(|e| raise(py, e))?;
        Ok(Plan { plan })
    }

    /// The remaining holes of `plan` replanned from hole `at` (the robot in contact there), in
    /// the operator's new `order` (without `at` and the holes visited before it).
    #[pyo3(signature = (plan, library, at, order, threads = None))]
    fn replan(&self, py: Python<'_>, plan: &Plan, library: &Library, at: &str, order: Vec<String>, threads: Option<usize>) -> PyResult<Plan> {
        let cell = &self.cell;
        let pool = pool(py, threads)?;
        let replanned = interruptible(py, |stop| install(&pool, || cell.replan(&plan.plan, &library.library, at, &order, Some(stop))), |py, _| Ok(py.None()))?;
        let plan = replanned.map_err(|e| raise(py, e))?;
        Ok(Plan { plan })
    }

    /// The plan timed: a copy of it with `timing` (seconds per hole and of the tour), and the
    /// trajectory (the cell's `[limits]`, `[cell] approach_speed` and `dwell_s`).
    fn time_plan(&self, py: Python<'_>, plan: &Plan) -> PyResult<(Plan, Trajectory)> {
        let cell = &self.cell;
        let (trajectory, timing) = py.detach(|| cell.time_plan(&plan.plan)).map_err(|e| raise(py, e))?;
        let mut timed = plan.plan.clone();
        timed.timing = Some(timing);
        Ok((Plan { plan: timed }, Trajectory { trajectory }))
    }

    /// The joint limits of timed trajectories: `velocity`, `acceleration`, `jerk` per joint.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let limits = self.cell.limits().map_err(|e| raise(py, e))?;
        json_to_python(py, &serde_json::to_value(&limits).expect("serialises"))
    }

    fn __repr__(&self) -> String {
        format!("rivet.Cell({:?}: {} with {} holes)", self.cell.task.source, self.cell.task.robot.name, self.cell.task.scene.holes.len())
    }
}

fn warn(py: Python<'_>, cell: &rivet::Cell) -> PyResult<()> {
    let warnings = py.import("warnings")?;
    for w in cell.warnings() {
        warnings.call_method1("warn", (w,))?;
    }
    Ok(())
}

#[pymodule]
fn _rivet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Robot>()?;
    m.add_class::<VibrationModel>()?;
    m.add_class::<Cell>()?;
    m.add_class::<Library>()?;
    m.add_class::<Plan>()?;
    m.add_class::<Trajectory>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
