//! The coal peer of `cargo xtask bench`: installs the pinned coal wheel into a bench-only venv,
//! builds `benches/peer/coal_peer.cpp` against it with the system g++, runs `benches/peer.rs`
//! (ours, coal's GJK, `coal::distance` and parry, interleaved in one process), and writes the
//! report's same-run GJK table and the GJK target rows from its `custom/peer.json`.
//!
//! Only the bench command builds any of this; `cargo xtask test` never installs the wheel. If
//! the wheel cannot be installed or the peer cannot be built or run, `peer.json` records why
//! and the report says "not measured" with that reason: no number stands in for a measurement.

use crate::bench::{first3, t, verdict};
use crate::util::{self, root};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The bench target the driver is (run here, not by the criterion pass).
pub const BENCH: &str = "peer";

/// Rounds of the interleaved measurement (`--quick`: fewer).
const ROUNDS: usize = 101;
const QUICK_ROUNDS: usize = 15;

/// The same-run ratio targets of issue 12: ours cold / coal's GJK.
const TARGETS: [(&str, f64); 3] = [("box8", 0.6), ("hull16", 0.6), ("hull256", 0.5)];

fn requirements() -> PathBuf {
    root().join("benches/peer/requirements.txt")
}

fn results(home: &Path) -> PathBuf {
    home.join("custom").join("peer.json")
}

/// Builds and runs the peer, leaving `peer.json` under `home`: the measurement, or
/// `{"skipped": reason}`. Fails only if even that file cannot be written.
pub fn run(target: &Path, home: &Path, quick: bool) -> Result<(), String> {
    let file = results(home);
    let dir = file.parent().unwrap_or(home);
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    // A stale result must not pass for this run's.
    let _ = std::fs::remove_file(&file);
    let started = Instant::now();
    match build(&target.join("peer")).and_then(|lib| {
        eprintln!(
            "xtask: coal peer built in {:.0} s",
            started.elapsed().as_secs_f64()
        );
        drive(&lib, home, if quick { QUICK_ROUNDS } else { ROUNDS })
            .map_err(|e| Failure::new("the peer bench (benches/peer.rs) failed", e))
    }) {
        Ok(()) if file.is_file() => Ok(()),
        Ok(()) => skip(
            &file,
            &Failure::new("the peer bench wrote no peer.json", String::new()),
        ),
        Err(f) => skip(&file, &f),
    }
}

/// Why the peer was not measured: a short reason for the report, the details for the log.
struct Failure {
    what: &'static str,
    detail: String,
}

impl Failure {
    fn new(what: &'static str, detail: String) -> Self {
        Self { what, detail }
    }
}

fn skip(file: &Path, f: &Failure) -> Result<(), String> {
    eprintln!(
        "xtask: COAL PEER SKIPPED, the report will say so: {}: {}",
        f.what, f.detail
    );
    let text = serde_json::json!({ "skipped": f.what, "detail": f.detail }).to_string();
    std::fs::write(file, text).map_err(|e| format!("{}: {e}", file.display()))
}

/// The venv (created on first use, pins reinstalled when the requirements file changes) and
/// the shim built against its coal. Returns the shared library's path.
fn build(dir: &Path) -> Result<PathBuf, Failure> {
    let has_gxx = Command::new("g++")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_gxx {
        return Err(Failure::new(
            "g++ not found (`cargo xtask setup` installs it)",
            String::new(),
        ));
    }
    let venv_failed = |e: String| Failure::new("cannot create the coal venv", e);
    std::fs::create_dir_all(dir).map_err(|e| venv_failed(format!("{}: {e}", dir.display())))?;
    let venv = dir.join("venv");
    let python = venv.join("bin/python");
    if !python.is_file() {
        util::run(Command::new("python3").args(["-m", "venv"]).arg(&venv)).map_err(venv_failed)?;
    }
    let pins = std::fs::read_to_string(requirements())
        .map_err(|e| venv_failed(format!("{}: {e}", requirements().display())))?;
    let stamp = venv.join("dual-arm-guard-peer-requirements.txt");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(pins.as_str()) {
        util::run(
            Command::new(&python)
                .args(["-m", "pip", "install", "--quiet"])
                .args(["--disable-pip-version-check", "-r"])
                .arg(requirements()),
        )
        .map_err(|e| {
            Failure::new(
                "cannot install the coal wheel (benches/peer/requirements.txt)",
                e,
            )
        })?;
        std::fs::write(&stamp, &pins)
            .map_err(|e| venv_failed(format!("{}: {e}", stamp.display())))?;
    }
    let prefix = cmeel_prefix(&venv)
        .map_err(|e| Failure::new("the coal wheel has no headers where expected", e))?;
    let lib = dir.join("coal_peer.so");
    let libdir = prefix.join("lib");
    let mut cc = Command::new("g++");
    // -isystem: warnings in our shim, none from coal's, Eigen's or Boost's headers.
    cc.args([
        "-std=c++17",
        "-O3",
        "-DNDEBUG",
        "-fPIC",
        "-shared",
        "-Wall",
        "-Wextra",
    ])
    // coal's exported compile definitions (lib/cmake/coal/coalTargets.cmake), so the
    // headers describe the library as it was built.
    .args([
        "-DCOAL_HAS_OCTOMAP",
        "-DCOAL_HAVE_OCTOMAP",
        "-DOCTOMAP_MAJOR_VERSION=1",
        "-DOCTOMAP_MINOR_VERSION=10",
        "-DOCTOMAP_PATCH_VERSION=0",
    ])
    .arg("-isystem")
    .arg(prefix.join("include"))
    .arg("-isystem")
    .arg(prefix.join("include/eigen3"))
    .arg(root().join("benches/peer/coal_peer.cpp"))
    .arg("-o")
    .arg(&lib)
    .arg(format!("-L{}", libdir.display()))
    .arg("-lcoal")
    .arg(format!("-Wl,-rpath,{}", libdir.display()));
    util::run(&mut cc)
        .map_err(|e| Failure::new("cannot build benches/peer/coal_peer.cpp with g++", e))?;
    Ok(lib)
}

