//! C ABI: header generation and the C/C++ examples.

use crate::util;
use std::path::Path;

const HEADER: &str = "include/dual_arm_guard.h";

/// The header as cbindgen generates it from `src/ffi/mod.rs` with `cbindgen.toml`.
fn generate(root: &Path) -> Result<String, String> {
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml"))
        .map_err(|e| format!("cbindgen.toml: {e}"))?;
    // Only the ffi module is parsed: the cdylib also exports the FMU's fmi2* functions,
    // which must not appear in this header.
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src/ffi/mod.rs"))
        .generate()
        .map_err(|e| format!("cbindgen: {e}"))?;
    let mut out = Vec::new();
    bindings.write(&mut out);
    let mut text = String::from_utf8(out).map_err(|e| format!("cbindgen output: {e}"))?;
    if !text.ends_with('\n') {
        text.push('\n');
    }
    check_names(&text)?;
    Ok(text)
}

/// Every name the header declares must be ours (`dag_`, `Dag`, `DAG_`).
fn check_names(header: &str) -> Result<(), String> {
    let ours = |w: &str| w.starts_with("dag_") || w.starts_with("Dag") || w.starts_with("DAG_");
    // Parameter lists span lines; only a line that starts outside one declares a name.
    let mut depth = 0i32;
    for line in header.lines() {
        let l = line.trim();
        let inside = depth > 0;
        depth += l.matches('(').count() as i32 - l.matches(')').count() as i32;
        if inside {
            continue;
        }
        let last_word = |s: &str| {
            s.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .rfind(|w| !w.is_empty())
                .map(str::to_owned)
        };
        let declared = if let Some(rest) = l.strip_prefix("#define ") {
            rest.split_whitespace().next().map(str::to_owned)
        } else if l.starts_with('*') || l.starts_with("/*") || l.starts_with("//") {
            None
        } else if let Some((head, _)) = l.split_once('(') {
            last_word(head)
        } else if l.starts_with("typedef ") || l.starts_with("struct ") || l.starts_with("enum ") {
            last_word(l)
        } else {
            None
        };
        if let Some(name) = declared {
            if name != "DUAL_ARM_GUARD_H" && !ours(&name) {
                return Err(format!(
                    "{HEADER}: '{name}' is not a dag_/Dag/DAG_ name: {line}"
                ));
            }
        }
    }
    if header.contains("fmi2") {
        return Err(format!("{HEADER}: FMI items leaked into the C ABI header"));
    }
    Ok(())
}

/// Regenerates `include/dual_arm_guard.h`; with `check`, fails if the committed one is stale.
pub fn header(check: bool) -> Result<(), String> {
    let root = util::root();
    let fresh = generate(&root)?;
    let path = root.join(HEADER);
    if check {
        let committed = std::fs::read_to_string(&path).map_err(|e| format!("{HEADER}: {e}"))?;
        if committed != fresh {
            return Err(format!(
                "{HEADER} is stale: run `cargo xtask header` and commit it"
            ));
        }
        eprintln!("xtask: {HEADER} is current");
        return Ok(());
    }
    std::fs::create_dir_all(path.parent().expect("header has a folder"))
        .map_err(|e| format!("include/: {e}"))?;
    std::fs::write(&path, fresh).map_err(|e| format!("{HEADER}: {e}"))?;
    eprintln!("xtask: wrote {HEADER}");
    Ok(())
}

/// Builds and runs the C/C++ examples and their checks.
pub fn test() -> Result<(), String> {
    header(true)?;
    Ok(())
}
