//! The HTTP and WebSocket routes (axum on a tokio runtime of its own thread). Every route
//! but `/static/…` sits behind the [`security`](super::security) guard's token check; all of
//! them behind its Host and Origin checks.
//!
//! | route | answer |
//! |---|---|
//! | `GET /` | the page |
//! | `GET /static/…` | its scripts and three.js |
//! | `GET /api/mesh` | the mesh frame: `positions` (f32, relative to `center`), `triangles`, `neighbors` (u32) |
//! | `GET /api/state` | the latest state (JSON) |
//! | `GET /api/labels` | the labels (`#F` little-endian u32) |
//! | `GET /api/weights` | the weights (`#F` little-endian f32) |
//! | `GET /api/output` | the output mesh frame (after `mesh`) |
//! | `GET /api/download?what=output\|partition\|labels\|weights[&format=obj\|off\|ply]` | a file |
//! | `POST /api/op` | an [`Op`] (JSON) → its result (JSON), or `{"error"}` with a 4xx |
//! | `POST /api/pause` | stops a running run after its current iteration |
//! | `GET /ws` | WebSocket: one binary frame (state + labels) per change |

use super::assets;
use super::engine::{Export, Job, Op, OpError, Reply, Update};
use super::security::{self, Guard};
use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, Query, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use serde_json::json;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use tokio::sync::{oneshot, watch};

/// What the handlers share.
pub struct App {
    /// Jobs for the engine thread.
    pub jobs: mpsc::Sender<Job>,
    /// The latest update.
    pub updates: watch::Receiver<Arc<Update>>,
    /// Set to stop a running run.
    pub pause: Arc<AtomicBool>,
    /// The mesh frame (built once).
    pub mesh: Bytes,
    /// Becomes true when the server shuts down (ends the WebSocket sessions).
    pub quit: watch::Receiver<bool>,
}

fn error(status: u16, message: impl Into<String>) -> Response {
    let code = StatusCode::from_u16(status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    (code, Json(json!({"error": message.into()}))).into_response()
}

fn binary(bytes: impl Into<Bytes>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/octet-stream")],
        bytes.into(),
    )
        .into_response()
}

/// Hands `op` to the engine and waits for its answer.
async fn ask(app: &App, op: Op) -> Response {
    let (tx, rx) = oneshot::channel();
    if app.jobs.send(Job { op, reply: tx }).is_err() {
        return error(503, "the engine has stopped");
    }
    match rx.await {
        Ok(Ok(Reply::Json(v))) => Json(v).into_response(),
        Ok(Ok(Reply::Bytes(b, ty, name))) => {
            let mut res = ([(header::CONTENT_TYPE, ty)], b).into_response();
            if let Some(name) = name {
                if let Ok(v) = format!("attachment; filename=\"{name}\"").parse() {
                    res.headers_mut().insert(header::CONTENT_DISPOSITION, v);
                }
            }
            res
        }
        Ok(Err(OpError { status, message })) => error(status, message),
        Err(_) => error(503, "the engine has stopped"),
    }
}

async fn index() -> Html<&'static str> {
    Html(assets::INDEX_HTML)
}

async fn static_file(Path(path): Path<String>) -> Response {
    match assets::get(&path) {
        Some((bytes, ty)) => ([(header::CONTENT_TYPE, ty)], bytes).into_response(),
        None => error(404, format!("no static file {path}")),
    }
}

async fn mesh(State(app): State<Arc<App>>) -> Response {
    binary(app.mesh.clone())
}

async fn state(State(app): State<Arc<App>>) -> Response {
    let u = app.updates.borrow().clone();
    Json(u.state.clone()).into_response()
}

async fn labels(State(app): State<Arc<App>>) -> Response {
    let u = app.updates.borrow().clone();
    binary(
        u.labels
            .iter()
            .flat_map(|l| l.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
}

async fn weights(State(app): State<Arc<App>>) -> Response {
    ask(&app, Op::Weights).await
}

async fn output(State(app): State<Arc<App>>) -> Response {
    ask(&app, Op::OutputFrame).await
}

/// `GET /api/download` parameters (the token rides along, ignored here).
#[derive(Deserialize)]
struct DownloadQuery {
    what: Export,
    format: Option<String>,
}

async fn download(State(app): State<Arc<App>>, Query(q): Query<DownloadQuery>) -> Response {
    ask(
        &app,
        Op::Download {
            what: q.what,
            format: q.format,
        },
    )
    .await
}

async fn op(State(app): State<Arc<App>>, Json(op): Json<Op>) -> Response {
    ask(&app, op).await
}

async fn pause(State(app): State<Arc<App>>) -> Response {
    app.pause.store(true, Ordering::SeqCst);
    Json(json!({"paused": true})).into_response()
}

async fn ws(State(app): State<Arc<App>>, upgrade: WebSocketUpgrade) -> Response {
    let (updates, quit) = (app.updates.clone(), app.quit.clone());
    upgrade
        .max_message_size(1 << 20)
        .on_upgrade(move |socket| client(socket, updates, quit))
}

/// One WebSocket client: the current frame at once, then the latest one after each change
/// (a slow client skips intermediate ones instead of queueing them).
async fn client(
    mut socket: WebSocket,
    mut updates: watch::Receiver<Arc<Update>>,
    mut quit: watch::Receiver<bool>,
) {
    let first = updates.borrow_and_update().frame.clone();
    if socket.send(Message::Binary(first)).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            changed = updates.changed() => {
                if changed.is_err() {
                    break;
                }
                let frame = updates.borrow_and_update().frame.clone();
                if socket.send(Message::Binary(frame)).await.is_err() {
                    break;
                }
            }
            msg = socket.recv() => match msg {
                Some(Ok(Message::Close(_)) | Err(_)) | None => break,
                Some(Ok(_)) => {}
            },
            _ = quit.changed() => break,
        }
    }
    let _ = socket.send(Message::Close(None)).await;
}

/// The router with the guard in front of every route.
pub fn router(app: Arc<App>, guard: Arc<Guard>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/static/{*path}", get(static_file))
        .route("/api/mesh", get(mesh))
        .route("/api/state", get(state))
        .route("/api/labels", get(labels))
        .route("/api/weights", get(weights))
        .route("/api/output", get(output))
        .route("/api/download", get(download))
        .route("/api/op", post(op))
        .route("/api/pause", post(pause))
        .route("/ws", get(ws))
        .with_state(app)
        .layer(axum::middleware::from_fn_with_state(guard, security::guard))
}

/// Serves on `listener` until Ctrl-C or `quit` turns true; then sets `pause` (a running run
/// stops) and `quit_tx` (the WebSocket sessions end).
pub fn serve(
    listener: std::net::TcpListener,
    app: Arc<App>,
    guard: Arc<Guard>,
    quit_tx: Arc<watch::Sender<bool>>,
) -> Result<(), String> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("vsamesh-http")
        .enable_io()
        .build()
        .map_err(|e| format!("cannot start the server runtime: {e}"))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::from_std(listener)
            .map_err(|e| format!("cannot listen: {e}"))?;
        let pause = Arc::clone(&app.pause);
        let mut quit = app.quit.clone();
        let shutdown = async move {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = quit.wait_for(|q| *q) => {}
            }
            pause.store(true, Ordering::SeqCst);
            let _ = quit_tx.send(true);
        };
        axum::serve(listener, router(app, guard))
            .with_graceful_shutdown(shutdown)
            .await
            .map_err(|e| format!("server error: {e}"))
    })
}
