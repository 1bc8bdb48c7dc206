//! The session's engine: one thread (not the server's) owns the mesh and the
//! [`Approximator`] and carries out the page's requests one at a time, with the same library
//! calls the Python `Approximator` makes. After every change it publishes an [`Update`] (the
//! state as JSON and the labels as a `u32` array, encoded once as a [`frame`](super::frame))
//! that every WebSocket client then receives; a Lloyd run publishes one after each iteration
//! and stops early when the page asks for a pause.

use super::frame::{self, Array};
use crate::input::{check_output_format, input_labels, Input};
use crate::CliError;
use serde::Deserialize;
use serde_json::{json, Value};
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Instant;
use tokio::sync::{oneshot, watch};
use vsamesh::mesh::io::{write_mesh_to, Format, WriteOptions};
use vsamesh::mesh::PolyMesh;
use vsamesh::meshing::{extract_mesh, ChordCriterion, Meshing, MeshingOptions, OutputKind};
use vsamesh::{ApproxError, Approximator, Assignment, MetricKind, ModelOptions, Seeding};

/// Most iterations one `run` request may ask for.
const MAX_RUN: usize = 10_000;
/// Largest weight painting can reach.
const MAX_WEIGHT: f64 = 1e6;

/// A request of the page (the JSON body of `POST /api/op`, tagged by `op`).
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum Op {
    /// Lloyd iterations, keeping the best state met (streamed; stops at a pause).
    Run {
        /// Number of iterations, 1 ..= 10000.
        iterations: usize,
    },
    /// One Lloyd iteration.
    Step,
    /// A new proxy at this face (its region is split around it).
    Insert {
        /// Face index (repaired mesh order, as the page's mesh has it).
        face: usize,
    },
    /// Delete this region: merge it with the neighbour whose merge adds the least error.
    Delete {
        /// Region label.
        region: usize,
    },
    /// Split this region in two.
    Split {
        /// Region label.
        region: usize,
    },
    /// One teleportation attempt.
    Teleport,
    /// Merge the cheapest pair of adjacent regions.
    MergeBest,
    /// Insert proxies at the worst faces of the worst regions.
    AddWorst {
        /// How many, >= 1.
        count: usize,
    },
    /// Seed again (with new settings where given) and run the session's iterations.
    Restart {
        /// Number of proxies.
        k: Option<usize>,
        /// `l21` or `l2`.
        metric: Option<String>,
        /// `hierarchical`, `random` or `incremental`.
        seeding: Option<String>,
        /// Random seed.
        seed: Option<u64>,
        /// `flood` or `boundary`.
        assign: Option<String>,
    },
    /// Paint per-face weights with a round brush around a face.
    Paint {
        /// Face at the brush center.
        face: usize,
        /// Brush radius, as a fraction of the bounding-box diagonal, in (0, 1].
        radius: f64,
        /// Weight added at the center (falling off linearly to the rim), in [0, 1000].
        strength: f64,
        /// Reset the weights under the brush to 1 instead.
        #[serde(default)]
        erase: bool,
    },
    /// All weights back to 1.
    ClearWeights,
    /// Build the output mesh.
    Mesh {
        /// Chord subdivision threshold (paper criterion). Default the library's.
        chord_threshold: Option<f64>,
        /// Triangles instead of polygons.
        #[serde(default)]
        triangles: bool,
    },
    /// Write a file to the path the user typed.
    Export {
        /// The path, as typed (relative paths are relative to where `vsamesh view` runs).
        path: String,
        /// What to write.
        what: Export,
        /// Replace an existing file.
        #[serde(default)]
        overwrite: bool,
    },
    /// (`GET /api/output`) the output mesh as a frame.
    #[serde(skip)]
    OutputFrame,
    /// (`GET /api/weights`) the weights as `f32`.
    #[serde(skip)]
    Weights,
    /// (`GET /api/download`) a file's bytes.
    #[serde(skip)]
    Download {
        /// What.
        what: Export,
        /// File format for meshes (`obj`, `off`, `ply`).
        format: Option<String>,
    },
}

