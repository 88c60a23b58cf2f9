"""Every shipped cell's FMU through fmpy: validation, variables sized from the cell, a
simulation against the Rust API's `guard::step_into` on the same inputs, FMU states (a PUMA
state is refused), and instantiation failing on missing or broken resources."""

import pathlib
import re
import shutil
import tempfile
import zipfile
from ctypes import byref

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from conftest import MEASURED, Reference, cell_cases, lagged_difference
from test_fmpy import ERROR, Slave

CASES = cell_cases()
JOINT = re.compile(r"^arm([12])\.(q|dq|dtau)\[(\d+)\]$")
BASE = [f"arm{a}.base.{c}" for a in (1, 2) for c in ("x", "y", "z", "roll", "pitch", "yaw")]


def joint_counts(reference):
    """Joints of arm 1 and arm 2, from the reference's input columns."""
    n = {1: 0, 2: 0}
    for name in reference.names:
        m = JOINT.match(name)
        if m and m.group(2) == "q":
            n[int(m.group(1))] = max(n[int(m.group(1))], int(m.group(3)))
    return n[1], n[2]


def inputs_of(reference):
    return [n for n in reference.names if JOINT.match(n) and JOINT.match(n).group(2) != "dtau"]


def compared_reals(reference):
    return [n for n in reference.names if n.startswith(("arm1.dtau", "arm2.dtau"))] + [
        "distance",
        "force",
    ]


def test_every_shipped_cell_has_an_fmu():
    assert CASES, "DAG_CELL_FMUS lists no cell FMU: `cargo xtask test` builds one per cells/*.toml"


@pytest.fixture(scope="module", params=CASES, ids=[pathlib.Path(f).stem for f, _ in CASES])
def cell(request):
    fmu, csv = request.param
    return fmu, Reference(csv)


def test_validate_fmu_finds_no_problems(cell):
    assert validate_fmu(cell[0]) == []


def test_variables_are_sized_from_the_cell(cell, fmu_path):
    fmu, reference = cell
    n1, n2 = joint_counts(reference)
    assert n1 > 0 and n2 > 0
    md = read_model_description(fmu)
    v = {x.name: x for x in md.modelVariables}
    assert len({x.valueReference for x in md.modelVariables}) == len(md.modelVariables)
    for arm, n in ((1, n1), (2, n2)):
        for j in range(1, n + 1):
            for q in ("q", "dq"):
                assert v[f"arm{arm}.{q}[{j}]"].causality == "input"
            assert v[f"arm{arm}.dtau[{j}]"].causality == "output"
        assert f"arm{arm}.q[{n + 1}]" not in v and f"arm{arm}.dtau[{n + 1}]" not in v
    for name in BASE:
        assert v[name].causality == "parameter" and v[name].variability == "fixed", name
    # Every scalar of the PUMA FMU is there with its type and causality (its yaw-only base
    # aside, which the full bases replace).
    puma = read_model_description(fmu_path)
    for p in puma.modelVariables:
        if JOINT.match(p.name) or p.name.startswith("arm2.base."):
            continue
        assert p.name in v, p.name
        assert (v[p.name].type, v[p.name].causality) == (p.type, p.causality), p.name
    assert md.guid != puma.guid
    identifier = md.coSimulation.modelIdentifier
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
    assert f"binaries/linux64/{identifier}.so" in names
    assert "resources/cell.toml" in names


def test_guids_differ_between_cells(fmu_path):
    guids = [read_model_description(f).guid for f, _ in CASES] + [read_model_description(fmu_path).guid]
    assert len(set(guids)) == len(guids)


def test_simulate_fmu_matches_the_rust_api(cell):
    fmu, reference = cell
    assert np.max(reference["force"]) > 0, "the reference trajectory must bring the guard into action"
    reals = compared_reals(reference)
    trace = simulate_fmu(
        fmu,
        start_time=0.0,
        stop_time=float(reference.time[-1]),
        step_size=reference.step,
        output_interval=reference.step,
        input=reference.input_signals(inputs_of(reference)),
        output=reals + ["link1", "link2"],
    )
    worst = max(lagged_difference(reference, trace[n], n) for n in reals)
    links = max(lagged_difference(reference, trace[n], n) for n in ("link1", "link2"))
    MEASURED[f"{pathlib.Path(fmu).stem}: fmpy vs Rust API, max |difference|"] = worst
    assert worst <= 1e-12
    assert links == 0


def sweep(s, reference, start, stop):
    """Samples start..stop of the reference through the slave; the outputs after each step."""
    inputs = [s.vr[n] for n in inputs_of(reference)]
    columns = [reference.names.index(n) for n in inputs_of(reference)]
    outputs = [s.vr[n] for n in compared_reals(reference)]
    trace = []
    for k in range(start, stop):
        s.fmu.setReal(inputs, [float(reference.data[k, c]) for c in columns])
        s.fmu.doStep(currentCommunicationPoint=float(reference.time[k]), communicationStepSize=reference.step)
        trace.append(s.fmu.getReal(outputs))
    return trace


def test_fmu_state_round_trips_and_a_puma_state_is_refused(cell, fmu_path):
    fmu, reference = cell
    # fmpy's logger proxy forwards to the slave that installed it last: finish with the PUMA
    # slave before the cell's is made.
    puma = Slave(fmu_path)
    try:
        puma.init()
        puma_state = puma.fmu.getFMUstate()
        puma_data = puma.fmu.serializeFMUstate(puma_state)
        puma.fmu.freeFMUstate(puma_state)
    finally:
        puma.close()
    s = Slave(fmu)
    try:
        s.init()
        sweep(s, reference, 0, 200)
        state = s.fmu.getFMUstate()
        ahead = sweep(s, reference, 200, 300)
        s.fmu.setFMUstate(state)
        assert sweep(s, reference, 200, 300) == ahead
        data = s.fmu.serializeFMUstate(state)
        s.fmu.freeFMUstate(state)
        restored = s.fmu.deSerializeFMUstate(data)
        s.fmu.setFMUstate(restored)
        assert sweep(s, reference, 200, 300) == ahead
        s.fmu.freeFMUstate(restored)
        assert len(data) != len(puma_data)
        s.refused(ERROR, "not a state of this FMU", s.fmu.deSerializeFMUstate, puma_data)
    finally:
        s.close()


def instantiate_in(directory, md):
    """fmi2Instantiate of the FMU unpacked in `directory`: (slave or None, logged messages)."""
    messages = []

    def log(env, name, status, category, message):
        messages.append(message.decode())

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
    addLoggerProxy(byref(callbacks))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=directory,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="cell",
    )
    try:
        fmu.instantiate(callbacks=callbacks)
    except Exception:
        return None, messages
    return fmu, messages


def test_missing_or_broken_resources_fail_instantiation_with_the_reason(cell):
    fmu, _ = cell
    md = read_model_description(fmu)
    directory = tempfile.mkdtemp()
    try:
        extract(fmu, directory)
        ok, _ = instantiate_in(directory, md)
        assert ok is not None, "the intact FMU instantiates"
        ok.freeInstance()
        cell_toml = pathlib.Path(directory, "resources", "cell.toml")
        text = cell_toml.read_text()
        cell_toml.unlink()
        slave, messages = instantiate_in(directory, md)
        assert slave is None
        assert any("cell.toml: no such file" in m for m in messages), messages
        cell_toml.write_text(text + "\n[this is not toml\n")
        slave, messages = instantiate_in(directory, md)
        assert slave is None
        assert any("cell.toml" in m and "cannot be read" in m for m in messages), messages
    finally:
        shutil.rmtree(directory, ignore_errors=True)
