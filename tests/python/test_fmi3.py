"""The FMI 3.0 FMUs through fmpy and fmi-sim: validation, scenario A (arrays in, arrays out)
against the Rust API and against the FMI 2.0 FMU bit for bit, every shipped cell's FMI 3.0 FMU
against its reference, a tunable gain retuned mid-run, and the low-level FMU3Slave API's error
paths.

`cargo xtask test` passes the FMUs in `DAG_FMU3` and `DAG_CELL_FMUS3` (one `FMU<TAB>CSV` line
per cell) and the pinned fmi-sim binary in `DAG_FMI_SIM`."""

import os
import pathlib
import shutil
import subprocess
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import (
    COMPARED_INTEGERS,
    COMPARED_REALS,
    MEASURED,
    ROOT,
    Reference,
    lagged_difference,
)

ARRAYS = ["arm1.q", "arm1.dq", "arm2.q", "arm2.dq"]


@pytest.fixture(scope="session")
def fmu3_path():
    path = pathlib.Path(os.environ.get("DAG_FMU3", ROOT / "fmu" / "DualArmGuard-fmi3.fmu"))
    assert path.is_file(), f"{path} is missing: run `cargo fmu`"
    return str(path)


def array_inputs(reference, dof):
    """The reference's scalar input columns as fmpy's structured input of the FMI 3.0 arrays."""
    dtype = [("time", np.float64)] + [(a, np.float64, (dof[int(a[3]) - 1],)) for a in ARRAYS]
    signals = np.zeros(len(reference.time), dtype=dtype)
    signals["time"] = reference.time
    for a in ARRAYS:
        n = dof[int(a[3]) - 1]
        signals[a] = np.stack([reference[f"{a}[{j}]"] for j in range(1, n + 1)], axis=1)
    return signals


def column(trace, name):
    """A scalar output's column, or element j of an array (`arm1.dtau[j]`, `pair[1].jd[j]`,
    1-based)."""
    if name.endswith("]"):
        array, j = name[:-1].rsplit("[", 1)
        return trace[array][:, int(j) - 1]
    return trace[name]


def array_of(name):
    """The FMI 3.0 variable an FMI 2.0 name belongs to (`pair[1].jd[3]` → `pair[1].jd`)."""
    return name.rsplit("[", 1)[0] if name.endswith("]") else name


def simulate3(fmu, reference, dof, outputs, **kw):
    arrays = sorted({array_of(n) for n in outputs})
    return simulate_fmu(
        fmu,
        start_time=0.0,
        stop_time=float(reference.time[-1]),
        step_size=reference.step,
        output_interval=reference.step,
        input=array_inputs(reference, dof),
        output=arrays,
        **kw,
    )


def test_validate_fmi3_fmu_finds_no_problems(fmu3_path):
    assert validate_fmu(fmu3_path) == []
    md = read_model_description(fmu3_path)
    assert md.fmiVersion == "3.0"
    q = next(v for v in md.modelVariables if v.name == "arm1.q")
    assert [d.start for d in q.dimensions] == ["6"] or [int(d.start) for d in q.dimensions] == [6]


def test_fmi3_matches_the_rust_api_and_the_fmi2_fmu_on_scenario_a(
    fmu3_path, reference, fmpy_trace
):
    trace = simulate3(fmu3_path, reference, (6, 6), COMPARED_REALS + COMPARED_INTEGERS)
    worst = max(lagged_difference(reference, column(trace, n), n) for n in COMPARED_REALS)
    links = max(lagged_difference(reference, trace[n], n) for n in COMPARED_INTEGERS)
    MEASURED["fmpy FMI 3.0 vs Rust API, max |difference| (torques, distance, force)"] = worst
    assert worst <= 1e-12
    assert links == 0
    # The same model on the same glue: the FMI 2.0 FMU's trace, bit for bit.
    for n in COMPARED_REALS + COMPARED_INTEGERS:
        a, b = np.asarray(column(trace, n)), np.asarray(fmpy_trace[n])
        assert a.shape == b.shape, n
        assert np.array_equal(a.view(np.uint64) if a.dtype == np.float64 else a,
                              b.view(np.uint64) if b.dtype == np.float64 else b), n


def cell_cases3():
    text = os.environ.get("DAG_CELL_FMUS3", "")
    return [tuple(line.split("\t")) for line in text.splitlines() if line.strip()]


@pytest.mark.parametrize("case", cell_cases3(), ids=lambda c: pathlib.Path(c[0]).stem)
def test_fmi3_cell_fmus_match_their_rust_api_reference(case):
    fmu, csv = case
    assert validate_fmu(fmu) == []
    reference = Reference(csv)
    md = read_model_description(fmu)
    size = {v.name: int(v.dimensions[0].start) for v in md.modelVariables if v.dimensions}
    dof = (size["arm1.q"], size["arm2.q"])
    names = [f"arm{a}.dtau[{j}]" for a in (1, 2) for j in range(1, dof[a - 1] + 1)]
    trace = simulate3(fmu, reference, dof, names + ["distance", "force"])
    worst = max(lagged_difference(reference, column(trace, n), n) for n in names + ["distance"])
    MEASURED[f"fmpy FMI 3.0 vs Rust API, {pathlib.Path(fmu).stem}"] = worst
    assert np.max(reference["force"]) > 0
    assert worst <= 1e-12


