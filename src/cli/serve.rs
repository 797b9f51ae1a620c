//! `rivet serve`: the operator's station over HTTP. The cell, its library and the progress are
//! held in memory by [`rivet::station`]; this door parses requests, applies actions one at a
//! time in arrival order, starts a replan after each (cancelling the one it supersedes), and
//! tells every browser of each change over server-sent events.

use std::convert::Infallible;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::anyhow;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use clap::Args;
use serde::Deserialize;
use serde_json::{json, Value};
use tokio::sync::{broadcast, oneshot, OnceCell};
use tokio_stream::wrappers::BroadcastStream;
use tokio_stream::StreamExt;

use super::check::load_cell;
use super::{fail, Failure};
use rivet::pipeline::{OptimizeRequest, Plan};
use rivet::station::{Action, Progress, Station};
use rivet::timing::Trajectory;
use rivet::{Cell, Error, Library};

#[derive(Args)]
pub struct ServeArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// A library written by `rivet optimize` for this task.
    #[arg(long, value_name = "LIBRARY.json", conflicts_with = "optimize")]
    library: Option<PathBuf>,
    /// Optimise the library at start (progress shown on the page); the default without
    /// --library, unless the state directory holds a library of the same settings.
    #[arg(long)]
    optimize: bool,
    /// ω of the library to work at, rad/s [default: the task's first, else 70].
    #[arg(long, allow_negative_numbers = true)]
    omega: Option<f64>,
    /// M: the first M configurations of each hole of --library, or M of the optimisation
    /// [default: all of the library's; the task's M when optimising].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    configs_per_hole: Option<usize>,
    /// Address to listen on; anything but loopback requires a token.
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "ADDR:PORT")]
    bind: SocketAddr,
    /// Directory for the progress (`state.json`, `actions.jsonl`, and the library when
    /// optimised at start), written after every action and read back at start.
    #[arg(long, value_name = "DIR")]
    state: Option<PathBuf>,
    /// Required on every request that changes state (`Authorization: Bearer TOKEN`); generated
    /// and printed when --bind is not loopback and none is given.
    #[arg(long, value_name = "TOKEN")]
    token: Option<String>,
    /// Worker threads for optimisation and planning [default: all cores]; results do not depend
    /// on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    threads: Option<usize>,
}

/// Largest request body accepted, bytes.
const BODY_LIMIT: usize = 64 * 1024;

/// The page: self-contained, no outside resource.
const PAGE: &str = include_str!("station.html");

struct App {
    ready: OnceCell<Ready>,
    /// Holes optimised of all, while the library is made at start.
    optimizing: Mutex<Option<(usize, usize)>>,
    /// A start that failed (the page and the API say so).
    failed: Mutex<Option<String>>,
    events: broadcast::Sender<(String, String)>,
    token: Option<String>,
    state_dir: Option<PathBuf>,
    /// Threads of their own for what an action waits for (the selection, the motion to the
    /// current hole), so that it does not queue behind the planning of whole tours.
    quick: Arc<rayon::ThreadPool>,
}

struct Ready {
    station: Arc<Station>,
    /// Every configuration's standoff line computed ahead ([`Station::warm`]).
    warmed: AtomicBool,
    inner: tokio::sync::Mutex<Inner>,
    stats: Mutex<Stats>,
}

/// What changes with every action.
struct Inner {
    progress: Progress,
    /// The newest plan and the version of the progress it was made for.
    plan: Option<(u64, Arc<Plan>)>,
    /// The newest selection (see [`Station::preview`]), shown until its plan is ready.
    preview: Option<(u64, Arc<Plan>)>,
    /// The newest timing: version, and the seconds of the tour with the next motion, or why it
    /// cannot be timed.
    timing: Option<(u64, Result<(f64, Arc<Trajectory>), String>)>,
    /// Set when a newer action supersedes the replan under way.
    stop: Arc<AtomicBool>,
}

