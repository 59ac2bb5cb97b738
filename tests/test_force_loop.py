"""ForceLoop (eqs. 7 and 14, corrected; with the integral term of the design notes) against
hand numbers."""

import math

import pytest
from pydrake.systems.analysis import Simulator

from grinding.systems.paper.force_loop import ForceLoop

H = 1e-3  # s, control period


def _fix(system, context, force, s_f, wall_seen=1.0, cop_offset=0.0, reading=None,
         f_task=math.inf):
    """The inputs; the F/T's ``reading`` the same as the estimate unless given; no task's
    force below ``f_final`` unless given."""
    system.GetInputPort("normal_force_measured").FixValue(context, [force])
    system.GetInputPort("normal_force_reading").FixValue(
        context, [force if reading is None else reading])
    system.GetInputPort("s_f").FixValue(context, [s_f])
    system.GetInputPort("wall_seen").FixValue(context, [wall_seen])
    system.GetInputPort("cop_offset").FixValue(context, [cop_offset])
    system.GetInputPort("f_task").FixValue(context, [f_task])


def _update_at(system, context, t, force, s_f, cop_offset=0.0, reading=None, f_task=math.inf):
    """The periodic update at time t with the given inputs, copied into the context, which
    then moves on to the next sample t + H, where Drake's simulator reads the outputs
    (``f_d`` is the value the update wrote for that sample)."""
    context.SetTime(t)
    _fix(system, context, force, s_f, cop_offset=cop_offset, reading=reading, f_task=f_task)
    # the result of the system's (unique) periodic discrete update at the context time
    new_state = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(new_state)
    context.SetTime(t + H)


def _out(system, context, name):
    return system.GetOutputPort(name).Eval(context)[0]


def _at(system, context, t, force, s_f=1.0):
    """Outputs (f_cmd, f_d) at the sample time t: after the update at t - H, with the given
    inputs at both."""
    _update_at(system, context, t - H, force, s_f)
    return _out(system, context, "f_cmd"), _out(system, context, "f_d")


def test_no_command_before_contact():
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0)
    context = system.CreateDefaultContext()
    for k, (force, s_f) in enumerate([(0.0, 0.0), (2.0, 0.5), (4.99, 0.98)]):
        _update_at(system, context, k * H, force, s_f)
        assert math.isnan(_out(system, context, "t_impact"))
        # F_d = 0 and F_cmd = 0 (not (1 + K_PF) F_d, not K_PF * (0 - 4.99))
        assert _out(system, context, "f_d") == 0.0
        assert _out(system, context, "f_cmd") == 0.0
        assert _out(system, context, "force_error_integral") == 0.0


def test_contact_latched_by_s_f_and_ramp_by_hand():
    # F_0 = 0 (the paper): S_f reaching s_f_contact starts the ramp, r_f = 90 / 0.5 = 180 N/s
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5)
    context = system.CreateDefaultContext()
    _update_at(system, context, 1.399, force=0.0, s_f=0.98)
    assert math.isnan(_out(system, context, "t_impact"))
    _update_at(system, context, 1.4, force=0.0, s_f=0.995)  # s_f >= 0.99, force 0 < 5
    assert _out(system, context, "t_impact") == 1.4
    # mid-ramp t = 1.65: F_d = 180 * 0.25 = 45; with F_res = 40: F_cmd = 45 + 0.5 * 5 = 47.5
    assert _at(system, context, 1.65, force=40.0) == pytest.approx((47.5, 45.0))


