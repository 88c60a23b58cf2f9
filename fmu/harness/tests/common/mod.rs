//! Helpers shared by the harness's integration tests.

use dual_arm_guard_harness::plot;
use dual_arm_guard_harness::sim::Trace;

/// Draws every chart of `traces` into a temporary directory and checks that the charts named in
/// `expected` are among them and that every chart is a PNG of real size (not an empty canvas).
pub fn assert_charts_are_non_empty_pngs(traces: &[Trace], tag: &str, expected: &[&str]) {
    let dir = std::env::temp_dir().join(format!("dual-arm-guard-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let files = plot::all(traces, &dir).unwrap();
    for name in expected {
        assert!(files.iter().any(|f| f.ends_with(name)), "{name} missing");
    }
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        assert!(
            bytes.len() > 10_000 && bytes.starts_with(b"\x89PNG"),
            "{}",
            f.display()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
