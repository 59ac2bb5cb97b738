"""SelectionBlender (eqs. 9-13, corrected as in the design notes) against hand numbers."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from grinding.systems.paper.selection_blender import SelectionBlender

D_INITIAL = 0.02  # m, radar range when the disc face touches the wall
D_FINAL = 0.10  # m


def _fix(system, context, d_wall, force, valid, hold=1.0):
    system.GetInputPort("d_wall").FixValue(context, [d_wall])
    system.GetInputPort("normal_force_measured").FixValue(context, [force])
    system.GetInputPort("radars_valid").FixValue(context, [valid])
    system.GetInputPort("blind_hold").FixValue(context, [hold])


def _outputs(system, d_wall, force=0.0, context=None, valid=1.0):
    if context is None:
        context = system.CreateDefaultContext()
    _fix(system, context, d_wall, force, valid)
    s_f = system.GetOutputPort("s_f").Eval(context)[0]
    s_v = system.GetOutputPort("s_v").Eval(context)[0]
    return s_f, s_v


def _update(system, context, force, d_wall=1.0, valid=1.0):
    """One periodic update with the given inputs, copied back into the context."""
    _fix(system, context, d_wall, force, valid)
    # the result of the system's (unique) periodic discrete update at the context time
    new_state = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(new_state)


def test_k_a_by_hand():
    system = SelectionBlender(D_INITIAL, D_FINAL, s_f_final=0.01, s_f0=1.0)
    # k_a = ln(0.01 / 1) / (0.10 - 0.02) = -4.605170186 / 0.08 = -57.56462732 1/m
    assert system.k_a == pytest.approx(-57.56462732, rel=1e-9)
    with pytest.raises(AttributeError):
        system.k_a = 1.0


@pytest.mark.parametrize("s_f0, s_f_final", [(1.0, 0.01), (0.8, 0.02)])
def test_smooth_end_points_and_midpoint(s_f0, s_f_final):
    system = SelectionBlender(D_INITIAL, D_FINAL, s_f_final=s_f_final, s_f0=s_f0)
    # S_f(d_initial) = s_f0 * exp(0) = s_f0
    assert _outputs(system, D_INITIAL)[0] == pytest.approx(s_f0, rel=1e-12)
    # S_f(d_final) = s_f0 * exp(ln(s_f_final / s_f0)) = s_f_final
    assert _outputs(system, D_FINAL)[0] == pytest.approx(s_f_final, rel=1e-12)
    # midpoint 0.06 m: s_f0 * exp(ln(ratio) / 2) = s_f0 * sqrt(s_f_final / s_f0)
    #   = sqrt(s_f0 * s_f_final): sqrt(0.01) = 0.1; sqrt(0.8 * 0.02) = sqrt(0.016) = 0.1264911
    expected_mid = {1.0: 0.1, 0.8: 0.12649110640673517}[s_f0]
    assert _outputs(system, 0.06)[0] == pytest.approx(expected_mid, rel=1e-12)


def test_smooth_values_by_hand():
    system = SelectionBlender(D_INITIAL, D_FINAL, s_f_final=0.01, s_f0=1.0)
    # quarter point 0.04 m: 0.01 ** (1/4) = 0.316227766
    assert _outputs(system, 0.04)[0] == pytest.approx(0.31622776601683794, rel=1e-12)
    # beyond d_final, 0.14 m = d_final + half the span: 0.01 * 0.01 ** (1/2) = 0.001
    assert _outputs(system, 0.14)[0] == pytest.approx(0.001, rel=1e-12)


def test_smooth_clipped_to_one_below_d_initial():
    system = SelectionBlender(D_INITIAL, D_FINAL, s_f_final=0.01, s_f0=1.0)
    # 1 * exp(-57.56 * (0.0 - 0.02)) = exp(1.151) = 3.16 -> clipped to 1
    for d in (0.0, 0.01, -1.0, -1e300, -math.inf):
        s_f, s_v = _outputs(system, d)
        assert s_f == 1.0
        assert s_v == 0.0
    # with s_f0 = 0.8 < 1 the exponential still rises past s_f0 below d_initial:
    # k_a = ln(0.025) / 0.08 = -3.6888795 / 0.08 = -46.110993;
    # at 0.019 m: 0.8 * exp(0.046110993) = 0.8 * 1.0471906 = 0.8377525
    system = SelectionBlender(D_INITIAL, D_FINAL, s_f_final=0.02, s_f0=0.8)
    assert _outputs(system, 0.019)[0] == pytest.approx(0.8377525, rel=1e-6)
    assert _outputs(system, 0.0)[0] == 1.0  # 0.8 * exp(0.9222) = 2.01 -> 1


def test_smooth_strictly_decreasing_and_s_v_complement():
    system = SelectionBlender(D_INITIAL, D_FINAL, s_f_final=0.01, s_f0=1.0)
    context = system.CreateDefaultContext()
    grid = np.linspace(D_INITIAL, D_FINAL, 41)
    s_f = []
    for d in grid:
        value, s_v = _outputs(system, d, context=context)
        assert 0.0 <= value <= 1.0
        assert s_v == pytest.approx(1.0 - value, abs=1e-15)  # eq. (11)
        s_f.append(value)
    assert np.all(np.diff(s_f) < 0.0)


def test_no_return_gives_zero():
    system = SelectionBlender(D_INITIAL, D_FINAL)
    assert _outputs(system, math.inf) == (0.0, 1.0)
    assert _outputs(system, math.nan) == (0.0, 1.0)


def test_smooth_has_feedthrough_from_d_wall_only():
    system = SelectionBlender(D_INITIAL, D_FINAL)
    # the force acts only through the contact latch's update, not directly
    assert _outputs(system, 0.06, force=500.0)[0] == pytest.approx(0.1, rel=1e-12)
    d_wall = system.GetInputPort("d_wall").get_index()
    force = system.GetInputPort("normal_force_measured").get_index()
    s_f = system.GetOutputPort("s_f").get_index()
    assert system.HasDirectFeedthrough(input_port=d_wall, output_port=s_f)
    assert not system.HasDirectFeedthrough(input_port=force, output_port=s_f)


def test_smooth_holds_s_f_at_1_after_first_contact():
    # Before contact S_f follows the radars; once the force has exceeded the threshold
    # it stays 1 even when the radars see the wall far away or not at all (a hole).
    system = SelectionBlender(D_INITIAL, D_FINAL, force_threshold=5.0)
    context = system.CreateDefaultContext()
    assert _outputs(system, 0.06, force=0.0, context=context)[0] == pytest.approx(0.1)
    _update(system, context, force=6.0)
    for d_wall in (0.06, 0.5, math.inf, math.nan):
        assert _outputs(system, d_wall, force=0.0, context=context) == (1.0, 0.0)
    # Out of view (inf: a hole, the edge) the latch holds through updates ...
    _update(system, context, force=0.0, d_wall=math.inf)
    assert _outputs(system, math.inf, context=context) == (1.0, 0.0)
    # ... touching, it holds too; off a wall in view by more than 2 mm, it releases.
    _update(system, context, force=6.0, d_wall=D_INITIAL + 0.005)
    assert _outputs(system, D_INITIAL + 0.005, context=context) == (1.0, 0.0)
    _update(system, context, force=0.0, d_wall=D_INITIAL + 0.005)
    s_f = _outputs(system, D_INITIAL + 0.005, context=context)[0]
    assert s_f == pytest.approx(system.smooth_s_f(D_INITIAL + 0.005)) and s_f < 1.0


def test_wall_seen_within_the_blending_range():
    system = SelectionBlender(D_INITIAL, D_FINAL)
    context = system.CreateDefaultContext()
    for d_wall, seen in ((D_INITIAL, 1.0), (D_FINAL, 1.0), (D_FINAL + 1e-6, 0.0),
                         (math.inf, 0.0), (math.nan, 0.0)):
        _fix(system, context, d_wall, 0.0, 1.0)
        assert system.GetOutputPort("wall_seen").Eval(context)[0] == seen


def _blind_outputs(system, context, d_wall, valid, hold=1.0):
    """(s_f, s_v, wall_seen, pause) for the inputs, force 0."""
    _fix(system, context, d_wall, 0.0, valid, hold)
    return tuple(system.GetOutputPort(name).Eval(context)[0]
                 for name in ("s_f", "s_v", "wall_seen", "pause"))


def test_smooth_blind_before_contact_holds_the_approach():
    # Two returns (d_wall 0.06 m, the plane unknown): S_f = 1 rather than the smooth
    # law's 0.1, the wall reported unseen (the force loop pushes nothing) and the plan
    # paused. With no return at all the same, where the smooth law would give S_f = 0.
    system = SelectionBlender(D_INITIAL, D_FINAL, force_threshold=5.0)
    context = system.CreateDefaultContext()
    for d_wall in (0.06, math.inf):
        for valid in (0.0, math.nan):  # NaN: no estimate, as blind as 0
            assert _blind_outputs(system, context, d_wall, valid) == (1.0, 0.0, 0.0, 1.0)
    # The plane seen again: back on the smooth law at the distance, the plan running.
    s_f, s_v, seen, pause = _blind_outputs(system, context, 0.06, 1.0)
    assert (s_f, s_v, seen, pause) == (pytest.approx(0.1), pytest.approx(0.9), 1.0, 0.0)
    # In contact (the latch set) blindness pauses nothing: S_f stays 1 on the F/T.
    _update(system, context, force=6.0, d_wall=0.06, valid=0.0)
    assert _blind_outputs(system, context, 0.06, 0.0) == (1.0, 0.0, 1.0, 0.0)
    assert _blind_outputs(system, context, math.inf, 0.0) == (1.0, 0.0, 0.0, 0.0)


def test_blind_on_the_scan_keeps_the_smooth_law():
    # Where the blind approach does not hold (the scan at stand-off: blind_hold 0), S_f
    # stays on the smooth law at the returns left (0.1 at 0.06 m; 0 with none), so the
    # position loop keeps the stand-off; the path is still reported blind.
    system = SelectionBlender(D_INITIAL, D_FINAL, force_threshold=5.0)
    context = system.CreateDefaultContext()
    s_f, s_v, seen, pause = _blind_outputs(system, context, 0.06, 0.0, hold=0.0)
    assert (s_f, s_v, seen, pause) == (pytest.approx(0.1), pytest.approx(0.9), 0.0, 1.0)
    assert _blind_outputs(system, context, math.inf, 0.0, hold=0.0) == (0.0, 1.0, 0.0, 1.0)
    assert _blind_outputs(system, context, 0.06, 0.0, hold=math.nan)[0] == 1.0


def test_direct_blind_before_contact_pauses_and_keeps_s_f():
    # Direct switching keeps S_f = 0 until the force latch; blind, the plan still pauses.
    system = SelectionBlender(D_INITIAL, D_FINAL, mode="direct", force_threshold=5.0)
    context = system.CreateDefaultContext()
    assert _blind_outputs(system, context, 0.06, 0.0) == (0.0, 1.0, 0.0, 1.0)
    assert _blind_outputs(system, context, 0.06, 1.0) == (0.0, 1.0, 1.0, 0.0)
    _update(system, context, force=6.0, valid=0.0)
    assert _blind_outputs(system, context, 0.06, 0.0) == (1.0, 0.0, 1.0, 0.0)


def test_pause_feeds_through_from_radars_valid_only():
    system = SelectionBlender(D_INITIAL, D_FINAL)
    pause = system.GetOutputPort("pause").get_index()
    for name, expected in (("radars_valid", True), ("d_wall", False),
                           ("normal_force_measured", False), ("blind_hold", False)):
        port = system.GetInputPort(name).get_index()
        assert system.HasDirectFeedthrough(input_port=port, output_port=pause) == expected


def test_direct_mode_latch():
    system = SelectionBlender(D_INITIAL, D_FINAL, mode="direct", force_threshold=5.0)
    context = system.CreateDefaultContext()
    # before any force: 0, whatever the radar says (0.0 m would be S_f = 1 in smooth mode)
    assert _outputs(system, 0.0, force=0.0, context=context) == (0.0, 1.0)
    _update(system, context, force=4.0)
    assert _outputs(system, 0.0, force=4.0, context=context) == (0.0, 1.0)
    _update(system, context, force=5.0)  # equal to the threshold: does not exceed it
    assert _outputs(system, 0.0, force=5.0, context=context) == (0.0, 1.0)
    _update(system, context, force=math.nan)  # no measurement: no latch
    assert _outputs(system, 0.0, force=math.nan, context=context) == (0.0, 1.0)
    _update(system, context, force=5.1)  # exceeds: jumps to 1
    assert _outputs(system, 0.0, force=5.1, context=context) == (1.0, 0.0)
    for force in (0.0, -3.0, math.nan):  # the force drops (or the tool bounces off)
        _update(system, context, force=force)
        assert _outputs(system, math.inf, force=force, context=context) == (1.0, 0.0)


def test_direct_mode_periodic_in_simulator():
    system = SelectionBlender(
        D_INITIAL, D_FINAL, mode="direct", force_threshold=5.0, control_period_s=1e-3
    )
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    _fix(system, context, 0.5, 0.0, 1.0)
    simulator.AdvanceTo(0.0105)
    assert system.GetOutputPort("s_f").Eval(context)[0] == 0.0
    system.GetInputPort("normal_force_measured").FixValue(context, [6.0])
    simulator.AdvanceTo(0.0115)  # one update at t = 0.011 s sees 6 N > 5 N
    assert system.GetOutputPort("s_f").Eval(context)[0] == 1.0
    assert system.GetOutputPort("s_v").Eval(context)[0] == 0.0
    s_f = system.GetOutputPort("s_f").get_index()
    for name in ("d_wall", "normal_force_measured"):
        port = system.GetInputPort(name).get_index()
        assert not system.HasDirectFeedthrough(input_port=port, output_port=s_f)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(d_initial=-0.01, d_final=0.1), "d_initial"),
        (dict(d_initial=math.nan, d_final=0.1), "d_initial"),
        (dict(d_initial=0.05, d_final=0.05), "d_final"),
        (dict(d_initial=0.05, d_final=0.01), "d_final"),
        (dict(d_initial=0.0, d_final=math.inf), "d_final"),
        (dict(d_initial=0.0, d_final=0.1, s_f_final=0.0), "s_f_final"),
        (dict(d_initial=0.0, d_final=0.1, s_f_final=1.0), "s_f_final"),
        (dict(d_initial=0.0, d_final=0.1, s_f_final=0.6, s_f0=0.5), "s_f_final"),
        (dict(d_initial=0.0, d_final=0.1, s_f0=1.5), "s_f0"),
        (dict(d_initial=0.0, d_final=0.1, s_f0=0.0), "s_f0"),
        (dict(d_initial=0.0, d_final=0.1, mode="linear"), "mode"),
        (dict(d_initial=0.0, d_final=0.1, force_threshold=0.0), "force_threshold"),
        (dict(d_initial=0.0, d_final=0.1, control_period_s=0.0), "control_period_s"),
        (dict(d_initial=0.0, d_final=0.1, control_period_s="1ms"), "control_period_s"),
    ],
)
def test_bad_arguments_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SelectionBlender(**kwargs)