def test_seek_at_f_0_then_ramp_from_measured_contact_by_hand():
    # F_0 = 10 N, F_final = 90 N, w = 0.5 s: r_f = (90 - 10) / 0.5 = 160 N/s
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0)
    assert system.r_f == pytest.approx(160.0)
    context = system.CreateDefaultContext()
    _update_at(system, context, 1.399, force=0.0, s_f=0.98)
    assert math.isnan(_out(system, context, "t_impact"))
    assert _out(system, context, "f_cmd") == 0.0
    _update_at(system, context, 1.4, force=0.0, s_f=0.995)  # S_f = 1: seek the wall at F_0
    assert math.isnan(_out(system, context, "t_impact"))
    # seeking: F_d = F_0 = 10; F_cmd = 10 + 0.5 * (10 - 0) = 15
    assert _out(system, context, "f_d") == pytest.approx(10.0)
    assert _out(system, context, "f_cmd") == pytest.approx(15.0)
    # the force rising below the 5 N threshold does not take the push down: F_cmd = (1 +
    # K_PF) F_0 = 15 N at 4 N (eq. 7's feedback would give 10 + 0.5 * (10 - 4) = 13 N)
    _update_at(system, context, 1.44, force=4.0, s_f=1.0)
    assert math.isnan(_out(system, context, "t_impact"))
    assert _out(system, context, "f_cmd") == pytest.approx(15.0)
    _update_at(system, context, 1.45, force=6.0, s_f=1.0)  # 6 N >= 5 N: contact, ramp
    assert _out(system, context, "t_impact") == 1.45
    # mid-ramp t = 1.70: F_d = 10 + 160 * 0.25 = 50 = (F_0 + F_final) / 2;
    # with F_res = 45: F_cmd = 50 + 0.5 * (50 - 45) = 52.5
    assert _at(system, context, 1.70, force=45.0) == pytest.approx((52.5, 50.0))
    # end of the ramp t = 1.95: F_d = 10 + 160 * 0.5 = 90, no jump at t_impact + w
    assert _at(system, context, 1.95, force=90.0) == pytest.approx((90.0, 90.0))
    # after w, t = 2.5: F_d = F_final = 90; F_res = 92: F_cmd = 90 + 0.5 * (90 - 92) = 89
    assert _at(system, context, 2.5, force=92.0) == pytest.approx((89.0, 90.0))
    # the latch holds when S_f and the force fall again
    _update_at(system, context, 2.6, force=0.0, s_f=0.0)
    assert _out(system, context, "t_impact") == 1.45
    assert _out(system, context, "f_d") == pytest.approx(90.0)


def _updates(system, context, start, count, force, s_f=1.0, cop_offset=0.0, reading=None,
             f_task=math.inf):
    """``count`` updates from ``start`` (s), every H, with the given inputs."""
    for k in range(count):
        _update_at(system, context, start + k * H, force=force, s_f=s_f,
                   cop_offset=cop_offset, reading=reading, f_task=f_task)


def test_the_task_force_caps_the_ramp_and_is_followed_after_it():
    # F_0 = 10 N, r_f = 160 N/s, K_IF = 20 1/s; the task's force 20 N (past an area's end):
    # the ramp stops there (62.5 ms after the contact at 1.0 s), the integral counts from
    # 20 N once the ramp's 0.5 s are over; the task's force up to 60 N: F_d follows it.
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0, K_IF=20.0)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.999, force=0.0, s_f=1.0, f_task=20.0)  # seeking at F_0
    _updates(system, context, 1.0, 200, force=19.0, f_task=20.0)
    assert _out(system, context, "t_impact") == 1.0
    assert _out(system, context, "f_d") == 20.0
    assert _out(system, context, "f_cmd") == pytest.approx(20.5)  # 20 + 0.5 (20 - 19)
    assert _out(system, context, "force_error_integral") == 0.0
    _updates(system, context, 1.2, 330, force=19.0, f_task=20.0)  # 1 N short from 1.5 s
    assert _out(system, context, "force_error_integral") == pytest.approx(0.030, abs=1.1e-3)
    _updates(system, context, 1.53, 1, force=19.0, f_task=60.0)
    assert _out(system, context, "f_d") == 60.0
    integral = _out(system, context, "force_error_integral")
    assert _out(system, context, "f_cmd") == pytest.approx(60.0 + 0.5 * 41.0 + 20.0 * integral)


def _on_a_rim():
    """F_0 = 10 N, r_f = 160 N/s (0.16 N a period), K_PF = 0.5, rim_cop = 53 mm."""
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0,
                       rim_cop=0.053)
    return system, system.CreateDefaultContext()


