//! `cargo xtask bench`: run the criterion benches and write `BENCHMARKS.md` from their results.
//!
//! Medians come from criterion's `estimates.json`; per-call step percentiles (which criterion's
//! per-sample means cannot give) from `criterion/custom/step_latency.json`, written by
//! `benches/guard.rs` (and its other `custom/` files, read with a minimal key search); the
//! same-run coal comparison from `custom/peer.json` (see `peer.rs`).

use crate::util;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

const USAGE: &str = "cargo xtask bench [--report-only] [--quick]
  (no flag)      run every bench in benches/ (~10 min on 2 cores), then write BENCHMARKS.md
  --report-only  rewrite BENCHMARKS.md from the results already in target/criterion
  --quick        short criterion runs (smoke test; the report says so)";

/// The paper's Table 2 (Pentium 100 MHz, ms): hierarchical and all-pairs columns.
const PAPER: [(&str, Option<f64>, Option<f64>); 5] = [
    ("link search (FK + coarse stage)", Some(42.1), None),
    ("polytope distance", Some(4.81), Some(92.4)),
    ("Jacobians", Some(0.279), Some(0.279)),
    ("impedance", Some(0.081), Some(0.081)),
    ("total", Some(47.27), Some(92.769)),
];

/// The stages before issue 12's work (BENCHMARKS.md at a6840f9, this machine, load 1.0):
/// (criterion id under `step_<set>/`, random, scenario A), ns.
const BEFORE_12: [(&str, &str, f64, f64); 8] = [
    ("forward kinematics, both arms", "fk", 447.0, 176.0),
    (
        "coarse stage (hierarchical)",
        "coarse/hierarchical",
        939.0,
        950.0,
    ),
    (
        "polytope distance (hierarchical)",
        "polytope/hierarchical",
        1190.0,
        2060.0,
    ),
    (
        "coarse stage (all-pairs)",
        "coarse/all_pairs",
        1080.0,
        924.0,
    ),
    (
        "FK + both stages in one call (hierarchical)",
        "distance/hierarchical",
        2920.0,
        3140.0,
    ),
    ("Jacobians", "jacobian", 90.0, 104.0),
    (
        "impedance (with the effective mass)",
        "impedance",
        483.0,
        347.0,
    ),
    (
        "total step (hierarchical)",
        "total/hierarchical",
        9190.0,
        7040.0,
    ),
];

pub fn run(args: &[String]) -> Result<(), String> {
    let mut report_only = false;
    let mut quick = false;
    for a in args {
        match a.as_str() {
            "--report-only" => report_only = true,
            "--quick" => quick = true,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => return Err(format!("bench: unknown argument '{other}'\n{USAGE}")),
        }
    }
    let root = util::root();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let home = target.join("criterion");
    let load_before = read_trim("/proc/loadavg");
    if !report_only {
        // On a fresh machine: g++ and python3-venv for the coal peer, as for the tests.
        crate::setup::system_packages()?;
        // coal's peer is its own step (it builds C++ against a wheel), not a criterion bench.
        crate::peer::run(&target, &home, quick)?;
        let benches: Vec<String> = bench_names(&root)?
            .into_iter()
            .filter(|b| b != crate::peer::BENCH)
            .collect();
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args(["bench", "-p", "dual-arm-guard"]);
        for b in &benches {
            cmd.args(["--bench", b]);
        }
        if quick {
            cmd.args([
                "--",
                "--warm-up-time",
                "0.2",
                "--measurement-time",
                "0.4",
                "--sample-size",
                "20",
            ]);
        }
        cmd.env("CRITERION_HOME", &home);
        util::run(&mut cmd)?;
        crate::python::bench(&target, quick)?;
    }
    let load_after = read_trim("/proc/loadavg");
    let r = Results { home: home.clone() };
    let md = report(&r, &load_before, &load_after, quick, report_only)?;
    let out = root.join("BENCHMARKS.md");
    std::fs::write(&out, md).map_err(|e| format!("{}: {e}", out.display()))?;
    eprintln!("xtask: wrote {}", out.display());
    Ok(())
}

