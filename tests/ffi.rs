//! The C ABI against the Rust API it wraps: the same inputs must give the same numbers.
//!
//! `c_examples_match_rust_api` replays the raw output of the C and C++ examples; `cargo xtask
//! test` runs it with `DAG_FFI_RAW` set to those files (it is ignored otherwise, since only
//! xtask can build them).

mod common;

use common::{scenario_a, Rng, DEG};
use dual_arm_guard::ffi::*;
use dual_arm_guard::geometry::gjk;
use dual_arm_guard::guard::{self, Data, DistanceMode, GuardConfig, Model};
use dual_arm_guard::Vec3;
use std::ffi::CStr;
use std::ptr;

/// Scenario A's sweep: linear ramp of arm 1's joint 1 at 15°/s, 1 kHz, as in the examples.
const RATE: f64 = 15.0 * DEG;
const DT: f64 = 1e-3;

fn new_guard(config: &DagConfig) -> *mut DagGuard {
    let mut g = ptr::null_mut();
    // SAFETY: valid pointers to a config and an out-pointer.
    assert_eq!(unsafe { dag_guard_new(config, &mut g) }, DagStatus::DAG_OK);
    assert!(!g.is_null());
    g
}

fn default_config() -> DagConfig {
    let mut c = std::mem::MaybeUninit::uninit();
    // SAFETY: `c` is writable; on DAG_OK it is initialised.
    unsafe {
        assert_eq!(dag_config_default(c.as_mut_ptr()), DagStatus::DAG_OK);
        c.assume_init()
    }
}

