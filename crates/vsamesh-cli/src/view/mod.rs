//! `vsamesh view`: the paper's interactive session (§3.5) in the browser.
//!
//! The CLI loads and repairs the mesh, then serves a page on 127.0.0.1 (a free port unless
//! `--port`) and prints its URL, which carries the session token. The page (three.js) draws
//! the mesh coloured by region, the boundaries, the proxies as ellipses, the output mesh and
//! the error history; its buttons and clicks call the library operations on the engine
//! thread, whose updates stream back over a WebSocket.
//!
//! * [`engine`] — the thread that owns the [`vsamesh::Approximator`] and runs the requests;
//! * [`server`] — HTTP routes and the WebSocket (axum, on its own tokio thread);
//! * [`security`] — token, Host and Origin checks;
//! * [`frame`] — the binary message format (JSON header + typed arrays);
//! * [`assets`] — the embedded page, scripts and three.js.

mod assets;
mod engine;
mod frame;
mod security;
mod server;

use crate::args::ViewArgs;
use crate::input::load;
use crate::options::partition_options;
use crate::CliError;
use engine::{Engine, Settings};
use frame::Array;
use serde_json::json;
use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::atomic::AtomicBool;
use std::sync::{mpsc, Arc};
use vsamesh::mesh::topology::Topology;
use vsamesh::ApproxError;

/// Runs `vsamesh view` until Ctrl-C.
pub fn run(a: &ViewArgs, quiet: bool, verbose: bool) -> Result<(), CliError> {
    let o = &a.partition;
    if o.labels.is_some() {
        return Err(CliError::Usage(
            "--labels is not used by view: export the labels from the page".into(),
        ));
    }
    let input = load(&o.mesh, &o.repair)?;
    if verbose && !quiet {
        eprintln!("repair: {}", input.repaired.report);
    }
    let options = partition_options(o, &input)?;
    let settings = Settings {
        // without k, a --max-error search is bounded by the number of faces only
        k: options.k.unwrap_or(usize::MAX),
        metric: options.model.metric,
        seeding: options.seeding,
        seed: options.seed,
        assignment: options.assignment,
        iterations: options.iterations,
        tolerance: options.tolerance,
        teleport_every: options.teleport_every,
        teleport_max: options.teleport_max,
        max_error: options.max_error,
        smoothing: options.model.smoothing,
        raise_k: options.raise_k,
    };
    // the cheap checks of k before the URL goes out (the components' one comes with seeding)
    let faces = input.repaired.mesh.num_faces();
    match options.k {
        Some(0) => return Err(CliError::Usage(ApproxError::ZeroK.to_string())),
        Some(k) if k > faces => {
            return Err(CliError::Usage(
                ApproxError::KExceedsFaces { k, faces }.to_string(),
            ))
        }
        _ => {}
    }
    let mesh_frame = mesh_frame(&input, &o.mesh.display().to_string());

    let listener = std::net::TcpListener::bind(SocketAddr::new(a.bind, a.port)).map_err(|e| {
        CliError::Usage(format!(
            "cannot listen on {}:{}: {e} (choose another --port, or 0 for any free one)",
            a.bind, a.port
        ))
    })?;
    let port = listener
        .local_addr()
        .map_err(|e| CliError::Usage(format!("cannot listen: {e}")))?
        .port();
    listener
        .set_nonblocking(true)
        .map_err(|e| CliError::Usage(format!("cannot listen: {e}")))?;
    let token = security::new_token().map_err(CliError::Usage)?;
    let host = match a.bind {
        ip if ip.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST).to_string(),
        IpAddr::V6(ip) => format!("[{ip}]"),
        ip => ip.to_string(),
    };
    let url = format!("http://{host}:{port}/?token={token}");
    if o.json {
        println!("{}", json!({"url": url, "port": port}));
    } else {
        println!("{url}");
    }
    let _ = std::io::stdout().flush();
    if !quiet {
        eprintln!(
            "vsamesh view: {} ({} faces) at the URL above; Ctrl-C to stop",
            o.mesh.display(),
            input.repaired.mesh.num_faces()
        );
    }

    let (updates_tx, updates_rx) = tokio::sync::watch::channel(engine::initial_update());
    let (quit_tx, quit_rx) = tokio::sync::watch::channel(false);
    let quit_tx = Arc::new(quit_tx);
    let (jobs_tx, jobs_rx) = mpsc::channel();
    let pause = Arc::new(AtomicBool::new(false));
    let app = Arc::new(server::App {
        jobs: jobs_tx,
        updates: updates_rx,
        pause: Arc::clone(&pause),
        mesh: mesh_frame.into(),
        quit: quit_rx,
    });
    let guard = Arc::new(security::Guard { token, port });
    let server = {
        let quit_tx = Arc::clone(&quit_tx);
        std::thread::Builder::new()
            .name("vsamesh-server".into())
            .spawn(move || server::serve(listener, app, guard, quit_tx))
            .map_err(|e| CliError::Usage(format!("cannot start the server: {e}")))?
    };
    if !a.no_browser {
        open_browser(&url, quiet);
    }
    let weights = options.model.weights.clone();
    let engine = Engine::new(Arc::new(input), settings, weights, updates_tx, pause);
    // the engine runs here, on the command's thread of the worker pool: its parallel steps
    // use the pool, and the server's threads stay free to answer
    let served = engine.serve(&jobs_rx);
    let _ = quit_tx.send(true);
    drop(jobs_rx);
    let stopped = server
        .join()
        .map_err(|_| CliError::Usage("the server thread failed".into()))?;
    served?;
    stopped.map_err(CliError::Usage)
}

/// The mesh as the page receives it once: positions relative to the bounding-box center
/// (f32 keeps full precision there), triangles and the face adjacency (for the boundaries).
fn mesh_frame(input: &crate::input::Input, file: &str) -> Vec<u8> {
    let mesh = &input.repaired.mesh;
    let center = engine::mesh_center(mesh);
    let positions: Vec<f32> = mesh
        .positions()
        .iter()
        .flat_map(|p| [0, 1, 2].map(|i| (p[i] - center[i]) as f32))
        .collect();
    let triangles: Vec<u32> = mesh.triangles().iter().flatten().copied().collect();
    let neighbors: Vec<u32> = Topology::new(mesh)
        .neighbors
        .into_iter()
        .flatten()
        .collect();
    let (lo, hi) = mesh.bounding_box();
    frame::encode(
        json!({
            "kind": "mesh",
            "file": file,
            "faces": mesh.num_faces(),
            "vertices": mesh.num_vertices(),
            "center": center,
            "bbox_min": lo,
            "bbox_max": hi,
            "diagonal": mesh.diagonal(),
        }),
        &[
            ("positions", Array::F32(&positions)),
            ("triangles", Array::U32(&triangles)),
            ("neighbors", Array::U32(&neighbors)),
        ],
    )
}

/// Opens `url` in the system browser; failure is only a note (the URL is printed).
fn open_browser(url: &str, quiet: bool) {
    let mut cmd = if cfg!(target_os = "macos") {
        std::process::Command::new("open")
    } else if cfg!(windows) {
        let mut c = std::process::Command::new("cmd");
        c.args(["/C", "start", ""]);
        c
    } else {
        std::process::Command::new("xdg-open")
    };
    let spawned = cmd
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if let Err(e) = spawned {
        if !quiet {
            eprintln!("note: cannot open a browser ({e}); open the URL above");
        }
    }
}