#[derive(Default)]
struct Stats {
    /// Seconds from an action's arrival to its tour's selection (what the page shows), and to
    /// its tour's every motion planned and validated, of every replan that finished.
    tour_latencies: Vec<f64>,
    plan_latencies: Vec<f64>,
    superseded: usize,
    actions: usize,
    rejected: usize,
}

/// How a replan ended.
enum Outcome {
    /// The selection, its motions under way.
    Selected,
    Superseded,
    Failed(String),
}

/// An error as the API answers it: status, message, and the field it concerns.
struct ApiError(StatusCode, String, Option<String>);

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(json!({"error": self.1, "field": self.2}))).into_response()
    }
}

impl From<Error> for ApiError {
    fn from(e: Error) -> ApiError {
        match e {
            Error::Invalid { field, message } => ApiError(StatusCode::BAD_REQUEST, format!("{field}: {message}"), Some(field)),
            other => ApiError(StatusCode::INTERNAL_SERVER_ERROR, other.to_string(), None),
        }
    }
}

fn bad_request(message: impl Into<String>) -> ApiError {
    ApiError(StatusCode::BAD_REQUEST, message.into(), None)
}

pub fn run(args: ServeArgs) -> Result<(), Failure> {
    let threads = super::args::thread_count(args.threads)?;
    let _ = rayon::ThreadPoolBuilder::new().num_threads(threads).build_global();
    if args.configs_per_hole == Some(0) {
        return Err(Failure::Usage(anyhow!("--configs-per-hole: expected at least 1, found 0")));
    }
    let loopback = args.bind.ip().is_loopback();
    let token = match (&args.token, loopback) {
        (Some(t), _) if t.trim().is_empty() => return Err(Failure::Usage(anyhow!("--token: expected a non-empty token"))),
        (Some(t), _) => Some(t.clone()),
        (None, true) => None,
        (None, false) => Some(generated_token()),
    };
    if let Some(dir) = &args.state {
        std::fs::create_dir_all(dir).map_err(|e| Failure::Failed(anyhow!("--state: cannot create `{}`: {e}", dir.display())))?;
        rivet::output::check_writable(&dir.join("probe")).map_err(|e| Failure::Failed(anyhow!("--state: cannot write in `{}`: {e}", dir.display())))?;
    }
    let cell = load_cell(args.task.as_ref())?;
    let omega = args.omega.or_else(|| cell.task.omegas.as_ref().map(|w| w[0])).unwrap_or(70.0);
    if !(omega.is_finite() && omega > 0.0) {
        return Err(Failure::Usage(anyhow!("--omega: expected a positive frequency in rad/s, found {omega}")));
    }
    let mut request = OptimizeRequest::of_task(&cell.task);
    request.omegas = vec![omega];
    if let Some(m) = args.configs_per_hole {
        request.configs_per_hole = m;
    }
    // The library: given, kept in the state directory by an earlier start, or made now.
    let saved_library = args.state.as_ref().map(|d| d.join("library.json"));
    let library = match &args.library {
        Some(path) => Some(Library::load_for_planning(path, args.configs_per_hole, cell.task.robot.dof()).map_err(fail)?),
        None => match saved_library.as_ref().filter(|p| p.exists()) {
            Some(path) => {
                let l = Library::load(path).map_err(fail)?;
                // Without --configs-per-hole, the kept library's M is the station's.
                let mut wanted = request.clone();
                if args.configs_per_hole.is_none() {
                    wanted.configs_per_hole = l.settings.optimize.configs_per_hole;
                }
                if l.settings == cell.library_settings(&wanted) {
                    println!("library: {} (made by an earlier start)", path.display());
                    Some(l)
                } else {
                    println!("library: {} was made with other settings; optimising again", path.display());
                    None
                }
            }
            None => None,
        },
    };
    let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().map_err(|e| Failure::Failed(anyhow!("async runtime: {e}")))?;
    let (events, _) = broadcast::channel(256);
    let quick = rayon::ThreadPoolBuilder::new().num_threads(threads).thread_name(|k| format!("rivet-quick-{k}")).build().map_err(|e| Failure::Failed(anyhow!("thread pool: {e}")))?;
    let app = Arc::new(App { ready: OnceCell::new(), optimizing: Mutex::new(None), failed: Mutex::new(None), events, token: token.clone(), state_dir: args.state.clone(), quick: Arc::new(quick) });
    // A library given or kept: the station is ready before the server listens.
    let mut pending = None;
    match library {
        Some(l) => start_station(&app, cell, l, omega).map_err(fail)?,
        None => pending = Some((cell, request)),
    }
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.bind).await.map_err(|e| Failure::Failed(anyhow!("--bind {}: {e}", args.bind)))?;
        let address = listener.local_addr().map_err(|e| Failure::Failed(anyhow!("--bind: {e}")))?;
        match &token {
            Some(t) => println!("rivet serve: http://{address}/?token={t}\ntoken (required on every change): {t}"),
            None => println!("rivet serve: http://{address}/"),
        }
        if app.state_dir.is_none() {
            println!("the progress is not saved (give --state DIR to keep it across restarts)");
        }
        if let Some((cell, request)) = pending {
            let app = app.clone();
            tokio::task::spawn_blocking(move || optimise_at_start(app, cell, request, saved_library));
        }
        let router = router(app.clone());
        axum::serve(listener, router).with_graceful_shutdown(async { tokio::signal::ctrl_c().await.ok(); }).await.map_err(|e| Failure::Failed(anyhow!("server: {e}")))
    })?;
    println!("rivet serve: stopped");
    Ok(())
}

