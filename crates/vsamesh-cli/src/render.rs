//! `vsamesh render`.

use crate::args::RenderArgs;
use crate::CliError;

/// Runs `render`.
pub fn run(_a: &RenderArgs, _quiet: bool) -> Result<(), CliError> {
    Err(CliError::Usage("render: not yet".into()))
}
