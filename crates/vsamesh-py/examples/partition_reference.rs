//! Reference run of `vsamesh::partition` for the Python tests (`tests/test_reference.py`):
//! the same mesh and options through the Rust library directly, to check that the bindings
//! return the same labels and errors.
//!
//! Reads from stdin `V F`, then `V` lines `x y z`, then `F` lines `i j k`; options as
//! arguments `--k N --metric M --seeding S --seed N --iterations N --teleport-every N
//! [--convergence T] [--max-error E] [--smooth-normals] [--raise-k]`. Prints `error`,
//! `seeding_error`, `history` and `labels` lines (floats in shortest round-trip form).

use std::io::Read;
use std::process::ExitCode;
use vsamesh::smoothing::SmoothingOptions;
use vsamesh::{PartitionOptions, TriMesh};

fn parse<T: std::str::FromStr>(s: Option<&str>, what: &str) -> Result<T, String> {
    s.ok_or_else(|| format!("missing {what}"))?
        .parse()
        .map_err(|_| format!("invalid {what}"))
}

fn options(args: &[String]) -> Result<PartitionOptions, String> {
    let mut o = PartitionOptions::default();
    let mut it = args.iter().map(String::as_str);
    while let Some(flag) = it.next() {
        match flag {
            "--k" => o.k = Some(parse(it.next(), flag)?),
            "--metric" => o.model.metric = parse(it.next(), flag)?,
            "--seeding" => o.seeding = parse(it.next(), flag)?,
            "--seed" => o.seed = parse(it.next(), flag)?,
            "--iterations" => o.iterations = parse(it.next(), flag)?,
            "--teleport-every" => o.teleport_every = parse(it.next(), flag)?,
            "--convergence" => o.convergence = Some(parse(it.next(), flag)?),
            "--max-error" => o.max_error = Some(parse(it.next(), flag)?),
            "--smooth-normals" => o.model.smoothing = Some(SmoothingOptions::default()),
            "--raise-k" => o.raise_k = true,
            _ => return Err(format!("unknown argument {flag}")),
        }
    }
    Ok(o)
}

fn mesh(text: &str) -> Result<TriMesh, String> {
    let mut tokens = text.split_ascii_whitespace();
    let nv: usize = parse(tokens.next(), "vertex count")?;
    let nf: usize = parse(tokens.next(), "face count")?;
    let mut positions = Vec::with_capacity(nv);
    for _ in 0..nv {
        let mut p = [0.0; 3];
        for c in &mut p {
            *c = parse(tokens.next(), "coordinate")?;
        }
        positions.push(p);
    }
    let mut triangles = Vec::with_capacity(nf);
    for _ in 0..nf {
        let mut t = [0u32; 3];
        for i in &mut t {
            *i = parse(tokens.next(), "index")?;
        }
        triangles.push(t);
    }
    TriMesh::new(positions, triangles).map_err(|e| e.to_string())
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = options(&args)?;
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| e.to_string())?;
    let mesh = mesh(&text)?;
    let (p, _) = vsamesh::partition(&mesh, &options).map_err(|e| e.to_string())?;
    let join = |v: Vec<String>| v.join(" ");
    println!("error {}", p.error);
    println!("seeding_error {}", p.seeding_error);
    println!(
        "history {}",
        join(p.history.iter().map(f64::to_string).collect())
    );
    println!(
        "labels {}",
        join(p.labels.iter().map(u32::to_string).collect())
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("partition_reference: {e}");
            ExitCode::FAILURE
        }
    }
}
