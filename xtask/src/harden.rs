//! Hardening runs: libFuzzer targets (`cargo xtask fuzz`), the AddressSanitizer soak
//! (`cargo xtask soak`) and the short fuzz smoke run that `cargo xtask test` ends with.
//!
//! cargo-fuzz passes nightly-only `-Z` flags, so it runs as `cargo +nightly fuzz` when a nightly
//! toolchain is installed and as `RUSTC_BOOTSTRAP=1 cargo fuzz` on the default toolchain
//! otherwise (a fresh CI machine may only have stable). `DAG_FUZZ_TOOLCHAIN=stable` forces the
//! fallback, `DAG_FUZZ_TOOLCHAIN=<name>` any installed toolchain.

use crate::setup;
use crate::util::{root, run};
use std::path::PathBuf;
use std::process::Command;

/// Every fuzz target in `fuzz/fuzz_targets/`.
const TARGETS: [&str; 4] = [
    "polytope_distance",
    "guard_step",
    "fmi_sequence",
    "cell_parsers",
];

/// Seconds per target of the smoke run inside `cargo xtask test` (4 targets: 60 s in all).
const SMOKE_SECONDS: u64 = 15;

/// Default seconds per target of `cargo xtask fuzz`.
const FUZZ_SECONDS: u64 = 600;

/// Default steps per mode of `cargo xtask soak`.
const SOAK_STEPS: u64 = 1_000_000;

const HOST: &str = "x86_64-unknown-linux-gnu";

fn fuzz_dir() -> PathBuf {
    root().join("fuzz")
}

/// The toolchain to pass as `+name`, or `None` for the default one with `RUSTC_BOOTSTRAP`.
fn nightly() -> Option<String> {
    match std::env::var("DAG_FUZZ_TOOLCHAIN") {
        Ok(t) if t == "stable" || t.is_empty() => return None,
        Ok(t) => return Some(t),
        Err(_) => {}
    }
    let list = Command::new("rustup")
        .args(["toolchain", "list"])
        .output()
        .ok()?;
    String::from_utf8_lossy(&list.stdout)
        .lines()
        .any(|l| l.starts_with("nightly"))
        .then(|| "nightly".to_string())
}

/// `cargo [+nightly] ARGS` through the rustup proxy, with the variables the outer cargo set
/// for xtask removed so that they cannot pin the toolchain or share a target directory.
fn cargo_on_nightly(args: &[&str]) -> Command {
    let mut cmd = Command::new("cargo");
    match nightly() {
        Some(t) => {
            cmd.arg(format!("+{t}"));
        }
        None => {
            cmd.env("RUSTC_BOOTSTRAP", "1");
        }
    }
    cmd.args(args)
        .env_remove("RUSTUP_TOOLCHAIN")
        .env_remove("RUSTC")
        .env_remove("RUSTDOC")
        .env_remove("CARGO");
    cmd
}

fn fuzz_command(args: &[&str]) -> Command {
    let mut cmd = cargo_on_nightly(&["fuzz"]);
    // Sanitizer builds get their own target directory: sharing one with the normal builds
    // would rebuild everything each time the flags switch.
    cmd.args(args)
        .env("CARGO_TARGET_DIR", fuzz_dir().join("target"));
    cmd
}

/// Runs `target` for `seconds` on the kept inputs (seeds and regressions, read-only) plus a
/// working corpus under `fuzz/target/`; crashes go to `fuzz/artifacts/<target>/`.
fn run_target(target: &str, seconds: u64, jobs: u32) -> Result<(), String> {
    let dir = fuzz_dir();
    let work = dir.join("target/corpus").join(target);
    let artifacts = dir.join("artifacts").join(target);
    let seeds = dir.join("corpus").join(target);
    let regressions = dir.join("regressions").join(target);
    for d in [&work, &artifacts, &seeds, &regressions] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    let s = |p: &PathBuf| p.to_string_lossy().into_owned();
    let mut args = vec![
        "run".to_string(),
        target.to_string(),
        s(&work),
        s(&seeds),
        s(&regressions),
        "--".to_string(),
        format!("-max_total_time={seconds}"),
        format!("-artifact_prefix={}/", artifacts.display()),
        "-print_final_stats=1".to_string(),
        "-max_len=4096".to_string(),
    ];
    if jobs > 1 {
        args.push(format!("-fork={jobs}"));
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&mut fuzz_command(&args))
}

/// `cargo xtask fuzz [TARGET...] [--time SECONDS] [--jobs N]`: each target for SECONDS
/// (default 600) in turn.
pub fn fuzz(rest: &[String]) -> Result<(), String> {
    let mut seconds = FUZZ_SECONDS;
    let mut jobs = 1;
    let mut targets = Vec::new();
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--time" => seconds = number(it.next(), "--time")?,
            "--jobs" => jobs = number(it.next(), "--jobs")? as u32,
            t if TARGETS.contains(&t) => targets.push(t),
            other => {
                return Err(format!(
                    "fuzz: unknown argument '{other}' (targets: {})",
                    TARGETS.join(", ")
                ))
            }
        }
    }
    if targets.is_empty() {
        targets.extend(TARGETS);
    }
    setup::cargo_fuzz()?;
    run(&mut fuzz_command(&["build"]))?;
    for t in targets {
        run_target(t, seconds, jobs)?;
    }
    Ok(())
}

/// The short fuzz run of `cargo xtask test`: every target for a few seconds, which also
/// replays every kept seed and regression input first.
pub fn smoke() -> Result<(), String> {
    setup::cargo_fuzz()?;
    run(&mut fuzz_command(&["build"]))?;
    for t in TARGETS {
        run_target(t, SMOKE_SECONDS, 1)?;
    }
    Ok(())
}

/// `cargo xtask soak [--steps N]`: `tests/soak.rs` with N random steps per mode (default 10⁶)
/// under AddressSanitizer (leak checking on).
pub fn soak(rest: &[String]) -> Result<(), String> {
    let mut steps = SOAK_STEPS;
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--steps" => steps = number(it.next(), "--steps")?,
            other => return Err(format!("soak: unknown argument '{other}'")),
        }
    }
    // `--target` keeps the sanitizer flags off build scripts and proc macros, and puts the
    // instrumented artifacts in their own directory.
    let mut cmd = cargo_on_nightly(&[
        "test",
        "--release",
        "--target",
        HOST,
        "-p",
        "dual-arm-guard",
        "--test",
        "soak",
        "--",
        "--nocapture",
        "--test-threads=1",
    ]);
    cmd.env(
        "RUSTFLAGS",
        "-Zsanitizer=address -Cunsafe-allow-abi-mismatch=sanitizer -Cforce-frame-pointers=yes",
    )
    .env(
        "ASAN_OPTIONS",
        "detect_leaks=1:halt_on_error=1:abort_on_error=1:quarantine_size_mb=16",
    )
    // A bounded quarantine keeps RSS meaningful: freed blocks (the FMU's event log lines)
    // otherwise pile up to 256 MiB and read as growth.
    .env("DAG_SOAK_RSS_SLACK_MB", "48")
    .env("DAG_SOAK_STEPS", steps.to_string());
    run(&mut cmd)
}

fn number(v: Option<&String>, flag: &str) -> Result<u64, String> {
    v.and_then(|s| s.replace('_', "").parse().ok())
        .ok_or_else(|| format!("{flag} needs a positive integer"))
}
