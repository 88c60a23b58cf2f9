//! FMU packaging (`cargo fmu [--fmi2 | --fmi3] [--pairs K] [--cell CELL.toml]...`: both FMI
//! versions by default, with `K` = 4 closest-pair output slots) and the out-of-process tests: symbol check, `fmpy validate`, and the pytest suite
//! (fmpy, fmi-sim and libcosim) against Rust-API reference traces, for the PUMA FMUs and every
//! shipped cell's.
//!
//! Every FMU carries the same release cdylib, with its debug info stripped (`objcopy
//! --strip-debug` of a copy; `target/` keeps the unstripped one), and a `modelDescription.xml`
//! whose `generationDateAndTime` is the commit's (see [`generation_date`]). The committed copies
//! in `modelDescription/` carry no date (they would change with every commit); a library test
//! compares them with the tables.

use crate::util::{cargo, root};
use dual_arm_guard::cell::{self, CellSpec};
use dual_arm_guard::fmi::description::ModelInfo;
use dual_arm_guard::fmi2::model_description::{self as md2, model_identifier};
use dual_arm_guard::fmi2::resources;
use dual_arm_guard::fmi2::variables::{
    Causality, CellTables, Table, Variable, DEFAULT_FMU_PAIRS, MAX_FMU_PAIRS,
};
use dual_arm_guard::fmi3::model_description as md3;
use dual_arm_guard::guard::{self, Data, GuardConfig, Model};
use dual_arm_guard::testkit::{scenario_a, slices, Sample};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The committed copy of the FMI 2.0 XML (a library test compares it with the table).
const XML_PATH: &str = "modelDescription/modelDescription.xml";
/// The packaged FMI 2.0 FMU.
const FMU_PATH: &str = "fmu/DualArmGuard.fmu";
/// Where the committed FMI 3.0 XMLs live: `modelDescription/fmi3/<model identifier>.xml`
/// (`DualArmGuard.xml` for the PUMA FMU).
const XML3_DIR: &str = "modelDescription/fmi3";
/// The packaged FMI 3.0 FMU.
const FMU3_PATH: &str = "fmu/DualArmGuard-fmi3.fmu";

/// Which FMI versions a build packages, and how many closest-pair slots their tables have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Versions {
    /// FMI 2.0 (`<id>.fmu`).
    pub fmi2: bool,
    /// FMI 3.0 (`<id>-fmi3.fmu`).
    pub fmi3: bool,
    /// The `pair[k]` output slots, `K` (`--pairs K`).
    pub pairs: usize,
}

impl Versions {
    /// Both, with the default pair slots: what `cargo fmu` builds.
    pub const BOTH: Versions = Versions {
        fmi2: true,
        fmi3: true,
        pairs: DEFAULT_FMU_PAIRS,
    };

    /// Whether these FMUs are the default build's, whose XMLs are committed (a build with
    /// other pair slots leaves the committed copies alone).
    fn committed(self) -> bool {
        self.pairs == DEFAULT_FMU_PAIRS
    }
}

/// The FMI version of one package.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fmi {
    V2,
    V3,
}

impl Fmi {
    /// The FMU file's name for model identifier `id`.
    fn file_name(self, id: &str) -> String {
        match self {
            Fmi::V2 => format!("{id}.fmu"),
            Fmi::V3 => format!("{id}-fmi3.fmu"),
        }
    }

    /// Where the binary goes in the FMU (the versions name the platform differently).
    fn binary_path(self, id: &str) -> String {
        match self {
            Fmi::V2 => format!("binaries/linux64/{id}.so"),
            Fmi::V3 => format!("binaries/x86_64-linux/{id}.so"),
        }
    }

    /// The XML of `table` with `date` as `generationDateAndTime`.
    fn xml(self, table: &Table, date: Option<&str>) -> String {
        let info = match self {
            Fmi::V2 => md2::info_of(table),
            Fmi::V3 => md3::info_of(table),
        };
        let info = ModelInfo {
            generation_date: date,
            ..info
        };
        match self {
            Fmi::V2 => md2::xml_of_model(&info),
            Fmi::V3 => md3::xml_of_model(&info),
        }
    }

    /// The documentation page of `table`.
    fn documentation(self, table: &Table) -> String {
        match self {
            Fmi::V2 => md2::documentation_html_of(table),
            Fmi::V3 => md3::documentation_html_of(table),
        }
    }