/// Where the cmeel wheels put their headers and libraries inside the venv.
fn cmeel_prefix(venv: &Path) -> Result<PathBuf, String> {
    let lib = venv.join("lib");
    let found = std::fs::read_dir(&lib)
        .map_err(|e| format!("{}: {e}", lib.display()))?
        .flatten()
        .map(|e| e.path().join("site-packages/cmeel.prefix"))
        .find(|p| p.join("include/coal/config.hh").is_file());
    found.ok_or_else(|| {
        format!(
            "no coal headers under {}/python*/site-packages/cmeel.prefix",
            lib.display()
        )
    })
}

fn drive(lib: &Path, home: &Path, rounds: usize) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    util::run(
        Command::new(cargo)
            .args(["bench", "-p", "dual-arm-guard", "--bench", BENCH])
            .env("DAG_COAL_PEER", lib)
            .env("DAG_PEER_ROUNDS", rounds.to_string())
            .env("CRITERION_HOME", home),
    )
}

/// The driver's results, or why there are none.
enum Peer {
    Measured(Value),
    Missing(String),
}

impl Peer {
    fn read(home: &Path) -> Self {
        let file = results(home);
        let json = match std::fs::read_to_string(&file) {
            Ok(text) => match serde_json::from_str::<Value>(&text) {
                Ok(v) => v,
                Err(e) => return Peer::Missing(format!("{}: {e}", file.display())),
            },
            Err(_) => {
                return Peer::Missing(
                    "no peer results (run `cargo xtask bench` without --report-only)".into(),
                )
            }
        };
        match json.get("skipped").and_then(Value::as_str) {
            Some(reason) => Peer::Missing(reason.to_string()),
            None => Peer::Measured(json),
        }
    }

    fn class(&self, class: &str) -> Option<&Value> {
        match self {
            Peer::Measured(v) => v.get("classes")?.get(class),
            Peer::Missing(_) => None,
        }
    }

    fn median(&self, class: &str, method: &str) -> Option<f64> {
        self.class(class)?
            .get("timings")?
            .get(method)?
            .get("median_ns")?
            .as_f64()
    }

    /// The faster of our cold variants and which it is.
    fn best_ours(&self, class: &str) -> Option<(f64, &'static str)> {
        let brute = self.median(class, "ours_cold").map(|v| (v, "brute-force"));
        let hill = self.median(class, "ours_hill").map(|v| (v, "hill-climb"));
        match (brute, hill) {
            (Some(b), Some(h)) => Some(if h.0 < b.0 { h } else { b }),
            (b, h) => b.or(h),
        }
    }
}

const METHODS: [(&str, &str); 5] = [
    ("ours_cold", "ours brute-force"),
    ("ours_hill", "ours hill-climb"),
    ("coal_gjk", "coal GJK"),
    ("coal_distance", "coal::distance"),
    ("parry", "parry"),
];

const CLASSES: [&str; 7] = [
    "box8",
    "hull16",
    "hull64",
    "hull256",
    "segment",
    "touching",
    "intersecting",
];

fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:.2}", a / b),
        _ => "—".into(),
    }
}