def test_a_tunable_gain_set_between_steps_acts_from_the_next_step(fmu3_path, reference):
    """fmpy's FMU3Slave: k1 and force_cap changed at 5.9 s (the arms in the guard's reach and
    soon in contact, where the force is force_cap) change the torques from the next step on."""
    dtau = 24
    md = read_model_description(fmu3_path)
    k1, cap = (next(v for v in md.modelVariables if v.name == n) for n in ("k1", "force_cap"))
    assert k1.variability == cap.variability == "tunable"

    def run(retune):
        s = Slave3(fmu3_path)
        out = []
        for k in range(len(reference.time)):
            t = float(reference.time[k])
            if retune and k == 3000:
                s.fmu.setFloat64([k1.valueReference, cap.valueReference], [60.0, 300.0])
            u = np.concatenate([[reference[f"{a}[{j}]"][k] for j in range(1, 7)] for a in ARRAYS])
            s.fmu.setFloat64([0, 6, 12, 18], list(u))
            s.fmu.doStep(t, reference.step)
            out.append(s.fmu.getFloat64([dtau], 6))
        s.close()
        return np.array(out)

    base, tuned = run(False), run(True)
    assert np.array_equal(base[:3000], tuned[:3000]), "nothing changes before the retune"
    assert not np.array_equal(base[3000:], tuned[3000:]), "the new k1 acts"


class Slave3:
    """An initialized FMU3Slave of the PUMA FMU, with a logger recording the messages."""

    def __init__(self, fmu_path):
        self.dir = tempfile.mkdtemp()
        extract(fmu_path, self.dir)
        self.md = read_model_description(fmu_path)
        self.messages = []
        self.fmu = FMU3Slave(
            guid=self.md.instantiationToken,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="guard3",
        )

        def log(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.fmu.instantiate(logMessage=log)
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_low_level_error_paths_raise_with_a_logged_reason(fmu3_path):
    s = Slave3(fmu3_path)
    with pytest.raises(Exception):
        s.fmu.getFloat64([1], 1)
    assert "unknown value reference 1" in s.messages[-1][2]
    s.fmu.reset()
    s.fmu.enterInitializationMode(startTime=0.0)
    s.fmu.exitInitializationMode()
    with pytest.raises(Exception):
        s.fmu.setFloat64([0], [0.0] * 5)
    assert "nValues = 5" in s.messages[-1][2]
    s.fmu.reset()
    s.fmu.enterInitializationMode(startTime=0.0)
    s.fmu.exitInitializationMode()
    with pytest.raises(Exception):
        s.fmu.setFloat64([0], [0.0, float("nan"), 0.0, 0.0, 0.0, 0.0])
    assert "arm1.q[2]" in s.messages[-1][2] and "not a finite number" in s.messages[-1][2]
    s.fmu.reset()
    s.fmu.freeInstance()
    shutil.rmtree(s.dir, ignore_errors=True)


def fmi_sim():
    path = os.environ.get("DAG_FMI_SIM")
    if not path:
        pytest.fail("DAG_FMI_SIM is not set: `cargo xtask test` passes the pinned fmi-sim")
    return path


def test_fmi_sim_simulates_the_fmi2_fmu_as_fmpy_does(fmu_path, tmp_path):
    """fmi-sim (crates.io, pinned) steps the FMI 2.0 FMU at its start inputs; its outputs equal
    fmpy's for the same experiment."""
    out = tmp_path / "fmi2.csv"
    run = subprocess.run(
        [fmi_sim(), "--model", fmu_path, "--output-file", str(out), "co-simulation",
         "--step", "0.001", "-f", "0.05"],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    got = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    want = simulate_fmu(fmu_path, stop_time=0.05, step_size=0.001, output_interval=0.001,
                        output=["distance", "force"])
    assert len(got) >= 2
    for name in ["distance", "force"]:
        assert np.array_equal(got[name], want[name][: len(got)]), name


def test_fmi_sim_reads_fmi3_arrays_one_value_each_which_the_fmu_refuses(fmu3_path):
    """fmi-sim 0.7.0 loads, instantiates and initializes the FMI 3.0 FMU, then records each
    output with nValues = 1, also the arrays (`arm1.dtau` holds 6 values): the FMU refuses that
    call with fmi3Error and the reason logged, as FMI 3.0 requires, and fmi-sim stops. (fmi-sim
    has no array support yet; fmpy and the fmi crate's import simulate the FMU.)"""
    run = subprocess.run(
        [fmi_sim(), "--model", fmu3_path, "co-simulation", "--step", "0.001", "-f", "0.05"],
        capture_output=True, text=True, timeout=300,
        # fmi-sim passes the FMU's log messages to its logger, shown at RUST_LOG=info.
        env={**os.environ, "RUST_BACKTRACE": "0", "RUST_LOG": "info"},
    )
    log = run.stdout + run.stderr
    assert "fmi3ExitInitializationMode" in log, log
    assert (
        "fmi3GetFloat64: nValues = 1 but the 1 value reference(s) given name 6 values" in log
    ), log
    assert run.returncode != 0