fn bench_names(root: &Path) -> Result<Vec<String>, String> {
    let dir = root.join("benches");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "rs").then(|| p.file_stem()?.to_str().map(str::to_string))?
        })
        .collect();
    names.sort();
    Ok(names)
}

fn read_trim(path: &str) -> String {
    std::fs::read_to_string(path)
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

fn command_line(prog: &str, args: &[&str]) -> String {
    Command::new(prog)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// The number that follows `"key":` at or after byte `from` of `text`, and where it ends.
fn number_after(text: &str, key: &str, from: usize) -> Option<(f64, usize)> {
    let pat = format!("\"{key}\":");
    let start = text.get(from..)?.find(&pat)? + from + pat.len();
    let rest = text[start..].trim_start();
    let skipped = text.len() - start - rest.len();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(rest.len());
    let v = rest[..end].parse().ok()?;
    Some((v, start + skipped + end))
}

struct Results {
    home: PathBuf,
}

/// A criterion median with its 95 % confidence interval (ns).
#[derive(Clone, Copy)]
struct Est {
    median: f64,
    lo: f64,
    hi: f64,
}

impl Results {
    /// Criterion's median estimate for bench `id`: its directory under the criterion home
    /// (criterion turns the `/` in a group name into `_`).
    fn est(&self, id: &str) -> Option<Est> {
        let path = self.home.join(id).join("new").join("estimates.json");
        let text = std::fs::read_to_string(path).ok()?;
        let at = text.find("\"median\":")?;
        let (lo, p) = number_after(&text, "lower_bound", at)?;
        let (hi, p) = number_after(&text, "upper_bound", p)?;
        let (median, _) = number_after(&text, "point_estimate", p)?;
        Some(Est { median, lo, hi })
    }

    fn median(&self, id: &str) -> Option<f64> {
        self.est(id).map(|e| e.median)
    }

    /// `field` of the `side` ("warm" or "cold") of run `key` in `custom/coherence.json`.
    fn coherence(&self, key: &str, side: &str, field: &str) -> Option<f64> {
        let text = std::fs::read_to_string(self.home.join("custom/coherence.json")).ok()?;
        let at = text.find(&format!("\"{key}\":"))?;
        let at = at + text[at..].find(&format!("\"{side}\":"))?;
        number_after(&text, field, at).map(|x| x.0)
    }

    fn latency(&self, key: &str, field: &str) -> Option<f64> {
        self.custom("step_latency.json", key, field)
    }

    /// `field` of object `key` (empty: top level) in a bench-written `custom/` JSON file.
    fn custom(&self, file: &str, key: &str, field: &str) -> Option<f64> {
        let text = std::fs::read_to_string(self.home.join("custom").join(file)).ok()?;
        // An empty key reads a top-level field.
        let at = if key.is_empty() {
            0
        } else {
            text.find(&format!("\"{key}\":"))?
        };
        number_after(&text, field, at).map(|x| x.0)
    }

    /// Relative width of every criterion median's 95 % CI found, for the noise summary.
    fn ci_widths(&self) -> Vec<f64> {
        let mut out = Vec::new();
        let mut stack = vec![self.home.clone()];
        while let Some(dir) = stack.pop() {
            let Ok(rd) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() && p.file_name().is_some_and(|n| n != "base" && n != "custom") {
                    if p.file_name().is_some_and(|n| n == "new") {
                        if let Ok(rel) = dir.strip_prefix(&self.home) {
                            if let Some(e) = self.est(&rel.to_string_lossy()) {
                                out.push((e.hi - e.lo) / e.median);
                            }
                        }
                    } else {
                        stack.push(p);
                    }
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out
    }
}

/// A time in ns as a table cell, in ns below 1 µs and µs above.
pub(crate) fn t(ns: Option<f64>) -> String {
    match ns {
        Some(v) if v < 1000.0 => format!("{v:.0} ns"),
        Some(v) => format!("{:.2} µs", v / 1000.0),
        None => "—".into(),
    }
}

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.2}", a / b),
        _ => "—".into(),
    }
}

pub(crate) fn verdict(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "**met**",
        Some(false) => "missed",
        None => "not measured",
    }
}