/// What an export or download holds.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Export {
    /// The output mesh (after `mesh`): .obj, .off or .ply.
    Output,
    /// The input mesh with its partition (.ply gets per-face `proxy` and colour).
    Partition,
    /// One label per input triangle, -1 for faces dropped by repair (`--labels` format).
    Labels,
    /// One weight per input triangle (`--weights` format).
    Weights,
}

/// A request's answer.
pub enum Reply {
    /// JSON.
    Json(Value),
    /// Bytes with a content type and, for downloads, a file name.
    Bytes(Vec<u8>, &'static str, Option<String>),
}

/// A refused or failed request: HTTP status and message.
#[derive(Debug)]
pub struct OpError {
    /// 400 (bad value), 404 (no such face/region), 409 (not possible now), 500.
    pub status: u16,
    /// What went wrong.
    pub message: String,
}

fn bad(message: impl Into<String>) -> OpError {
    OpError {
        status: 400,
        message: message.into(),
    }
}

fn conflict(message: impl Into<String>) -> OpError {
    OpError {
        status: 409,
        message: message.into(),
    }
}

impl From<ApproxError> for OpError {
    fn from(e: ApproxError) -> Self {
        let status = match e {
            ApproxError::NoSuchFace { .. } | ApproxError::NoSuchProxy { .. } => 404,
            ApproxError::CannotSplit(_) | ApproxError::NotAdjacent(..) | ApproxError::NotSeeded => {
                409
            }
            _ => 400,
        };
        OpError {
            status,
            message: e.to_string(),
        }
    }
}

/// A job for the engine thread.
pub struct Job {
    /// The request.
    pub op: Op,
    /// Where the answer goes.
    pub reply: oneshot::Sender<Result<Reply, OpError>>,
}

/// What the WebSocket clients receive after each change.
pub struct Update {
    /// The state (also served by `GET /api/state`).
    pub state: Value,
    /// The encoded frame: `state` plus the `labels` array.
    pub frame: axum::body::Bytes,
    /// `#F` labels.
    pub labels: Arc<Vec<u32>>,
}

/// Session settings the page can change with `restart`.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Number of proxies.
    pub k: usize,
    /// Metric.
    pub metric: MetricKind,
    /// Seeding method.
    pub seeding: Seeding,
    /// Random seed.
    pub seed: u64,
    /// Face reassignment.
    pub assignment: Assignment,
    /// Iterations run after each (re)start.
    pub iterations: usize,
    /// Early stop of runs.
    pub tolerance: Option<f64>,
    /// Teleportation period.
    pub teleport_every: usize,
    /// Teleportation batch.
    pub teleport_max: usize,
    /// Insert proxies until this error at start (instead of `iterations`).
    pub max_error: Option<f64>,
    /// Normal smoothing of the model.
    pub smoothing: Option<vsamesh::smoothing::SmoothingOptions>,
    /// Raise k to the number of components when below.
    pub raise_k: bool,
}

/// One point of the session's error timeline.
#[derive(Debug, Clone, Copy)]
struct Point {
    error: f64,
    /// What produced it (an operation name).
    op: &'static str,
    /// During a run: the least error met since the run started (the state the run ends in).
    best: f64,
}

/// The engine's state.
pub struct Engine {
    input: Arc<Input>,
    centroids: Vec<[f64; 3]>,
    diagonal: f64,
    settings: Settings,
    weights: Vec<f64>,
    weights_version: u64,
    ap: Option<Approximator>,
    output: Option<(Meshing, Value)>,
    output_version: u64,
    timeline: Vec<Point>,
    version: u64,
    status: &'static str,
    last_op: Value,
    updates: watch::Sender<Arc<Update>>,
    pause: Arc<AtomicBool>,
}

/// The empty update published before the engine has a partition.
pub fn initial_update() -> Arc<Update> {
    let state = json!({"version": 0, "status": "loading", "k": 0});
    Arc::new(Update {
        frame: frame::encode(state.clone(), &[("labels", Array::U32(&[]))]).into(),
        state,
        labels: Arc::new(Vec::new()),
    })
}

