//! The paper reproduction's acceptance numbers, from actual closed-loop runs of the shipped
//! scenario file. The guard in the loop is the FMU when `fmu/DualArmGuard.fmu` has been built
//! (as `cargo xtask test` does before `cargo test`), else the library's Rust API.

use dual_arm_guard::robot::puma560::{frames, BasePose};
use dual_arm_guard_harness::backend::{self, BackendKind};
use dual_arm_guard_harness::report::Summary;
use dual_arm_guard_harness::sim::{self, Trace};
use dual_arm_guard_harness::{plot, scenario};
use std::path::PathBuf;
use std::sync::OnceLock;

fn kind() -> BackendKind {
    let fmu = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../DualArmGuard.fmu");
    if fmu.is_file() && backend::FMU_AVAILABLE {
        BackendKind::Fmu(fmu)
    } else {
        BackendKind::Rust
    }
}

fn traces() -> &'static [Trace] {
    static RUNS: OnceLock<Vec<Trace>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let kind = kind();
        scenario::paper()
            .iter()
            .map(|sc| {
                let mut g = backend::create(&kind, &sc.guard_config()).expect("guard loads");
                sim::run(sc, g.as_mut()).expect("run completes")
            })
            .collect()
    })
}

fn run(name: &str) -> (&'static Trace, Summary) {
    let t = traces()
        .iter()
        .find(|t| t.scenario.name == name)
        .expect("run exists");
    (t, Summary::of(t))
}

#[test]
fn a_without_guard_link2_hits_the_other_arms_forearm_near_59_deg() {
    let (t, s) = run("A_none");
    assert!(s.collision && s.min_distance == 0.0, "{s:?}");
    assert_eq!(s.links, (2, 3));
    let first = t.records.iter().find(|r| r.contact).unwrap();
    let angle = first.q[0][0].to_degrees();
    assert!(
        (angle - 59.2).abs() < 1.0,
        "first contact at {angle:.2} deg"
    );
}

#[test]
fn a_with_spring_only_avoids_contact_but_rings() {
    let (_, s) = run("A_spring");
    assert!(!s.collision && s.min_distance > 0.0, "{s:?}");
    assert!(
        s.oscillations >= 2,
        "{} local minima below d0",
        s.oscillations
    );
}

#[test]
fn a_with_paper_impedance_avoids_contact_without_ringing() {
    let (_, s) = run("A_impedance");
    assert!(!s.collision && s.min_distance > 0.0, "{s:?}");
    assert_eq!(s.oscillations, 1, "{s:?}");
    assert_eq!(s.limit_mask, [0, 0], "a joint went past its limit");
}

#[test]
fn b_guard_keeps_the_arms_apart_and_bends_the_path() {
    let (free, s0) = run("B_none");
    let (guarded, s1) = run("B_impedance");
    assert!(s0.collision, "the unguarded B motion must collide: {s0:?}");
    assert!(!s1.collision && s1.min_distance > 0.0, "{s1:?}");
    let (arm, _) = guarded.scenario.moving().unwrap();
    let base = if arm == 0 {
        BasePose::ARM1
    } else {
        BasePose::ARM2
    };
    let wrist = |t: &Trace, i: usize| frames(&base, &t.records[i].q[arm]).origin[6];
    let deviation = (0..free.records.len())
        .map(|i| (wrist(free, i) - wrist(guarded, i)).norm())
        .fold(0.0, f64::max);
    assert!(
        deviation > 0.03,
        "wrist paths differ by only {deviation:.3} m"
    );
}

#[test]
fn guard_steps_take_well_under_a_millisecond() {
    for t in traces() {
        let s = Summary::of(t);
        assert!(
            s.guard_mean < 1e-3,
            "{}: {:.1} us per step",
            s.name,
            s.guard_mean * 1e6
        );
    }
}

#[test]
fn charts_are_non_empty_pngs() {
    let dir = std::env::temp_dir().join(format!("dual-arm-guard-plots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let files = plot::all(traces(), &dir).unwrap();
    for name in ["A_distance.png", "A_joint.png", "B_topview.png"] {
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
