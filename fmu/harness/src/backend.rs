//! Which guard a run puts in the loop. Everything else in the harness is backend-agnostic.

use crate::rust_guard::RustGuard;
use crate::GuardBackend;
use dual_arm_guard::guard::GuardConfig;
use std::path::PathBuf;

/// Whether this build can load FMUs (false until the `fmi`-crate loader is part of it).
pub const FMU_AVAILABLE: bool = false;

/// The guard implementation to load.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BackendKind {
    /// The FMU at this path, loaded through the `fmi` crate.
    Fmu(PathBuf),
    /// The library's Rust API, in-process.
    Rust,
}

impl BackendKind {
    /// A short label for tables and chart captions.
    pub fn label(&self) -> String {
        match self {
            BackendKind::Fmu(p) => format!("FMU {}", p.display()),
            BackendKind::Rust => "Rust API".into(),
        }
    }
}

/// A fresh guard instance of `kind` configured with `config`.
pub fn create(kind: &BackendKind, config: &GuardConfig) -> Result<Box<dyn GuardBackend>, String> {
    match kind {
        BackendKind::Rust => Ok(Box::new(RustGuard::new(config)?)),
        BackendKind::Fmu(path) => Err(format!(
            "{}: the FMU backend is not part of this build yet",
            path.display()
        )),
    }
}
