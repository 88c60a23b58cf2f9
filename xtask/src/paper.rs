//! The main job: build the FMU and co-simulate the paper's scenarios through it.
//!
//! `cargo paper [ARGS]` builds `fmu/DualArmGuard.fmu`, then runs the harness binary (release)
//! with that FMU in the loop, writing CSVs, PNG charts and `summary.txt` into `out/paper/`
//! (git-ignored). ARGS go to the harness (`--out DIR`, `--scenarios FILE`, `--only NAMES`,
//! `--rust` to put the Rust API in the loop instead; see `--help`).

use crate::util;

/// Where the main job writes unless ARGS say otherwise.
pub const OUT: &str = "out/paper";

/// `cargo paper [ARGS]`.
pub fn run(args: &[String]) -> Result<(), String> {
    // The harness's `fmi` crate runs bindgen, which needs libclang: a fresh machine lacks it.
    crate::setup::system_packages()?;
    let fmu = crate::fmu::build()?;
    let mut cmd: Vec<String> = [
        "run",
        "--quiet",
        "--release",
        "-p",
        "dual-arm-guard-harness",
        "--bin",
        "paper",
        "--",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let wants_rust = args.iter().any(|a| a == "--rust" || a == "--fmu");
    if !wants_rust {
        cmd.push("--fmu".into());
        cmd.push(fmu.display().to_string());
    }
    if !args.iter().any(|a| a == "--out") {
        cmd.push("--out".into());
        cmd.push(util::root().join(OUT).display().to_string());
    }
    cmd.extend(args.iter().cloned());
    let refs: Vec<&str> = cmd.iter().map(String::as_str).collect();
    util::cargo(&refs)
}
