//! The main job: build the FMU and co-simulate the paper's scenarios through it.

/// `cargo paper [ARGS]`.
pub fn run(_args: &[String]) -> Result<(), String> {
    Err("not built yet".into())
}

/// Checks of the paper reproduction that run outside `cargo test`.
pub fn test() -> Result<(), String> {
    Ok(())
}