    /// The committed copy of `table`'s XML (no date), if it is committed: the PUMA's and the
    /// shipped cells'.
    fn committed(self, table: &Table, id: &str) -> (PathBuf, String) {
        match self {
            Fmi::V2 if !table.is_cell() => (root().join(XML_PATH), md2::xml_of(table)),
            Fmi::V2 => (
                root().join(format!("modelDescription/{id}.xml")),
                md2::xml_of(table),
            ),
            Fmi::V3 => (
                root().join(format!("{XML3_DIR}/{id}.xml")),
                md3::xml_of(table),
            ),
        }
    }
}

/// The versions `versions` selects.
fn selected(versions: Versions) -> Vec<Fmi> {
    let mut v = Vec::new();
    if versions.fmi2 {
        v.push(Fmi::V2);
    }
    if versions.fmi3 {
        v.push(Fmi::V3);
    }
    v
}

/// `generationDateAndTime`: the commit's date (`git log -1 --format=%ct`, in UTC), or
/// `SOURCE_DATE_EPOCH` when set (reproducible builds outside a checkout). `None` (no attribute)
/// when neither is available, e.g. in an unpacked source archive without `.git`.
pub fn generation_date() -> Option<String> {
    let epoch = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .or_else(|| {
            let out = Command::new("git")
                .args(["log", "-1", "--format=%ct"])
                .current_dir(root())
                .output()
                .ok()?;
            String::from_utf8(out.stdout).ok()?.trim().parse().ok()
        })?;
    Some(utc(epoch))
}

/// `secs` since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (the civil-from-days algorithm of the
/// proleptic Gregorian calendar).
fn utc(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3_600,
        rem % 3_600 / 60,
        rem % 60
    )
}

pub(crate) fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

/// `cargo fmu [--fmi2 | --fmi3] [--pairs K] [--cell CELL.toml]... | --test`: the PUMA FMUs, or
/// the FMUs of each cell given, in both FMI versions unless `--fmi2` or `--fmi3` picks one, with
/// `K` `pair[k]` output slots (default 4; 0 to 16; only the default build rewrites the
/// committed XMLs and the SSP, whose guard is the default one); `--test`
/// builds the PUMA FMUs and runs the FMU tests of `cargo xtask test` (which build every shipped
/// cell's FMUs) without the rest of the suite.
pub fn run(args: &[String]) -> Result<(), String> {
    let mut cells = Vec::new();
    let (mut only2, mut only3) = (false, false);
    let mut pairs = DEFAULT_FMU_PAIRS;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--cell" => cells.push(PathBuf::from(
                it.next().ok_or("--cell needs a cell file (CELL.toml)")?,
            )),
            "--pairs" => {
                let k = it.next().ok_or("--pairs needs a number of pair slots")?;
                pairs = k
                    .parse()
                    .ok()
                    .filter(|&k| k <= MAX_FMU_PAIRS)
                    .ok_or_else(|| {
                        format!("--pairs {k}: the pair slots are a whole number from 0 to {MAX_FMU_PAIRS}")
                    })?;
            }
            "--fmi2" => only2 = true,
            "--fmi3" => only3 = true,
            "--test" if args.len() == 1 => {
                crate::ssp::build_all(&build()?)?;
                return test();
            }
            other => {
                return Err(format!(
                    "fmu: unknown argument '{other}' (usage: cargo fmu [--fmi2 | --fmi3] \
                     [--pairs K] [--cell CELL.toml]... or cargo fmu --test)"
                ))
            }
        }
    }
    let versions = Versions {
        fmi2: only2 || !only3,
        fmi3: only3 || !only2,
        pairs,
    };
    if cells.is_empty() {
        let fmus = build_versions(versions)?;
        // The SSP wires the FMI 2.0 guard (libcosim has no FMI 3.0), so it needs that one.
        if versions.fmi2 && versions.committed() {
            crate::ssp::build_all(&fmus[0])?;
        }
        return Ok(());
    }
    for c in cells {
        build_cell_versions(&c, &root().join("fmu"), versions)?;
    }
    Ok(())
}

