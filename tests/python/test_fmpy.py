"""The FMU through fmpy: validation, scenario A against the Rust API, and the low-level
FMU2Slave API's error paths (each returns the documented status with a log message)."""

import math
from ctypes import byref
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from conftest import COMPARED_INTEGERS, COMPARED_REALS, MEASURED, lagged_difference

OK, DISCARD, ERROR = 0, 2, 3


def test_validate_fmu_finds_no_problems(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_simulate_fmu_matches_the_rust_api_on_scenario_a(fmpy_trace, reference):
    assert np.max(reference["force"]) > 0, "scenario A must bring the guard into action"
    worst = max(lagged_difference(reference, fmpy_trace[n], n) for n in COMPARED_REALS)
    links = max(lagged_difference(reference, fmpy_trace[n], n) for n in COMPARED_INTEGERS)
    MEASURED["fmpy vs Rust API, max |difference| (torques, distance, force)"] = worst
    assert worst <= 1e-12
    assert links == 0


# ---------------------------------------------------------------------------------------------
# Low-level API
# ---------------------------------------------------------------------------------------------


class Slave:
    """An FMU2Slave with a logger that records (status, category, message)."""

    def __init__(self, fmu_path, logging_on=False):
        self.dir = tempfile.mkdtemp()
        extract(fmu_path, self.dir)
        self.md = read_model_description(fmu_path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def log(env, name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
        # fmpy's proxy formats the variadic "%s" message before it reaches Python.
        addLoggerProxy(byref(self.callbacks))
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="guard",
        )
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def init(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def refused(self, status, needle, call, *args):
        """`call(*args)` fails with `status` and logs a message containing `needle`."""
        with pytest.raises(FMICallException) as e:
            call(*args)
        assert e.value.status == status
        assert self.messages, "a log message"
        s, _, msg = self.messages[-1]
        assert s == status and needle in msg, msg

    def close(self):
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def slave(fmu_path):
    s = Slave(fmu_path)
    yield s
    s.close()


def sweep(s, reference, start, stop):
    """Scenario A's samples start..stop through the slave; the outputs after each step."""
    inputs = [s.vr[n] for n in reference.names[1:25]]
    outputs = [s.vr[n] for n in COMPARED_REALS]
    h = reference.step
    trace = []
    for k in range(start, stop):
        s.fmu.setReal(inputs, list(reference.data[k, 1:25]))
        s.fmu.doStep(currentCommunicationPoint=float(reference.time[k]), communicationStepSize=h)
        trace.append(s.fmu.getReal(outputs))
    return trace


def test_wrong_value_reference_is_an_error_with_a_log_message(slave):
    slave.init()
    slave.refused(ERROR, "unknown value reference 999", slave.fmu.getReal, [999])
    slave.fmu.reset()
    slave.init()
    slave.refused(ERROR, "distance of type Real, not Integer", slave.fmu.getInteger, [slave.vr["distance"]])


def test_wrong_call_order_is_an_illegal_call_sequence(slave):
    slave.refused(ERROR, "fmi2DoStep: illegal call sequence", slave.fmu.doStep, 0.0, 1e-3)
    slave.init()  # the refused call left the instance as it was
    slave.refused(ERROR, "fmi2EnterInitializationMode: illegal call sequence", slave.fmu.enterInitializationMode)


def test_nan_input_is_an_error_naming_the_variable_and_outputs_stay_valid(slave, reference):
    slave.init()
    sweep(slave, reference, 0, 10)
    out = [slave.vr[n] for n in COMPARED_REALS]
    before = slave.fmu.getReal(out)
    slave.refused(ERROR, "arm2.dq[3]", slave.fmu.setReal, [slave.vr["arm2.dq[3]"]], [math.nan])
    assert slave.fmu.getReal(out) == before
    assert all(math.isfinite(x) for x in before)


def test_reset_and_reinitialise_reproduce_the_run(slave, reference):
    slave.init()
    first = sweep(slave, reference, 0, 3000)
    slave.fmu.reset()
    slave.init()
    assert sweep(slave, reference, 0, 3000) == first


def test_fmu_state_round_trips_in_memory_and_serialized(slave, reference):
    slave.init()
    sweep(slave, reference, 0, 2500)
    state = slave.fmu.getFMUstate()
    ahead = sweep(slave, reference, 2500, 3500)
    slave.fmu.setFMUstate(state)
    assert sweep(slave, reference, 2500, 3500) == ahead
    data = slave.fmu.serializeFMUstate(state)
    slave.fmu.freeFMUstate(state)
    sweep(slave, reference, 3500, 3600)
    restored = slave.fmu.deSerializeFMUstate(data)
    slave.fmu.setFMUstate(restored)
    assert sweep(slave, reference, 2500, 3500) == ahead
    slave.fmu.freeFMUstate(restored)
    corrupt = bytes(data[:-1])
    slave.refused(ERROR, "size", slave.fmu.deSerializeFMUstate, corrupt)


def test_status_queries_discard_with_a_log_message(fmu_path):
    s = Slave(fmu_path, logging_on=True)
    try:
        s.init()
        s.refused(DISCARD, "not available", s.fmu.getStatus, 0)
        s.fmu.doStep(0.0, 0.5)  # a discard leaves the instance usable
        assert s.fmu.getRealStatus(2) == 0.5  # fmi2LastSuccessfulTime
    finally:
        s.close()
