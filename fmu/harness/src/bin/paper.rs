//! `paper`: co-simulates the paper's scenarios (or a user's scenario file) with the guard in the
//! loop and writes CSVs, PNG charts and a summary table into one output folder.

use dual_arm_guard_harness::backend::{self, BackendKind};
use dual_arm_guard_harness::report::{self, Summary};
use dual_arm_guard_harness::{plot, scenario, sim};
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "\
paper: closed-loop co-simulation of two PUMA 560 arms with the collision guard in the loop

USAGE:
  paper [--fmu PATH | --rust] [--out DIR] [--scenarios FILE] [--only NAME[,NAME...]]

  --fmu PATH        put the FMU at PATH in the loop (through the fmi crate)
  --rust            put the library's Rust API in the loop instead
  --out DIR         output folder (default out/paper); created if missing
  --scenarios FILE  scenario file (default: the shipped fmu/harness/scenarios/paper.json)
  --only NAMES      run only these runs (comma separated)

Writes DIR/<run>.csv for every run, DIR/*.png charts and DIR/summary.txt.";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("paper: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[String]) -> Result<(), String> {
    let mut kind = None;
    let mut out = PathBuf::from("out/paper");
    let mut file = None;
    let mut only: Option<Vec<String>> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().cloned().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--fmu" => kind = Some(BackendKind::Fmu(PathBuf::from(value()?))),
            "--rust" => kind = Some(BackendKind::Rust),
            "--out" => out = PathBuf::from(value()?),
            "--scenarios" => file = Some(PathBuf::from(value()?)),
            "--only" => only = Some(value()?.split(',').map(str::to_string).collect()),
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => return Err(format!("unknown argument '{other}'\n\n{USAGE}")),
        }
    }
    let kind = kind.ok_or(format!("choose a guard: --fmu PATH or --rust\n\n{USAGE}"))?;
    let mut scenarios = match &file {
        Some(p) => scenario::load(p)?,
        None => scenario::paper(),
    };
    if let Some(names) = &only {
        if let Some(missing) = names
            .iter()
            .find(|n| !scenarios.iter().any(|s| &s.name == *n))
        {
            return Err(format!("no run named '{missing}'"));
        }
        scenarios.retain(|s| names.contains(&s.name));
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;

    let mut traces = Vec::new();
    let mut rows = Vec::new();
    for sc in &scenarios {
        let mut guard = backend::create(&kind, &sc.guard_config())?;
        let trace = sim::run(sc, guard.as_mut()).map_err(|e| format!("{}: {e}", sc.name))?;
        report::write_csv(&trace, &out.join(format!("{}.csv", sc.name)))?;
        let s = Summary::of(&trace);
        eprintln!(
            "paper: {} done (d_min {:.1} mm)",
            sc.name,
            s.min_distance * 1e3
        );
        rows.push(s);
        traces.push(trace);
    }
    let charts = plot::all(&traces, &out)?;
    let mut text = format!("guard: {}\n\n{}", kind.label(), report::table(&rows));
    text.push_str(
        "\ncomm: guard communication step; d_min: smallest monitored distance; links: arm-1 link - arm-2 link \
         at first contact (else at d_min); osc: local minima of d below d0 (1 mm hysteresis); err: largest \
         |q - q_plan| of any joint at the end; rest: every joint slower than 1e-3 rad/s over the last second; \
         F_rev: sample-to-sample reversals of the guard's force by more than 1 N each way (chatter); \
         step/p99/max: mean, 99th percentile and largest wall time of one guard call.\n\
         In A the plan's end is inside the other arm (every planned pose from 60 deg on overlaps it), so a \
         collision-free run cannot end on it: the guarded runs come to rest where the guard's push balances the \
         controller's pull.\n",
    );
    text.push_str("\nfiles:\n");
    for t in &traces {
        text.push_str(&format!("  {}.csv\n", t.scenario.name));
    }
    for c in &charts {
        text.push_str(&format!(
            "  {}\n",
            c.file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default()
        ));
    }
    print!("{text}");
    std::fs::write(out.join("summary.txt"), &text).map_err(|e| e.to_string())?;
    println!("\nwrote {}", out.display());
    Ok(())
}