fn generated_token() -> String {
    use rand::RngCore;
    let mut bytes = [0u8; 16];
    rand::rng().fill_bytes(&mut bytes);
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The library made at start, shown on the page as it goes, then the station started.
fn optimise_at_start(app: Arc<App>, cell: Cell, request: OptimizeRequest, saved: Option<PathBuf>) {
    let total = cell.task.scene.holes.len();
    *app.optimizing.lock().unwrap() = Some((0, total));
    let progress = |done: usize, total: usize| {
        *app.optimizing.lock().unwrap() = Some((done, total));
        let _ = app.events.send(("optimizing".into(), json!({"done": done, "total": total}).to_string()));
    };
    println!("optimising {total} holes (M = {}, ω = {})", request.configs_per_hole, request.omegas[0]);
    let result = cell.optimize(&request, None, &progress, &AtomicBool::new(false)).and_then(|library| {
        if let Some(path) = &saved {
            library.save(path)?;
        }
        start_station(&app, cell, library, request.omegas[0])
    });
    *app.optimizing.lock().unwrap() = None;
    match result {
        Ok(()) => println!("library ready"),
        Err(e) => {
            eprintln!("error: {e}");
            *app.failed.lock().unwrap() = Some(e.to_string());
            let _ = app.events.send(("failed".into(), json!({"error": e.to_string()}).to_string()));
        }
    }
}

/// The station on its library, the progress read back from the state directory (or the
/// initial one), and the first tour planned.
fn start_station(app: &Arc<App>, cell: Cell, library: Library, omega: f64) -> Result<(), Error> {
    let station = Station::new(cell, library, omega)?;
    let progress = match &app.state_dir {
        Some(dir) => match station.resume(dir)? {
            Some(p) => {
                println!("progress read back from {}: version {}, {} done, {} skipped, {} remaining", dir.display(), p.version, p.done.len(), p.skipped.len(), p.order.len());
                p
            }
            None => {
                let p = station.initial();
                station.save(dir, &p, None)?;
                p
            }
        },
        None => station.initial(),
    };
    let started = Instant::now();
    let plan = station.plan(&progress, None)?;
    println!("tour of {} holes planned in {:.2} s", plan.order.len(), started.elapsed().as_secs_f64());
    let station = Arc::new(station);
    let version = progress.version;
    let ready = Ready { station: station.clone(), warmed: AtomicBool::new(false), inner: tokio::sync::Mutex::new(Inner { progress, plan: Some((version, Arc::new(plan.clone()))), preview: None, timing: None, stop: Arc::new(AtomicBool::new(false)) }), stats: Mutex::new(Stats::default()) };
    if app.ready.set(ready).is_err() {
        return Err(Error::Failed("the station was started twice".into()));
    }
    let _ = app.events.send(("state".into(), json!({"version": version}).to_string()));
    let _ = app.events.send(("plan".into(), serde_json::to_string(&Station::figures(version, &plan)).expect("serialises")));
    let app = app.clone();
    std::thread::spawn(move || {
        time_plan(&app, version, &plan);
        let started = Instant::now();
        station.warm();
        if let Some(r) = app.ready.get() {
            r.warmed.store(true, Ordering::SeqCst);
        }
        println!("standoff lines of every configuration ready in {:.2} s", started.elapsed().as_secs_f64());
    });
    Ok(())
}

/// The tour timed; kept and announced if no newer action came meanwhile.
fn time_plan(app: &Arc<App>, version: u64, plan: &Plan) {
    let Some(ready) = app.ready.get() else { return };
    let timed = ready.station.time(plan).map(|(total, next)| (total, Arc::new(next))).map_err(|e| e.to_string());
    let mut inner = ready.inner.blocking_lock();
    if inner.progress.version == version {
        let event = match &timed {
            Ok((total, _)) => json!({"version": version, "tour_s": total}),
            Err(e) => json!({"version": version, "error": e}),
        };
        inner.timing = Some((version, timed));
        let _ = app.events.send(("timing".into(), event.to_string()));
    }
}

fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/api/state", get(state))
        .route("/api/plan", get(plan))
        .route("/api/drawing", get(drawing))
        .route("/api/robot", get(robot))
        .route("/api/motion", get(motion))
        .route("/api/trajectory", get(trajectory))
        .route("/api/stats", get(stats))
        .route("/api/events", get(events))
        .route("/api/action", post(|s, h, b| act(s, h, b, None)))
        .route("/api/next", post(|s, h, b| act(s, h, b, Some("next"))))
        .route("/api/order", post(|s, h, b| act(s, h, b, Some("order"))))
        .route("/api/done", post(|s, h, b| act(s, h, b, Some("done"))))
        .route("/api/skip", post(|s, h, b| act(s, h, b, Some("skip"))))
        .route("/api/settings", post(|s, h, b| act(s, h, b, Some("settings"))))
        .fallback(|| async { ApiError(StatusCode::NOT_FOUND, "no such page: see the README's station API".into(), None) })
        .method_not_allowed_fallback(|| async { ApiError(StatusCode::METHOD_NOT_ALLOWED, "method not allowed here: GET reads, POST acts".into(), None) })
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .with_state(app)
}

