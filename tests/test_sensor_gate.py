"""SensorGate: each reading against its range, by hand.

Two joints (measured_state = [q1, q2, v1, v2]) within 10 rad and 3141.6 rad/s; the F/T
within [20, 20, 20, 900, 500, 500] N m and N; the radars' returns in [1 mm, 1 m].
"""

import math

import numpy as np
import pytest

from grinding.systems.safety.sensor_gate import SensorGate

NAN, INF = math.nan, math.inf
WRENCH_RANGE = [20.0, 20.0, 20.0, 900.0, 500.0, 500.0]


@pytest.fixture
def gate():
    system = SensorGate(2, position_range=10.0, velocity_range=math.pi / 1e-3,
                        wrench_range=WRENCH_RANGE, min_range=1e-3, max_range=1.0)
    context = system.CreateDefaultContext()
    system.GetInputPort("measured_state").FixValue(context, [0.1, -0.2, 0.3, -0.4])
    system.GetInputPort("wrench").FixValue(context, [0.5, 1.0, -1.5, 90.0, 2.0, -3.0])
    system.GetInputPort("ranges").FixValue(context, [0.05, 0.06, 0.07, 0.08])
    return system, context


def _out(system, context, name, value=None):
    if value is not None:
        system.GetInputPort(name).FixValue(context, value)
    return np.array(system.GetOutputPort(name).Eval(context))


def test_readings_within_their_ranges_pass_bit_for_bit(gate):
    system, context = gate
    edge = [10.0, -10.0, math.pi / 1e-3, -0.0]  # the encoders' range is inclusive
    assert _out(system, context, "measured_state", edge).tolist() == edge
    assert math.copysign(1, _out(system, context, "measured_state")[3]) == -1  # -0.0 stays
    wrench = [19.999, -5e-324, 0.0, -899.9, 499.9, -0.0]
    assert _out(system, context, "wrench", wrench).tolist() == wrench
    ranges = [1e-3, 1.0, 0.5, 5e-2]
    assert _out(system, context, "ranges", ranges).tolist() == ranges


@pytest.mark.parametrize("bad", [NAN, INF, -INF, 1e308, 10.0 + 1e-9])
def test_an_encoder_out_of_range_is_no_reading(gate, bad):
    system, context = gate
    out = _out(system, context, "measured_state", [0.1, bad, 0.3, -0.4])
    assert np.all(np.isnan(out))


def test_a_velocity_past_half_a_turn_per_period_is_no_reading(gate):
    system, context = gate
    assert np.all(np.isnan(_out(system, context, "measured_state",
                                [0.1, 0.2, 3141.6, 0.0])))  # pi / 1 ms = 3141.59 rad/s
    assert not np.any(np.isnan(_out(system, context, "measured_state",
                                    [0.1, 0.2, 3141.5, 0.0])))


@pytest.mark.parametrize("index, value", [(0, 20.0), (2, -20.0), (3, 900.0), (4, -500.0),
                                          (5, 1e308), (1, NAN), (3, -INF)])
def test_an_ft_reading_at_its_range_is_saturated_and_spoils_all_six(gate, index, value):
    system, context = gate
    wrench = [0.5, 1.0, -1.5, 90.0, 2.0, -3.0]
    wrench[index] = value
    assert np.all(np.isnan(_out(system, context, "wrench", wrench)))


def test_a_radar_outside_its_range_is_no_return(gate):
    system, context = gate
    out = _out(system, context, "ranges", [NAN, 1.8e308, 9.99e-4, -0.0])
    assert out.tolist() == [INF] * 4
    out = _out(system, context, "ranges", [0.2, -INF, 1.0 + 1e-12, 5e-324])
    assert out.tolist() == [0.2, INF, INF, INF]  # each beam on its own


def test_the_gate_holds_nothing(gate):
    system, context = gate
    assert context.num_total_states() == 0
    _out(system, context, "wrench", [NAN] * 6)
    assert _out(system, context, "wrench", [0.5, 1.0, -1.5, 90.0, 2.0, -3.0]).tolist() \
        == [0.5, 1.0, -1.5, 90.0, 2.0, -3.0]


@pytest.mark.parametrize("kwargs, names", [
    (dict(position_range=0.0), "position_range"), (dict(velocity_range=NAN), "velocity_range"),
    (dict(wrench_range=[1.0] * 5), "wrench_range"), (dict(wrench_range=[1, 1, 1, 1, 1, -1]),
                                                     "wrench_range"),
    (dict(min_range=-1e-3), "min_range"), (dict(max_range=1e-3), "max_range")])
def test_bad_arguments_name_themselves(kwargs, names):
    args = dict(position_range=10.0, velocity_range=100.0, wrench_range=WRENCH_RANGE,
                min_range=1e-3, max_range=1.0) | kwargs
    with pytest.raises(ValueError, match=names):
        SensorGate(2, **args)
