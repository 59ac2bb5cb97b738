"""The supervisor alone: when it trips, on what, and the safe state it commands.
The closed loop under each sustained fault is in tests/test_faults.py."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from rigs import fix_arm_state, arm_state

from grinding.scenario import ScenarioError, load_scenario
from grinding.systems.safety.supervisor import (CAUSES, HEALTHY, SAFE, Supervisor,
                                                backoff_duration, quintic_stop, safe_switch)

H = 1e-3
Q0 = np.array([0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 0.0])  # the scenario's arm.q0
ARGS = dict(control_period_s=H, ft_timeout_s=0.02, ft_frozen_samples=40,
            encoder_frozen_samples=10, radars_dark_s=0.05, release_rate=180.0, backoff=0.05,
            v_max=0.1, a_max=0.5, j_max=2.5)


class Rig:
    """The supervisor with every input fixed; ``step`` advances one period with the inputs
    given (the rest as they were)."""

    def __init__(self, **kwargs):
        self.block = Supervisor(**{**ARGS, **kwargs})
        self.context = self.block.CreateDefaultContext()
        self.k = 0
        self.x = np.r_[Q0, np.full(6, 0.01)]
        fix_arm_state(self.block, self.context, Q0)
        self.set(wrench=np.zeros(6), ranges=np.full(4, 0.1), t_impact=[1.0], blind_hold=[0.0],
                 command=np.r_[1.52, 0.0, 1.2, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 90.0, 1.0, 0.0])
        self.simulator = Simulator(self.block, self.context)
        self.simulator.Initialize()

    def set(self, **inputs):
        for name, value in inputs.items():
            self.block.GetInputPort(name).FixValue(self.context, np.asarray(value, float))

    def step(self, moving=True, **inputs):
        """One period; with ``moving`` the encoders read new joint positions (an arm in
        motion); the F/T reads a new value unless ``wrench`` is given."""
        self.k += 1
        if moving:
            self.x[:6] += 1e-6
        inputs.setdefault("wrench", np.full(6, 1e-3 * self.k))
        self.set(measured_state=self.x, **inputs)
        self.simulator.AdvanceTo(self.k * H)
        return self.status()

    def status(self):
        return self.block.GetOutputPort("status").Eval(self.context)

    def select(self, name):
        return self.block.GetOutputPort(name).Eval(self.context)

    def command(self):
        return self.block.GetOutputPort("command").Eval(self.context)


def cause(code):
    return CAUSES[int(code) - 1] if code else None


def test_healthy_readings_never_trip():
    rig = Rig()
    for k in range(300):
        status = rig.step(wrench=np.full(6, k * 1e-3), ranges=np.full(4, 0.1 + k * 1e-6))
    assert status[0] == 0 and math.isnan(status[1])
    assert [rig.select(name) for name in ("wrench_select", "command_select", "drive_stop")] \
        == [HEALTHY] * 3


@pytest.mark.parametrize("spell, trips", [(20, False), (21, True)])
def test_ft_nonfinite_trips_when_longer_than_the_timeout(spell, trips):
    # 20 ms at 1 ms: a spell of 20 NaN samples is ridden through, the 21st trips.
    rig = Rig()
    rig.step()
    for k in range(spell):
        status = rig.step(wrench=np.full(6, np.nan))
    assert cause(status[0]) == ("ft_nonfinite" if trips else None)
    status = rig.step(wrench=np.ones(6))  # a reading again: a spell that ended resets
    for k in range(20):
        status = rig.step(wrench=np.full(6, np.nan))
    assert cause(status[0]) == ("ft_nonfinite" if trips else None)


def test_ft_frozen_counts_only_while_the_encoders_change():
    rig = Rig()
    rig.x[6:] = 0.0  # at rest, the plan too: a noiseless reading may repeat forever
    command = rig.block.GetInputPort("command").Eval(rig.context).copy()
    command[3:6] = 0.0
    rig.step(wrench=np.ones(6), command=command)
    for k in range(100):
        status = rig.step(moving=False, wrench=np.ones(6))
    assert status[0] == 0
    for k in range(39):  # moving: 40 repeats in a row trip (the count held at rest: 0)
        status = rig.step(wrench=np.ones(6))
    assert status[0] == 0
    status = rig.step(wrench=np.ones(6))
    assert cause(status[0]) == "ft_frozen"
    assert status[1] == pytest.approx((rig.k - 1) * H)  # the update at the last sample
    assert rig.select("wrench_select") == SAFE and rig.select("command_select") == SAFE
    assert rig.select("drive_stop") == HEALTHY


def test_ft_frozen_check_off():
    rig = Rig(ft_frozen_samples=0)
    for k in range(200):
        status = rig.step(wrench=np.ones(6))
    assert status[0] == 0


@pytest.mark.parametrize("v, dr_d, trips", [(0.01, 0.0, True), (0.0, 0.1, True),
                                            (0.0, 0.0, False)])
def test_encoders_frozen_count_while_the_joints_should_move(v, dr_d, trips):
    # The reading's own velocity, or the plan's, says the joints move: 10 repeats trip. At
    # rest with the plan still, a repeat is what an ideal encoder at a fixed point reads.
    rig = Rig()
    rig.x = np.r_[Q0, np.full(6, v)]
    command = rig.block.GetInputPort("command").Eval(rig.context).copy()
    command[3:6] = [0.0, dr_d, 0.0]
    rig.step(command=command)
    for k in range(9):
        status = rig.step(moving=False)
    assert status[0] == 0
    status = rig.step(moving=False)
    assert cause(status[0]) == ("encoders_frozen" if trips else None)
    if trips:  # the drives' own stop; the controller's command is left alone
        assert rig.select("drive_stop") == SAFE
        assert rig.select("command_select") == HEALTHY == rig.select("wrench_select")


def test_encoders_nonfinite():
    rig = Rig()
    rig.step()
    rig.x = np.full(12, np.nan)
    for k in range(10):
        status = rig.step(moving=False)
    assert cause(status[0]) == "encoders_nonfinite"


def test_radars_dark_count_in_contact_only():
    # 50 ms allowed: dark out of contact holds the count, in contact it runs; a return
    # resets it.
    rig = Rig()
    dark = np.full(4, np.inf)
    for k in range(100):
        status = rig.step(ranges=dark, t_impact=[np.nan])
    for k in range(50):
        status = rig.step(t_impact=[1.0])
    assert status[0] == 0
    rig.step(ranges=np.full(4, 0.1))
    for k in range(50):
        status = rig.step(ranges=[np.nan, np.inf, np.inf, np.nan])
    assert status[0] == 0
    status = rig.step()
    assert cause(status[0]) == "radars_dark"


def test_a_blind_hold_that_lasts_trips():
    # 50 ms allowed (radars_dark_s): a hold of 50 periods passes, the count starts again
    # after it; the 51st period of a hold trips, into the safe state.
    rig = Rig()
    for k in range(50):
        status = rig.step(blind_hold=[1.0], t_impact=[np.nan])
    rig.step(blind_hold=[0.0])
    for k in range(50):
        status = rig.step(blind_hold=[1.0])
    assert status[0] == 0
    status = rig.step()
    assert cause(status[0]) == "blind_hold" and rig.select("command_select") == SAFE


def test_the_trip_latches():
    rig = Rig()
    rig.step()
    for k in range(21):
        rig.step(wrench=np.full(6, np.nan))
    t_trip = rig.status()[1]
    for k in range(50):  # the sensor recovers: the supervisor does not
        status = rig.step(wrench=np.full(6, k * 1.0))
    assert cause(status[0]) == "ft_nonfinite" and status[1] == t_trip
    assert rig.select("command_select") == SAFE


def test_safe_command_releases_stops_backs_off_and_holds():
    # Tripped while sliding at 0.1 m/s along +y (no acceleration) and pushing 90 N: the
    # force ramps to 0 at 180 N/s (0.5 s), the reference stops on a quintic from 0.1 m/s
    # (T >= 0.5 s, 1.875 v / a = 0.375 s, sqrt(5.78 v / j) = 0.48 s: T = 0.5 s) at
    # v T / 2 = 25 mm; then from the tool's position (normal component) it moves 50 mm
    # along -x_T in max(1.875 d / v, sqrt(5.7735 d / a), (60 d / j)^(1/3)) = 1.063 s.
    rig = Rig()
    rig.step()
    for k in range(21):
        rig.step(wrench=np.full(6, np.nan))
    t_trip = rig.status()[1]
    n = arm_state(Q0).R_WT[:, 0]
    p_tool = arm_state(Q0).p_WT
    r, f, s_f = [], [], []
    for k in range(1800):
        rig.step(wrench=np.full(6, np.nan))
        c = rig.command()
        r.append(c[:3]), f.append(c[9]), s_f.append(c[10:])
    r, f, s_f = np.array(r), np.array(f), np.array(s_f)
    t = t_trip + H * np.arange(1, 1801)
    np.testing.assert_allclose(f[t < t_trip + 0.5], 90.0 - 180.0 * (t[t < t_trip + 0.5]
                                                                    - t_trip), atol=1e-9)
    assert np.all(f[t >= t_trip + 0.5] == 0.0)
    release = t < t_trip + 0.5 - 1e-9
    np.testing.assert_array_equal(s_f[release], np.tile([1.0, 0.0], (release.sum(), 1)))
    stop = r[np.searchsorted(t, t_trip + 0.5) - 1]
    np.testing.assert_allclose(stop, [1.52, 0.025, 1.2], atol=1e-4)
    back = t >= t_trip + 0.5 + 1e-9
    np.testing.assert_array_equal(s_f[back], np.tile([0.0, 1.0], (back.sum(), 1)))
    start = [1.52, 0.025, 1.2] + n * (n @ (p_tool - [1.52, 0.025, 1.2]))
    T_b = backoff_duration(0.05, 0.1, 0.5, 2.5)
    assert T_b == pytest.approx((60 * 0.05 / 2.5) ** (1 / 3))
    held = t > t_trip + 0.5 + T_b + 1e-9
    np.testing.assert_allclose(r[held], np.tile(start - 0.05 * n, (held.sum(), 1)),
                               atol=1e-4)
    # Within each phase never faster than v_max (at the switch the reference's normal
    # component, which S_f = 1 ignored, takes the tool's: no jump of the position error).
    for phase in (release, back):
        steps = np.linalg.norm(np.diff(r[phase], axis=0), axis=1)
        assert steps.max() <= 0.1 * H + 1e-9


def test_quintic_stop_meets_its_ends_and_limits():
    for v0, a0 in (([0.1, 0, 0], [0, 0, 0]), ([0.06, 0, 0], [0.5, 0, 0]),
                   ([0.0, 0.07, -0.02], [0.0, -0.3, 0.1])):
        T, c = quintic_stop(v0, a0, 0.5, 2.5, T_min=0.2)
        tau = np.linspace(0, T, 2001)
        p = np.array([np.polyval(c[::-1, i], tau) for i in range(3)]).T
        v, a = np.gradient(p, tau, axis=0), None
        np.testing.assert_allclose(c[1], v0), np.testing.assert_allclose(2 * c[2], a0)
        end = [np.polyval(np.polyder(c[::-1, i], m), T) for m in (1, 2) for i in range(3)]
        np.testing.assert_allclose(end, 0.0, atol=1e-9)
        a = np.gradient(v, tau, axis=0)
        j = np.gradient(a, tau, axis=0)
        assert T >= 0.2 and np.linalg.norm(a, axis=1).max() <= 0.5 * 1.01
        assert np.linalg.norm(j[5:-5], axis=1).max() <= 2.5 * 1.01


def test_the_scenario_checks_the_supervisor():
    for text, words in (
            ("safety: {supervisor: {ft_frozen_samples: 20}}\n"
             "sensors: {force_torque: {resolution: [0.00265957, 0.00531915, 0.00531915, "
             "0.25, 0.25, 0.25], noise_std: [0.00066489, 0.00132979, 0.00132979, 0.0625, "
             "0.0625, 0.0625]}}", ["ft_frozen_samples = 20", "[38, 10000]"]),
            ("sensors: {force_torque: {resolution: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]}}",
             ["ft_frozen_samples = 40", "0 (off)"]),
            ("safety: {supervisor: {ft_channel_frozen_samples: 100}}\n"
             "sensors: {force_torque: {resolution: [0.00265957, 0.00531915, 0.00531915, "
             "0.25, 0.25, 0.25], noise_std: [0.00066489, 0.00132979, 0.00132979, 0.0625, "
             "0.0625, 0.0625]}}", ["ft_channel_frozen_samples = 100", "[226, 10000]"]),
            ("faults: {ft_frozen_components: [7]}", ["faults.ft_frozen_components"]),
            ("faults: {encoders_frozen_joints: [2, 2]}", ["faults.encoders_frozen_joints"]),
            ("safety: {supervisor: {ft_timeout_s: 0.001}}", ["ft_timeout_s", "[0.002, 1]"]),
            ("safety: {supervisor: {encoder_frozen_samples: 1}}", ["encoder_frozen_samples"]),
            ("safety: {supervisor: {backoff: 0.0}}", ["safety.supervisor.backoff"]),
            ("safety: {supervisor: {release_rate: -1.0}}", ["release_rate"]),
            ("safety: {supervisor: {radars_dark_diameters: 0.0}}", ["radars_dark_diameters"]),
            ("controller: {ft_tare_s: 0.0}", ["controller.ft_tare_s"])):
        with pytest.raises(ScenarioError) as error:
            load_scenario(text=text)
        assert all(word in str(error.value) for word in words), str(error.value)
    assert load_scenario(text="safety: {supervisor: {ft_frozen_samples: 0}}\nsensors: "
                         "{force_torque: {resolution: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]}}")


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="ft_frozen_samples"):
        Supervisor(**{**ARGS, "ft_frozen_samples": 1})
    with pytest.raises(ValueError, match="backoff"):
        Supervisor(**{**ARGS, "backoff": 0.0})


def test_safe_switch_ports():
    switch = safe_switch(3)
    assert switch.GetInputPort("healthy").get_index() == HEALTHY
    assert switch.GetInputPort("safe").get_index() == SAFE


@pytest.mark.parametrize("watched, trips", [(True, True), (False, False)])
def test_one_frozen_ft_component_trips_when_watched(watched, trips):
    # f_x (component 4) stuck while the other five and the arm change: 30 readings in a row
    # with it repeated trip (the whole-vector count never starts: the vector changes).
    rig = Rig(ft_channel_frozen_samples=30, ft_channels=[False] * 3 + [watched] + [False] * 2)
    status = None
    for k in range(29 + 1):
        wrench = np.full(6, 1e-3 * (k + 1))
        wrench[3] = 5.0
        status = rig.step(wrench=wrench)
        assert status[0] == 0  # the first reading is not a repeat: 29 repeats so far
    wrench[:] = 0.5
    wrench[3] = 5.0
    status = rig.step(wrench=wrench)
    assert cause(status[0]) == ("ft_frozen" if trips else None)


def test_one_frozen_joint_trips_while_the_others_move():
    # Joint 2's q and v repeat while the other joints move: after its first held reading,
    # 10 repeats in a row trip.
    rig = Rig()
    for k in range(11):
        rig.x[1] = 0.42  # held
        status = rig.step()
        assert status[0] == 0 if k < 10 else cause(status[0]) == "encoders_frozen"
    assert rig.select("drive_stop") == SAFE


def test_one_joint_that_moves_only_in_velocity_is_not_frozen():
    # A quantized q may hold while v (noisy) changes: no repeat of [q_j; v_j].
    rig = Rig()
    for k in range(50):
        rig.x[1] = 0.42
        rig.x[7] = 0.01 + 1e-4 * k
        status = rig.step()
    assert status[0] == 0


@pytest.mark.parametrize("port, expected", [("measured_state", "encoders_nonfinite"),
                                            ("wrench", "ft_nonfinite")])
def test_a_nan_from_the_first_sample_is_nonfinite_not_frozen(port, expected):
    # The memory starts as NaN: a NaN reading from the start is never "the same reading".
    rig = Rig()
    nan = np.full(12 if port == "measured_state" else 6, np.nan)
    status = None
    for k in range(25):
        if port == "measured_state":
            rig.set(measured_state=nan)
            rig.k += 1
            rig.simulator.AdvanceTo(rig.k * H)
            status = rig.status()
        else:
            status = rig.step(wrench=nan)
        if status[0]:
            break
    assert cause(status[0]) == expected