def test_the_ramp_waits_while_the_force_lags_by_more_than_its_lead():
    # F_0 = 10 N, r_f = 160 N/s (0.16 N a period), lead 2 N; contact latched at 1.0 s.
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0, K_IF=20.0,
                       ramp_lead=2.0)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.999, force=0.0, s_f=1.0)  # seeking at F_0
    # A rim barely loaded: 6 N from 1.0 s; eq. (14) asks 10.16 N at 1.001 s, more than
    # 6 + 2: F_d holds at F_0 = 10 N (never below F_0), the clock held 0.1 s by 1.1 s.
    _updates(system, context, 1.0, 100, force=6.0)
    assert _out(system, context, "t_impact") == 1.0
    assert _out(system, context, "f_d") == pytest.approx(10.0)
    # 50 N from 1.1 s: the ramp runs on from 10 N (10.16 N at 1.101 s) up to 50 + 2 =
    # 52 N, reached 42 / 160 = 0.2625 s later (1.3625 s), and holds there: at 1.5 s F_d =
    # 52 N, F_cmd = 52 + 0.5 (52 - 50) = 53 N; no integral during the ramp.
    _updates(system, context, 1.1, 1, force=50.0)
    assert _out(system, context, "f_d") == pytest.approx(10.16)
    _updates(system, context, 1.101, 399, force=50.0)
    assert _out(system, context, "f_d") == pytest.approx(52.0)
    assert _out(system, context, "f_cmd") == pytest.approx(53.0)
    assert _out(system, context, "force_error_integral") == 0.0
    # 45 N at 1.5 s (a bounce, a rim unloading): F_d falls with it to 45 + 2 = 47 N, F_cmd =
    # 47 + 0.5 (47 - 45) = 48 N, the push still 2 N ahead; then 89 N: the ramp runs again
    # from 47 N, to 90 N in 43 / 160 = 0.26875 s: it ends at 1.76975 s; the integral
    # starts with the update at 1.770 s: 30 updates of 1 N x 1 ms to 1.8 s.
    _updates(system, context, 1.5, 1, force=45.0)
    assert _out(system, context, "f_d") == pytest.approx(47.0)
    assert _out(system, context, "f_cmd") == pytest.approx(48.0)
    _updates(system, context, 1.501, 268, force=89.0)
    assert _out(system, context, "f_d") == pytest.approx(47.0 + 0.16 * 268)  # 89.88 N
    _updates(system, context, 1.769, 31, force=89.0)
    assert _out(system, context, "f_d") == 90.0
    assert _out(system, context, "force_error_integral") == pytest.approx(0.030)
    # Once over, the ramp is not held again: a dip to 50 N leaves F_d at F_final.
    _updates(system, context, 1.8, 10, force=50.0)
    assert _out(system, context, "f_d") == 90.0


def test_the_ramps_lead_counts_from_the_sensors_reading():
    # As above (F_0 = 10 N, r_f = 160 N/s, lead 2 N), the ramp waiting at a 20 N contact.
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0, ramp_lead=2.0)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.999, force=0.0, s_f=1.0)
    _updates(system, context, 1.0, 200, force=20.0)
    assert _out(system, context, "f_d") == pytest.approx(22.0)
    # The estimate swinging to 25 N while the sensor reads 20 N: F_d stays 20 + 2 = 22 N;
    # F_cmd = 22 + 0.5 (22 - 25) = 20.5 N (eq. 7 on the estimate).
    _updates(system, context, 1.2, 1, force=25.0, reading=20.0)
    assert _out(system, context, "f_d") == pytest.approx(22.0)
    assert _out(system, context, "f_cmd") == pytest.approx(20.5)
    # The sensor reading 25 N: F_d 0.16 N a period towards 27 N.
    _updates(system, context, 1.201, 1, force=20.0, reading=25.0)
    assert _out(system, context, "f_d") == pytest.approx(22.16)
    # A dropped reading: the gate is the estimate (20 N), F_d back to 22 N.
    _updates(system, context, 1.202, 1, force=20.0, reading=math.nan)
    assert _out(system, context, "f_d") == pytest.approx(22.0)
    # The force falling to 3 N: F_d no lower than F_0 = 10 N.
    _updates(system, context, 1.203, 1, force=3.0)
    assert _out(system, context, "f_d") == pytest.approx(10.0)


