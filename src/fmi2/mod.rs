//! FMI 2.0 co-simulation interface: the FMU `DualArmGuard` exported from this crate's cdylib.
//!
//! The FMI 2.0 boilerplate lives here, on the glue every FMU of the cdylib shares
//! ([`crate::fmi`]: panic boundary, instance, logger, the guard's model and variable table);
//! the guard ([`crate::guard`]) knows nothing of FMI:
//!
//! * [`variables`]: the variable table (in [`crate::fmi`]), the single source of value
//!   references, of both versions' `modelDescription.xml` and of the documentation page, and
//!   the GUID derived from it;
//! * [`model_description`]: writes the FMI 2.0 XML and the HTML page from the table;
//! * [`state_machine`]: the standard's states and which call each allows;
//! * [`functions`]: the 34 exported `fmi2*` functions, each through the glue's checking wrapper
//!   (state machine, NULL checks, panics caught, refusals logged, status escalation);
//! * [`instance`]: the glue's instance and the guard model behind it;
//! * [`resources`]: a cell FMU's `resources/` (the cell file and what it reads): packing and
//!   reading back from `fmuResourceLocation`;
//! * [`logging`]: the log categories and the master's logger callback;
//! * [`types`]: the FMI 2.0 C types.
//!
//! `cargo fmu` packages the release cdylib as `fmu/DualArmGuard.fmu` (the built-in PUMA 560
//! cell); `cargo fmu --cell CELL.toml` packages the same binary as `fmu/<cell name>.fmu`, with
//! the cell in its resources and a variable table built from it.
//!
#![doc = include_str!("conventions.md")]

pub mod functions;
pub mod instance;
pub mod logging;
pub mod model_description;
pub mod state_machine;
pub mod types;

/// A cell FMU's resources, shared with FMI 3.0 ([`crate::fmi::resources`]).
pub use crate::fmi::resources;
/// The guard's variable table, shared with FMI 3.0 ([`crate::fmi::variables`]).
pub use crate::fmi::variables;

#[cfg(test)]
mod cell_tests;
#[cfg(test)]
mod pair_tests;
#[cfg(test)]
mod tests;
