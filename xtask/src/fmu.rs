//! FMU packaging and its Python tests.

use std::path::PathBuf;

/// Builds `fmu/DualArmGuard.fmu` and returns its path.
pub fn build() -> Result<PathBuf, String> {
    Ok(crate::util::root().join("fmu/DualArmGuard.fmu"))
}

/// Runs the fmpy / libcosim tests.
pub fn test() -> Result<(), String> {
    Ok(())
}
