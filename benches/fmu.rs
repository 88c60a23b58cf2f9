//! The FMU's overhead: one sample through the FMI 2.0 C symbols (`fmi2SetReal` of the 24
//! inputs, `fmi2DoStep`, `fmi2GetReal` of the 20 Real outputs) against `guard::step` on the
//! same inputs, over scenario A's sweep; and the same reading the 4 closest-pair slots too
//! (their 92 Reals and 9 Integers) against `guard::step` + `closest_pairs(4)`.

mod common;

use common::scenario_a_configs;
use criterion::{criterion_group, criterion_main, Criterion};
use dual_arm_guard::fmi2::functions::{
    fmi2DoStep, fmi2FreeInstance, fmi2GetInteger, fmi2GetReal, fmi2SetReal,
};
use dual_arm_guard::fmi2::types::{fmi2Component, FMI2_FALSE};
use dual_arm_guard::fmi2::variables::{Kind, Table, DEFAULT_CONFIG};
use dual_arm_guard::guard::pairs::closest_pairs;
use dual_arm_guard::guard::{self, Data, Model};
use dual_arm_guard::testkit::{Fmu, Sample};
use std::hint::black_box;

const H: f64 = 1e-3;
const DQ1: [f64; 6] = [0.26, 0.0, 0.0, 0.0, 0.0, 0.0];
const DQ2: [f64; 6] = [0.0; 6];

/// The FMU's inputs (value references 0..24: arm1.q, arm1.dq, arm2.q, arm2.dq) per sample.
fn inputs() -> Vec<[f64; 24]> {
    scenario_a_configs()
        .iter()
        .map(|(q1, q2)| {
            let mut u = [0.0; 24];
            u[0..6].copy_from_slice(q1);
            u[6..12].copy_from_slice(&DQ1);
            u[12..18].copy_from_slice(q2);
            u[18..24].copy_from_slice(&DQ2);
            u
        })
        .collect()
}

/// An initialised co-simulation instance (no logger: the sample path logs nothing then), freed
/// by the caller.
fn instance() -> fmi2Component {
    Fmu::puma("bench")
        .expect("an instance of the PUMA FMU")
        .into_raw()
}

