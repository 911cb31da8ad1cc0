//! `poppet serve`: the interactive explorer. A local HTTP server (axum) with one page whose
//! assets are all embedded in the binary, and a JSON API over the library (see [`api`]).
//! Bound to 127.0.0.1 unless `--bind` says otherwise; every request is validated and bounded,
//! at most as many computations run at once as there are permits, and no request names a file.

pub mod api;

use crate::error::{CliError, CliResult};
use api::{ApiError, Limits};
use axum::extract::rejection::JsonRejection;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use clap::Args;
use serde::Serialize;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use tokio::sync::Semaphore;

/// The page: HTML, CSS and JavaScript in one file, no external asset.
pub const PAGE: &str = include_str!("page.html");

/// Flags of `poppet serve`.
#[derive(Args, Debug, Clone)]
pub struct ServeArgs {
    /// Port (0 picks a free one; the address is printed).
    #[arg(long, default_value_t = 8377)]
    pub port: u16,
    /// Address to listen on. Anything but a loopback address exposes the explorer to the network.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Computations allowed at once (further requests get 503 until one ends).
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// Wall-time limit of one request, seconds.
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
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
        .layer(DefaultBodyLimit::max(32 * 1024))
        .with_state(state)
}

async fn page() -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        PAGE,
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
    error(400, &format!("bad request: {}", e.body_text()))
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

/// Runs `poppet serve` until interrupted.
pub fn run(a: &ServeArgs) -> CliResult<()> {
    if !(a.time_limit.is_finite() && a.time_limit > 0.0 && a.time_limit <= 3600.0) {
        return Err(CliError(format!(
            "--time-limit {} must lie in (0, 3600]",
            a.time_limit
        )));
    }
    if a.workers == 0 || a.workers > 64 {
        return Err(CliError(format!("--workers {}: choose 1 to 64", a.workers)));
    }
    let limits = Limits {
        seconds: a.time_limit,
        ..Limits::default()
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CliError(format!("cannot start the server runtime: {e}")))?;
    rt.block_on(async {
        let addr = SocketAddr::new(a.bind, a.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| CliError(format!("cannot listen on {addr}: {e}")))?;
        let local = listener
            .local_addr()
            .map_err(|e| CliError(format!("cannot read the listening address: {e}")))?;
        if !a.bind.is_loopback() {
            eprintln!(
                "poppet: WARNING: listening on {local}, which other machines can reach. The explorer \
                 has no authentication: anyone who reaches this address can use its computing time."
            );
        }
        // The first line on stdout is the address, for scripts.
        println!("poppet explorer at http://{local}/ (Ctrl-C to stop)");
        use std::io::Write;
        let _ = std::io::stdout().flush();
        axum::serve(listener, router(a.workers, limits))
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
            .map_err(|e| CliError(format!("server: {e}")))
    })
}
