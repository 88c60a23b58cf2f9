//! Many guard instances on many threads give bitwise the outputs of one instance alone: the
//! guard has no global state, and `Model` is shared read-only.

mod common;

use common::{scenario_a, Rng, DEG};
use dual_arm_guard::fmi2::variables::Table;
use dual_arm_guard::guard::{self, Data, GuardConfig, Model, Output};
use dual_arm_guard::testkit::Sample;
use std::sync::Arc;

fn run(model: &Model, seed: u64) -> Vec<Output> {
    let mut data = Data::new(model);
    let mut rng = Rng(seed);
    (0..3000)
        .map(|k| {
            let (mut q1, mut q2) = scenario_a(k as f64 * 0.05 * DEG);
            q1[1] += rng.range(-0.05, 0.05);
            q2[0] += rng.range(-0.05, 0.05);
            let dq1 = [0.26, rng.range(-0.2, 0.2), 0.0, 0.0, 0.0, 0.0];
            guard::step(model, &mut data, 1e-3, &q1, &dq1, &q2, &[0.0; 6]).unwrap()
        })
        .collect()
}

/// Every output as the FMU's Real outputs (the table's order) and `ddf`, the filter state the
/// next step builds on, as bits.
fn bits(outs: &[Output]) -> Vec<u64> {
    // The outputs a step returns (the pair slots are ranked from a workspace, not an output).
    let table = Table::puma_with_pairs(0).unwrap();
    outs.iter()
        .flat_map(|o| {
            let mut v = Sample::of_step([&[]; 4], o).real_outputs(&table).unwrap();
            v.push(o.repulsion.ddf);
            v.into_iter().map(f64::to_bits)
        })
        .collect()
}

#[test]
fn threads_share_a_model_and_match_a_lone_instance() {
    let model = Arc::new(Model::new(GuardConfig::default()).unwrap());
    let alone: Vec<Vec<u64>> = (0..8).map(|s| bits(&run(&model, s))).collect();
    let handles: Vec<_> = (0..8u64)
        .map(|s| {
            let m = Arc::clone(&model);
            std::thread::spawn(move || bits(&run(&m, s)))
        })
        .collect();
    for (s, h) in handles.into_iter().enumerate() {
        assert_eq!(
            h.join().unwrap(),
            alone[s],
            "thread {s} differs from the lone run"
        );
    }
}
