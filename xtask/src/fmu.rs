//! FMU packaging (`cargo fmu`) and its out-of-process tests: symbol check, `fmpy validate`,
//! and the pytest suite (fmpy and libcosim) against a Rust-API reference trace.

use crate::util::{cargo, root};
use dual_arm_guard::fmi2::model_description::{documentation_html, xml, MODEL_IDENTIFIER};
use dual_arm_guard::fmi2::variables::variables;
use dual_arm_guard::guard::{self, Data, GuardConfig, Model};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The committed copy of the XML (a library test compares it with the table).
const XML_PATH: &str = "modelDescription/modelDescription.xml";
/// The packaged FMU.
const FMU_PATH: &str = "fmu/DualArmGuard.fmu";

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

/// Builds `fmu/DualArmGuard.fmu` and returns its path: the release cdylib as
/// `binaries/linux64/DualArmGuard.so`, the XML (also written to `modelDescription/`) and
/// `documentation/index.html`, all from this build's variable table.
pub fn build() -> Result<PathBuf, String> {
    cargo(&["build", "--release", "--lib", "-p", "dual-arm-guard"])?;
    let so = target_dir().join("release/libdual_arm_guard.so");
    let binary = std::fs::read(&so).map_err(|e| format!("{}: {e}", so.display()))?;
    let xml = xml();
    let xml_path = root().join(XML_PATH);
    std::fs::create_dir_all(xml_path.parent().expect("has a parent"))
        .and_then(|()| std::fs::write(&xml_path, &xml))
        .map_err(|e| format!("{}: {e}", xml_path.display()))?;
    let fmu = root().join(FMU_PATH);
    let (doc, binary_name) = (
        documentation_html(),
        format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
    );
    let entries: [(&str, &[u8]); 3] = [
        ("modelDescription.xml", xml.as_bytes()),
        (&binary_name, &binary),
        ("documentation/index.html", doc.as_bytes()),
    ];
    zip_to(&fmu, &entries).map_err(|e| format!("{}: {e}", fmu.display()))?;
    eprintln!("xtask: wrote {}", fmu.display());
    Ok(fmu)
}

fn zip_to(path: &Path, entries: &[(&str, &[u8])]) -> Result<(), String> {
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

/// Scenario A of the method (§7): arm 1 at (θ, 0, −180°, 0, 0, 0) with θ rising linearly from
/// 0 to 150° in 10 s (15°/s, the velocity consistent with it), arm 2 still at
/// (−15°, 50°, −170°, 0, 0, 0); sampled every `dt`.
pub fn scenario_a_inputs(t: f64) -> [[f64; 6]; 4] {
    let rate = 15f64.to_radians();
    [
        [rate * t, 0.0, (-180f64).to_radians(), 0.0, 0.0, 0.0],
        [rate, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            (-15f64).to_radians(),
            50f64.to_radians(),
            (-170f64).to_radians(),
            0.0,
            0.0,
            0.0,
        ],
        [0.0; 6],
    ]
}

/// Sample period of the cross-master reference trace: 2⁻⁹ s (≈ 1.95 ms). Every multiple of it
/// is exact both in binary floating point and in libcosim's integer nanoseconds, so fmpy
/// (which steps by `(n+1)·h − n·h`) and libcosim hand the FMU bit-identical times and step
/// sizes, and any trace difference is the FMU's, not rounding in the masters' clocks. (At
/// 1 ms fmpy's step sizes wobble by an ulp and the guard's differenced f̈ amplifies that to
/// ~3e-10 N·m.) 5121 samples cover scenario A's 10 s.
const REFERENCE_STEP: f64 = 1.0 / 512.0;

/// Writes scenario A's inputs and the Rust API's outputs, one row per sample, columns named
/// as the FMU's variables, values in shortest round-trip form.
fn write_reference(path: &Path, dt: f64, samples: usize) -> Result<(), String> {
    let model = Model::new(GuardConfig::default()).map_err(|e| e.to_string())?;
    let mut data = Data::new(&model);
    let names: Vec<String> = variables()
        .into_iter()
        .filter(|v| v.signal.causality != dual_arm_guard::fmi2::variables::Causality::Parameter)
        .map(|v| v.name)
        .collect();
    let mut csv = format!("time,{}\n", names.join(","));
    for k in 0..samples {
        let t = k as f64 * dt;
        let [q1, dq1, q2, dq2] = scenario_a_inputs(t);
        let o =
            guard::step(&model, &mut data, dt, &q1, &dq1, &q2, &dq2).map_err(|e| e.to_string())?;
        let mut row = vec![t];
        for a in [q1, dq1, q2, dq2, o.dtau1, o.dtau2] {
            row.extend(a);
        }
        row.push(o.distance);
        row.extend(o.p1);
        row.extend(o.p2);
        row.push(o.repulsion.force);
        row.extend([o.link1 as f64, o.link2 as f64, o.gjk_calls as f64]);
        row.extend([o.collision as u8 as f64, o.limit_warning as u8 as f64]);
        debug_assert_eq!(row.len(), names.len() + 1);
        let mut line = String::new();
        for (i, x) in row.iter().enumerate() {
            let _ = write!(line, "{}{x:?}", if i == 0 { "" } else { "," });
        }
        csv += &line;
        csv.push('\n');
    }
    std::fs::create_dir_all(path.parent().expect("has a parent"))
        .and_then(|()| std::fs::write(path, csv))
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Every exported `fmi2*` symbol of the packaged binary must be one of the 34 (and all present).
fn check_symbols() -> Result<(), String> {
    let so = target_dir().join("release/libdual_arm_guard.so");
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&so)
        .output()
        .map_err(|e| format!("nm: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let found: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .filter(|s| s.starts_with("fmi2"))
        .collect();
    let missing: Vec<&&str> = FMI2_CS_FUNCTIONS
        .iter()
        .filter(|f| !found.contains(f))
        .collect();
    if !missing.is_empty() || found.len() != FMI2_CS_FUNCTIONS.len() {
        return Err(format!(
            "{}: expected the 34 FMI 2.0 co-simulation functions, found {} (missing {missing:?})",
            so.display(),
            found.len()
        ));
    }
    eprintln!("xtask: nm -D: all 34 FMI 2.0 co-simulation functions exported");
    Ok(())
}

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

/// Runs the fmpy / libcosim tests: the symbol check, `fmpy validate`, then pytest (in the
/// venv) on the packaged FMU and a fresh Rust-API reference trace of scenario A.
pub fn test() -> Result<(), String> {
    let python = crate::setup::venv_python()?;
    let fmu = root().join(FMU_PATH);
    if !fmu.is_file() {
        return Err(format!(
            "{} is missing: run `cargo fmu` first",
            fmu.display()
        ));
    }
    check_symbols()?;
    fmpy_validate(&python, &fmu)?;
    let reference = target_dir().join("fmu-test/scenario_a.csv");
    write_reference(&reference, REFERENCE_STEP, 5_121)?;
    let status = Command::new(&python)
        .args(["-m", "pytest", "-q", "tests/python"])
        .env("DAG_FMU", &fmu)
        .env("DAG_SCENARIO_A", &reference)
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