impl Engine {
    /// An engine for `input`, publishing to `updates`; `pause` stops a running run.
    pub fn new(
        input: Arc<Input>,
        settings: Settings,
        weights: Option<Vec<f64>>,
        updates: watch::Sender<Arc<Update>>,
        pause: Arc<AtomicBool>,
    ) -> Self {
        let mesh = &input.repaired.mesh;
        let centroids = (0..mesh.num_faces())
            .map(|f| {
                let [a, b, c] = mesh.corners(f);
                [0, 1, 2].map(|i| (a[i] + b[i] + c[i]) / 3.0)
            })
            .collect();
        let nf = mesh.num_faces();
        let diagonal = mesh.diagonal();
        let painted = weights.is_some();
        Self {
            centroids,
            diagonal,
            settings,
            weights: weights.unwrap_or_else(|| vec![1.0; nf]),
            weights_version: u64::from(painted),
            ap: None,
            output: None,
            output_version: 0,
            timeline: Vec::new(),
            version: 0,
            status: "loading",
            last_op: Value::Null,
            updates,
            pause,
            input,
        }
    }

    /// Builds the approximator, seeds and runs the starting iterations (streamed), then
    /// serves jobs until every sender is gone.
    pub fn serve(mut self, jobs: &mpsc::Receiver<Job>) -> Result<(), CliError> {
        self.status = "seeding";
        self.publish(None);
        self.start(true).map_err(|e| CliError::Usage(e.message))?;
        self.status = "ready";
        self.publish(None);
        while let Ok(job) = jobs.recv() {
            let t = Instant::now();
            let name = op_name(&job.op);
            let result = self.handle(job.op);
            let seconds = t.elapsed().as_secs_f64();
            if !matches!(name, "output_frame" | "weights" | "download") {
                self.last_op = json!({
                    "op": name,
                    "seconds": seconds,
                    "ok": result.is_ok(),
                    "error": result.as_ref().err().map(|e| e.message.clone()),
                });
                self.status = "ready";
                self.publish(None);
            }
            // the page may have gone: nobody to answer
            let _ = job.reply.send(result);
        }
        Ok(())
    }

    fn ap(&mut self) -> Result<&mut Approximator, OpError> {
        self.ap.as_mut().ok_or_else(|| conflict("no partition yet"))
    }

    fn painted(&self) -> bool {
        self.weights.iter().any(|&w| w != 1.0)
    }

    /// (Re)builds the approximator if needed, seeds it and runs the session's iterations.
    fn start(&mut self, rebuild: bool) -> Result<Value, OpError> {
        let s = self.settings.clone();
        if rebuild || self.ap.is_none() {
            let mut model = ModelOptions::default();
            model.metric = s.metric;
            model.weights = self.painted().then(|| self.weights.clone());
            model.smoothing = s.smoothing;
            let mut ap = Approximator::new(&self.input.repaired.mesh, &model)?;
            ap.set_teleport_every(s.teleport_every);
            ap.set_teleport_max(s.teleport_max);
            self.ap = Some(ap);
        }
        self.output = None;
        self.timeline.clear();
        let ap = self.ap()?;
        ap.set_assignment(s.assignment);
        if let Some(target) = s.max_error {
            let ap = self.ap()?;
            ap.seed(ap.num_components().max(1), s.seeding, s.seed)?;
            ap.run(3)?;
            while ap.error() > target && ap.num_proxies() < s.k.min(ap.num_faces()) {
                if ap.add_proxies(1)? == 0 {
                    break;
                }
                ap.run(3)?;
            }
            let e = ap.error();
            self.point(e, "seed");
            return Ok(json!({"k": self.ap()?.num_proxies()}));
        }
        let k = if s.raise_k {
            s.k.max(ap.num_components())
        } else {
            s.k
        };
        ap.seed(k, s.seeding, s.seed)?;
        let e = ap.error();
        self.point(e, "seed");
        if s.iterations == 0 {
            return Ok(json!({"iterations": 0}));
        }
        self.status = "running";
        self.publish(None);
        self.run(s.iterations)
    }

    fn point(&mut self, error: f64, op: &'static str) {
        self.timeline.push(Point {
            error,
            op,
            best: error,
        });
    }