async fn page() -> impl IntoResponse {
    ([(header::CACHE_CONTROL, "no-store")], Html(PAGE))
}

/// The station once started, else 503 with what it is doing.
fn ready(app: &App) -> Result<&Ready, ApiError> {
    if let Some(r) = app.ready.get() {
        return Ok(r);
    }
    if let Some(e) = app.failed.lock().unwrap().clone() {
        return Err(ApiError(StatusCode::SERVICE_UNAVAILABLE, format!("the station could not start: {e}"), None));
    }
    let what = match *app.optimizing.lock().unwrap() {
        Some((done, total)) => format!("optimising the library: {done} of {total} holes"),
        None => "starting".into(),
    };
    Err(ApiError(StatusCode::SERVICE_UNAVAILABLE, what, None))
}

async fn state(State(app): State<Arc<App>>) -> Result<Json<Value>, ApiError> {
    let r = match ready(&app) {
        Ok(r) => r,
        Err(e) if e.0 == StatusCode::SERVICE_UNAVAILABLE => {
            let optimizing = *app.optimizing.lock().unwrap();
            let failed = app.failed.lock().unwrap().clone();
            return Ok(Json(json!({"phase": if failed.is_some() { "failed" } else { "optimizing" }, "optimizing": optimizing.map(|(d, t)| json!({"done": d, "total": t})), "error": failed})));
        }
        Err(e) => return Err(e),
    };
    let inner = r.inner.lock().await;
    Ok(Json(view(r, &inner)))
}

