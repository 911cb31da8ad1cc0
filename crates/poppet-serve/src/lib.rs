//! The explorer behind `poppet serve`: a local HTTP server (axum) with one page whose assets
//! are all embedded, and a JSON API over the library's studies (see [`api`]): the same
//! studies with the same defaults as the command line, differing only by the request's
//! deadline. Every request is validated and bounded, at most as many computations run at once
//! as there are permits, and no request names a file. It depends on the library and the
//! figures' palette, never on the command line.

pub mod api;

use api::{ApiError, Limits};
use axum::extract::rejection::JsonRejection;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Serialize;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use tokio::sync::Semaphore;

/// The page: HTML, CSS and JavaScript in one file, no external asset.
pub const PAGE: &str = include_str!("page.html");

/// How the server runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Port (0 picks a free one).
    pub port: u16,
    /// Address to listen on; anything but a loopback address exposes the explorer.
    pub bind: IpAddr,
    /// Computations allowed at once (further requests get 503 until one ends).
    pub workers: usize,
    /// Wall-time limit of one request, seconds.
    pub time_limit: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            port: 8377,
            bind: IpAddr::V4(std::net::Ipv4Addr::LOCALHOST),
            workers: 2,
            time_limit: 60.0,
        }
    }
}

impl Config {
    /// The longest time limit of a request, seconds.
    pub const MAX_TIME_LIMIT: f64 = 3600.0;
    /// The most computations at once.
    pub const MAX_WORKERS: usize = 64;

    /// Checks the configuration before anything listens: the setting that is out of range
    /// (`time_limit`, `workers`) and why, in one line.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let t = self.time_limit;
        if !(t.is_finite() && t > 0.0 && t <= Self::MAX_TIME_LIMIT) {
            return Err((
                "time_limit",
                format!("{t:e} must lie in (0, {}]", Self::MAX_TIME_LIMIT),
            ));
        }
        if self.workers == 0 || self.workers > Self::MAX_WORKERS {
            return Err((
                "workers",
                format!("{}: choose 1 to {}", self.workers, Self::MAX_WORKERS),
            ));
        }
        Ok(())
    }
}

/// Shared state of the server.
pub struct AppState {
    permits: Arc<Semaphore>,
    limits: Limits,
}

/// The router: the page and the API, with a small body limit.
pub fn router(workers: usize, limits: Limits) -> Router {
    let state = Arc::new(AppState {
        permits: Arc::new(Semaphore::new(workers.max(1))),
        limits,
    });
    Router::new()
        .route("/", get(page))
        .route("/favicon.ico", get(|| async { StatusCode::NO_CONTENT }))
        .route("/api/limits", get(limits_handler))
        .route("/api/simulate", post(simulate))
        .route("/api/chart", post(chart))
        .route("/api/diagram", post(diagram))
        .route("/api/units", post(units))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(axum::middleware::from_fn(declared_length))
        .with_state(state)
}

/// The largest request body, bytes.
const BODY_LIMIT: usize = 32 * 1024;

/// A request that declares a body over the limit is answered 413 at once, before its body is
/// read.
async fn declared_length(req: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let declared = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    match declared {
        Some(n) if n > BODY_LIMIT as u64 => error(
            413,
            &format!("request body of {n} bytes: the limit is {BODY_LIMIT} bytes"),
        ),
        _ => next.run(req).await,
    }
}

async fn method_not_allowed(method: axum::http::Method, uri: axum::http::Uri) -> Response {
    let allowed = match uri.path() {
        "/" | "/favicon.ico" | "/api/limits" => "GET",
        _ => "POST",
    };
    error(
        405,
        &format!("{method} is not allowed on {}: use {allowed}", uri.path()),
    )
}

/// The page with the class palette of the figures filled in.
fn page_text() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        PAGE.replace("__CLASS_PALETTE__", &poppet_render::palette::palette_json())
            .replace(
                "__CURVE_STYLES__",
                &poppet_render::palette::curve_styles_json(),
            )
    })
}

async fn page() -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        page_text(),
    )
}

async fn not_found() -> Response {
    error(
        404,
        "no such page: the explorer is at / and its API under /api/",
    )
}