def test_contact_latched_by_force():
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=1.0, force_threshold=5.0)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.199, force=4.9, s_f=0.0)
    assert math.isnan(_out(system, context, "t_impact"))
    _update_at(system, context, 0.2, force=5.0, s_f=0.0)  # force >= threshold, S_f = 0
    assert _out(system, context, "t_impact") == 0.2
    # F_0 = 0 (paper): F_d one sample after t_impact = 180 N/s * 1 ms = 0.18 N;
    # F_cmd = 0.18 + 1 * (0.18 - 5) = -4.64 (back off)
    assert _out(system, context, "f_d") == pytest.approx(0.18)
    assert _out(system, context, "f_cmd") == pytest.approx(-4.64)
    # t = 0.45: F_d = 180 N/s * 0.25 s = 45 = F_final / 2
    assert _at(system, context, 0.45, force=40.0) == pytest.approx((50.0, 45.0))


def _integral_system(integral_limit=10.0):
    # F_0 = 0, F_final = 0.9 N, w = 1 ms: F_d = 0.9 from the first update after contact on;
    # K_PF = 0.5, K_IF = 20 1/s; the integral runs once the ramp is over and while the
    # measured force is at least the 0.5 N contact threshold.
    return ForceLoop(
        f_final=0.9,
        ramp_duration_s=H,
        K_PF=0.5,
        K_IF=20.0,
        integral_limit=integral_limit,
        force_threshold=0.5,
        control_period_s=H,
    )


def test_integral_holds_without_contact_force():
    system = _integral_system()
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.0, force=0.0, s_f=1.0)  # latched by S_f, no force yet
    for k in range(1, 4):
        _update_at(system, context, k * H, force=0.4, s_f=1.0)  # below 0.5 N: a gap
    assert _out(system, context, "force_error_integral") == 0.0
    _update_at(system, context, 4 * H, force=2.0, s_f=1.0)
    # e_4 = 0.9 - 2 = -1.1: I = 1e-3 * -1.1
    assert _out(system, context, "force_error_integral") == pytest.approx(-1.1e-3)


def test_integral_hand_sum():
    system = _integral_system()
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.0, force=2.0, s_f=1.0)  # contact at t = 0, I = 0
    assert _out(system, context, "t_impact") == 0.0
    assert _out(system, context, "force_error_integral") == 0.0
    for k in range(1, 6):
        _update_at(system, context, k * H, force=2.0, s_f=1.0)
    # e_k = F_final - F_res = 0.9 - 2 = -1.1 for k = 1..5: I = 5 * 1e-3 * -1.1 = -5.5e-3 N s
    assert _out(system, context, "force_error_integral") == pytest.approx(-5.5e-3)
    # t = 5 ms: F_d = 0.9; F_cmd = 0.9 + 0.5 * (0.9 - 2) + 20 * (-5.5e-3)
    #   = 0.9 - 0.55 - 0.11 = 0.24
    assert _out(system, context, "f_cmd") == pytest.approx(0.24)


def test_integral_in_simulator_runs_at_the_control_period():
    system = _integral_system()
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    _fix(system, context, force=2.0, s_f=1.0)
    simulator.AdvanceTo(0.0055)  # updates at 0 (contact), 1, ..., 5 ms
    assert _out(system, context, "t_impact") == 0.0
    assert _out(system, context, "force_error_integral") == pytest.approx(-5.5e-3)
    # t = 5.5 ms: F_d = 0.9; F_cmd = 0.9 + 0.5 * (0.9 - 2) - 0.11 = 0.24
    assert _out(system, context, "f_d") == pytest.approx(0.9)
    assert _out(system, context, "f_cmd") == pytest.approx(0.24)