/// What `GET /api/state` answers once the station is ready.
fn view(r: &Ready, inner: &Inner) -> Value {
    let p = &inner.progress;
    let planned = inner.plan.as_ref().filter(|(v, _)| *v == p.version).map(|(_, plan)| plan.as_ref());
    let plan = planned.or_else(|| inner.preview.as_ref().filter(|(v, _)| *v == p.version).map(|(_, plan)| plan.as_ref()));
    let holes = r.station.holes(p, plan);
    let figures = plan.map(|plan| Station::figures(p.version, plan));
    let timed = inner.timing.as_ref().filter(|(v, _)| *v == p.version).map(|(_, t)| t);
    let tour_s = timed.and_then(|t| t.as_ref().ok()).map(|t| t.0);
    let timing_error = timed.and_then(|t| t.as_ref().err());
    json!({
        "phase": "ready",
        "version": p.version,
        "current": p.current(),
        "done": p.done,
        "skipped": p.skipped,
        "order": p.order,
        "q": p.q,
        "at": p.at,
        "selector": p.selector,
        "lambda": p.lambda,
        "omega": r.station.omega,
        "selected": plan.is_some(),
        "planned": planned.is_some(),
        "warmed": r.warmed.load(Ordering::SeqCst),
        "tour": figures,
        "tour_s": tour_s,
        "timing_error": timing_error,
        "holes": holes,
    })
}

async fn plan(State(app): State<Arc<App>>) -> Result<Response, ApiError> {
    let r = ready(&app)?;
    let inner = r.inner.lock().await;
    let Some((version, plan)) = inner.plan.clone() else { return Err(ApiError(StatusCode::SERVICE_UNAVAILABLE, "no tour planned yet".into(), None)) };
    drop(inner);
    let body = serde_json::to_string(plan.as_ref()).expect("a plan serialises");
    Ok(versioned("application/json", version, body))
}

/// A document of the progress `version` (header `X-Rivet-Version`).
fn versioned(content_type: &'static str, version: u64, body: String) -> Response {
    ([(header::CONTENT_TYPE, HeaderValue::from_static(content_type)), (header::HeaderName::from_static("x-rivet-version"), HeaderValue::from(version))], body).into_response()
}

