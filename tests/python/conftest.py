"""Shared fixtures: the packaged FMU and the Rust-API reference trace of scenario A.

`cargo xtask test` (through `fmu::test`) builds both and passes their paths in `DAG_FMU` and
`DAG_SCENARIO_A`; the reference CSV has one row per guard sample, columns named as the FMU's
variables (inputs at that sample, then the Rust API's outputs for them). It also builds every
shipped cell's FMU with a reference trace of its own, listed in `DAG_CELL_FMUS` (one
`FMU<TAB>CSV` line per cell).
"""

import os
import pathlib

import numpy as np
import pytest
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Outputs compared between masters and the Rust API: the torque corrections, the distance,
# the repulsion force and the link pair.
TORQUES = [f"arm{a}.dtau[{j}]" for a in (1, 2) for j in range(1, 7)]
# The first and the last of the default FMU's 4 closest-pair slots (a slot is often empty).
PAIRS = [f"pair[{k}].{f}" for k in (1, 4) for f in ("distance", "signed_distance")] + [
    f"pair[{k}].{f}[{i}]" for k in (1, 4) for f, n in (("normal", 3), ("jd", 12))
    for i in range(1, n + 1)
]
COMPARED_REALS = TORQUES + ["distance", "force"] + PAIRS
COMPARED_INTEGERS = ["link1", "link2", "pair_count", "pair[1].link1", "pair[4].link2"]
INPUTS = [f"arm{a}.{q}[{j}]" for a in (1, 2) for q in ("q", "dq") for j in range(1, 7)]

# What the tests measured, printed in pytest's summary (maximum trace differences).
MEASURED = {}


def pytest_terminal_summary(terminalreporter):
    if MEASURED:
        terminalreporter.section("measured")
        for k, v in MEASURED.items():
            terminalreporter.write_line(f"{k}: {v}")


class Reference:
    """The Rust API's scenario-A trace."""

    def __init__(self, path):
        with open(path) as f:
            self.names = f.readline().strip().split(",")
        self.data = np.loadtxt(path, delimiter=",", skiprows=1)
        self.time = self.data[:, 0]

    def __getitem__(self, name):
        return self.data[:, self.names.index(name)]

    @property
    def step(self):
        return float(self.time[1] - self.time[0])

    def input_signals(self, names=INPUTS):
        """The inputs `names` as fmpy's structured input array."""
        dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
        signals = np.zeros(len(self.time), dtype=dtype)
        signals["time"] = self.time
        for n in names:
            signals[n] = self[n]
        return signals


def cell_cases():
    """(FMU path, reference CSV path) of every cell FMU `cargo xtask test` built."""
    text = os.environ.get("DAG_CELL_FMUS", "")
    return [tuple(line.split("\t")) for line in text.splitlines() if line.strip()]


@pytest.fixture(scope="session")
def fmu_path():
    path = pathlib.Path(os.environ.get("DAG_FMU", ROOT / "fmu" / "DualArmGuard.fmu"))
    assert path.is_file(), f"{path} is missing: run `cargo fmu`"
    return str(path)


@pytest.fixture(scope="session")
def reference():
    path = os.environ.get("DAG_SCENARIO_A", ROOT / "target" / "fmu-test" / "scenario_a.csv")
    assert pathlib.Path(path).is_file(), (
        f"{path} is missing: `cargo xtask test` writes the Rust-API reference trace there "
        "(DAG_SCENARIO_A overrides the path)"
    )
    return Reference(path)


@pytest.fixture(scope="session")
def fmpy_trace(fmu_path, reference):
    """fmpy's simulate_fmu over scenario A at the reference's sample period."""
    return simulate_fmu(
        fmu_path,
        start_time=0.0,
        stop_time=float(reference.time[-1]),
        step_size=reference.step,
        output_interval=reference.step,
        input=reference.input_signals(),
        output=COMPARED_REALS + COMPARED_INTEGERS,
    )


def lagged_difference(reference, values, name):
    """Largest |FMU − Rust| for one output of a master's trace, one row per communication
    point from t = 0: row 0 is the initialization output (the response to the start inputs,
    as the first sample), and row k + 1, read after doStep(t_k, h), is sample k."""
    ref = reference[name]
    got = np.asarray(values, dtype=np.float64)
    n = min(len(got) - 1, len(ref))
    assert n >= len(ref) - 1, f"{name}: {len(got)} rows for {len(ref)} samples"
    initial = abs(got[0] - ref[0])
    stepped = np.max(np.abs(got[1 : 1 + n] - ref[:n]))
    return max(initial, stepped)