fn last_error() -> String {
    // SAFETY: never NULL, valid until the next failure on this thread.
    unsafe { CStr::from_ptr(dag_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn default_config_is_the_rust_default() {
    let c = default_config();
    let r = GuardConfig::default();
    assert_eq!((c.k1, c.k2, c.k3), (r.gains.k1, r.gains.k2, r.gains.k3));
    assert_eq!(
        (c.d0, c.force_cap, c.ddf_time_constant),
        (r.d0, r.force_cap, r.ddf_time_constant)
    );
    assert_eq!(
        (c.base2_position, c.base2_yaw),
        (r.base2.position, r.base2.yaw)
    );
    assert_eq!(c.mode, DAG_MODE_HIERARCHICAL);
}

#[test]
fn step_matches_the_rust_api_bit_for_bit_over_scenario_a() {
    for mode in [DAG_MODE_HIERARCHICAL, DAG_MODE_ALL_PAIRS] {
        let config = DagConfig {
            mode,
            ..default_config()
        };
        let g = new_guard(&config);
        let model = Model::new(GuardConfig {
            mode: if mode == DAG_MODE_ALL_PAIRS {
                DistanceMode::AllPairs
            } else {
                DistanceMode::Hierarchical
            },
            ..GuardConfig::default()
        })
        .unwrap();
        let mut data = Data::new(&model);
        for k in (0..=10_000).step_by(7) {
            let (q1, q2) = scenario_a(RATE * k as f64 * DT);
            let dq1 = [RATE, 0.0, 0.0, 0.0, 0.0, 0.0];
            let dq2 = [0.0; 6];
            let want = guard::step(&model, &mut data, 7.0 * DT, &q1, &dq1, &q2, &dq2).unwrap();
            let mut got = DagOutput::default();
            // SAFETY: live handle and arrays of 6 doubles.
            let s = unsafe {
                dag_guard_step(
                    g,
                    7.0 * DT,
                    q1.as_ptr(),
                    dq1.as_ptr(),
                    q2.as_ptr(),
                    dq2.as_ptr(),
                    &mut got,
                )
            };
            assert_eq!(s, DagStatus::DAG_OK);
            assert_eq!(got.dtau1, want.dtau1, "k = {k}");
            assert_eq!(got.dtau2, want.dtau2);
            assert_eq!(
                (got.distance, got.distance_rate),
                (want.distance, want.distance_rate)
            );
            assert_eq!(
                (got.p1, got.p2, got.normal),
                (want.p1, want.p2, want.normal)
            );
            let r = want.repulsion;
            assert_eq!(
                (got.force, got.z, got.f, got.df, got.ddf),
                (r.force, r.z, r.f, r.df, r.ddf)
            );
            assert_eq!(
                (got.link1, got.link2),
                (want.link1.into(), want.link2.into())
            );
            assert_eq!(
                (got.collision, got.limit_warning),
                (want.collision, want.limit_warning)
            );
            assert_eq!(
                (got.limit_mask1, got.limit_mask2),
                (want.limit_mask1, want.limit_mask2)
            );
            assert_eq!(
                (got.gjk_calls, got.gjk_iterations),
                (want.gjk_calls, want.gjk_iterations)
            );

            let mut sep = DagSeparation::default();
            // SAFETY: as above.
            let s = unsafe {
                dag_guard_distance(g, q1.as_ptr(), q2.as_ptr(), DAG_MODE_ALL_PAIRS, &mut sep)
            };
            assert_eq!(s, DagStatus::DAG_OK);
            let mut scratch = Data::new(&model);
            let w = guard::distance_only(&model, &mut scratch, &q1, &q2, DistanceMode::AllPairs)
                .unwrap();
            assert_eq!(
                (sep.distance, sep.p1, sep.p2),
                (w.distance, w.p1.into(), w.p2.into())
            );
            assert_eq!(
                (sep.link1, sep.link2, sep.collision),
                (w.link1.into(), w.link2.into(), w.collision)
            );
        }
        // SAFETY: the live handle, freed once.
        unsafe { dag_guard_free(g) };
    }
}

#[test]
fn distance_between_steps_does_not_change_the_next_step() {
    let config = default_config();
    let (a, b) = (new_guard(&config), new_guard(&config));
    let dq1 = [RATE, 0.0, 0.0, 0.0, 0.0, 0.0];
    let zero = [0.0; 6];
    let mut outs = [DagOutput::default(); 2];
    for k in 0..40 {
        let (q1, q2) = scenario_a((20.0 + 0.05 * k as f64) * DEG);
        for (g, o) in [a, b].into_iter().zip(outs.iter_mut()) {
            // SAFETY: live handles, arrays of 6 doubles.
            unsafe {
                if g == b {
                    let mut sep = DagSeparation::default();
                    let s = dag_guard_distance(
                        g,
                        zero.as_ptr(),
                        q2.as_ptr(),
                        DAG_MODE_HIERARCHICAL,
                        &mut sep,
                    );
                    assert_eq!(s, DagStatus::DAG_OK);
                }
                let s = dag_guard_step(
                    g,
                    DT,
                    q1.as_ptr(),
                    dq1.as_ptr(),
                    q2.as_ptr(),
                    zero.as_ptr(),
                    o,
                );
                assert_eq!(s, DagStatus::DAG_OK);
            }
        }
        assert_eq!(outs[0], outs[1], "k = {k}");
    }
    // SAFETY: live handles, each freed once.
    unsafe {
        dag_guard_free(a);
        dag_guard_free(b);
    }
}

#[test]
fn polytope_distance_matches_gjk() {
    let mut rng = Rng(7);
    for case in 0..200 {
        let cloud = |rng: &mut Rng, c: Vec3, n: usize| -> Vec<f64> {
            (0..n)
                .flat_map(|_| {
                    let v = c + Vec3::new(
                        rng.range(-0.2, 0.2),
                        rng.range(-0.2, 0.2),
                        rng.range(-0.2, 0.2),
                    );
                    [v.x, v.y, v.z]
                })
                .collect()
        };
        let c2 = Vec3::new(
            rng.range(-0.6, 0.6),
            rng.range(-0.6, 0.6),
            rng.range(-0.6, 0.6),
        );
        let (na, nb) = (1 + case % 13, 1 + case % 7);
        let a = cloud(&mut rng, Vec3::zeros(), na);
        let b = cloud(&mut rng, c2, nb);
        let mut p = DagProximity::default();
        // SAFETY: arrays of the stated lengths.
        let s = unsafe { dag_polytope_distance(a.as_ptr(), a.len(), b.as_ptr(), b.len(), &mut p) };
        assert_eq!(s, DagStatus::DAG_OK);
        let va: Vec<Vec3> = a.chunks(3).map(Vec3::from_column_slice).collect();
        let vb: Vec<Vec3> = b.chunks(3).map(Vec3::from_column_slice).collect();
        let w = gjk::polytope_distance(&va, &vb);
        assert_eq!(
            (p.distance, p.collision, p.iterations),
            (w.distance, w.intersecting, w.iterations)
        );
        assert_eq!((p.p1, p.p2), (w.p1.into(), w.p2.into()));
    }
}

#[test]
fn refused_calls_name_the_argument() {
    let g = new_guard(&default_config());
    let (mut q1, q2) = scenario_a(0.0);
    q1[4] = f64::NAN;
    let zero = [0.0; 6];
    let mut o = DagOutput::default();
    // SAFETY: live handle, arrays of 6 doubles, or NULL where the test says so.
    unsafe {
        let s = dag_guard_step(
            g,
            DT,
            q1.as_ptr(),
            zero.as_ptr(),
            q2.as_ptr(),
            zero.as_ptr(),
            &mut o,
        );
        assert_eq!(s, DagStatus::DAG_NON_FINITE);
        assert_eq!(last_error(), "dag_guard_step: q1[4] is not a finite number");
        let s = dag_guard_step(
            g,
            -DT,
            q2.as_ptr(),
            zero.as_ptr(),
            q2.as_ptr(),
            zero.as_ptr(),
            &mut o,
        );
        assert_eq!(s, DagStatus::DAG_INVALID_ARGUMENT);
        assert!(last_error().contains("-0.001"), "{}", last_error());
        let s = dag_guard_step(
            g,
            DT,
            q2.as_ptr(),
            ptr::null(),
            q2.as_ptr(),
            zero.as_ptr(),
            &mut o,
        );
        assert_eq!(s, DagStatus::DAG_NULL_POINTER);
        assert!(last_error().starts_with("dag_guard_step: dq1 is a null pointer"));
        dag_guard_free(g);
    }
    assert_eq!(o, DagOutput::default(), "refused calls write nothing");
}

/// Numbers of one raw line of the examples, split at `|` into inputs and outputs.
fn parse(line: &str) -> (String, Vec<f64>, Vec<f64>) {
    let (head, tail) = line.split_once('|').expect("raw line has inputs | outputs");
    let mut words = head.split_whitespace();
    let kind = words.next().expect("line kind").to_owned();
    let num = |w: &str| w.parse::<f64>().unwrap_or_else(|e| panic!("'{w}': {e}"));
    (
        kind,
        words.map(num).collect(),
        tail.split_whitespace().map(num).collect(),
    )
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
#[ignore = "run by `cargo xtask test`, which builds the C/C++ examples and sets DAG_FFI_RAW"]
fn c_examples_match_rust_api() {
    let files = std::env::var("DAG_FFI_RAW").expect("DAG_FFI_RAW lists the examples' raw output");
    for file in files.split(':') {
        let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{file}: {e}"));
        let model = Model::new(GuardConfig::default()).unwrap();
        let mut data = Data::new(&model);
        let (mut steps, mut worst) = (0usize, 0.0f64);
        let mut compare = |line: usize, got: &[f64], want: &[f64]| {
            assert_eq!(got.len(), want.len(), "{file}:{line}: field count");
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                assert!(
                    close(*g, *w),
                    "{file}:{line}: field {i}: C gives {g}, Rust {w}"
                );
                worst = worst.max((g - w).abs());
            }
        };
        for (n, line) in text.lines().enumerate() {
            let (kind, input, output) = parse(line);
            let want: Vec<f64> = match kind.as_str() {
                "step" => {
                    assert_eq!(
                        input.len(),
                        25,
                        "{file}:{}: dt and four joint arrays",
                        n + 1
                    );
                    let j = |k: usize| &input[1 + 6 * k..7 + 6 * k];
                    let o =
                        guard::step(&model, &mut data, input[0], j(0), j(1), j(2), j(3)).unwrap();
                    let r = o.repulsion;
                    steps += 1;
                    o.dtau1
                        .iter()
                        .chain(&o.dtau2)
                        .chain(&[o.distance, o.distance_rate])
                        .chain(&o.p1)
                        .chain(&o.p2)
                        .chain(&o.normal)
                        .chain(&[r.force, r.z, r.f, r.df, r.ddf])
                        .copied()
                        .chain([
                            o.link1.into(),
                            o.link2.into(),
                            (o.collision as u8).into(),
                            (o.limit_warning as u8).into(),
                            o.limit_mask1.into(),
                            o.limit_mask2.into(),
                            o.gjk_calls.into(),
                            o.gjk_iterations.into(),
                        ])
                        .collect()
                }
                "distance" => {
                    let mut scratch = Data::new(&model);
                    let s = guard::distance_only(
                        &model,
                        &mut scratch,
                        &input[..6],
                        &input[6..12],
                        DistanceMode::AllPairs,
                    )
                    .unwrap();
                    [s.distance]
                        .into_iter()
                        .chain(s.p1.iter().copied())
                        .chain(s.p2.iter().copied())
                        .chain([s.link1.into(), s.link2.into(), (s.collision as u8).into()])
                        .collect()
                }
                other => panic!("{file}:{}: unknown line kind '{other}'", n + 1),
            };
            compare(n + 1, &output, &want);
        }
        assert_eq!(steps, 10_001, "{file}: the whole sweep");
        println!("{file}: {steps} steps match the Rust API (largest difference {worst:e})");
    }
}