async fn drawing(State(app): State<Arc<App>>) -> Result<Json<Value>, ApiError> {
    let r = ready(&app)?;
    Ok(Json(serde_json::to_value(r.station.drawing()).expect("serialises")))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotQuery {
    q: Option<String>,
}

async fn robot(State(app): State<Arc<App>>, query: Result<Query<RobotQuery>, axum::extract::rejection::QueryRejection>) -> Result<Json<Value>, ApiError> {
    let Query(query) = query.map_err(|e| bad_request(e.body_text()))?;
    let r = ready(&app)?;
    let q = match query.q {
        Some(text) => super::args::float_list(&text).map_err(|e| ApiError(StatusCode::BAD_REQUEST, format!("q: {e}"), Some("q".into())))?.0,
        None => r.inner.lock().await.progress.q.clone(),
    };
    let station = r.station.clone();
    let svg = tokio::task::spawn_blocking(move || station.robot_picture(&q)).await.map_err(internal)??;
    Ok(Json(json!({"svg": svg})))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MotionQuery {
    frames: Option<usize>,
}

async fn motion(State(app): State<Arc<App>>, query: Result<Query<MotionQuery>, axum::extract::rejection::QueryRejection>) -> Result<Json<Value>, ApiError> {
    let Query(query) = query.map_err(|e| bad_request(e.body_text()))?;
    let frames = query.frames.unwrap_or(24);
    if !(2..=200).contains(&frames) {
        return Err(ApiError(StatusCode::BAD_REQUEST, format!("frames: expected 2 to 200, found {frames}"), Some("frames".into())));
    }
    let r = ready(&app)?;
    let Some((version, plan)) = r.inner.lock().await.plan.clone() else { return Err(ApiError(StatusCode::SERVICE_UNAVAILABLE, "no tour planned yet".into(), None)) };
    let station = r.station.clone();
    let pictures = tokio::task::spawn_blocking(move || station.motion_pictures(&plan, frames)).await.map_err(internal)??;
    Ok(Json(json!({"version": version, "frames": pictures})))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectoryQuery {
    format: Option<String>,
    rate: Option<f64>,
}

/// The next motion, timed: JSON (the parametrisation) or CSV at `rate`.
async fn trajectory(State(app): State<Arc<App>>, query: Result<Query<TrajectoryQuery>, axum::extract::rejection::QueryRejection>) -> Result<Response, ApiError> {
    let Query(query) = query.map_err(|e| bad_request(e.body_text()))?;
    let r = ready(&app)?;
    let inner = r.inner.lock().await;
    let (version, next) = match inner.timing.clone().filter(|t| t.0 == inner.progress.version) {
        Some((version, Ok((_, next)))) => (version, next),
        Some((_, Err(e))) => return Err(ApiError(StatusCode::SERVICE_UNAVAILABLE, format!("the next motion cannot be timed: {e}"), None)),
        None => return Err(ApiError(StatusCode::SERVICE_UNAVAILABLE, "the next motion is not timed yet (it follows every replan)".into(), None)),
    };
    drop(inner);
    match query.format.as_deref().unwrap_or("json") {
        "json" => Ok(versioned("application/json", version, serde_json::to_string(next.as_ref()).expect("serialises"))),
        "csv" => {
            let rate = query.rate.unwrap_or(1000.0);
            if !(rate.is_finite() && rate > 0.0 && rate <= 100_000.0) {
                return Err(ApiError(StatusCode::BAD_REQUEST, format!("rate: expected samples per second in (0, 100000], found {rate}"), Some("rate".into())));
            }
            let station = r.station.clone();
            let csv = tokio::task::spawn_blocking(move || rivet::pipeline::timed_csv(&station.cell.task.robot, &next, rate)).await.map_err(internal)?;
            Ok(versioned("text/csv", version, csv))
        }
        other => Err(ApiError(StatusCode::BAD_REQUEST, format!("format: expected `json` or `csv`, found `{other}`"), Some("format".into()))),
    }
}

async fn stats(State(app): State<Arc<App>>) -> Result<Json<Value>, ApiError> {
    let r = ready(&app)?;
    let s = r.stats.lock().unwrap();
    let quantiles = |l: &[f64]| {
        let mut l = l.to_vec();
        l.sort_by(f64::total_cmp);
        let at = |q: f64| if l.is_empty() { None } else { Some(l[((l.len() - 1) as f64 * q).round() as usize]) };
        json!({"count": l.len(), "p50_s": at(0.5), "p99_s": at(0.99), "max_s": l.last()})
    };
    Ok(Json(json!({"actions": s.actions, "rejected": s.rejected, "superseded": s.superseded, "tour": quantiles(&s.tour_latencies), "plan": quantiles(&s.plan_latencies)})))
}

async fn events(State(app): State<Arc<App>>) -> Sse<impl tokio_stream::Stream<Item = Result<Event, Infallible>>> {
    let stream = BroadcastStream::new(app.events.subscribe()).filter_map(|m| m.ok()).map(|(name, data)| Ok(Event::default().event(name).data(data)));
    let hello = tokio_stream::once(Ok(Event::default().event("hello").data("{}")));
    Sse::new(hello.chain(stream)).keep_alive(KeepAlive::default())
}

fn internal(e: impl std::fmt::Display) -> ApiError {
    ApiError(StatusCode::INTERNAL_SERVER_ERROR, e.to_string(), None)
}

/// Token and origin of a request that changes state.
fn authorise(app: &App, headers: &HeaderMap) -> Result<(), ApiError> {
    if let Some(origin) = headers.get(header::ORIGIN).and_then(|o| o.to_str().ok()) {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).unwrap_or("");
        if origin.split("://").nth(1) != Some(host) {
            return Err(ApiError(StatusCode::FORBIDDEN, format!("origin `{origin}` is not this station (`{host}`)"), None));
        }
    }
    if let Some(token) = &app.token {
        let given = headers.get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(|v| v.strip_prefix("Bearer ")).or_else(|| headers.get("x-rivet-token").and_then(|v| v.to_str().ok()));
        match given {
            None => return Err(ApiError(StatusCode::UNAUTHORIZED, "this station requires its token: `Authorization: Bearer TOKEN`".into(), None)),
            Some(g) if !same(g.as_bytes(), token.as_bytes()) => return Err(ApiError(StatusCode::UNAUTHORIZED, "wrong token".into(), None)),
            Some(_) => {}
        }
    }
    let json = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).is_some_and(|v| v.split(';').next().is_some_and(|t| t.trim().eq_ignore_ascii_case("application/json")));
    if !json {
        return Err(ApiError(StatusCode::UNSUPPORTED_MEDIA_TYPE, "expected a JSON body (`Content-Type: application/json`)".into(), None));
    }
    Ok(())
}

/// Equal, in time independent of where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// An action: checked, applied to the progress (one at a time, in arrival order), saved, and
/// replanned; the answer waits for the new tour, or says that a newer action superseded it.
async fn act(State(app): State<Arc<App>>, headers: HeaderMap, body: Result<Bytes, BytesRejection>, kind: Option<&'static str>) -> Result<Json<Value>, ApiError> {
    let arrived = Instant::now();
    authorise(&app, &headers)?;
    let body = body.map_err(|e| ApiError(e.status(), e.body_text(), None))?;
    let action = parse_action(&body, kind)?;
    let r = ready(&app)?;
    let mut inner = r.inner.lock().await;
    let before = inner.progress.clone();
    let plan = if action.needs_plan() {
        match inner.plan.clone().filter(|(v, _)| *v == before.version) {
            Some((_, plan)) => Some(plan),
            None => {
                // The whole tour is not planned yet: the motion to the current hole alone.
                let (station, p, pool) = (r.station.clone(), before.clone(), app.quick.clone());
                Some(Arc::new(tokio::task::spawn_blocking(move || pool.install(|| station.next_leg(&p))).await.map_err(internal)??))
            }
        }
    } else {
        None
    };
    let next = match action.apply(&before, plan.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            r.stats.lock().unwrap().rejected += 1;
            let mut e = ApiError::from(e);
            e.1 = format!("{} (at version {})", e.1, before.version);
            return Err(e);
        }
    };
    if let Some(dir) = app.state_dir.clone() {
        let (station, p, a) = (r.station.clone(), next.clone(), action.clone());
        tokio::task::spawn_blocking(move || station.save(&dir, &p, Some(&a))).await.map_err(internal)??;
    }
    inner.stop.store(true, Ordering::SeqCst);
    let stop = Arc::new(AtomicBool::new(false));
    inner.stop = stop.clone();
    inner.progress = next.clone();
    inner.timing = None;
    inner.preview = None;
    r.stats.lock().unwrap().actions += 1;
    let _ = app.events.send(("state".into(), json!({"version": next.version, "action": action.name()}).to_string()));
    let (told, outcome) = oneshot::channel();
    let (app2, p) = (app.clone(), next.clone());
    tokio::task::spawn_blocking(move || replan(&app2, p, &stop, arrived, told));
    drop(inner);
    let version = next.version;
    let outcome = tokio::time::timeout(Duration::from_secs(60), outcome).await;
    // The answer: the action's version, and the station as GET /api/state gives it now (with
    // this action's tour, unless a newer action came meanwhile).
    let now = view(r, &*r.inner.lock().await);
    let answer = |superseded: bool| Json(json!({"version": version, "action": action.name(), "superseded": superseded, "state": now}));
    match outcome {
        Ok(Ok(Outcome::Selected)) => Ok(answer(false)),
        Ok(Ok(Outcome::Superseded)) => Ok(answer(true)),
        Ok(Ok(Outcome::Failed(e))) => Err(ApiError(StatusCode::INTERNAL_SERVER_ERROR, format!("the action was applied (version {version}) but the replan failed: {e}"), None)),
        Ok(Err(_)) | Err(_) => Ok(answer(false)),
    }
}