fn report(
    r: &Results,
    load_before: &str,
    load_after: &str,
    quick: bool,
    report_only: bool,
) -> Result<String, String> {
    let mut md = String::new();
    let w = &mut md;
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let widths = r.ci_widths();
    if widths.is_empty() {
        return Err(format!(
            "no criterion results under {} (run `cargo xtask bench` first)",
            r.home.display()
        ));
    }
    let pct = |q: f64| widths[((widths.len() - 1) as f64 * q) as usize] * 100.0;

    let _ = writeln!(w, "# Benchmarks\n");
    let _ = writeln!(
        w,
        "Generated by `cargo xtask bench` (criterion benches in `benches/`, this report by \
         `xtask/src/bench.rs`; `cargo xtask bench --report-only` rewrites it from the last \
         results). Do not edit by hand.\n"
    );
    if quick {
        let _ = writeln!(
            w,
            "> **Quick run** (`--quick`): short samples, numbers are rough.\n"
        );
    }
    let _ = writeln!(w, "| | |\n|---|---|");
    let _ = writeln!(w, "| machine | {cpu}, {cores} logical cores |");
    let _ = writeln!(
        w,
        "| OS / toolchain | Linux {} / {} |",
        read_trim("/proc/sys/kernel/osrelease"),
        command_line("rustc", &["-V"])
    );
    let _ = writeln!(
        w,
        "| commit | {} |",
        command_line("git", &["log", "-1", "--format=%h %s"])
    );
    let _ = writeln!(
        w,
        "| date | {} |",
        command_line("date", &["-u", "+%Y-%m-%d %H:%M UTC"])
    );
    if !report_only {
        let _ = writeln!(
            w,
            "| load average (1, 5, 15 min) | before: {}; after: {} |",
            first3(load_before),
            first3(load_after)
        );
    }
    let _ = writeln!(
        w,
        "| noise | width of criterion's 95 % CI on the median, relative: median {:.1} %, \
         90th percentile {:.1} %, worst {:.1} % over {} benches |\n",
        pct(0.5),
        pct(0.9),
        pct(1.0),
        widths.len()
    );
    let _ = writeln!(
        w,
        "All times are criterion medians of per-sample means unless marked as per-call \
         percentiles. Each bench cycles through a fixed input set (1000 random configurations \
         within the joint limits, or scenario A's 1501-sample sweep, or the class's pairs), so \
         a median is the mean over that set.\n"
    );

    // Table 2.
    let _ = writeln!(w, "## The guard step, as the paper's Table 2\n");
    let _ = writeln!(
        w,
        "Paper: Pentium 100 MHz, ms. Ours: default PUMA model (8-vertex boxes), µs. \"Link \
         search\" is forward kinematics of both arms plus the coarse stage (world-frame coarse \
         models and the 16 bounding-sphere lower bounds; the polytope stage then takes pairs \
         best first, refining a pair's bound to the elliptic-cylinder one when it comes up, \
         until the next bound cannot beat the best distance plus the blend's reach); in \
         all-pairs mode the coarse stage moves the coarse models and finds the axis-to-axis \
         directions GJK starts from. Stages are timed on their own (the coarse and polytope \
         stages over pre-staged workspaces, 32 at a time, cold: these benches and the random \
         configurations have no temporal coherence); \"total\" is `guard::step` itself, whose \
         warm starts on random configurations come from an unrelated configuration.\n"
    );
    for set in ["random", "scenario_a"] {
        let s = |id: &str| r.median(&format!("step_{set}/{id}"));
        let fk = s("fk");
        let add = |a: Option<f64>, b: Option<f64>| Some(a? + b?);
        let rows: [(&str, [Option<f64>; 2]); 7] = [
            ("  forward kinematics, both arms", [fk, fk]),
            (
                "  coarse stage",
                [s("coarse/hierarchical"), s("coarse/all_pairs")],
            ),
            (
                "link search (FK + coarse stage)",
                [
                    add(fk, s("coarse/hierarchical")),
                    add(fk, s("coarse/all_pairs")),
                ],
            ),
            (
                "polytope distance",
                [s("polytope/hierarchical"), s("polytope/all_pairs")],
            ),
            ("Jacobians", [s("jacobian"), s("jacobian")]),
            ("impedance", [s("impedance"), s("impedance")]),
            ("total", [s("total/hierarchical"), s("total/all_pairs")]),
        ];
        let _ = writeln!(
            w,
            "### {}\n",
            if set == "random" {
                "Random configurations"
            } else {
                "Scenario A sweep (arm 1 = (θ, 0, −180°, 0, 0, 0), θ 0 → 150°; arm 2 = (−15°, 50°, −170°, 0, 0, 0))"
            }
        );
        let _ = writeln!(
            w,
            "| stage | paper hier. (ms) | ours hier. | paper all-pairs (ms) | ours all-pairs | all-pairs / hier. |"
        );
        let _ = writeln!(w, "|---|---:|---:|---:|---:|---:|");
        for (name, [h, a]) in rows {
            let paper = PAPER.iter().find(|p| p.0 == name);
            let ms = |v: Option<f64>| v.map_or("".into(), |v| format!("{v}"));
            let _ = writeln!(
                w,
                "| {name} | {} | {} | {} | {} | {} |",
                ms(paper.and_then(|p| p.1)),
                t(h),
                ms(paper.and_then(|p| p.2)),
                t(a),
                ratio(a, h)
            );
        }
        let sum = |m: &str| {
            Some(
                fk? + s(&format!("coarse/{m}"))?
                    + s(&format!("polytope/{m}"))?
                    + s("jacobian")?
                    + s("impedance")?,
            )
        };
        let _ = writeln!(
            w,
            "| *sum of the stages* | | {} | | {} | |",
            t(sum("hierarchical")),
            t(sum("all_pairs"))
        );
        let _ = writeln!(
            w,
            "| *FK + both stages in one call* | | {} | | {} | |\n",
            t(s("distance/hierarchical")),
            t(s("distance/all_pairs"))
        );
    }

    // Per-call latency.
    let _ = writeln!(w, "## Per-call step latency\n");
    let _ = writeln!(
        w,
        "Each `guard::step` call timed on its own with `std::time::Instant` (60 000 calls per \
         row, cycling through the set; the timer itself costs ≈ {} ns per reading pair and is \
         included). The tail includes whatever the shared machine's scheduler did; *per \
         config* takes each configuration's fastest call over the passes (what the \
         configuration itself costs) and gives the 99th percentile and the worst of those.\n",
        r.latency("", "timer_overhead_ns_p50")
            .map_or("?".into(), |v| format!("{v:.0}"))
    );
    let _ = writeln!(
        w,
        "| set / mode | p50 | p90 | p99 | p99.9 | max | mean | per config: p99 | per config: max | GJK calls / step | in contact |"
    );
    let _ = writeln!(w, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for key in [
        "random/hierarchical",
        "random/all_pairs",
        "scenario_a/hierarchical",
        "scenario_a/all_pairs",
    ] {
        let l = |f: &str| r.latency(key, f);
        let _ = writeln!(
            w,
            "| {key} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            t(l("p50_ns")),
            t(l("p90_ns")),
            t(l("p99_ns")),
            t(l("p999_ns")),
            t(l("max_ns")),
            t(l("mean_ns")),
            t(l("config_p99_ns")),
            t(l("config_max_ns")),
            l("gjk_calls_per_step").map_or("—".into(), |v| format!("{v:.2}")),
            l("contact_fraction").map_or("—".into(), |v| format!("{:.0} %", v * 100.0)),
        );
    }
    let _ = writeln!(w);

    // Scaling.
    // Temporal coherence.
    let co = |key: &str, side: &str, f: &str| r.coherence(key, side, f);
    let _ = writeln!(w, "## Temporal coherence: warm and cold steps\n");
    let _ = writeln!(
        w,
        "`guard::step_into` on runs of consecutive 1 kHz samples: scenario A's sweep at 1 ms \
         (10 001 samples, joint 1 at 15°/s, through contact and out) and random walks (ten walks \
         of 1000 samples from random starts, every joint's speed drifting within ±60°/s, the walk \
         of `tests/warm_start.rs`). *Warm*: the workspace keeps each pair's GJK end state \
         (what a control loop gets); *cold*: its warm starts are cleared \
         before every sample. Each call timed on its own, warm and cold passes interleaved \
         (the test suite checks that both report the same distance to 1e-12 m, the same pair \
         and the same torques to rounding).\n"
    );
    let _ = writeln!(
        w,
        "| run / mode | warm p50 | warm p99 | warm mean | cold p50 | cold p99 | cold mean | warm / cold (mean) | GJK calls / step |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for run in [
        "scenario_a_1ms",
        "puma_walk",
        "ur5_pair_walk",
        "panda_pair_walk",
        "baxter_walk",
    ] {
        for mode in ["hierarchical", "all_pairs"] {
            let key = format!("{run}/{mode}");
            let c = |side: &str, f: &str| co(&key, side, f);
            let _ = writeln!(
                w,
                "| {key} | {} | {} | {} | {} | {} | {} | {} | {} |",
                t(c("warm", "p50_ns")),
                t(c("warm", "p99_ns")),
                t(c("warm", "mean_ns")),
                t(c("cold", "p50_ns")),
                t(c("cold", "p99_ns")),
                t(c("cold", "mean_ns")),
                ratio(c("warm", "mean_ns"), c("cold", "mean_ns")),
                c("warm", "gjk_calls_per_step").map_or("—".into(), |x| format!("{x:.2}"))
            );
        }
    }
    let _ = writeln!(w);

    // The stages before and after.
    let _ = writeln!(w, "## The cheap stages, before and after\n");
    let _ = writeln!(
        w,
        "The Table 2 stages now against the same benches before the speed work (commit a6840f9's \
         report on this machine, load 1.0; typed in from that report, not re-run). The \
         hierarchical coarse stage was then the 16 elliptic-cylinder bounds and is now the 16 \
         bounding-sphere bounds; the elliptic-cylinder bounds of the pairs the search reaches \
         moved into the polytope stage, so compare FK + both stages as one call.\n"
    );
    let _ = writeln!(
        w,
        "| stage | random: before | now | now / before | scenario A: before | now | now / before |\n\
         |---|---:|---:|---:|---:|---:|---:|"
    );
    for (name, id, rb, sb) in BEFORE_12 {
        let (rn, sn) = (
            r.median(&format!("step_random/{id}")),
            r.median(&format!("step_scenario_a/{id}")),
        );
        let _ = writeln!(
            w,
            "| {name} | {} | {} | {} | {} | {} | {} |",
            t(Some(rb)),
            t(rn),
            ratio(rn, Some(rb)),
            t(Some(sb)),
            t(sn),
            ratio(sn, Some(sb))
        );
    }
    let _ = writeln!(w);

    let _ = writeln!(w, "## Scaling with refined link polytopes\n");
    let _ = writeln!(
        w,
        "`guard::step` over the random configurations with every link box replaced by a rounded \
         box of the given vertex count (cross-section corners rounded, swept along the link \
         axis; every vertex checked inside its coarse model, and hierarchical == all-pairs \
         checked on every configuration before timing). 8 = the default model.\n"
    );
    let _ = writeln!(
        w,
        "| vertices / link | hierarchical | all-pairs | all-pairs / hierarchical |"
    );
    let _ = writeln!(w, "|---:|---:|---:|---:|");
    for v in [8, 16, 64, 256] {
        let h = r.median(&format!("scaling/hierarchical/{v}"));
        let a = r.median(&format!("scaling/all_pairs/{v}"));
        let _ = writeln!(w, "| {v} | {} | {} | {} |", t(h), t(a), ratio(a, h));
    }
    let _ = writeln!(w);

    // GJK.
    let _ = writeln!(w, "## Geometry kernels\n");
    let _ = writeln!(
        w,
        "GJK distance on the reference pairs of `tests/data/polytope_pairs.json`, per class. \
         Before timing, ours and parry3d-f64 (`query::distance` on `ConvexPolyhedron::from_convex_hull`, \
         or `Segment`, identity poses) are both checked against the reference distance on every \
         pair (to 1e-9 m). *Warm*: `gjk::distance_warm` from the same pair's previous result \
         (the pair unchanged, the best case for a control loop). *Hill-climb*: \
         `geometry::hull::ConvexHull` (steepest ascent over the hull's edge graph instead of a \
         scan of every vertex; hull built outside the timed loop), also checked against the \
         reference; the guard hill-climbs polytope bodies of 48 vertices or more \
         (`guard::model::HILL_CLIMB_MIN_VERTICES`) and scans the others. These are criterion medians; \
         the ratios to coal come from the same-run table below.\n"
    );
    let _ = writeln!(
        w,
        "| class | ours cold | ours warm | ours hill-climb cold | hill-climb warm | parry distance | parry closest_points | best ours cold / parry |"
    );
    let _ = writeln!(w, "|---|---:|---:|---:|---:|---:|---:|---:|");
    for class in [
        "box8",
        "hull16",
        "hull64",
        "hull256",
        "segment",
        "touching",
        "intersecting",
    ] {
        let g = |id: &str| r.median(&format!("gjk_{class}/{id}"));
        let best = best_cold(r, class);
        let _ = writeln!(
            w,
            "| {class} | {} | {} | {} | {} | {} | {} | {} |",
            t(g("ours_cold")),
            t(g("ours_warm")),
            t(g("ours_hill")),
            t(g("ours_hill_warm")),
            t(g("parry")),
            t(g("parry_closest_points")),
            ratio(best, g("parry")),
        );
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "| kernel | median |\n|---|---:|");
    let _ = writeln!(
        w,
        "| segment–segment closest points | {} |",
        t(r.median("segment_closest_points"))
    );
    let _ = writeln!(
        w,
        "| one coarse bound (elliptic cylinder vs cylinder / sphere) | {} |\n",
        t(r.median("coarse_bound"))
    );
    crate::peer::kernels(w, &r.home);

    // FMU.
    let fmu = r.median("fmu/do_step");
    let rust = r.median("fmu/rust_step");
    let paired = |f: &str| r.custom("fmu_overhead.json", "", f);
    let overhead = paired("overhead_ns");
    if fmu.is_some() || overhead.is_some() {
        let _ = writeln!(w, "## FMU overhead\n");
        let _ = writeln!(
            w,
            "One sample through the FMI 2.0 C symbols (`fmi2SetReal` of the 24 inputs, \
             `fmi2DoStep`, `fmi2GetReal` of the 20 Real outputs) against `guard::step` on the \
             same inputs (scenario A's sweep; both checked bitwise equal on every sample \
             first). *Paired*: {} rounds of the whole sweep through each path back to back, \
             median of the per-round differences — less exposed to the machine's load than \
             the difference of two criterion medians.\n",
            paired("rounds").map_or("?".into(), |v| format!("{v:.0}"))
        );
        let _ = writeln!(w, "| | criterion median | paired median |\n|---|---:|---:|");
        let _ = writeln!(
            w,
            "| `guard::step` | {} | {} |",
            t(rust),
            t(paired("rust_step_ns"))
        );
        let _ = writeln!(
            w,
            "| FMU sample | {} | {} |",
            t(fmu),
            t(paired("fmu_sample_ns"))
        );
        let _ = writeln!(
            w,
            "| overhead | {} | {} |",
            t(fmu.zip(rust).map(|(a, b)| a - b)),
            t(overhead)
        );
        let _ = writeln!(
            w,
            "| `guard::step` + `closest_pairs(4)` | | {} |",
            t(paired("rust_step_pairs_ns"))
        );
        let _ = writeln!(
            w,
            "| FMU sample reading the 4 pair slots too (92 Reals, 9 Integers) | | {} |",
            t(paired("fmu_sample_pairs_ns"))
        );
        let _ = writeln!(
            w,
            "| overhead with the pair slots | | {} |\n",
            t(paired("pairs_overhead_ns"))
        );
        let _ = writeln!(
            w,
            "The FMU ranks its pair slots only when a master reads them (the first two rows \
             read none, so they cost nothing there).\n"
        );
    }

    // URDF cells.
    let _ = writeln!(w, "## The step on URDF cells\n");
    let _ = writeln!(
        w,
        "`guard::step_into` on the shipped cells (`cells/`), 1000 random configurations within \
         the joint limits (±π for continuous joints), joint velocities 0.2 and −0.1 rad/s. \
         Bodies: mesh hulls (UR5, Panda), boxes, and cylinders with their exact support \
         (Baxter); coarse models fitted to every body. Random configurations of these arms \
         overlap often (the UR5s reach under their table): the contact column says how often. \
         Bodies of 48 vertices or more use hill-climbing support; warm starts come from an \
         unrelated configuration here (see the coherence table for 1 kHz runs, warm and cold). \
         The Panda pair's all-pairs / hierarchical ratio is one of the targets below.\n"
    );
    let _ = writeln!(
        w,
        "| cell | joints | bodies (arm 1, arm 2, obstacles) | pairs | hierarchical | GJK calls/step | \
         all-pairs | GJK calls/step | all-pairs / hierarchical | contacts |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|---:|"
    );
    for cell in ["ur5_pair", "panda_pair", "baxter"] {
        let c = |mode: &str, f: &str| r.custom("cell_steps.json", &format!("{cell}/{mode}"), f);
        let (h, a) = (
            r.median(&format!("cell_step_{cell}/hierarchical")),
            r.median(&format!("cell_step_{cell}/all_pairs")),
        );
        let text =
            std::fs::read_to_string(r.home.join("custom/cell_steps.json")).unwrap_or_default();
        let list = |field: &str| -> String {
            text.find(&format!("\"{cell}/hierarchical\":"))
                .and_then(|at| {
                    let from = at + text[at..].find(&format!("\"{field}\": ["))? + field.len() + 5;
                    let to = from + text[from..].find(']')?;
                    Some(text[from..to].to_string())
                })
                .unwrap_or_else(|| "—".into())
        };
        let f = |x: Option<f64>| x.map_or("—".into(), |x| format!("{x:.2}"));
        let _ = writeln!(
            w,
            "| {cell} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            list("dof"),
            list("bodies"),
            c("hierarchical", "pairs").map_or("—".into(), |p| format!("{p:.0}")),
            t(h),
            f(c("hierarchical", "gjk_calls_per_step")),
            t(a),
            f(c("all_pairs", "gjk_calls_per_step")),
            ratio(a, h),
            c("hierarchical", "contact_fraction")
                .map_or("—".into(), |x| format!("{:.0} %", x * 100.0))
        );
    }
    let _ = writeln!(w);

    // The closest pairs.
    let _ = writeln!(
        w,
        "## The step with the closest pairs and their Jacobians\n"
    );
    let _ = writeln!(
        w,
        "`guard::step_into` followed by `guard::closest_pairs` with k = 4 (the four closest body \
         pairs within d0 of the minimum, each with its 1 × (n1 + n2) distance Jacobian) against \
         the plain step, hierarchical: the PUMA cell's random and scenario A sets, and 1000 \
         random configurations of each shipped cell. The ranking reuses the step's exact \
         distances and runs GJK (cold) on the pairs the step's search skipped; the step's own \
         GJK calls are unchanged.\n"
    );
    let _ = writeln!(
        w,
        "| set | plain step | step + 4 pairs | cost over the plain step | extra GJK calls/step |\n\
         |---|---:|---:|---:|---:|"
    );
    for set in ["random", "scenario_a", "ur5_pair", "panda_pair", "baxter"] {
        let (p, k) = (
            r.median(&format!("pairs_{set}/plain")),
            r.median(&format!("pairs_{set}/k4")),
        );
        let cost = match (p, k) {
            (Some(p), Some(k)) if p > 0.0 => {
                format!("{:+.0} % ({})", (k / p - 1.0) * 100.0, t(Some(k - p)))
            }
            _ => "—".into(),
        };
        let _ = writeln!(
            w,
            "| {set} | {} | {} | {cost} | {} |",
            t(p),
            t(k),
            r.custom("pairs.json", set, "extra_gjk_calls")
                .map_or("—".into(), |x| format!("{x:.2}"))
        );
    }
    let _ = writeln!(w);

    crate::python::report_section(w, r.home.parent().unwrap_or(&r.home));

    // Targets.
    let _ = writeln!(w, "## Targets\n");
    let _ = writeln!(w, "| target | now | status |\n|---|---:|---|");
    crate::peer::gjk_targets(w, &r.home);
    let co = |key: &str, side: &str| r.coherence(key, side, "mean_ns");
    let (warm, cold) = (
        co("scenario_a_1ms/hierarchical", "warm"),
        co("scenario_a_1ms/hierarchical", "cold"),
    );
    let x = warm.zip(cold).map(|(w, c)| w / c);
    let _ = writeln!(
        w,
        "| guard step, scenario A sweep at 1 ms: warm / cold ≤ 0.4 | {} / {} = {} | {} |",
        t(warm),
        t(cold),
        x.map_or("—".into(), |x| format!("{x:.2}")),
        verdict(x.map(|x| x <= 0.4))
    );
    let h = r.median("step_random/total/hierarchical");
    let a = r.median("step_random/total/all_pairs");
    let x = a.zip(h).map(|(a, h)| a / h);
    let _ = writeln!(
        w,
        "| all-pairs / hierarchical step, PUMA cell, random configurations ≥ 5 | {} / {} = {} | {} |",
        t(a),
        t(h),
        x.map_or("—".into(), |x| format!("{x:.2}")),
        verdict(x.map(|x| x >= 5.0))
    );
    let h = r.median("cell_step_panda_pair/hierarchical");
    let a = r.median("cell_step_panda_pair/all_pairs");
    let x = a.zip(h).map(|(a, h)| a / h);
    let _ = writeln!(
        w,
        "| all-pairs / hierarchical step, Panda-pair cell, random configurations ≥ 10 | {} / {} = {} | {} |",
        t(a),
        t(h),
        x.map_or("—".into(), |x| format!("{x:.2}")),
        verdict(x.map(|x| x >= 10.0))
    );
    let step = r.custom("fmu_overhead.json", "", "rust_step_ns");
    let x = overhead.zip(step).map(|(o, s)| o / s);
    let _ = writeln!(
        w,
        "| `fmi2SetReal` + `fmi2DoStep` + `fmi2GetReal` over `guard::step` ≤ 0.1 | {} / {} = {} (paired) | {} |",
        t(overhead),
        t(step),
        x.map_or("—".into(), |x| format!("{x:.3}")),
        verdict(x.map(|x| x <= 0.1))
    );
    let _ = writeln!(
        w,
        "\nWhere it should land (not a ratio target): the PUMA step's median on this machine \
         ≤ 1 µs. Now: per-call p50 {} and p99 {} on random configurations, {} and {} on \
         scenario A's sweep at 1 ms (warm). Segment–segment closest points: {} (≤ 50 ns).",
        t(r.latency("random/hierarchical", "p50_ns")),
        t(r.latency("random/hierarchical", "p99_ns")),
        t(r.coherence("scenario_a_1ms/hierarchical", "warm", "p50_ns")),
        t(r.coherence("scenario_a_1ms/hierarchical", "warm", "p99_ns")),
        t(r.median("segment_closest_points")),
    );
    Ok(md)
}

/// The faster of our two cold GJK variants (brute-force or hill-climbing support) for a class.
fn best_cold(r: &Results, class: &str) -> Option<f64> {
    let brute = r.median(&format!("gjk_{class}/ours_cold"));
    let hill = r.median(&format!("gjk_{class}/ours_hill"));
    match (brute, hill) {
        (Some(b), Some(h)) => Some(b.min(h)),
        (b, h) => b.or(h),
    }
}

pub(crate) fn first3(loadavg: &str) -> String {
    loadavg
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(", ")
}