    /// Keep-best Lloyd run of at most `n` iterations, publishing after each.
    fn run(&mut self, n: usize) -> Result<Value, OpError> {
        if n == 0 || n > MAX_RUN {
            return Err(bad(format!("iterations = {n}: expected 1 ..= {MAX_RUN}")));
        }
        self.pause.store(false, Ordering::SeqCst);
        let tolerance = self.settings.tolerance;
        let mut ap = self.ap.take().ok_or_else(|| conflict("no partition yet"))?;
        let start_error = ap.error();
        let mut best = start_error;
        let mut done = 0;
        let t = Instant::now();
        self.status = "running";
        let result = ap.run_keep_best_observed(n, tolerance, &mut |a, i, e| {
            done = i;
            best = best.min(e);
            self.timeline.push(Point {
                error: e,
                op: "iteration",
                best,
            });
            self.publish(Some((a, i, n)));
            if self.pause.load(Ordering::SeqCst) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        let end = ap.error();
        self.ap = Some(ap);
        result?;
        self.output = None;
        self.point(end, "run end");
        Ok(json!({
            "iterations": done,
            "paused": done < n && self.pause.load(Ordering::SeqCst),
            "start_error": start_error,
            "error": end,
            "seconds": t.elapsed().as_secs_f64(),
        }))
    }

    fn handle(&mut self, op: Op) -> Result<Reply, OpError> {
        let nf = self.centroids.len();
        let out = match op {
            Op::Run { iterations } => self.run(iterations)?,
            Op::Step => {
                let e = self.ap()?.iterate()?;
                self.output = None;
                self.point(e, "step");
                json!({"error": e})
            }
            Op::Insert { face } => {
                let label = self.ap()?.insert_proxy_at(face)?;
                self.edited("insert")?;
                json!({"label": label, "face": face})
            }
            Op::Delete { region } => {
                let ap = self.ap()?;
                let k = ap.num_proxies();
                if region >= k {
                    return Err(ApproxError::NoSuchProxy {
                        index: region,
                        count: k,
                    }
                    .into());
                }
                let best = ap
                    .merge_candidates()
                    .into_iter()
                    .filter(|c| c.i == region || c.j == region)
                    .min_by(|a, b| a.cost.total_cmp(&b.cost).then(a.i.cmp(&b.i)).then(a.j.cmp(&b.j)))
                    .ok_or_else(|| {
                        conflict(format!(
                            "region {region} has no neighbouring region to merge with (it is a whole component)"
                        ))
                    })?;
                ap.merge(best.i, best.j)?;
                self.edited("delete")?;
                json!({"merged": [best.i, best.j], "label": best.i, "cost": best.cost})
            }
            Op::Split { region } => {
                self.ap()?.split(region)?;
                self.edited("split")?;
                json!({"region": region})
            }
            Op::Teleport => {
                let moved = self.ap()?.teleport()?;
                self.edited("teleport")?;
                json!({"teleported": moved})
            }
            Op::MergeBest => {
                let c = self.ap()?.merge_best()?;
                self.edited("merge best")?;
                json!({"merged": c.map(|c| [c.i, c.j]), "cost": c.map(|c| c.cost)})
            }
            Op::AddWorst { count } => {
                if count == 0 {
                    return Err(bad("count must be at least 1"));
                }
                let n = self.ap()?.add_proxies(count)?;
                self.edited("add")?;
                json!({"inserted": n})
            }
            Op::Restart {
                k,
                metric,
                seeding,
                seed,
                assign,
            } => {
                let old_metric = self.settings.metric;
                let mut s = self.settings.clone();
                if let Some(k) = k {
                    s.k = k;
                    s.max_error = None;
                }
                if let Some(m) = metric {
                    s.metric = m
                        .parse()
                        .map_err(|e: vsamesh::metric::UnknownMetric| bad(e.to_string()))?;
                }
                if let Some(m) = seeding {
                    s.seeding = m
                        .parse()
                        .map_err(|e: vsamesh::lloyd::UnknownSeeding| bad(e.to_string()))?;
                }
                if let Some(m) = assign {
                    s.assignment = m
                        .parse()
                        .map_err(|e: vsamesh::lloyd::UnknownAssignment| bad(e.to_string()))?;
                }
                s.seed = seed.unwrap_or(s.seed);
                let rebuild = s.metric != old_metric;
                let previous = std::mem::replace(&mut self.settings, s);
                match self.start(rebuild) {
                    Ok(v) => v,
                    Err(e) => {
                        self.settings = previous;
                        return Err(e);
                    }
                }
            }
            Op::Paint {
                face,
                radius,
                strength,
                erase,
            } => {
                if face >= nf {
                    return Err(ApproxError::NoSuchFace {
                        index: face,
                        count: nf,
                    }
                    .into());
                }
                if !(radius.is_finite() && radius > 0.0 && radius <= 1.0) {
                    return Err(bad(format!("radius = {radius}: expected (0, 1]")));
                }
                if !(strength.is_finite() && (0.0..=1000.0).contains(&strength)) {
                    return Err(bad(format!("strength = {strength}: expected [0, 1000]")));
                }
                let r = radius * self.diagonal;
                let c = self.centroids[face];
                let mut painted = 0usize;
                for (w, p) in self.weights.iter_mut().zip(&self.centroids) {
                    let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2))
                        .sqrt();
                    if d <= r {
                        *w = if erase {
                            1.0
                        } else {
                            (*w + strength * (1.0 - d / r)).min(MAX_WEIGHT)
                        };
                        painted += 1;
                    }
                }
                let weights = self.painted().then(|| self.weights.clone());
                self.ap()?.set_weights(weights.as_deref())?;
                self.weights_version += 1;
                self.edited("paint")?;
                json!({"faces": painted})
            }
            Op::ClearWeights => {
                self.weights.iter_mut().for_each(|w| *w = 1.0);
                self.ap()?.set_weights(None)?;
                self.weights_version += 1;
                self.edited("clear weights")?;
                json!({})
            }
            Op::Mesh {
                chord_threshold,
                triangles,
            } => {
                let threshold =
                    chord_threshold.unwrap_or(vsamesh::meshing::DEFAULT_CHORD_THRESHOLD);
                if !(threshold.is_finite() && threshold >= 0.0) {
                    return Err(bad(format!("chord_threshold = {threshold}: expected >= 0")));
                }
                let mut options = MeshingOptions::default();
                options.chord = ChordCriterion::Balanced { threshold };
                options.output = if triangles {
                    OutputKind::Triangles
                } else {
                    OutputKind::Polygons
                };
                let p = self.ap()?.partition();
                let t = Instant::now();
                let m = extract_mesh(&self.input.repaired.mesh, &p.labels, &p.proxies, &options)
                    .map_err(|e| OpError {
                        status: 422,
                        message: e.to_string(),
                    })?;
                let v = &m.validation;
                let summary = json!({
                    "valid": v.ok,
                    "problems": v.problems,
                    "vertices": v.vertices,
                    "faces": v.faces,
                    "polygons": !triangles,
                    "closed": v.closed,
                    "manifold": v.manifold,
                    "oriented": v.oriented,
                    "boundary_loops": v.boundary_loops,
                    "components": v.components,
                    "seconds": t.elapsed().as_secs_f64(),
                    "k": p.k(),
                });
                self.output = Some((m, summary.clone()));
                self.output_version += 1;
                summary
            }
            Op::Export {
                path,
                what,
                overwrite,
            } => return self.export(&path, what, overwrite).map(Reply::Json),
            Op::OutputFrame => return self.output_frame(),
            Op::Weights => {
                let w: Vec<f32> = self.weights.iter().map(|&w| w as f32).collect();
                let bytes = w.iter().flat_map(|x| x.to_le_bytes()).collect();
                return Ok(Reply::Bytes(bytes, "application/octet-stream", None));
            }
            Op::Download { what, format } => {
                let ext = format.as_deref().unwrap_or(match what {
                    Export::Output => "obj",
                    Export::Partition => "ply",
                    Export::Labels | Export::Weights => "txt",
                });
                let name = format!(
                    "{}.{ext}",
                    match what {
                        Export::Output => "output",
                        Export::Partition => "partition",
                        Export::Labels => "labels",
                        Export::Weights => "weights",
                    }
                );
                let bytes = self.file_bytes(what, Path::new(&name))?;
                return Ok(Reply::Bytes(bytes, "application/octet-stream", Some(name)));
            }
        };
        Ok(Reply::Json(out))
    }

