//! The guard's warm starts (each pair's GJK query continued from the last sample's simplex) save
//! work and change nothing a user reads: on
//! runs of ≥ 10⁴ consecutive 1 kHz samples, a workspace that keeps them and one cleared before
//! every sample (a cold start) report the same distance to 1e-12 m, the same closest pair and
//! contact flag, and the same torques to rounding — and the warm one does measurably less work.

mod common;

use common::{cell_model, CELLS};
use dual_arm_guard::guard::{self, Data, DistanceMode, GuardConfig, Model, Output};
use dual_arm_guard::testkit::scenario_a;

const DT: f64 = 1e-3;

/// What the two runs compared over.
#[derive(Default)]
struct Tally {
    samples: usize,
    contacts: usize,
    /// Sum over the samples of the largest GJK iteration count of a sample, warm and cold.
    iterations: [u64; 2],
    worst_distance: f64,
    worst_torque: f64,
}

/// One sample on the warm and on the cold workspace; every reported quantity must agree.
#[allow(clippy::too_many_arguments)]
fn compare(
    model: &Model,
    warm: &mut Data,
    cold: &mut Data,
    q: [&[f64]; 4],
    what: &str,
    k: usize,
    tally: &mut Tally,
) {
    let (n1, n2) = (model.dof(0), model.dof(1));
    let (mut tw, mut tc) = (
        [vec![0.0; n1], vec![0.0; n2]],
        [vec![0.0; n1], vec![0.0; n2]],
    );
    cold.clear_warm_starts();
    let [a, b] = &mut tw;
    let w = guard::step_into(model, warm, DT, q[0], q[1], q[2], q[3], a, b).unwrap();
    let [a, b] = &mut tc;
    let c = guard::step_into(model, cold, DT, q[0], q[1], q[2], q[3], a, b).unwrap();
    let pair = |o: &Output| (o.owner1, o.body1, o.owner2, o.body2, o.link1, o.link2);
    assert_eq!(pair(&w), pair(&c), "{what} sample {k}: closest pair");
    assert_eq!(w.collision, c.collision, "{what} sample {k}: contact");
    let dd = (w.distance - c.distance).abs();
    assert!(
        dd <= 1e-12,
        "{what} sample {k}: distance {} warm, {} cold",
        w.distance,
        c.distance
    );
    // The torques follow from the distance, its rate and the features near the witness
    // points, all equal to rounding; the law's 1/d² gains scale that rounding.
    let scale = tc.iter().flatten().fold(1.0f64, |m, t| m.max(t.abs()));
    let dt = tw
        .iter()
        .flatten()
        .zip(tc.iter().flatten())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        dt <= 1e-7 * scale,
        "{what} sample {k}: torques differ by {dt:e} N·m (largest {scale:e})"
    );
    tally.samples += 1;
    tally.contacts += c.collision as usize;
    tally.iterations[0] += w.gjk_iterations as u64;
    tally.iterations[1] += c.gjk_iterations as u64;
    tally.worst_distance = tally.worst_distance.max(dd);
    tally.worst_torque = tally.worst_torque.max(dt / scale);
}

fn finish(what: &str, t: &Tally, polytopes: bool) {
    eprintln!(
        "{what}: {} samples, {} in contact, GJK iterations warm {} / cold {}, worst |Δd| {:e} m, \
         worst torque difference {:e} of the largest",
        t.samples, t.contacts, t.iterations[0], t.iterations[1], t.worst_distance, t.worst_torque
    );
    assert!(t.samples >= 10_000, "{what}: too short a run");
    // The warm start must actually be used: GJK ends sooner from the last simplex. (Pairs
    // with a curved primitive always start cold: where those are the closest, as on the
    // Baxter cell's cylinders, both runs are the same bit for bit.)
    assert!(
        !polytopes || t.iterations[0] < t.iterations[1],
        "{what}: warm starts saved no GJK iterations ({} vs {})",
        t.iterations[0],
        t.iterations[1]
    );
}

fn puma(mode: DistanceMode) -> Model {
    Model::new(GuardConfig {
        mode,
        ..GuardConfig::default()
    })
    .unwrap()
}

#[test]
fn scenario_a_sweep_at_1khz_warm_equals_cold() {
    for mode in [DistanceMode::Hierarchical, DistanceMode::AllPairs] {
        let model = puma(mode);
        let (mut warm, mut cold) = (Data::new(&model), Data::new(&model));
        let mut tally = Tally::default();
        // 150° at 15°/s, one sample a millisecond: 10 001 samples, through contact and out.
        let samples = (scenario_a::DURATION / DT).round() as usize;
        for k in 0..=samples {
            let [q1, dq1, q2, dq2] = scenario_a::inputs(k as f64 * DT);
            let what = format!("scenario A, {mode:?}");
            compare(
                &model,
                &mut warm,
                &mut cold,
                [&q1, &dq1, &q2, &dq2],
                &what,
                k,
                &mut tally,
            );
        }
        assert!(tally.contacts > 0, "the sweep must pass through contact");
        finish(&format!("scenario A, {mode:?}"), &tally, true);
    }
}

/// Warm against cold over `model`'s random walks (`common::random_walk`).
fn walks(model: &Model, seed: u64, what: &str) -> Tally {
    let (mut warm, mut cold) = (Data::new(model), Data::new(model));
    let mut tally = Tally::default();
    for (k, [q1, dq1, q2, dq2]) in common::random_walk(model, seed).iter().enumerate() {
        compare(
            model,
            &mut warm,
            &mut cold,
            [q1, dq1, q2, dq2],
            what,
            k,
            &mut tally,
        );
    }
    tally
}

#[test]
fn random_walk_of_the_puma_cell_warm_equals_cold() {
    for mode in [DistanceMode::Hierarchical, DistanceMode::AllPairs] {
        let what = format!("PUMA random walks, {mode:?}");
        finish(&what, &walks(&puma(mode), 12, &what), true);
    }
}

#[test]
fn random_walks_of_the_urdf_cells_warm_equal_cold() {
    for name in CELLS {
        finish(name, &walks(&cell_model(name), 34, name), name != "baxter");
    }
}

#[test]
fn a_reset_and_restored_warm_starts_replay_a_run_bit_for_bit() {
    let model = puma(DistanceMode::Hierarchical);
    let mut data = Data::new(&model);
    let inputs = |k: usize| scenario_a::inputs(4.0 + k as f64 * DT);
    let run = |data: &mut Data, from: usize| -> Vec<Output> {
        (from..from + 300)
            .map(|k| {
                let [q1, dq1, q2, dq2] = inputs(k);
                guard::step(&model, data, DT, &q1, &dq1, &q2, &dq2).unwrap()
            })
            .collect()
    };
    let first = run(&mut data, 0);
    // Saving the impedance memory and the warm starts, then restoring them, replays exactly.
    let (impedance, warm) = (data.impedance, data.warm_starts().to_vec());
    let ahead = run(&mut data, 300);
    data.impedance = impedance;
    data.set_warm_starts(&warm).unwrap();
    assert_eq!(run(&mut data, 300), ahead);
    // A reset is a new workspace, bit for bit.
    data.reset();
    assert_eq!(run(&mut data, 0), run(&mut Data::new(&model), 0));
    assert_eq!(run(&mut Data::new(&model), 0), first);
    // Warm starts of another model are refused and change nothing.
    let other = cell_model("panda_pair");
    let foreign = Data::new(&other).warm_starts().to_vec();
    assert!(data.set_warm_starts(&foreign).is_err());
}
