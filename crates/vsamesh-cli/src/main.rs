//! `vsamesh` — command-line front end of the vsamesh library (Variational Shape
//! Approximation). Subcommands: `info`, `partition`, `approximate`, `eval`, `view`, `render`.
//!
//! Data goes to stdout (`--json`) or files; progress and logs go to stderr. Exit codes:
//! 0 success, 1 internal error (a bug), 2 usage error (bad flags or option values),
//! 3 input error (unreadable or invalid mesh, weights or labels file), 4 output error (cannot
//! write), 5 meshing failed, 141 stdout closed by its reader (e.g. `vsamesh eval A B | head
//! -1`; silent, as a Unix tool ended by SIGPIPE). Nothing is printed to stdout on failure, and
//! output files are written atomically.

mod args;
mod commands;
mod input;
mod options;
mod render;
mod report;
mod view;

use clap::Parser;
use std::process::ExitCode;

/// A failure, classified for the exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad option values (exit 2).
    Usage(String),
    /// Bad input (exit 3).
    Input(String),
    /// Cannot write output (exit 4).
    Output(String),
    /// Meshing failed (exit 5).
    Meshing(String),
}

impl CliError {
    fn code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Input(_) => 3,
            CliError::Output(_) => 4,
            CliError::Meshing(_) => 5,
        }
    }

    fn message(&self) -> &str {
        match self {
            CliError::Usage(m)
            | CliError::Input(m)
            | CliError::Output(m)
            | CliError::Meshing(m) => m,
        }
    }
}

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    let threads = cli.threads();
    if threads == Some(0) {
        eprintln!("error: --threads must be at least 1");
        return ExitCode::from(2);
    }
    // The command runs on a thread of the pool rather than next to it: the library's parallel
    // steps then start as cheap local joins instead of cross-thread injections, and no more
    // threads than asked for compete for the cores while the sequential steps run.
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
    {
        Ok(pool) => pool,
        Err(e) => {
            eprintln!(
                "error: cannot start {} threads: {e}",
                threads.map_or_else(|| "worker".to_string(), |n| n.to_string())
            );
            return ExitCode::from(1);
        }
    };
    let quiet = cli.quiet;
    // A panic is a bug: report it as an internal error, not as a crash with a backtrace. But
    // stdout closed by its reader is not one (`print!` panics on it): end quietly.
    std::panic::set_hook(Box::new(|info| {
        if !closed_stdout(info.payload()) {
            eprintln!("internal error (please report): {info}");
        }
    }));
    match pool.install(|| std::panic::catch_unwind(|| commands::run(cli))) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            if !quiet || e.code() != 0 {
                eprintln!("error: {}", e.message());
            }
            ExitCode::from(e.code())
        }
        Err(payload) if closed_stdout(payload.as_ref()) => ExitCode::from(CLOSED_STDOUT),
        Err(_) => ExitCode::from(1),
    }
}

/// Exit code when stdout was closed by its reader: 128 + SIGPIPE, what a shell reports for a
/// Unix tool that signal ended.
const CLOSED_STDOUT: u8 = 141;

/// Whether a panic payload is `print!`'s on a stdout whose reader has gone ("failed printing
/// to stdout: Broken pipe").
fn closed_stdout(payload: &(dyn std::any::Any + Send)) -> bool {
    let message = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    // (the error is the OS's: "Broken pipe (os error 32)" on Linux and macOS)
    message.starts_with("failed printing to stdout")
        && message.to_ascii_lowercase().contains("broken pipe")
}