    /// After an edit of the partition: the output mesh is out of date; a timeline point.
    fn edited(&mut self, op: &'static str) -> Result<(), OpError> {
        self.output = None;
        let e = self.ap()?.error();
        self.point(e, op);
        Ok(())
    }

    /// The bytes of an export, in the format `path`'s extension names.
    fn file_bytes(&mut self, what: Export, path: &Path) -> Result<Vec<u8>, OpError> {
        let input = Arc::clone(&self.input);
        let per_line = |values: Vec<String>| {
            let mut s = String::new();
            for v in values {
                s.push_str(&v);
                s.push('\n');
            }
            s.into_bytes()
        };
        let mesh_bytes = |poly: &PolyMesh| -> Result<Vec<u8>, OpError> {
            check_output_format(path).map_err(|e| match e {
                CliError::Usage(m)
                | CliError::Input(m)
                | CliError::Output(m)
                | CliError::Meshing(m) => bad(m),
            })?;
            let format = Format::from_path(path).ok_or_else(|| bad("unknown format"))?;
            let mut out = Vec::new();
            write_mesh_to(&mut out, poly, format, &WriteOptions::default()).map_err(|e| {
                OpError {
                    status: 500,
                    message: e.to_string(),
                }
            })?;
            Ok(out)
        };
        match what {
            Export::Output => {
                let (m, _) = self
                    .output
                    .as_ref()
                    .ok_or_else(|| conflict("no output mesh: mesh first"))?;
                mesh_bytes(&m.mesh)
            }
            Export::Partition => {
                let labels = self.ap()?.labels();
                let m = &input.repaired.mesh;
                let poly =
                    PolyMesh::from_triangles(m.positions().to_vec(), m.triangles(), Some(labels));
                mesh_bytes(&poly)
            }
            Export::Labels => {
                let p = self.ap()?.partition();
                Ok(per_line(
                    input_labels(&p, &input)
                        .iter()
                        .map(i64::to_string)
                        .collect(),
                ))
            }
            Export::Weights => {
                let w = input.repaired.to_input_faces(&self.weights, 1.0);
                Ok(per_line(w.iter().map(f64::to_string).collect()))
            }
        }
    }

