//! Which guard a run puts in the loop. Everything else in the harness is backend-agnostic.

use crate::rust_guard::RustGuard;
use crate::GuardBackend;
use dual_arm_guard::guard::{DistanceMode, GuardConfig};
use std::path::PathBuf;

/// Whether this build can load FMUs (the `fmi`-crate loader is part of it).
pub const FMU_AVAILABLE: bool = true;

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
        BackendKind::Fmu(path) => {
            if config.mode != DistanceMode::Hierarchical {
                return Err("the FMU backend runs the hierarchical distance mode only".into());
            }
            let c = config;
            let parameters = [
                ("k1", c.gains.k1),
                ("k2", c.gains.k2),
                ("k3", c.gains.k3),
                ("d0", c.d0),
                ("force_cap", c.force_cap),
                ("ddf_time_constant", c.ddf_time_constant),
                ("mass_ratio_limit", c.mass_ratio_limit),
                ("arm2.base.x", c.base2.position[0]),
                ("arm2.base.y", c.base2.position[1]),
                ("arm2.base.z", c.base2.position[2]),
                ("arm2.base.yaw", c.base2.yaw),
            ];
            if c.base1 != dual_arm_guard::robot::puma560::BasePose::ARM1 {
                return Err("the FMU places arm 1 at the world origin".into());
            }
            Ok(Box::new(crate::fmu::FmuGuard::load(path, &parameters)?))
        }
    }
}