/// The release cdylib, built if stale, with its debug info stripped: one binary serves every
/// FMU (a cell lives in the FMU's resources, not in the binary). The copy in `target/` keeps
/// its debug info (benches and profilers want it).
pub(crate) fn release_binary() -> Result<Vec<u8>, String> {
    cargo(&["build", "--release", "--lib", "-p", "dual-arm-guard"])?;
    let so = target_dir().join("release/libdual_arm_guard.so");
    let stripped = target_dir().join("fmu-build/libdual_arm_guard.stripped.so");
    std::fs::create_dir_all(stripped.parent().expect("has a parent"))
        .map_err(|e| format!("{}: {e}", stripped.display()))?;
    crate::util::run(
        Command::new("objcopy")
            .arg("--strip-debug")
            .arg(&so)
            .arg(&stripped),
    )
    .map_err(|e| format!("{e} (objcopy is in binutils: `cargo xtask setup` installs it)"))?;
    std::fs::read(&stripped).map_err(|e| format!("{}: {e}", stripped.display()))
}

/// Builds the PUMA FMUs of both versions (`fmu/DualArmGuard.fmu` and
/// `fmu/DualArmGuard-fmi3.fmu`) and returns the FMI 2.0 one's path.
pub fn build() -> Result<PathBuf, String> {
    let fmus = build_versions(Versions::BOTH)?;
    Ok(fmus[0].clone())
}

/// Builds the PUMA FMU of each version in `versions` and returns their paths (FMI 2.0 first):
/// the stripped release cdylib as `binaries/<platform>/DualArmGuard.so`, the XML (also written,
/// without the date, to `modelDescription/`) and `documentation/index.html`, all from this
/// build's variable table.
pub fn build_versions(versions: Versions) -> Result<Vec<PathBuf>, String> {
    let binary = release_binary()?;
    let date = generation_date();
    let table = Table::puma_with_pairs(versions.pairs)?;
    let id = model_identifier(&table);
    let mut out = Vec::new();
    for v in selected(versions) {
        if versions.committed() {
            let (xml_path, committed) = v.committed(&table, &id);
            write_file(&xml_path, &committed)?;
        }
        let fmu = match v {
            Fmi::V2 => root().join(FMU_PATH),
            Fmi::V3 => root().join(FMU3_PATH),
        };
        let (xml, doc, binary_name) = (
            v.xml(&table, date.as_deref()),
            v.documentation(&table),
            v.binary_path(&id),
        );
        let entries: [(&str, &[u8]); 3] = [
            ("modelDescription.xml", xml.as_bytes()),
            (&binary_name, &binary),
            ("documentation/index.html", doc.as_bytes()),
        ];
        zip_to(&fmu, &entries).map_err(|e| format!("{}: {e}", fmu.display()))?;
        eprintln!(
            "xtask: wrote {} ({} closest-pair slots)",
            fmu.display(),
            table.pair_slots()
        );
        out.push(fmu);
    }
    Ok(out)
}

/// Builds the FMUs of both versions for the cell file `cell_file` into `out_dir` and returns the
/// FMI 2.0 one's path (see [`build_cell_versions`]).
pub fn build_cell(cell_file: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    let fmus = build_cell_versions(cell_file, out_dir, Versions::BOTH)?;
    Ok(fmus[0].clone())
}