/// The same-run table of the "Geometry kernels" section.
pub fn kernels(w: &mut String, home: &Path) {
    let p = Peer::read(home);
    let _ = writeln!(w, "### ours, coal and parry in the same run\n");
    let json = match &p {
        Peer::Measured(v) => v,
        Peer::Missing(reason) => {
            let _ = writeln!(w, "**Not measured**: {reason}\n");
            return;
        }
    };
    let rounds = json.get("rounds").and_then(Value::as_u64).unwrap_or(0);
    let _ =
        writeln!(
        w,
        "coal {} comes from the PyPI `libcoal` wheel (pinned in `benches/peer/requirements.txt`, \
         installed into a venv under the target dir): `cargo xtask bench` compiles \
         `benches/peer/coal_peer.cpp` against it with the system g++ (`-O3`) into a shared \
         library that `benches/peer.rs` loads into its own process, and every method is timed \
         there over all pairs of the class, one method after another in each of {rounds} rounds \
         (the order rotating), identity poses; cells are medians over the rounds of the mean \
         time per query, cold: ours from a fixed direction, coal's GJK as \
         `details::GJK::evaluate` on a `MinkowskiDiff` with its default settings (128 \
         iterations, tolerance 1e-6, guess (1, 0, 0), no state from earlier calls), \
         `coal::distance` with a default `DistanceRequest` (nearest points and signed \
         distance, so EPA runs on overlapping pairs), parry's `query::distance`. Every method \
         is first checked against the reference distance on every pair (to {:e} m); the last \
         column lists any that missed. Load average before / after: {} / {}.\n",
        json.get("coal_version")
            .and_then(Value::as_str)
            .unwrap_or("?"),
        json.get("agree_m").and_then(Value::as_f64).unwrap_or(1e-9),
        first3(json.get("load_before").and_then(Value::as_str).unwrap_or("?")),
        first3(json.get("load_after").and_then(Value::as_str).unwrap_or("?")),
    );
    let _ = writeln!(
        w,
        "| class | {} | best ours / coal GJK | best ours / coal::distance | best ours / parry | \
         spread | off the reference |",
        METHODS.map(|m| m.1).join(" | ")
    );
    let _ = writeln!(w, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for class in CLASSES {
        let Some(c) = p.class(class) else {
            let _ = writeln!(w, "| {class} | not in the results |||||||||");
            continue;
        };
        let cells: Vec<String> = METHODS.iter().map(|(m, _)| t(p.median(class, m))).collect();
        let best = p.best_ours(class);
        let best_v = best.map(|b| b.0);
        let which = best.map_or("", |b| if b.1 == "hill-climb" { " (hill)" } else { "" });
        // Round-to-round spread: the widest interquartile range, relative to its median.
        let spread = METHODS
            .iter()
            .filter_map(|(m, _)| {
                let s = c.get("timings")?.get(*m)?;
                let f = |k: &str| s.get(k).and_then(Value::as_f64);
                Some((f("p75_ns")? - f("p25_ns")?) / f("median_ns")?)
            })
            .fold(None, |acc: Option<f64>, x| {
                Some(acc.map_or(x, |a| a.max(x)))
            });
        let off: Vec<String> = METHODS
            .iter()
            .filter_map(|(m, name)| {
                let k = c.get("check")?.get(*m)?;
                let n = k.get("mismatches")?.as_u64()?;
                (n > 0).then(|| {
                    format!(
                        "{name}: {n} pairs, up to {:.1e} m",
                        k.get("max_abs_error_m")
                            .and_then(Value::as_f64)
                            .unwrap_or(f64::NAN)
                    )
                })
            })
            .collect();
        let _ = writeln!(
            w,
            "| {class} | {} | {}{which} | {}{which} | {}{which} | {} | {} |",
            cells.join(" | "),
            ratio(best_v, p.median(class, "coal_gjk")),
            ratio(best_v, p.median(class, "coal_distance")),
            ratio(best_v, p.median(class, "parry")),
            spread.map_or("—".into(), |s| format!("±{:.0} %", 50.0 * s)),
            if off.is_empty() {
                "none".into()
            } else {
                off.join("; ")
            }
        );
    }
    let _ = writeln!(
        w,
        "\n*Best ours*: the faster of brute-force and hill-climbing support, \"(hill)\" where it \
         is the latter. *Spread*: half the widest interquartile range over the rounds among the \
         class's methods, relative to its median.\n"
    );
}

/// The GJK rows of the targets table: ours cold / coal's GJK from the same run.
pub fn gjk_targets(w: &mut String, home: &Path) {
    let p = Peer::read(home);
    for (class, factor) in TARGETS {
        let best = p.best_ours(class);
        let coal = p.median(class, "coal_gjk");
        let now = match (best, coal, &p) {
            (Some((o, which)), Some(c), _) => {
                format!(
                    "{:.2} ({which} {} / coal {})",
                    o / c,
                    t(Some(o)),
                    t(Some(c))
                )
            }
            (_, _, Peer::Missing(reason)) => format!("— ({reason})"),
            _ => "—".into(),
        };
        let _ = writeln!(
            w,
            "| GJK {class} cold, best ours / coal's GJK ≤ {factor} (same run) | {now} | {} |",
            verdict(best.zip(coal).map(|((o, _), c)| o <= factor * c))
        );
    }
}
