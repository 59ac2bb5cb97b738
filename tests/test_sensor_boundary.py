"""The controller's sensor boundary: no value on any channel of the encoders, the F/T sensor or
the radars poisons a block's state or reaches the actuation.

The controller alone (``build_controller``) replays 0.1 s of the sensor streams recorded
from the paper's closed loop in contact (from t = 2.0 s), with each bad value -- NaN, +inf,
-inf, 1e308 (a driver's "max range" sentinel), -0.0, a denormal (5e-324) -- put in one
channel or in all channels of one sensor, for one sample or for ten. Against the same replay
with nothing put in, every period: the actuation is finite and within the joints' effort
limits; at the end every block's discrete state is finite wherever the clean replay's is;
and the run either rode the bad samples through (no trip) or the supervisor tripped on a
cause of that sensor. -0.0 and denormals are values like any other: never a trip.
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import InitializeParams, Simulator

from grinding.model.robot import joint_limits
from grinding.model.operating_point import operating_point
from grinding.scenario import Scenario
from grinding.simulate import advance, make_simulator
from grinding.systems.safety.supervisor import CAUSES

T_START, PERIODS, AT = 2.0, 100, 10
"""s: the replay's start (in contact, sliding); periods replayed; the period of the first
bad sample."""
BAD = {"nan": math.nan, "+inf": math.inf, "-inf": -math.inf, "1e308": 1e308, "-0.0": -0.0,
       "denormal": 5e-324}
HARMLESS = ("-0.0", "denormal")
SENSOR_CAUSES = {"measured_state": ("encoders_nonfinite", "encoders_frozen"),
                 "wrench": ("ft_nonfinite", "ft_frozen"),
                 "ranges": ("radars_dark", "blind_hold")}


@pytest.fixture(scope="module")
def recorded():
    """(op, the controller's context at T_START, the controller's inputs per period)."""
    op = operating_point(Scenario())
    built, simulator = make_simulator(op)
    assert advance(simulator, T_START) is None
    controller = built.diagram.GetSubsystemByName("controller")
    root = simulator.get_context()
    sub = controller.GetMyContextFromRoot(root)
    start = controller.CreateDefaultContext()
    start.SetTimeStateAndParametersFrom(sub)
    h = op.scenario.controller.control_period
    names = [controller.get_input_port(i).get_name() for i in range(controller.num_input_ports())]
    streams = []
    for k in range(PERIODS):
        streams.append({n: np.array(controller.GetInputPort(n).Eval(sub)) for n in names})
        simulator.AdvanceTo(T_START + (k + 1) * h)
    return op, controller, start, streams


def _replay(recorded, channel=None, value=None, which=slice(None), samples=1):
    """(actuation per period, the blocks' discrete states at the end, the supervisor's
    cause) of the replay, ``value`` put in ``channel``'s entries ``which`` for ``samples``
    periods from AT."""
    op, controller, start, streams = recorded
    context = controller.CreateDefaultContext()
    context.SetTimeStateAndParametersFrom(start)
    simulator = Simulator(controller, context)
    h = op.scenario.controller.control_period
    actuation = []
    for k, inputs in enumerate(streams):
        for name, reading in inputs.items():
            reading = reading.copy()
            if name == channel and AT <= k < AT + samples:
                reading[which] = value
            controller.GetInputPort(name).FixValue(context, reading)
        if k == 0:
            simulator.Initialize()
        simulator.AdvanceTo(T_START + k * h + h / 2)
        actuation.append(np.array(controller.GetOutputPort("actuation").Eval(context)))
    states = {}
    for block in controller.GetSystems():
        state = controller.GetSubsystemContext(block, context).get_discrete_state()
        for group in range(state.num_groups()):
            states[block.get_name(), group] = np.array(state.get_vector(group).value())
    supervisor = controller.GetSubsystemByName("supervisor")
    cause = int(supervisor.GetOutputPort("status").Eval(
        controller.GetSubsystemContext(supervisor, context))[0])
    return np.array(actuation), states, (CAUSES[cause - 1] if cause else None)


@pytest.fixture(scope="module")
def clean(recorded):
    return _replay(recorded)


def test_the_clean_replay_holds_the_contact(recorded, clean):
    actuation, states, cause = clean
    assert cause is None and np.all(np.isfinite(actuation))


@pytest.mark.parametrize("samples", [1, 10])
@pytest.mark.parametrize("which", ["one", "all"])
@pytest.mark.parametrize("bad", list(BAD))
@pytest.mark.parametrize("channel", list(SENSOR_CAUSES))
def test_a_bad_value_never_poisons_a_state_or_the_actuation(recorded, clean, channel, bad,
                                                           which, samples):
    op = recorded[0]
    effort = joint_limits(op.model)["effort"]
    actuation, states, cause = _replay(recorded, channel, BAD[bad],
                                       0 if which == "one" else slice(None), samples)
    assert np.all(np.isfinite(actuation)), "a bad sample reached the actuation"
    assert np.all(np.abs(actuation) <= effort * (1 + 1e-9)), "beyond the effort limits"
    poisoned = [key for key, x in states.items()
                if np.any(~np.isfinite(x) & np.isfinite(clean[1][key]))]
    assert not poisoned, f"non-finite state in {poisoned}"
    if bad in HARMLESS:
        assert cause is None, f"{bad} is a value like any other: tripped {cause}"
    else:
        assert cause in (None, *SENSOR_CAUSES[channel]), cause


# --- each block alone -----------------------------------------------------------------------
# Each block of the controller, in its state of the replay's first period, alone, with one of
# its vector inputs replaced whole by a bad value for one period and then given its clean
# inputs again: its outputs evaluate without an error and, RECOVER periods later, every state
# entry is finite that is finite when the block runs clean (a NaN a block keeps on purpose for
# a while, "not yet in contact", is not poison; one that stays is). A block does not count on
# the blocks before it for this (the gate, the tare, the switches).
RECOVER = 50
"""Control periods of clean inputs after the bad one (five of the radars' samples)."""


def _discrete(context):
    """Every discrete state group of a leaf context, end to end."""
    state = context.get_discrete_state()
    return np.concatenate([np.array(state.get_vector(g).value())
                           for g in range(state.num_groups())] or [np.zeros(0)])


def _run_alone(block, sub, clean, h, bad_port=None, bad_value=None):
    """The block's own context from ``sub``, run RECOVER + 1 periods from T_START with its
    ``clean`` inputs fixed (``bad_port`` replaced whole by ``bad_value`` in the first);
    returns its discrete state at the end."""
    own = block.CreateDefaultContext()
    own.SetTimeStateAndParametersFrom(sub)
    simulator = Simulator(block, own)
    params = InitializeParams()
    params.suppress_initialization_events = True
    for k in range(RECOVER + 1):
        for port, value in clean.items():
            if port == bad_port and k == 0:
                value = np.full(block.get_input_port(port).size(), bad_value)
            block.get_input_port(port).FixValue(own, value)
        for i in range(block.num_output_ports()):
            block.get_output_port(i).EvalAbstract(own)
        if k == 0:
            simulator.Initialize(params)
        simulator.AdvanceTo(T_START + k * h + h / 2)
    return _discrete(own)


def _block_names():
    from grinding.diagram.controller import build_controller
    return sorted(s.get_name() for s in build_controller(Scenario()).GetSystems()
                  if any(s.get_input_port(i).get_data_type().name == "kVectorValued"
                         for i in range(s.num_input_ports())))


@pytest.mark.parametrize("name", _block_names())
def test_a_bad_input_never_poisons_a_blocks_state(recorded, name):
    op, controller, start, streams = recorded
    h = op.scenario.controller.control_period
    context = controller.CreateDefaultContext()
    context.SetTimeStateAndParametersFrom(start)
    for port_name, reading in streams[0].items():
        controller.GetInputPort(port_name).FixValue(context, reading)
    block = controller.GetSubsystemByName(name)
    sub = controller.GetSubsystemContext(block, context)
    clean = {i: block.get_input_port(i).EvalAbstract(sub).Clone()
             for i in range(block.num_input_ports())}
    finite = np.isfinite(_run_alone(block, sub, clean, h))
    poisoned = [f"{block.get_input_port(i).get_name()} = {bad}"
                for i in clean if block.get_input_port(i).get_data_type().name == "kVectorValued"
                for bad, value in BAD.items()
                if np.any(finite & ~np.isfinite(_run_alone(block, sub, clean, h, i, value)))]
    assert not poisoned, f"{name}: non-finite state {RECOVER} periods after {poisoned}"
