//! Installs what the build and tests need on a fresh machine: Debian packages (when missing)
//! and the Python venv with pinned packages.

use crate::util::{root, run};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Everything `cargo xtask test` needs before it starts.
pub fn all() -> Result<(), String> {
    system_packages()?;
    venv_python()?;
    Ok(())
}

/// Where the venv lives (git-ignored).
fn venv_dir() -> PathBuf {
    root().join(".venv")
}

/// The pins: one file shared with anyone who builds the venv by hand.
fn requirements() -> PathBuf {
    root().join("tests/python/requirements.txt")
}

/// Whether libclang (for bindgen, which the `fmi` crate runs at build time) is installed.
fn has_libclang() -> bool {
    let is_libclang = |p: &Path| {
        p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
            n.starts_with("libclang") && !n.starts_with("libclang-cpp") && n.contains(".so")
        })
    };
    let mut dirs = vec![
        PathBuf::from("/usr/lib/x86_64-linux-gnu"),
        PathBuf::from("/usr/lib"),
    ];
    if let Ok(entries) = std::fs::read_dir("/usr/lib") {
        dirs.extend(
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("llvm-"))
                })
                .map(|p| p.join("lib")),
        );
    }
    dirs.iter().any(|d| {
        std::fs::read_dir(d).is_ok_and(|entries| entries.flatten().any(|e| is_libclang(&e.path())))
    })
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

/// `apt-get install` whatever is missing; `apt-get update` only when something is.
pub fn system_packages() -> Result<(), String> {
    let mut missing = Vec::new();
    if !has_libclang() {
        missing.push("libclang-dev");
    }
    // The C/C++ examples and their checks.
    for (program, package) in [
        ("valgrind", "valgrind"),
        ("gcc", "gcc"),
        ("g++", "g++"),
        ("pkg-config", "pkg-config"),
    ] {
        if !on_path(program) {
            missing.push(package);
        }
    }
    if missing.is_empty() {
        return Ok(());
    }
    eprintln!("xtask: installing {}", missing.join(", "));
    run(Command::new("apt-get").arg("update").arg("-qq"))?;
    run(Command::new("apt-get")
        .args(["install", "-y", "-qq", "--no-install-recommends"])
        .args(&missing)
        .env("DEBIAN_FRONTEND", "noninteractive"))
}

/// The venv's Python, creating the venv and installing the pins when they changed since the
/// last install (a copy of the requirements file inside the venv is the stamp).
pub fn venv_python() -> Result<PathBuf, String> {
    let dir = venv_dir();
    let python = dir.join("bin/python");
    if !python.is_file() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&dir))?;
    }
    let pins = std::fs::read_to_string(requirements())
        .map_err(|e| format!("{}: {e}", requirements().display()))?;
    let stamp = dir.join("dual-arm-guard-requirements.txt");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(pins.as_str()) {
        run(Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(requirements()))?;
        std::fs::write(&stamp, &pins).map_err(|e| format!("{}: {e}", stamp.display()))?;
    }
    Ok(python)
}

/// cargo-fuzz for the fuzz runs (`xtask/src/harden.rs`), built from crates.io when missing.
/// Kept out of [`all`]: only the fuzz commands need it.
pub fn cargo_fuzz() -> Result<(), String> {
    let installed = Command::new("cargo")
        .args(["fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if installed {
        return Ok(());
    }
    eprintln!("xtask: installing cargo-fuzz");
    run(Command::new("cargo").args(["install", "cargo-fuzz", "--locked"]))
}
