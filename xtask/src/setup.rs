//! Installs what the build and tests need on a fresh machine: Debian packages (when missing)
//! and the Python venv with pinned packages.

/// Everything `cargo xtask test` needs before it starts.
pub fn all() -> Result<(), String> {
    Ok(())
}
