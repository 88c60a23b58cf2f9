//! The FMU's `pair[k]` output slots (`cargo fmu --pairs K`): the Rust API's closest pairs, bit
//! for bit, whatever `K`, whenever they are read, and across saved states.

use super::functions::*;
use super::types::*;
use super::variables::{vr, Table, DEFAULT_FMU_PAIRS, MAX_FMU_PAIRS};
use crate::guard::pairs::closest_pairs;
use crate::guard::{self, Data, GuardConfig, Model};
use crate::testkit::{scenario_a, slices, Fmu, Sample};

/// The integer outputs of the slots: `pair_count`, then each slot's `link1`, `link2`.
fn pair_ints(fmu: &Fmu, table: &Table) -> Vec<i32> {
    let l = table.pairs().expect("slots");
    let mut vrs = vec![l.count as u32];
    for i in 0..l.k {
        let at = (l.first + i * l.stride + 11 + l.width) as u32;
        vrs.extend([at, at + 1]);
    }
    let mut out = vec![-1; vrs.len()];
    fmu.get_integer(&vrs, &mut out).unwrap();
    out
}

/// The Rust API's [`pair_ints`] after a step on `data`.
fn rust_pair_ints(model: &Model, data: &mut Data, k: usize) -> Vec<i32> {
    let ranked = closest_pairs(model, data, k).unwrap();
    let mut v = vec![ranked.len() as i32];
    for i in 0..k {
        v.extend(
            ranked
                .pairs()
                .get(i)
                .map_or([0, 0], |p| [p.link1.into(), p.link2.into()]),
        );
    }
    v
}

#[test]
fn the_slots_are_the_rust_apis_closest_pairs_for_any_k_read_or_not() {
    let dt = 5e-3;
    for k in [1, DEFAULT_FMU_PAIRS, 9, MAX_FMU_PAIRS] {
        let table = Table::puma_with_pairs(k).unwrap();
        assert_eq!(table.pair_slots(), k);
        let fmu = Fmu::puma_of("pairs", &table).unwrap();
        let model = Model::new(GuardConfig::default()).unwrap();
        let mut data = Data::new(&model);
        let (mut several, mut empty) = (false, false);
        for s in 0..=2000 {
            let t = s as f64 * dt;
            let u = scenario_a::inputs(t);
            fmu.set_inputs(&u).unwrap();
            fmu.do_step(t, dt).unwrap();
            let o = guard::step(&model, &mut data, dt, &u[0], &u[1], &u[2], &u[3]).unwrap();
            // Ranked when read: on every third step only, so that most steps leave them stale.
            if s % 3 != 0 {
                continue;
            }
            let want =
                Sample::of_step(slices(&u), &o).real_outputs_after(&table, &model, &mut data);
            assert_eq!(fmu.outputs().unwrap(), want.unwrap(), "k = {k}, t = {t}");
            let ints = pair_ints(&fmu, &table);
            assert_eq!(
                ints,
                rust_pair_ints(&model, &mut data, k),
                "k = {k}, t = {t}"
            );
            several |= ints[0] > 1;
            empty |= (ints[0] as usize) < k;
        }
        assert!(
            several || k == 1,
            "k = {k}: scenario A brings several pairs within d0"
        );
        assert!(
            empty || k < MAX_FMU_PAIRS,
            "k = {k}: some sample leaves slots empty"
        );
    }
}

#[test]
fn without_slots_the_table_is_the_one_before_them() {
    let table = Table::puma_with_pairs(0).unwrap();
    assert!(table.pairs().is_none());
    assert_eq!(table.variable_count(), super::variables::VARIABLE_COUNT);
    let fmu = Fmu::puma_of("no-pairs", &table).unwrap();
    let mut y = [0.0];
    assert!(fmu.get_real(&[vr::PAIR_FIRST], &mut y).is_err());
    // A GUID of no K is refused.
    let mut other = Table::puma().guid().to_string();
    other.replace_range(
        1..2,
        if other.as_bytes()[1] == b'0' {
            "1"
        } else {
            "0"
        },
    );
    assert!(crate::testkit::instantiate("x", &other).is_null());
}

#[test]
fn a_saved_state_holds_its_steps_pairs_even_if_unread() {
    let dt = 5e-3;
    let table = Table::puma();
    let fmu = Fmu::puma("state").unwrap();
    let model = Model::new(GuardConfig::default()).unwrap();
    let mut data = Data::new(&model);
    let mut at_save = Vec::new();
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    for s in 0..1300 {
        let t = s as f64 * dt;
        let u = scenario_a::inputs(t);
        fmu.set_inputs(&u).unwrap();
        fmu.do_step(t, dt).unwrap();
        let o = guard::step(&model, &mut data, dt, &u[0], &u[1], &u[2], &u[3]).unwrap();
        if s == 1200 {
            // Saved without reading the slots first.
            let c = fmu.component();
            assert_eq!(
                unsafe { fmi2GetFMUstate(c, &mut state) },
                fmi2Status::fmi2OK
            );
            let want =
                Sample::of_step(slices(&u), &o).real_outputs_after(&table, &model, &mut data);
            at_save = want.unwrap();
            assert!(
                rust_pair_ints(&model, &mut data, 4)[0] > 1,
                "several pairs at 6 s"
            );
        }
    }
    let c = fmu.component();
    assert_ne!(fmu.outputs().unwrap(), at_save);
    assert_eq!(unsafe { fmi2SetFMUstate(c, state) }, fmi2Status::fmi2OK);
    assert_eq!(fmu.outputs().unwrap(), at_save, "restored");
    // Serialized into a fresh instance, whose guard has no search to rank from.
    let mut size = 0usize;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c, state, &mut size) },
        fmi2Status::fmi2OK
    );
    let mut bytes = vec![0i8; size];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size) },
        fmi2Status::fmi2OK
    );
    let other = Fmu::puma("other").unwrap();
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    let oc = other.component();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(oc, bytes.as_ptr(), size, &mut restored) },
        fmi2Status::fmi2OK
    );
    assert_eq!(unsafe { fmi2SetFMUstate(oc, restored) }, fmi2Status::fmi2OK);
    assert_eq!(other.outputs().unwrap(), at_save, "deserialized");
    unsafe {
        fmi2FreeFMUstate(c, &mut state);
        fmi2FreeFMUstate(oc, &mut restored);
    }
}
