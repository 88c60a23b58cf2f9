//! Replays every kept fuzz input (`fuzz/regressions/<target>/`: inputs that once crashed,
//! `fuzz/corpus/<target>/`: seeds) through the fuzz harnesses, so they stay fixed on a plain
//! `cargo test` without cargo-fuzz or a nightly toolchain.

#[allow(dead_code)]
#[path = "../fuzz/src/harness.rs"]
mod harness;

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut n = 0;
    for dir in ["regressions", "corpus"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else {
            continue;
        };
        let mut files: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files.iter().filter(|f| f.is_file()) {
            let bytes = std::fs::read(f).unwrap();
            eprintln!("replaying {}", f.display());
            run(&bytes);
            n += 1;
        }
    }
    n
}

#[test]
fn polytope_distance_inputs() {
    assert!(replay("polytope_distance", harness::polytope_distance) > 0);
}

#[test]
fn guard_step_inputs() {
    replay("guard_step", harness::guard_step);
}

#[test]
fn fmi_sequence_inputs() {
    replay("fmi_sequence", harness::fmi_sequence);
}

/// The first polytope crash: `a` held a non-finite value and `b` a length of 20 doubles. The
/// C ABI reported `DAG_NON_FINITE`, but its documented check order puts lengths first.
#[test]
fn polytope_lengths_are_checked_before_values() {
    use dual_arm_guard::ffi::{dag_polytope_distance, DagProximity, DagStatus};
    let a = [f64::NAN, 0.0, 0.0];
    let b = [0.0; 20];
    let mut out = DagProximity::default();
    // SAFETY: arrays of the lengths passed, a writable output.
    let s = unsafe { dag_polytope_distance(a.as_ptr(), 3, b.as_ptr(), 20, &mut out) };
    assert_eq!(s, DagStatus::DAG_WRONG_LENGTH);
}
