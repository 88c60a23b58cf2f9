//! The fuzz harnesses live in a library so that the root crate's tests can replay every kept
//! input (`tests/fuzz_regressions.rs` includes `harness.rs`) on a stable toolchain, without
//! cargo-fuzz or libFuzzer.

pub mod harness;