/// Builds `<out_dir>/<model identifier>.fmu` (FMI 2.0) and `<model identifier>-fmi3.fmu`
/// (FMI 3.0), as `versions` selects, for the cell file `cell_file` and returns their paths: the
/// same stripped release cdylib, the XML and documentation from the cell's variable table, and
/// the cell with every file it reads in `resources/` (see `fmi::resources`). Before zipping,
/// the packed cell is read back from a scratch copy of `resources/` and must give the same cell
/// and table as the original.
pub fn build_cell_versions(
    cell_file: &Path,
    out_dir: &Path,
    versions: Versions,
) -> Result<Vec<PathBuf>, String> {
    let spec = cell::load(cell_file).map_err(|e| e.to_string())?;
    let table = CellTables::new(&spec)?.table(versions.pairs)?;
    let id = model_identifier(&table);
    let packed = resources::pack(&spec)?;
    check_packed(
        &spec,
        &table,
        &packed,
        &target_dir().join("fmu-build").join(&id),
    )?;
    let binary = release_binary()?;
    let date = generation_date();
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let mut out = Vec::new();
    for v in selected(versions) {
        if is_shipped(cell_file) && versions.committed() {
            // Committed like the PUMA's, so a change of a shipped cell's interface shows in
            // review (a library test compares them with the tables).
            let (xml_path, committed) = v.committed(&table, &id);
            write_file(&xml_path, &committed)?;
        }
        let (xml, doc, binary_name) = (
            v.xml(&table, date.as_deref()),
            v.documentation(&table),
            v.binary_path(&id),
        );
        let mut entries: Vec<(&str, &[u8])> = vec![
            ("modelDescription.xml", xml.as_bytes()),
            (&binary_name, &binary),
            ("documentation/index.html", doc.as_bytes()),
        ];
        entries.extend(packed.iter().map(|(n, b)| (n.as_str(), b.as_slice())));
        let fmu = out_dir.join(v.file_name(&id));
        zip_to(&fmu, &entries).map_err(|e| format!("{}: {e}", fmu.display()))?;
        eprintln!(
            "xtask: wrote {} (cell '{}', {} + {} joints, {} closest-pair slots, {} resource files)",
            fmu.display(),
            spec.name,
            table.dof(0),
            table.dof(1),
            table.pair_slots(),
            packed.len()
        );
        out.push(fmu);
    }
    Ok(out)
}

