//! FMI 2.0 co-simulation interface: the FMU `DualArmGuard` exported from this crate's cdylib.
//!
//! The standard's boilerplate lives here and only here, as in the Modelica Reference FMUs; the
//! guard ([`crate::guard`]) knows nothing of FMI:
//!
//! * [`variables`]: the variable table, the single source of value references, of
//!   `modelDescription.xml` and of the documentation page, and the GUID derived from it;
//! * [`model_description`]: writes the XML and the HTML page from the table;
//! * [`state_machine`]: the standard's states and which call each allows;
//! * [`functions`]: the 34 exported `fmi2*` functions, each through one checking wrapper
//!   (state machine, NULL checks, panics caught, refusals logged, status escalation);
//! * [`instance`]: one instance's values, guard model and workspace, and FMU-state snapshots;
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
pub mod resources;
pub mod state_machine;
pub mod types;
pub mod variables;

#[cfg(test)]
mod cell_tests;
#[cfg(test)]
mod tests;