def test_the_ramp_waits_while_the_disc_bears_on_its_rim():
    # Contact latched at 1.0 s by 6 N on the rim (centre of pressure 80 mm off centre):
    # F_d holds at F_0.
    system, context = _on_a_rim()
    _update_at(system, context, 0.999, force=0.0, s_f=1.0)  # seeking at F_0
    _updates(system, context, 1.0, 100, force=6.0, cop_offset=0.080)
    assert _out(system, context, "t_impact") == 1.0
    assert _out(system, context, "f_d") == pytest.approx(10.0)
    # 40 mm off centre from 1.1 s (most of the face bearing): the ramp runs on from 10 N,
    # 0.16 N a period; an unknown centre of pressure (NaN) does not hold it either.
    _updates(system, context, 1.1, 50, force=6.0, cop_offset=0.040)
    assert _out(system, context, "f_d") == pytest.approx(10.0 + 0.16 * 50)
    _update_at(system, context, 1.15, force=6.0, s_f=1.0, cop_offset=math.nan)
    assert _out(system, context, "f_d") == pytest.approx(10.0 + 0.16 * 51)


def test_a_rim_touched_before_the_seek_holds_the_ramp_at_f_0():
    # The rim meets a fillet before the radars put the wall at the disc (S_f = 0, F_d = 0
    # until then): the touch latches the contact and the ramp holds at its start, F_0,
    # never at the 0 it had before (F_cmd = F_0 + K_PF (F_0 - F) = 10 + 0.5 x 4 = 12 N).
    system, context = _on_a_rim()
    _update_at(system, context, 0.999, force=0.0, s_f=0.0)
    assert _out(system, context, "f_d") == 0.0
    _updates(system, context, 1.0, 10, force=6.0, s_f=0.0, cop_offset=0.080)
    assert _out(system, context, "t_impact") == 1.0
    assert _out(system, context, "f_d") == pytest.approx(10.0)
    assert _out(system, context, "f_cmd") == pytest.approx(12.0)


def test_the_ramp_waits_on_the_rim_at_most_its_duration():
    # Always on its rim: the ramp's clock is held for w = 0.5 s in all, then runs on (a
    # disc that cannot seat, on a crest or a fillet, still gets its force).
    system, context = _on_a_rim()
    _update_at(system, context, 0.999, force=0.0, s_f=1.0)
    _updates(system, context, 1.0, 700, force=6.0, cop_offset=0.080)  # 1.0 ... 1.699 s
    # held to ~1.5 s, then 0.2 s of ramp: 10 + 160 x 0.2 = 42 N (within one period)
    assert _out(system, context, "f_d") == pytest.approx(42.0, abs=0.17)


def test_integral_holds_while_the_disc_is_off_its_seat():
    # integral_cop_max = 10 mm: with the centre of pressure 20 mm off the disc centre the
    # integral holds (the disc rocking), at 10 mm (not beyond) and unknown (NaN) it runs.
    system = ForceLoop(f_final=0.9, ramp_duration_s=H, K_PF=0.5, K_IF=20.0,
                       force_threshold=0.5, control_period_s=H, integral_cop_max=0.010)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.0, force=2.0, s_f=1.0)  # contact at t = 0, I = 0
    for k in range(1, 3):  # e = 0.9 - 2 = -1.1: I = 2 * 1e-3 * -1.1
        _update_at(system, context, k * H, force=2.0, s_f=1.0, cop_offset=0.005)
    assert _out(system, context, "force_error_integral") == pytest.approx(-2.2e-3)
    for k in range(3, 6):  # off its seat: held
        _update_at(system, context, k * H, force=2.0, s_f=1.0, cop_offset=0.020)
    assert _out(system, context, "force_error_integral") == pytest.approx(-2.2e-3)
    # F_cmd = 0.9 + 0.5 * (0.9 - 2) + 20 * (-2.2e-3) = 0.306: the held integral still acts
    assert _out(system, context, "f_cmd") == pytest.approx(0.306)
    for k, cop in enumerate((0.010, math.nan), start=6):
        _update_at(system, context, k * H, force=2.0, s_f=1.0, cop_offset=cop)
    assert _out(system, context, "force_error_integral") == pytest.approx(-4.4e-3)