#[derive(Serialize)]
struct ErrorBody<'a> {
    error: &'a str,
}

fn error(status: u16, message: &str) -> Response {
    let code = StatusCode::from_u16(status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    (code, Json(ErrorBody { error: message })).into_response()
}

async fn limits_handler(State(st): State<Arc<AppState>>) -> Response {
    Json(st.limits).into_response()
}

/// Runs `f` on the blocking pool if a permit is free, within the time limit.
async fn bounded<T, F>(st: &AppState, f: F) -> Response
where
    T: Serialize + Send + 'static,
    F: FnOnce(&Limits) -> Result<T, ApiError> + Send + 'static,
{
    let Ok(permit) = st.permits.clone().try_acquire_owned() else {
        return error(
            503,
            "busy: the explorer is computing other requests; try again when they finish",
        );
    };
    let limits = st.limits;
    // The permit is released when the computation ends, even if the client has gone: the
    // number of computations in flight never exceeds the permits.
    let work = tokio::task::spawn_blocking(move || {
        let r = f(&limits);
        drop(permit);
        r
    });
    let grace = std::time::Duration::from_secs_f64(limits.seconds + 5.0);
    match tokio::time::timeout(grace, work).await {
        Err(_) => error(504, "time limit of the request exceeded"),
        Ok(Err(_)) => error(500, "internal error in the computation"),
        Ok(Ok(Err(e))) => error(e.status, &e.message),
        Ok(Ok(Ok(v))) => Json(v).into_response(),
    }
}

fn rejected(e: JsonRejection) -> Response {
    // 413 for a body over the limit, 415 without a JSON content type, 400 for anything else
    // (malformed JSON, unknown fields, wrong types).
    let status = match e.status().as_u16() {
        s @ (413 | 415) => s,
        _ => 400,
    };
    error(status, &format!("bad request: {}", e.body_text()))
}

async fn simulate(
    State(st): State<Arc<AppState>>,
    body: Result<Json<api::SimulateReq>, JsonRejection>,
) -> Response {
    match body {
        Ok(Json(req)) => bounded(&st, move |l| api::simulate(&req, l)).await,
        Err(e) => rejected(e),
    }
}

async fn chart(
    State(st): State<Arc<AppState>>,
    body: Result<Json<api::ChartReq>, JsonRejection>,
) -> Response {
    match body {
        Ok(Json(req)) => bounded(&st, move |l| api::chart(&req, l)).await,
        Err(e) => rejected(e),
    }
}

async fn diagram(
    State(st): State<Arc<AppState>>,
    body: Result<Json<api::DiagramReq>, JsonRejection>,
) -> Response {
    match body {
        Ok(Json(req)) => bounded(&st, move |l| api::diagram(&req, l)).await,
        Err(e) => rejected(e),
    }
}

async fn units(
    State(st): State<Arc<AppState>>,
    body: Result<Json<api::UnitsReq>, JsonRejection>,
) -> Response {
    match body {
        Ok(Json(req)) => bounded(&st, move |_| api::units(&req)).await,
        Err(e) => rejected(e),
    }
}

/// Serves until Ctrl-C: `listening` is told the address once the server listens (before any
/// request is answered).
pub fn run(c: &Config, listening: impl FnOnce(SocketAddr)) -> Result<(), String> {
    c.validate()
        .map_err(|(name, why)| format!("{name} {why}"))?;
    let limits = Limits {
        seconds: c.time_limit,
        ..Limits::default()
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the server runtime: {e}"))?;
    rt.block_on(async {
        let addr = SocketAddr::new(c.bind, c.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
        let local = listener
            .local_addr()
            .map_err(|e| format!("cannot read the listening address: {e}"))?;
        listening(local);
        axum::serve(listener, router(c.workers, limits))
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
            .map_err(|e| format!("server: {e}"))
    })
}

#[cfg(test)]
mod tests {
    //! The API through the router itself (no socket): valid and invalid requests, limits,
    //! the busy answer and the time limit.
    use super::*;
    use axum::body::Body;
    use axum::http::Request;
    use serde_json::{json, Value};
    use tower::ServiceExt;

    async fn call(app: Router, method: &str, uri: &str, body: String) -> (u16, Value, String) {
        let req = Request::builder()
            .method(method)
            .uri(uri)
            .header("content-type", "application/json")
            .body(Body::from(body))
            .unwrap();
        let resp = app.oneshot(req).await.unwrap();
        let status = resp.status().as_u16();
        let ctype = resp
            .headers()
            .get(header::CONTENT_TYPE)
            .map(|v| v.to_str().unwrap_or("").to_string())
            .unwrap_or_default();
        let bytes = axum::body::to_bytes(resp.into_body(), usize::MAX)
            .await
            .unwrap();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let v = serde_json::from_str(&text).unwrap_or(Value::Null);
        let _ = ctype;
        (status, v, text)
    }

    fn app() -> Router {
        router(2, Limits::default())
    }

    async fn post(app: Router, uri: &str, body: Value) -> (u16, Value) {
        let (s, v, _) = call(app, "POST", uri, body.to_string()).await;
        (s, v)
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_page_is_embedded_and_self_contained() {
        let (s, _, text) = call(app(), "GET", "/", String::new()).await;
        assert_eq!(s, 200);
        assert!(text.contains("poppet explorer") && text.contains("<script>"));
        for bad in ["src=\"http", "href=\"http", "src='http", "@import", "<link"] {
            assert!(
                !text.contains(bad),
                "the page loads an external asset: {bad}"
            );
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn simulate_answers_with_samples_events_and_the_regime() {
        let (s, v) = post(
            app(),
            "/api/simulate",
            json!({"q": 0.1, "delta": 20, "t_end": 100, "samples": 500}),
        )
        .await;
        assert_eq!(s, 200, "{v}");
        assert_eq!(v["regime"]["class"], "chatter-sticking");
        let t = v["t"].as_array().unwrap();
        assert!(t.len() >= 500);
        // Samples are in time order, events states included.
        let ts: Vec<f64> = t.iter().map(|x| x.as_f64().unwrap()).collect();
        assert!(ts.windows(2).all(|w| w[1] >= w[0]));
        assert!(v["sticks"].as_u64().unwrap() >= 1);
        let kinds: Vec<&str> = v["events"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["kind"].as_str().unwrap())
            .collect();
        for k in ["impact", "chatter", "stick", "release"] {
            assert!(kinds.contains(&k), "no {k} event");
        }
        // Defaults: the reference valve at q = 2 is a period-1 impacting orbit.
        let (s, v) = post(app(), "/api/simulate", json!({})).await;
        assert_eq!(s, 200);
        assert_eq!(v["regime"]["class"], "impacting-periodic-1");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn invalid_requests_get_400_with_a_message() {
        let cases = [
            (json!({"r": 1.5}), "restitution"),
            (json!({"q": -1}), "q"),
            (json!({"beta": 0}), "beta"),
            (json!({"t_end": 1e9}), "t_end"),
            (json!({"t_end": -1}), "t_end"),
            (json!({"samples": 10_000_000}), "samples"),
            (json!({"y0": [-1, 0, 10]}), "state"),
            (json!({"qq": 1}), "unknown field"),
            (json!({"q": "two"}), "invalid type"),
        ];
        for (body, needle) in cases {
            let (s, v) = post(app(), "/api/simulate", body.clone()).await;
            assert_eq!(s, 400, "{body}: {v}");
            let msg = v["error"].as_str().unwrap_or("");
            assert!(msg.contains(needle), "{body}: {msg}");
        }
        for raw in ["{not json", "{\"q\": 1e400}", "{\"t_end\": NaN}"] {
            let (s, v, _) = call(app(), "POST", "/api/simulate", raw.into()).await;
            assert_eq!(s, 400, "{raw}: {v}");
        }
        let big = format!("{{\"q\": 1, \"pad\": \"{}\"}}", "x".repeat(40_000));
        let (s, _, _) = call(app(), "POST", "/api/simulate", big).await;
        assert_eq!(s, 413, "bodies are limited");
        // A declared length over the limit is refused before the body is read.
        let req = Request::builder()
            .method("POST")
            .uri("/api/simulate")
            .header("content-type", "application/json")
            .header("content-length", "1000000000")
            .body(Body::from("{}"))
            .unwrap();
        let resp = app().oneshot(req).await.unwrap();
        assert_eq!(resp.status().as_u16(), 413);
        // A wrong method is 405 with a JSON error.
        for (method, uri) in [
            ("GET", "/api/simulate"),
            ("DELETE", "/api/chart"),
            ("POST", "/"),
        ] {
            let (s, v, _) = call(app(), method, uri, String::new()).await;
            assert_eq!(s, 405, "{method} {uri}");
            assert!(
                v["error"]
                    .as_str()
                    .is_some_and(|m| m.contains("not allowed")),
                "{v}"
            );
        }
        // Ranges whose span overflows, or beyond the valve's parameters, are bad input.
        for body in [
            json!({"q_range": [-1.7e308, 1.7e308], "delta_range": [1, 2], "n": 4}),
            json!({"q_range": [0, 1.7e308], "delta_range": [1, 2], "n": 4}),
            json!({"q_range": [0, 1], "delta_range": [1, 1e300], "n": 4}),
        ] {
            let (s, v) = post(app(), "/api/chart", body.clone()).await;
            assert_eq!(s, 400, "{body}: {v}");
        }
        for (uri, body) in [
            (
                "/api/chart",
                json!({"q_range": [1, 0], "delta_range": [1, 2], "n": 4}),
            ),
            (
                "/api/chart",
                json!({"q_range": [0, 1], "delta_range": [0, 2], "n": 4}),
            ),
            (
                "/api/chart",
                json!({"q_range": [0, 1], "delta_range": [1, 2], "n": 1000}),
            ),
            ("/api/diagram", json!({"q_range": [0, 1], "n": 100000})),
            ("/api/diagram", json!({"q_range": [-1, 1]})),
            ("/api/units", json!({"toml": "[poppet]\nmass = 3\n"})),
        ] {
            let (s, v) = post(app(), uri, body.clone()).await;
            assert_eq!(s, 400, "{uri} {body}: {v}");
            // One line for the page to show (a TOML error names its line and column).
            assert!(
                v["error"]
                    .as_str()
                    .is_some_and(|m| !m.is_empty() && m.lines().count() == 1),
                "{uri}: {v}"
            );
        }
        let (_, v) = post(app(), "/api/units", json!({"toml": "[poppet]\nmass = 3\n"})).await;
        assert!(
            v["error"].as_str().unwrap().starts_with("valve file:2:"),
            "{v}"
        );
    }

    #[test]
    fn a_failed_computation_is_422_and_bad_input_400() {
        let failed = api::ApiError::from(poppet::Error::NoConvergence("Newton".into()));
        assert_eq!(failed.status, 422);
        let failed = api::ApiError::from(poppet::Error::NoSolution("no orbit".into()));
        assert_eq!(failed.status, 422);
        let bad = api::ApiError::from(poppet::Error::parameter("q", -1.0, "must be > 0"));
        assert_eq!(bad.status, 400);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn no_request_names_a_file() {
        for uri in [
            "/../../etc/passwd",
            "/api/../Cargo.toml",
            "/examples/oil-valve.toml",
            "/api/load?path=/etc/passwd",
        ] {
            let (s, _, text) = call(app(), "GET", uri, String::new()).await;
            assert_eq!(s, 404, "{uri}");
            assert!(!text.contains("root:"), "{uri}");
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn chart_units_and_limits_answer() {
        let (s, v) = post(
            app(),
            "/api/chart",
            json!({"q_range": [0.5, 10], "delta_range": [2, 20], "n": 4, "probe": false}),
        )
        .await;
        assert_eq!(s, 200, "{v}");
        assert_eq!(v["classes"].as_array().unwrap().len(), 16);
        assert_eq!(v["q"].as_array().unwrap().len(), 4);
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/hand-valve.toml"
        ))
        .unwrap();
        let (s, v) = post(app(), "/api/units", json!({ "toml": text })).await;
        assert_eq!(s, 200, "{v}");
        assert!((v["q"].as_f64().unwrap() - 2.0).abs() < 1e-12);
        assert!((v["lift_mm"].as_f64().unwrap() - 1.0).abs() < 1e-12);
        assert!(v["r_stop"].is_null() && v["area"].is_null());
        // A valve with a stop and a lift shape: both come back, as the library reads them.
        let text = format!(
            "{}\n[seat.lift_dependence]\nlift_unit = \"mm\"\narea = [0.5, 0.0]\ndischarge = [-0.1, 0.0]\n",
            std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../examples/hand-valve-lift.toml"
            ))
            .unwrap()
        );
        let physical: poppet::valve::units::PhysicalValve = toml::from_str(&text).unwrap();
        let (p, _) = physical.dimensionless().unwrap();
        let (s, v) = post(app(), "/api/units", json!({ "toml": text })).await;
        assert_eq!(s, 200, "{v}");
        assert_eq!(v["r_stop"].as_f64(), p.r_stop);
        assert_eq!(v["lift_max"].as_f64(), p.lift_max);
        let shape = p.shape.unwrap();
        for (key, want) in [("area", shape.area), ("discharge", shape.discharge)] {
            let got: Vec<f64> = v[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(got, want.to_vec(), "{key}");
        }
        let (s, _, text) = call(app(), "GET", "/api/limits", String::new()).await;
        assert_eq!(s, 200);
        assert!(text.contains("chart_n"));
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn an_upper_stop_reaches_the_simulation_and_the_chart() {
        // Far above the border q = y_max √(y_max + δ) = √11 the valve rests pinned.
        let (s, v) = post(
            app(),
            "/api/simulate",
            json!({"q": 8, "delta": 10, "lift_max": 1, "t_end": 300}),
        )
        .await;
        assert_eq!(s, 200, "{v}");
        assert_eq!(v["regime"]["class"], "pinned", "{v}");
        let (s, v) = post(
            app(),
            "/api/chart",
            json!({"q_range": [0.5, 10], "delta_range": [2, 20], "n": 6, "probe": false,
                   "curves": true, "lift_max": 1}),
        )
        .await;
        assert_eq!(s, 200, "{v}");
        let border = v["curves"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["kind"] == "pinned-border")
            .expect("the pinned border among the curves");
        for p in border["points"].as_array().unwrap() {
            let (q, d) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            assert!((q - (1.0 + d).sqrt()).abs() < 1e-9, "{q} at δ = {d}");
        }
        assert!(v["classes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c == "pinned"));
        // No stop: lift_max 0 (or absent) is the paper's valve; a negative one is refused.
        let (s, v) = post(app(), "/api/simulate", json!({"lift_max": 0})).await;
        assert_eq!(s, 200, "{v}");
        // Without flow the valve stays shut: said so, not "chatter".
        let (s, v) = post(app(), "/api/simulate", json!({"q": 0, "t_end": 50})).await;
        assert_eq!(s, 200, "{v}");
        assert!(
            v["regime"]["label"].as_str().unwrap().starts_with("closed"),
            "{v}"
        );
        let (s, v) = post(app(), "/api/simulate", json!({"lift_max": -1})).await;
        assert_eq!(s, 400, "{v}");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_busy_server_says_so_and_work_is_bounded_in_time() {
        // One permit: while a chart computes, a second request is refused at once.
        let app1 = router(1, Limits::default());
        let long = tokio::spawn(post(
            app1.clone(),
            "/api/chart",
            json!({"q_range": [0.05, 12], "delta_range": [1, 20], "n": 24}),
        ));
        tokio::time::sleep(std::time::Duration::from_millis(150)).await;
        let (s, v) = post(app1.clone(), "/api/simulate", json!({})).await;
        assert_eq!(s, 503, "{v}");
        let (s, _) = long.await.unwrap();
        assert_eq!(s, 200);
        // After it ends, the permit is back.
        let (s, _) = post(app1, "/api/simulate", json!({})).await;
        assert_eq!(s, 200);
        // A tiny time limit stops a large chart with 504.
        let quick = router(
            1,
            Limits {
                seconds: 0.05,
                ..Limits::default()
            },
        );
        let (s, v) = post(
            quick,
            "/api/chart",
            json!({"q_range": [0.05, 12], "delta_range": [1, 20], "n": 64}),
        )
        .await;
        assert_eq!(s, 504, "{v}");
    }
}