/// Writes `packed` below `scratch`, reads the cell back from its `resources/cell.toml` and
/// requires the same cell (files aside) and variable table as `spec`.
fn check_packed(
    spec: &CellSpec,
    table: &Table,
    packed: &[(String, Vec<u8>)],
    scratch: &Path,
) -> Result<(), String> {
    let _ = std::fs::remove_dir_all(scratch);
    for (name, bytes) in packed {
        let p = scratch.join(name);
        std::fs::create_dir_all(p.parent().expect("has a parent"))
            .and_then(|()| std::fs::write(&p, bytes))
            .map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let back = cell::load(&scratch.join("resources").join(resources::CELL_FILE))
        .map_err(|e| format!("the packed cell does not load: {e}"))?;
    let strip = |s: &CellSpec| CellSpec {
        files: Vec::new(),
        ..s.clone()
    };
    if strip(&back) != strip(spec) {
        return Err(format!(
            "the cell packed from {} reads back differently from the original",
            spec.files
                .first()
                .map_or("?".into(), |f| f.display().to_string())
        ));
    }
    let back_table = CellTables::new(&back)?.table(table.pair_slots())?;
    if back_table.guid() != table.guid() {
        return Err("the packed cell's variable table differs from the original's".into());
    }
    if back.files.len() != spec.files.len() {
        return Err(format!(
            "the packed cell reads {} files, the original {}",
            back.files.len(),
            spec.files.len()
        ));
    }
    Ok(())
}

pub(crate) fn zip_to(path: &Path, entries: &[(&str, &[u8])]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut z = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        z.start_file(*name, opts).map_err(|e| e.to_string())?;
        z.write_all(bytes).map_err(|e| e.to_string())?;
    }
    z.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// Sample period of the cross-master reference trace: 2⁻⁹ s (≈ 1.95 ms). Every multiple of it
/// is exact both in binary floating point and in libcosim's integer nanoseconds, so fmpy
/// (which steps by `(n+1)·h − n·h`) and libcosim hand the FMU bit-identical times and step
/// sizes, and any trace difference is the FMU's, not rounding in the masters' clocks. (At
/// 1 ms fmpy's step sizes wobble by an ulp and the guard's differenced f̈ amplifies that to
/// ~3e-10 N·m.) 5121 samples cover scenario A's 10 s.
const REFERENCE_STEP: f64 = 1.0 / 512.0;

/// Writes scenario A's inputs (sampled every `dt`) and the Rust API's outputs, one row per
/// sample, columns named as the FMU's variables, values in shortest round-trip form.
fn write_reference(path: &Path, dt: f64, samples: usize) -> Result<(), String> {
    let model = Model::new(GuardConfig::default()).map_err(|e| e.to_string())?;
    let rows = (0..samples).map(|k| scenario_a::inputs(k as f64 * dt).map(|v| v.to_vec()));
    let csv = reference_csv(&Table::puma(), &model, dt, rows)?.0;
    write_file(path, &csv)
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    std::fs::create_dir_all(path.parent().expect("has a parent"))
        .and_then(|()| std::fs::write(path, text))
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// The CSV of a reference trace: a header of the table's inputs and outputs, then per sample
/// of `inputs` (q1, dq1, q2, dq2) the time, the inputs and the outputs of the Rust API's
/// `guard::step_into` on `model` for them. Also returns the largest repulsion force.
fn reference_csv(
    table: &Table,
    model: &Model,
    dt: f64,
    inputs: impl Iterator<Item = [Vec<f64>; 4]>,
) -> Result<(String, f64), String> {
    let columns: Vec<&Variable> = table
        .variables()
        .iter()
        .filter(|v| v.signal.causality != Causality::Parameter)
        .collect();
    let names: Vec<&str> = columns.iter().map(|v| v.name.as_str()).collect();
    let mut csv = format!("time,{}\n", names.join(","));
    let mut data = Data::new(model);
    let (mut t1, mut t2) = (vec![0.0; model.dof(0)], vec![0.0; model.dof(1)]);
    let mut largest = 0.0f64;
    for (k, u) in inputs.enumerate() {
        let t = k as f64 * dt;
        let [q1, dq1, q2, dq2] = &u;
        let o = guard::step_into(model, &mut data, dt, q1, dq1, q2, dq2, &mut t1, &mut t2)
            .map_err(|e| format!("t = {t}: {e}"))?;
        largest = largest.max(o.repulsion.force);
        let _ = write!(csv, "{t:?}");
        let ranked = match table.pairs() {
            Some(l) => Some((
                l,
                guard::pairs::closest_pairs(model, &mut data, l.k)
                    .map_err(|e| format!("t = {t}: {e}"))?
                    .clone(),
            )),
            None => None,
        };
        let sample = Sample {
            inputs: slices(&u),
            dtau: [&t1, &t2],
            output: &o,
            pairs: ranked.as_ref().map(|(l, r)| (*l, r)),
        };
        for v in &columns {
            let x = sample
                .value(v)
                .ok_or_else(|| format!("no reference value for {}", v.name))?;
            let _ = write!(csv, ",{x:?}");
        }
        csv.push('\n');
    }
    Ok((csv, largest))
}

/// Sample period and length of a cell's reference trace: 4 s at 2⁻⁹ s (see [`REFERENCE_STEP`]).
const CELL_REFERENCE_SAMPLES: usize = 2_049;

/// Joint `j` of arm `arm` at `t` on trajectory `seed`: a sine about the middle of the joint's
/// range (±1 rad about 0 where a limit is missing), each joint at its own frequency and
/// phase; the velocity is its derivative.
fn cell_joint(spec: &CellSpec, arm: usize, j: usize, seed: u32, t: f64) -> (f64, f64) {
    let c = &spec.arms[arm].chain;
    let (lo, hi) = (
        c.q_min.get(j).copied().unwrap_or(f64::NEG_INFINITY),
        c.q_max.get(j).copied().unwrap_or(f64::INFINITY),
    );
    let (mid, amp) = if lo.is_finite() && hi.is_finite() {
        ((lo + hi) / 2.0, (0.45 * (hi - lo)).min(1.2))
    } else {
        (0.0, 1.0)
    };
    // Deterministic, incommensurate frequencies (0.1..0.6 Hz) and phases per seed.
    let h = |k: u32| {
        let x = (seed.wrapping_mul(0x9e37_79b9) ^ k.wrapping_mul(0x85eb_ca6b))
            .wrapping_mul(0xc2b2_ae35);
        f64::from(x >> 8) / f64::from(1u32 << 24)
    };
    let key = (arm as u32) * 64 + j as u32;
    let w = 2.0 * std::f64::consts::PI * (0.1 + 0.5 * h(2 * key));
    let phase = 2.0 * std::f64::consts::PI * h(2 * key + 1);
    (
        mid + amp * (w * t + phase).sin(),
        amp * w * (w * t + phase).cos(),
    )
}

fn cell_inputs(spec: &CellSpec, seed: u32, t: f64) -> [Vec<f64>; 4] {
    let mut u: [Vec<f64>; 4] = Default::default();
    for arm in 0..2 {
        for j in 0..spec.arms[arm].chain.dof() {
            let (q, dq) = cell_joint(spec, arm, j, seed, t);
            u[2 * arm].push(q);
            u[2 * arm + 1].push(dq);
        }
    }
    u
}

/// Writes a reference trace of the cell `spec` to `path`: the first of a few deterministic
/// joint trajectories in which the guard acts (a trace with zero torques would test little).
fn write_cell_reference(spec: &CellSpec, path: &Path) -> Result<(), String> {
    let table = Table::for_cell(spec)?;
    let model = Model::from_cell(spec).map_err(|e| e.to_string())?;
    for seed in 0..32 {
        let rows =
            (0..CELL_REFERENCE_SAMPLES).map(|k| cell_inputs(spec, seed, k as f64 * REFERENCE_STEP));
        let (csv, force) = reference_csv(&table, &model, REFERENCE_STEP, rows)?;
        if force > 0.0 {
            eprintln!(
                "xtask: {}: reference trajectory {seed}, largest force {force:.1} N",
                spec.name
            );
            return write_file(path, &csv);
        }
    }
    Err(format!(
        "cell '{}': none of 32 joint trajectories brings the arms within d0",
        spec.name
    ))
}

/// Whether `cell_file` is one of the shipped cells.
fn is_shipped(cell_file: &Path) -> bool {
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    let dir = canonical(&root().join("cells"));
    dir.is_some() && canonical(cell_file).and_then(|c| c.parent().map(Path::to_path_buf)) == dir
}

/// The shipped cells: `cells/*.toml`, sorted.
fn shipped_cells() -> Result<Vec<PathBuf>, String> {
    let dir = root().join("cells");
    let mut cells: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    cells.sort();
    if cells.is_empty() {
        return Err(format!("{}: no shipped cell (*.toml)", dir.display()));
    }
    Ok(cells)
}

/// The exported `fmi2*` symbols of the packaged binary must be exactly the 34 of FMI 2.0
/// co-simulation, and the `fmi3*` ones exactly the 75 of `fmi3Functions.h` (Co-Simulation
/// carried out, the rest refusing with a logged reason).
fn check_symbols() -> Result<(), String> {
    let so = target_dir().join("release/libdual_arm_guard.so");
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&so)
        .output()
        .map_err(|e| format!("nm: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let symbols: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .collect();
    for (prefix, expected, what) in [
        ("fmi2", &FMI2_CS_FUNCTIONS[..], "FMI 2.0 co-simulation"),
        ("fmi3", &FMI3_FUNCTIONS[..], "FMI 3.0"),
    ] {
        let found: Vec<&str> = symbols
            .iter()
            .copied()
            .filter(|s| s.starts_with(prefix))
            .collect();
        let missing: Vec<&&str> = expected.iter().filter(|f| !found.contains(f)).collect();
        if !missing.is_empty() || found.len() != expected.len() {
            return Err(format!(
                "{}: expected the {} {what} functions, found {} (missing {missing:?})",
                so.display(),
                expected.len(),
                found.len()
            ));
        }
        eprintln!(
            "xtask: nm -D: all {} {what} functions exported",
            expected.len()
        );
    }
    Ok(())
}

/// Every function of FMI 3.0's `fmi3Functions.h`.
const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3ActivateModelPartition",
    "fmi3CompletedIntegratorStep",
    "fmi3DeserializeFMUState",
    "fmi3DoStep",
    "fmi3EnterConfigurationMode",
    "fmi3EnterContinuousTimeMode",
    "fmi3EnterEventMode",
    "fmi3EnterInitializationMode",
    "fmi3EnterStepMode",
    "fmi3EvaluateDiscreteStates",
    "fmi3ExitConfigurationMode",
    "fmi3ExitInitializationMode",
    "fmi3FreeFMUState",
    "fmi3FreeInstance",
    "fmi3GetAdjointDerivative",
    "fmi3GetBinary",
    "fmi3GetBoolean",
    "fmi3GetClock",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetContinuousStates",
    "fmi3GetDirectionalDerivative",
    "fmi3GetEventIndicators",
    "fmi3GetFMUState",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt16",
    "fmi3GetInt32",
    "fmi3GetInt64",
    "fmi3GetInt8",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetOutputDerivatives",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3GetString",
    "fmi3GetUInt16",
    "fmi3GetUInt32",
    "fmi3GetUInt64",
    "fmi3GetUInt8",
    "fmi3GetVariableDependencies",
    "fmi3GetVersion",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateScheduledExecution",
    "fmi3Reset",
    "fmi3SerializeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SetBinary",
    "fmi3SetBoolean",
    "fmi3SetClock",
    "fmi3SetContinuousStates",
    "fmi3SetDebugLogging",
    "fmi3SetFMUState",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt16",
    "fmi3SetInt32",
    "fmi3SetInt64",
    "fmi3SetInt8",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3SetString",
    "fmi3SetTime",
    "fmi3SetUInt16",
    "fmi3SetUInt32",
    "fmi3SetUInt64",
    "fmi3SetUInt8",
    "fmi3Terminate",
    "fmi3UpdateDiscreteStates",
];

/// The FMI 2.0 standard's 25 common and 9 co-simulation functions.
const FMI2_CS_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// `fmpy validate` must report no problems: it prints "No problems found." and exits 0, or
/// lists them and exits non-zero.
fn fmpy_validate(python: &Path, fmu: &Path) -> Result<(), String> {
    let fmpy = python.with_file_name("fmpy");
    let out = Command::new(&fmpy)
        .arg("validate")
        .arg(fmu)
        .output()
        .map_err(|e| format!("{}: {e}", fmpy.display()))?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprint!("{text}");
    if !out.status.success() || !text.contains("No problems found") {
        return Err(format!("fmpy validate {} reported problems", fmu.display()));
    }
    eprintln!("xtask: fmpy validate: no problems");
    Ok(())
}

/// Runs the fmpy / fmi-sim / libcosim tests: the symbol check, `fmpy validate` of every FMU,
/// then pytest (in the venv) on the packaged FMUs of both versions and a fresh Rust-API
/// reference trace of scenario A, and on every shipped cell's FMUs (built here into the target
/// directory) with its own reference trace (`DAG_CELL_FMUS`: one `FMU<TAB>CSV` line per cell;
/// `DAG_CELL_FMUS3`: the same for the FMI 3.0 FMUs). `DAG_FMI_SIM` is the pinned fmi-sim
/// binary ([`crate::setup::fmi_sim`]).
pub fn test() -> Result<(), String> {
    let python = crate::setup::venv_python()?;
    let fmi_sim = crate::setup::fmi_sim()?;
    let fmu = root().join(FMU_PATH);
    let fmu3 = root().join(FMU3_PATH);
    for f in [&fmu, &fmu3] {
        if !f.is_file() {
            return Err(format!("{} is missing: run `cargo fmu` first", f.display()));
        }
    }
    check_symbols()?;
    fmpy_validate(&python, &fmu)?;
    fmpy_validate(&python, &fmu3)?;
    let reference = target_dir().join("fmu-test/scenario_a.csv");
    write_reference(&reference, REFERENCE_STEP, 5_121)?;
    // Every shipped cell's FMUs (the same binary), validated, with its Rust-API reference.
    let cell_dir = target_dir().join("fmu-test/cells");
    let (mut cell_list, mut cell_list3) = (String::new(), String::new());
    for c in shipped_cells()? {
        let fmus = build_cell_versions(&c, &cell_dir, Versions::BOTH)?;
        for f in &fmus {
            fmpy_validate(&python, f)?;
        }
        let spec = cell::load(&c).map_err(|e| e.to_string())?;
        let csv = fmus[0].with_extension("csv");
        write_cell_reference(&spec, &csv)?;
        let _ = writeln!(cell_list, "{}\t{}", fmus[0].display(), csv.display());
        let _ = writeln!(cell_list3, "{}\t{}", fmus[1].display(), csv.display());
    }
    let status = Command::new(&python)
        .args(["-m", "pytest", "-q", "tests/python"])
        .env("DAG_FMU", &fmu)
        .env("DAG_FMU3", &fmu3)
        .env("DAG_SCENARIO_A", &reference)
        .env("DAG_CELL_FMUS", &cell_list)
        .env("DAG_CELL_FMUS3", &cell_list3)
        .env("DAG_FMI_SIM", &fmi_sim)
        .current_dir(root())
        .status()
        .map_err(|e| format!("pytest: {e}"))?;
    match status.code() {
        Some(0) => Ok(()),
        // pytest's "no tests collected": the suite went missing, which must not pass.
        Some(5) => Err("pytest collected no tests in tests/python".into()),
        _ => Err(format!("pytest failed ({status})")),
    }
}