/// The body as an action: the route names it, or the body's `action` field does.
fn parse_action(body: &[u8], kind: Option<&str>) -> Result<Action, ApiError> {
    let mut value: Value = serde_json::from_slice(body).map_err(|e| bad_request(format!("the body is not JSON: {e}")))?;
    let Some(object) = value.as_object_mut() else { return Err(bad_request("expected a JSON object")) };
    if let Some(kind) = kind {
        if let Some(given) = object.get("action").filter(|a| a.as_str() != Some(kind)) {
            return Err(bad_request(format!("action: this route takes `{kind}`, the body says {given}")));
        }
        object.insert("action".into(), Value::String(kind.into()));
    }
    serde_path_to_error::deserialize::<_, Action>(value).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().to_string();
        if path == "." { bad_request(message) } else { ApiError(StatusCode::BAD_REQUEST, format!("{path}: {message}"), Some(path)) }
    })
}

/// The selection of progress `p`'s tour, then its motions (on a blocking thread): each kept
/// and announced if no newer action came meanwhile (the answer to the action goes with the
/// selection), then the tour timed.
fn replan(app: &Arc<App>, p: Progress, stop: &AtomicBool, arrived: Instant, told: oneshot::Sender<Outcome>) {
    let Some(r) = app.ready.get() else { return };
    let current = |r: &Ready| r.inner.blocking_lock().progress.version == p.version;
    let superseded = || {
        r.stats.lock().unwrap().superseded += 1;
        Outcome::Superseded
    };
    let selected = match app.quick.install(|| r.station.preview(&p)) {
        Err(e) => Outcome::Failed(e.to_string()),
        Ok(preview) => {
            let preview = Arc::new(preview);
            let mut inner = r.inner.blocking_lock();
            if inner.progress.version == p.version {
                inner.preview = Some((p.version, preview.clone()));
                drop(inner);
                r.stats.lock().unwrap().tour_latencies.push(arrived.elapsed().as_secs_f64());
                let _ = app.events.send(("tour".into(), serde_json::to_string(&Station::figures(p.version, &preview)).expect("serialises")));
                Outcome::Selected
            } else {
                drop(inner);
                superseded()
            }
        }
    };
    let go_on = matches!(selected, Outcome::Selected);
    let _ = told.send(selected);
    if !go_on || !current(r) {
        return;
    }
    match r.station.plan(&p, Some(stop)) {
        Err(Error::Interrupted) => {
            superseded();
        }
        Err(e) => {
            let _ = app.events.send(("failed".into(), json!({"version": p.version, "error": e.to_string()}).to_string()));
        }
        Ok(plan) => {
            let plan = Arc::new(plan);
            let mut inner = r.inner.blocking_lock();
            if inner.progress.version == p.version {
                inner.plan = Some((p.version, plan.clone()));
                drop(inner);
                r.stats.lock().unwrap().plan_latencies.push(arrived.elapsed().as_secs_f64());
                let _ = app.events.send(("plan".into(), serde_json::to_string(&Station::figures(p.version, &plan)).expect("serialises")));
                time_plan(app, p.version, &plan);
            } else {
                drop(inner);
                superseded();
            }
        }
    }
}