def test_integral_clamped_without_windup():
    system = _integral_system(integral_limit=0.004)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.0, force=2.0, s_f=1.0)
    # e = -1.1 each step: I = -0.0011, -0.0022, -0.0033, then -0.0044 clamped to -0.004
    expected = [-0.0011, -0.0022, -0.0033, -0.004]
    for k, value in enumerate(expected, start=1):
        _update_at(system, context, k * H, force=2.0, s_f=1.0)
        assert _out(system, context, "force_error_integral") == pytest.approx(value)
    # k = 5: F_d = 0.9, F_res = 0.6 -> e = +0.3: I = -0.004 + 0.0003 = -0.0037 at once
    _update_at(system, context, 5 * H, force=0.6, s_f=1.0)
    assert _out(system, context, "force_error_integral") == pytest.approx(-0.0037)


def test_nan_force_is_no_measurement():
    system = _integral_system()
    context = system.CreateDefaultContext()
    # before contact: NaN cannot latch contact, and the command stays 0
    _update_at(system, context, 0.0, force=math.nan, s_f=0.0)
    assert math.isnan(_out(system, context, "t_impact"))
    assert _out(system, context, "f_cmd") == 0.0
    # S_f alone still latches contact while the sensor is silent
    _update_at(system, context, 0.0, force=math.nan, s_f=1.0)
    assert _out(system, context, "t_impact") == 0.0
    for k in range(1, 6):
        _update_at(system, context, k * H, force=2.0, s_f=1.0)
    assert _out(system, context, "force_error_integral") == pytest.approx(-5.5e-3)
    for bad in (math.nan, math.inf):
        _update_at(system, context, 6 * H, force=bad, s_f=1.0)
        # integral held at -5.5e-3; F_d = 0.9;
        # F_cmd = F_d + K_IF I (no proportional term) = 0.9 + 20 * (-5.5e-3) = 0.79
        assert _out(system, context, "force_error_integral") == pytest.approx(-5.5e-3)
        assert _out(system, context, "f_cmd") == pytest.approx(0.79)
    # paper's law (K_IF = 0): the command is exactly F_d
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5)
    context = system.CreateDefaultContext()
    _update_at(system, context, 0.0, force=0.0, s_f=1.0)
    assert _at(system, context, 0.25, force=math.nan) == pytest.approx((45.0, 45.0))


def test_ports_and_feedthrough():
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5)
    for name in ("normal_force_measured", "normal_force_reading", "s_f", "wall_seen",
                 "cop_offset", "f_task"):
        assert system.GetInputPort(name).size() == 1
    for name in ("f_cmd", "f_d", "t_impact", "force_error_integral"):
        assert system.GetOutputPort(name).size() == 1
    force = system.GetInputPort("normal_force_measured").get_index()
    s_f = system.GetInputPort("s_f").get_index()
    f_cmd = system.GetOutputPort("f_cmd").get_index()
    f_d = system.GetOutputPort("f_d").get_index()
    assert system.HasDirectFeedthrough(input_port=force, output_port=f_cmd)
    assert not system.HasDirectFeedthrough(input_port=s_f, output_port=f_cmd)
    assert not system.HasDirectFeedthrough(input_port=force, output_port=f_d)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(f_final=math.nan), "f_final"),
        (dict(f_final=-1.0), "f_final"),
        (dict(ramp_duration_s=0.0), "ramp_duration_s"),
        (dict(ramp_duration_s=math.inf), "ramp_duration_s"),
        (dict(K_PF=-0.1), "K_PF"),
        (dict(f_0=-1.0), "f_0"),
        (dict(K_IF=-1.0), "K_IF"),
        (dict(integral_limit=0.0), "integral_limit"),
        (dict(integral_limit=math.nan), "integral_limit"),
        (dict(s_f_contact=0.0), "s_f_contact"),
        (dict(s_f_contact=1.5), "s_f_contact"),
        (dict(force_threshold=0.0), "force_threshold"),
        (dict(control_period_s=-1e-3), "control_period_s"),
        (dict(K_PF="high"), "K_PF"),
        (dict(integral_cop_max=0.0), "integral_cop_max"),
        (dict(integral_cop_max=math.nan), "integral_cop_max"),
        (dict(rim_cop=0.0), "rim_cop"),
    ],
)
def test_bad_arguments_raise(kwargs, name):
    args = dict(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        ForceLoop(**args)


def _in_contact(system):
    context = system.CreateDefaultContext()
    _update_at(system, context, 1.0, force=0.0, s_f=1.0)  # S_f = 1: seek at F_0
    _update_at(system, context, 1.1, force=6.0, s_f=1.0)  # contact: ramp from 1.1
    for k in range(1, 11):
        _update_at(system, context, 1.1 + k * H, force=6.0, s_f=1.0)
    return context


def test_contact_loss_goes_back_to_seeking_at_f_0():
    # F_0 = 10, threshold 5 N, loss after 20 ms below it (contact_loss_s = 0.02); a 5 ms
    # ramp, so the integral runs from 1.105 s on.
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.005, K_PF=0.5, f_0=10.0, K_IF=20.0,
                       contact_loss_s=0.02, control_period_s=H)
    context = _in_contact(system)
    assert _out(system, context, "t_impact") == pytest.approx(1.1)
    assert _out(system, context, "force_error_integral") != 0.0
    t0 = 1.2
    for k in range(20):  # 0 .. 19 ms below the threshold: still in contact
        _update_at(system, context, t0 + k * H, force=0.0, s_f=1.0)
    assert _out(system, context, "t_impact") == pytest.approx(1.1)
    _update_at(system, context, t0 + 20 * H, force=0.0, s_f=1.0)  # 20 ms: lost
    assert math.isnan(_out(system, context, "t_impact"))
    assert _out(system, context, "force_error_integral") == 0.0
    # seeking again: F_d = F_0 = 10, F_cmd = 10 + 0.5 * (10 - 0) = 15, not 90 + ...
    assert _at(system, context, t0 + 0.03, force=0.0) == pytest.approx((15.0, 10.0))
    # touching again at 1.3 restarts the ramp from F_0: at 1.302 s, 2 ms into the 5 ms
    # ramp, F_d = 10 + (80 / 0.005) * 0.002 = 42 N
    _update_at(system, context, 1.3, force=6.0, s_f=1.0)
    assert _out(system, context, "t_impact") == pytest.approx(1.3)
    assert _at(system, context, 1.302, force=42.0) == pytest.approx((42.0, 42.0))