    /// Writes an export to exactly `path` (nothing else is created but the temporary file
    /// beside it that makes the write atomic).
    fn export(&mut self, path: &str, what: Export, overwrite: bool) -> Result<Value, OpError> {
        if path.trim().is_empty() {
            return Err(bad("type a file path"));
        }
        let p = Path::new(path);
        if p.is_dir() {
            return Err(bad(format!("{path} is a folder: type a file path")));
        }
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            if !dir.is_dir() {
                return Err(bad(format!("folder {} does not exist", dir.display())));
            }
        }
        if p.exists() && !overwrite {
            return Err(conflict(format!(
                "{path} exists (tick overwrite to replace it)"
            )));
        }
        let bytes = self.file_bytes(what, p)?;
        crate::report::write_bytes_atomic(p, &bytes).map_err(|e| OpError {
            status: 500,
            message: format!("{path}: {e}"),
        })?;
        Ok(json!({"written": path, "bytes": bytes.len()}))
    }

    fn output_frame(&self) -> Result<Reply, OpError> {
        let (m, summary) = self
            .output
            .as_ref()
            .ok_or_else(|| conflict("no output mesh: mesh first"))?;
        let center = self.center();
        let positions: Vec<f32> = m
            .mesh
            .positions
            .iter()
            .flat_map(|p| [0, 1, 2].map(|i| (p[i] - center[i]) as f32))
            .collect();
        let (tris, src) = m.mesh.fan_triangles();
        let triangles: Vec<u32> = tris.iter().flatten().copied().collect();
        let proxy: Vec<u32> = match &m.mesh.face_proxy {
            Some(fp) => src.iter().map(|&f| fp[f as usize]).collect(),
            None => src.clone(),
        };
        // polygon sides, each once
        let mut pairs: Vec<[u32; 2]> = m
            .mesh
            .faces()
            .flat_map(|f| {
                (0..f.len()).map(move |i| {
                    let (a, b) = (f[i], f[(i + 1) % f.len()]);
                    [a.min(b), a.max(b)]
                })
            })
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        let edges: Vec<u32> = pairs.into_iter().flatten().collect();
        let header = json!({"kind": "output", "version": self.output_version, "summary": summary});
        Ok(Reply::Bytes(
            frame::encode(
                header,
                &[
                    ("positions", Array::F32(&positions)),
                    ("triangles", Array::U32(&triangles)),
                    ("proxy", Array::U32(&proxy)),
                    ("edges", Array::U32(&edges)),
                ],
            ),
            "application/octet-stream",
            None,
        ))
    }

    /// The bounding-box center, which the page's coordinates are relative to.
    pub fn center(&self) -> [f64; 3] {
        mesh_center(&self.input.repaired.mesh)
    }

    /// Publishes the state; `running` = (engine mid-run, iteration, of).
    fn publish(&mut self, running: Option<(&Approximator, usize, usize)>) {
        self.version += 1;
        let ap = running.map(|(a, _, _)| a).or(self.ap.as_ref());
        let mut state = json!({
            "version": self.version,
            "status": self.status,
            "faces": self.centroids.len(),
            "metric": self.settings.metric.name(),
            "seeding": self.settings.seeding.name(),
            "assign": self.settings.assignment.name(),
            "seed": self.settings.seed,
            "iterations_setting": self.settings.iterations,
            "weights_version": self.weights_version,
            "painted": self.painted(),
            "output": self.output.as_ref().map(|(_, s)| s.clone()),
            "output_version": self.output_version,
            "last_op": self.last_op,
            "timeline": self.timeline.iter().map(|p| json!([p.error, p.op, p.best])).collect::<Vec<_>>(),
            "center": self.center(),
        });
        if let Some((_, i, n)) = running {
            state["run"] = json!({"iteration": i, "of": n});
        }
        let labels = match ap {
            Some(ap) if ap.is_seeded() => {
                let proxies = ap.proxies();
                let ellipses = ap.proxy_ellipses();
                state["k"] = json!(ap.num_proxies());
                state["error"] = json!(ap.error());
                state["proxies"] = proxies
                    .iter()
                    .zip(&ellipses)
                    .map(|(p, e)| {
                        json!({
                            "center": e.center, "normal": p.normal, "axes": e.axes, "radii": e.radii,
                            "error": p.error, "faces": p.faces, "area": p.area,
                        })
                    })
                    .collect();
                ap.labels()
            }
            _ => {
                state["k"] = json!(0);
                Vec::new()
            }
        };
        let frame = frame::encode(state.clone(), &[("labels", Array::U32(&labels))]);
        let _ = self.updates.send(Arc::new(Update {
            state,
            frame: frame.into(),
            labels: Arc::new(labels),
        }));
    }
}

/// The bounding-box center of `mesh`.
pub fn mesh_center(mesh: &vsamesh::TriMesh) -> [f64; 3] {
    let (lo, hi) = mesh.bounding_box();
    [0, 1, 2].map(|i| 0.5 * (lo[i] + hi[i]))
}

fn op_name(op: &Op) -> &'static str {
    match op {
        Op::Run { .. } => "run",
        Op::Step => "step",
        Op::Insert { .. } => "insert",
        Op::Delete { .. } => "delete",
        Op::Split { .. } => "split",
        Op::Teleport => "teleport",
        Op::MergeBest => "merge_best",
        Op::AddWorst { .. } => "add_worst",
        Op::Restart { .. } => "restart",
        Op::Paint { .. } => "paint",
        Op::ClearWeights => "clear_weights",
        Op::Mesh { .. } => "mesh",
        Op::Export { .. } => "export",
        Op::OutputFrame => "output_frame",
        Op::Weights => "weights",
        Op::Download { .. } => "download",
    }
}
