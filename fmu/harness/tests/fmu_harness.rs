//! The packaged FMU, loaded with the `fmi` crate, against the Rust API on scenario A.
//! Needs `fmu/DualArmGuard.fmu` (`cargo fmu`; `cargo xtask test` builds it first).

use dual_arm_guard::guard::{self, Data, GuardConfig, Model};
use dual_arm_guard::testkit::scenario_a;
use dual_arm_guard_harness::fmu::FmuGuard;
use dual_arm_guard_harness::{GuardBackend, GuardSample};
use std::path::PathBuf;

fn fmu_path() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../DualArmGuard.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo fmu` first",
        p.display()
    );
    p
}

/// Largest difference over every sample's torques, distance and force, and whether the
/// guard pushed at all (a trace of zeros would agree trivially).
fn compare(config: GuardConfig, fmu: &mut FmuGuard, dt: f64, samples: usize) -> (f64, bool) {
    let model = Model::new(config).unwrap();
    let mut data = Data::new(&model);
    let (mut worst, mut pushed) = (0.0f64, false);
    let mut s = GuardSample::new(fmu.dof());
    for k in 0..samples {
        let t = k as f64 * dt;
        let [q1, dq1, q2, dq2] = scenario_a::inputs(t);
        fmu.step(t, dt, &q1, &dq1, &q2, &dq2, &mut s).unwrap();
        let o = guard::step(&model, &mut data, dt, &q1, &dq1, &q2, &dq2).unwrap();
        for (a, b) in s
            .dtau1
            .iter()
            .chain(&s.dtau2)
            .zip(o.dtau1.iter().chain(&o.dtau2))
        {
            worst = worst.max((a - b).abs());
        }
        let g = &s.scalars;
        worst = worst
            .max((g.distance - o.distance).abs())
            .max((g.force - o.repulsion.force).abs());
        assert_eq!(
            (g.link1, g.link2, g.collision),
            (o.link1, o.link2, o.collision),
            "t = {t}"
        );
        pushed |= o.repulsion.force > 0.0;
    }
    (worst, pushed)
}

#[test]
fn fmu_through_the_fmi_crate_matches_the_rust_api_on_scenario_a() {
    let mut fmu = FmuGuard::load(&fmu_path(), &[]).unwrap();
    let (worst, pushed) = compare(GuardConfig::default(), &mut fmu, 1e-3, 10_001);
    eprintln!("fmi crate vs Rust API, scenario A at 1 ms: max |difference| = {worst:e}");
    assert!(pushed, "scenario A must bring the guard into action");
    assert!(worst <= 1e-12, "max difference {worst:e}");
}

#[test]
fn parameters_set_through_the_fmi_crate_reach_the_guard() {
    let mut cfg = GuardConfig::default();
    cfg.gains.k1 = 12.0;
    cfg.d0 = 0.3;
    cfg.base2.position[1] = 0.65;
    let mut fmu = FmuGuard::load(
        &fmu_path(),
        &[("k1", 12.0), ("d0", 0.3), ("arm2.base.y", 0.65)],
    )
    .unwrap();
    let (worst, pushed) = compare(cfg, &mut fmu, 5e-3, 2_001);
    assert!(pushed);
    assert!(worst <= 1e-12, "max difference {worst:e}");
}

#[test]
fn packaged_model_description_parses_with_every_output_in_the_model_structure() {
    let fmu = FmuGuard::load(&fmu_path(), &[]).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.model_name, "DualArmGuard");
    assert_eq!(md.guid, dual_arm_guard::fmi2::variables::guid());
    let table = dual_arm_guard::fmi2::variables::Table::puma();
    assert_eq!(md.num_variables(), table.variable_count());
    // 28 outputs, then `pair_count` and 4 closest-pair slots of 25 variables.
    let outputs = 28 + 1 + 4 * 25;
    assert_eq!(table.pair_slots(), 4);
    let ms = &md.model_structure;
    assert_eq!(ms.outputs.unknowns.len(), outputs);
    assert!(ms
        .outputs
        .unknowns
        .iter()
        .all(|u| u.dependencies.is_empty()));
    assert_eq!(ms.initial_unknowns.unknowns.len(), outputs);
}
