//! `vsamesh approximate`: partition + meshing.

use crate::args::ApproximateArgs;
use crate::CliError;

/// Runs `approximate`.
pub fn run(_a: &ApproximateArgs, _quiet: bool, _verbose: bool) -> Result<(), CliError> {
    Err(CliError::Usage("approximate is not available yet".into()))
}