def test_wall_gone_means_no_push():
    # The radars see no wall in reach and nothing touches: F_d = F_cmd = 0 (the force
    # axis only damps); when the wall is seen again the loop seeks at F_0.
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=10.0,
                       control_period_s=H)
    context = _in_contact(system)
    for k in range(30):
        context.SetTime(1.2 + k * H)
        _fix(system, context, 0.0, 1.0, wall_seen=0.0)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    assert _out(system, context, "f_d") == 0.0 and _out(system, context, "f_cmd") == 0.0
    _update_at(system, context, 1.3, force=0.0, s_f=1.0)  # wall seen again
    assert _out(system, context, "f_d") == pytest.approx(10.0)


def test_no_seek_latched_while_the_wall_is_out_of_view():
    # The blender's blind hold: S_f = 1 with wall_seen = 0 (radars dark before contact).
    # Seeking must not start then, nor when the radars see the wall again 2 cm away
    # (S_f back on the smooth law, 0.1): F_d = F_cmd = 0 throughout; it starts at F_0
    # once S_f from the radars reaches 0.99.
    system = ForceLoop(f_final=90.0, ramp_duration_s=0.5, K_PF=0.5, f_0=1.5,
                       force_threshold=1.0, control_period_s=H)
    context = system.CreateDefaultContext()
    for k in range(20):  # blind: the hold's S_f = 1, no wall in view
        context.SetTime(1.0 + k * H)
        _fix(system, context, 0.0, 1.0, wall_seen=0.0)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        assert _out(system, context, "f_d") == 0.0 and _out(system, context, "f_cmd") == 0.0
    for k in range(20):  # the wall seen again, 2 cm away: S_f from the radars, 0.1
        _update_at(system, context, 1.1 + k * H, force=0.0, s_f=0.1)
        assert _out(system, context, "f_d") == 0.0 and _out(system, context, "f_cmd") == 0.0
    _update_at(system, context, 1.2, force=0.0, s_f=0.995)  # at the disc: seek at F_0
    assert _out(system, context, "f_d") == pytest.approx(1.5)
    assert _out(system, context, "f_cmd") == pytest.approx(1.5 + 0.5 * 1.5)