fn fmu(c: &mut Criterion) {
    let u = inputs();
    let n = u.len();
    let in_vr: [u32; 24] = std::array::from_fn(|i| i as u32);
    let out_vr: [u32; 20] = std::array::from_fn(|i| 24 + i as u32);

    let model = Model::new(DEFAULT_CONFIG).expect("the FMU's default model");
    // Both paths must compute the same thing before their times are compared: every Real
    // output, bit for bit.
    {
        let fmu = Fmu::puma("bench-check").expect("an instance of the PUMA FMU");
        let table = Table::puma();
        let mut data = Data::new(&model);
        let mut y = vec![0.0; fmu.real_output_vrs().len()];
        for (k, x) in u.iter().enumerate() {
            let q = [&x[0..6], &x[6..12], &x[12..18], &x[18..24]];
            fmu.sample_into(k as f64 * H, H, &q, &mut y)
                .unwrap_or_else(|e| panic!("sample {k}: {e}"));
            let o = guard::step(&model, &mut data, H, q[0], q[1], q[2], q[3]).unwrap();
            let want = Sample::of_step(q, &o)
                .real_outputs_after(&table, &model, &mut data)
                .unwrap();
            assert!(
                y.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
                "sample {k}: the FMU's {y:?}, the Rust API's {want:?}"
            );
        }
    }

    let mut g = c.benchmark_group("fmu");
    let mut data = Data::new(&model);
    let mut i = 0;
    g.bench_function("rust_step", |b| {
        b.iter(|| {
            let x = &u[i % n];
            i += 1;
            black_box(guard::step(
                &model,
                &mut data,
                H,
                black_box(&x[0..6]),
                &x[6..12],
                &x[12..18],
                &x[18..24],
            ))
        })
    });
    let inst = instance();
    let mut y = [0.0; 20];
    let mut i = 0usize;
    g.bench_function("do_step", |b| {
        b.iter(|| {
            let x = &u[i % n];
            // SAFETY: `inst` is live; the arrays hold as many elements as passed.
            let s = unsafe {
                fmi2SetReal(inst, in_vr.as_ptr(), 24, black_box(x.as_ptr()));
                let s = fmi2DoStep(inst, i as f64 * H, H, FMI2_FALSE);
                fmi2GetReal(inst, out_vr.as_ptr(), 20, y.as_mut_ptr());
                s
            };
            i += 1;
            black_box((s, y[12]))
        })
    });
    g.finish();

    // Paired rounds: a pass of the sweep through each path back to back, so load changes on
    // the shared machine hit both alike; the overhead is the median of the per-round
    // differences (written to custom/fmu_overhead.json for the report).
    let rounds = 150;
    let mut diffs = Vec::with_capacity(rounds);
    let (mut rust_ns, mut fmu_ns) = (Vec::with_capacity(rounds), Vec::with_capacity(rounds));
    let mut pair_diffs = Vec::with_capacity(rounds);
    let (mut rust_pairs_ns, mut fmu_pairs_ns) =
        (Vec::with_capacity(rounds), Vec::with_capacity(rounds));
    let table = Table::puma();
    let (pair_vr, pair_int_vr): (Vec<u32>, Vec<u32>) = {
        let first = table.pairs().expect("the default FMU has pair slots").count as u32;
        let slots = table.variables().iter().filter(|v| v.vr >= first);
        let of = |k| {
            slots
                .clone()
                .filter(move |v| v.signal.kind == k)
                .map(|v| v.vr)
        };
        (of(Kind::Real).collect(), of(Kind::Integer).collect())
    };
    let (mut py, mut pi) = (vec![0.0; pair_vr.len()], vec![0; pair_int_vr.len()]);
    for _ in 0..rounds {
        let t = std::time::Instant::now();
        for x in &u {
            black_box(
                guard::step(
                    &model,
                    &mut data,
                    H,
                    &x[0..6],
                    &x[6..12],
                    &x[12..18],
                    &x[18..24],
                )
                .unwrap(),
            );
        }
        let r = t.elapsed().as_nanos() as f64 / n as f64;
        let t = std::time::Instant::now();
        for x in &u {
            // SAFETY: as above.
            unsafe {
                fmi2SetReal(inst, in_vr.as_ptr(), 24, x.as_ptr());
                black_box(fmi2DoStep(inst, i as f64 * H, H, FMI2_FALSE));
                fmi2GetReal(inst, out_vr.as_ptr(), 20, y.as_mut_ptr());
            }
            i += 1;
        }
        let f = t.elapsed().as_nanos() as f64 / n as f64;
        rust_ns.push(r);
        fmu_ns.push(f);
        diffs.push(f - r);
        // With the pair slots: the Rust API ranks them after its step, the FMU when they are
        // read.
        let t = std::time::Instant::now();
        for x in &u {
            black_box(
                guard::step(
                    &model,
                    &mut data,
                    H,
                    &x[0..6],
                    &x[6..12],
                    &x[12..18],
                    &x[18..24],
                )
                .unwrap(),
            );
            black_box(closest_pairs(&model, &mut data, 4).unwrap().len());
        }
        let r = t.elapsed().as_nanos() as f64 / n as f64;
        let t = std::time::Instant::now();
        for x in &u {
            // SAFETY: as above.
            unsafe {
                fmi2SetReal(inst, in_vr.as_ptr(), 24, x.as_ptr());
                black_box(fmi2DoStep(inst, i as f64 * H, H, FMI2_FALSE));
                fmi2GetReal(inst, out_vr.as_ptr(), 20, y.as_mut_ptr());
                fmi2GetReal(inst, pair_vr.as_ptr(), pair_vr.len(), py.as_mut_ptr());
                fmi2GetInteger(
                    inst,
                    pair_int_vr.as_ptr(),
                    pair_int_vr.len(),
                    pi.as_mut_ptr(),
                );
            }
            i += 1;
        }
        let f = t.elapsed().as_nanos() as f64 / n as f64;
        rust_pairs_ns.push(r);
        fmu_pairs_ns.push(f);
        pair_diffs.push(f - r);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let json = format!(
        "{{\"rounds\": {rounds}, \"rust_step_ns\": {:.1}, \"fmu_sample_ns\": {:.1}, \
         \"overhead_ns\": {:.1}, \"rust_step_pairs_ns\": {:.1}, \"fmu_sample_pairs_ns\": {:.1}, \
         \"pairs_overhead_ns\": {:.1}}}\n",
        median(&mut rust_ns),
        median(&mut fmu_ns),
        median(&mut diffs),
        median(&mut rust_pairs_ns),
        median(&mut fmu_pairs_ns),
        median(&mut pair_diffs)
    );
    eprintln!("fmu paired rounds: {json}");
    let path = common::custom_output_dir().join("fmu_overhead.json");
    std::fs::write(&path, json).expect("write fmu overhead");
    // SAFETY: live instance, not used afterwards.
    unsafe { fmi2FreeInstance(inst) };
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = fmu
}
criterion_main!(benches);
