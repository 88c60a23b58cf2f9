//! The closed loop on the UR5 cell (`cells/ur5_pair.toml`, `scenarios/ur5_pair.json`): two UR5s
//! with their URDF dynamics both reach into the space between them. Unguarded their plans drive
//! them into each other; with the guard in the loop they stay apart and come to rest.
//!
//! The guard in the loop is the cell's FMU, `fmu/ur5_pair.fmu` (`cargo fmu --cell
//! cells/ur5_pair.toml`; `cargo paper` and `cargo xtask test` build it), loaded through the
//! `fmi` crate; its runs must equal the Rust API's bit for bit.

mod common;

use dual_arm_guard::guard::{self, Data, DistanceMode};
use dual_arm_guard_harness::backend::BackendKind;
use dual_arm_guard_harness::report::Summary;
use dual_arm_guard_harness::scenario;
use dual_arm_guard_harness::sim::{self, Signal, Trace};
use dual_arm_guard_harness::world::World;
use std::path::PathBuf;
use std::sync::OnceLock;

fn fmu_path() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../ur5_pair.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo fmu --cell cells/ur5_pair.toml` first",
        p.display()
    );
    p
}

fn runs(kind: &BackendKind) -> Vec<Trace> {
    scenario::ur5_pair()
        .iter()
        .map(|sc| sim::run_kind(kind, sc).expect("run completes"))
        .collect()
}

fn fmu_traces() -> &'static [Trace] {
    static RUNS: OnceLock<Vec<Trace>> = OnceLock::new();
    RUNS.get_or_init(|| runs(&BackendKind::Fmu(fmu_path())))
}

fn rust_traces() -> &'static [Trace] {
    static RUNS: OnceLock<Vec<Trace>> = OnceLock::new();
    RUNS.get_or_init(|| runs(&BackendKind::Rust))
}

fn find<'a>(traces: &'a [Trace], name: &str) -> (&'a Trace, Summary) {
    let t = traces
        .iter()
        .find(|t| t.scenario.name == name)
        .expect("run exists");
    (t, Summary::of(t))
}

/// The plan alone, without dynamics: some planned pose puts the arms into each other (so any
/// run that stays clear has left the plan), and the start is clear of d0.
#[test]
fn the_plan_drives_the_arms_into_each_other() {
    let sc = &scenario::ur5_pair()[0];
    let world = World::for_scenario(sc).unwrap();
    let m = &world.monitor_arms;
    let mut data = Data::new(m);
    let mut d = |t: f64| {
        let [q, _, _] = sc.plan(t);
        guard::distance_only(m, &mut data, &q[0], &q[1], DistanceMode::AllPairs).unwrap()
    };
    let start = d(0.0);
    assert!(start.distance > sc.guard.d0, "{start:?}");
    let end = d(sc.duration);
    assert!(end.collision, "the plan's end is free: {end:?}");
}

fn check_unguarded(traces: &[Trace]) {
    let (t, s) = find(traces, "UR5_none");
    assert!(s.collision && s.min_distance == 0.0, "{s:?}");
    let first = t.records.iter().position(|r| r.contact).unwrap();
    // The contact is between the two arms' links, named from the URDF, not with the table.
    let (a, b) = t.body_names(first);
    assert!(a.ends_with("_link") && b.ends_with("_link"), "{a} - {b}");
    assert!(s.obstacle_min > 0.05, "an arm reached the table: {s:?}");
    // The plan is followed closely until the arms meet: the controller works on this plant.
    let k = first.saturating_sub(1);
    for arm in 0..2 {
        let err = t
            .q(k, arm)
            .iter()
            .zip(t.qd(k, arm))
            .map(|(q, qd)| (q - qd).abs())
            .fold(0.0, f64::max);
        assert!(
            err.to_degrees() < 2.0,
            "arm {arm}: {:.2} deg off the plan",
            err.to_degrees()
        );
    }
}

fn check_guarded(traces: &[Trace]) {
    let (t, s) = find(traces, "UR5_impedance");
    assert!(!s.collision && s.min_distance > 0.0, "{s:?}");
    assert!(s.at_rest, "{s:?}");
    assert_eq!(s.limit_mask, [0, 0], "a joint went past its limit");
    assert!(s.obstacle_min > 0.05, "an arm reached the table: {s:?}");
    // Held off its plan by the guard, not stopped short by the controller: the end is where
    // the plan would have the arms overlap, and the guard is still pushing there.
    assert!(s.final_error.to_degrees() > 1.0, "{s:?}");
    let last = t.records.last().unwrap();
    assert!(last.guard.force > 1.0, "{last:?}");
    // At rest each joint is in static equilibrium: gravity is compensated, so the guard's Δτ
    // must balance the PD spring on the tracking error, Kp (q_d − q) + Δτ = 0, on both arms.
    // The forearms pass side by side, so the repulsion is mostly horizontal and the waists
    // (joint 1) carry it: both are turned well aside.
    let k = t.records.len() - 1;
    for arm in 0..2 {
        let (q, qd, dtau) = (t.q(k, arm), t.qd(k, arm), t.dtau(k, arm));
        let kp = &t.scenario.controller[arm].kp;
        for j in 0..q.len() {
            let residual = kp[j] * (qd[j] - q[j]) + dtau[j];
            assert!(
                residual.abs() < 0.05,
                "arm {arm} joint {j}: Kp e = {}, dtau = {}",
                kp[j] * (qd[j] - q[j]),
                dtau[j]
            );
        }
        assert!(dtau[0].abs() > 5.0, "arm {arm}: {dtau:?}");
        assert!((q[0] - qd[0]).abs().to_degrees() > 5.0, "arm {arm}: {q:?}");
    }
}

#[test]
fn through_the_fmu_the_unguarded_plan_collides() {
    check_unguarded(fmu_traces());
}

#[test]
fn through_the_fmu_the_guarded_run_stays_clear_and_ends_at_rest() {
    check_guarded(fmu_traces());
}

#[test]
fn through_the_rust_api_the_same_holds() {
    check_unguarded(rust_traces());
    check_guarded(rust_traces());
}

#[test]
fn the_fmu_trace_equals_the_rust_api_trace_exactly() {
    for (f, r) in fmu_traces().iter().zip(rust_traces()) {
        assert_eq!(f.scenario.name, r.scenario.name);
        assert_eq!(f.records.len(), r.records.len());
        for (k, (a, b)) in f.records.iter().zip(&r.records).enumerate() {
            assert_eq!(a, b, "{} step {k}", f.scenario.name);
            for arm in 0..2 {
                for s in Signal::ALL {
                    assert_eq!(
                        f.signal(s, k, arm),
                        r.signal(s, k, arm),
                        "{} step {k} arm {arm} {s:?}",
                        f.scenario.name
                    );
                }
            }
        }
    }
}

#[test]
fn charts_of_the_ur5_runs_are_non_empty_pngs() {
    common::assert_charts_are_non_empty_pngs(
        rust_traces(),
        "ur5-plots",
        &["UR5_distance.png", "UR5_joint.png", "UR5_sideview.png"],
    );
}
