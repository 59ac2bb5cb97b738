"""The operating point: a scenario checked against its arm's model, and what follows from
both, each value against its definition worked out by hand."""

import dataclasses as dc
import math
from pathlib import Path

import numpy as np
import pytest

from grinding.model.gains import axis_inertia
from grinding.model.operating_point import (SEED_OFFSETS, as_operating_point, checked,
                                            operating_point, seeds)
from grinding.model.robot import set_arm_positions
from grinding.scenario import PROJECT_ARM_Q0, Scenario, ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "grinding" / "scenarios"


@pytest.fixture(scope="module")
def paper():
    return operating_point(Scenario())


def test_the_safety_layer_s_forces(paper):
    # safety.force_limit_factor 1.5 and force_margin_factor 0.1 of task.force 90 N.
    assert paper.force_limit == pytest.approx(135.0)
    assert paper.force_margin == pytest.approx(9.0)
    assert paper.trip_force == pytest.approx(126.0)


def test_the_radars_and_the_blender_s_distances(paper):
    # urdf/grinding_tool.urdf: the tcp at x = 0.22 m, the radars at 0.17 m, (y, z) = +-0.085.
    assert paper.radar_setback == pytest.approx(0.05)
    np.testing.assert_allclose(np.abs(paper.radar_yz), 0.085)
    # A flat wall (no curvature allowance): D_final = 50 mm + d_final_gap 40 mm.
    assert paper.d_final == pytest.approx(0.09)
    assert paper.d_initial == pytest.approx(0.05)
    # One disc diameter (2 x 0.09 m) at task.v_max 0.1 m/s: 1.8 s blind in contact.
    assert paper.disc_radius == 0.09
    assert paper.radars_dark_s == pytest.approx(1.8)


def test_a_convex_wall_moves_d_final_by_the_radars_view():
    s = Scenario()
    s = dc.replace(s, controller=dc.replace(s.controller, wall_curvature_max=1.0))
    # the radars 0.085 m off the axis see a 1 m column 0.085^2 / 2 = 3.6 mm further
    assert operating_point(s).d_final == pytest.approx(0.09 + 0.085**2 / 2)


def test_the_tool_the_seeds_and_the_nominal_wall(paper):
    assert paper.tool_mass == 5.0  # urdf/grinding_tool.urdf
    assert paper.nominal_stiffness == Scenario().controller.design_contact_stiffness == 2.0e5
    assert paper.seeds == seeds(0) == {"encoders": 1, "force_torque": 2, "radars": 3,
                                       "disturbance": 4}
    assert seeds(7) == {name: 7 + offset for name, offset in SEED_OFFSETS.items()}
    assert len(set(seeds(7).values())) == len(SEED_OFFSETS)  # every stream its own


def test_the_start_and_the_gains_the_model_gives(paper):
    np.testing.assert_array_equal(paper.q0, PROJECT_ARM_Q0)
    # The start is the tcp at q0, by the model's forward kinematics: (1.43, 0, 1.2) m (the
    # compiled kinematics of grinding.model.arm_dynamics: Drake's to roundoff).
    context = paper.model.CreateDefaultContext()
    set_arm_positions(paper.model, context, paper.q0)
    tcp = paper.model.GetFrameByName("tcp").CalcPoseInWorld(context).translation()
    np.testing.assert_allclose(paper.p_start, tcp, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(paper.p_start, [1.43, 0.0, 1.2], atol=1e-6)
    # The project arm's gains as the scenario documents them.
    assert paper.K_Dn == pytest.approx(149.5, abs=0.1)
    assert paper.omega_i == pytest.approx(7.0, abs=0.01)
    M_i, D_i, K_i = paper.wrist_gains
    np.testing.assert_allclose(M_i, 20.0 / paper.omega_i**2)
    np.testing.assert_allclose(K_i, 20.0 * paper.stiffness_shares)
    np.testing.assert_allclose(D_i, 2 * np.sqrt(M_i * K_i))  # zeta_i = 1


def test_the_wrist_inner_pd_follows_the_control_period():
    # Left out, omega_pd is 100 rad/s at 1 ms and 100 sqrt(1 ms / h) at a period h, written
    # into the complete scenario; given, it is kept.
    for h, omega in ((1e-3, 100.0), (2e-3, 100.0 / math.sqrt(2.0)), (4e-3, 50.0)):
        s = load_scenario(text=f"controller: {{control_period: {h}}}\n"
                               f"sensors: {{force_torque: {{sample_period: {h}}}}}")
        assert s.controller.wrist.omega_pd is None
        assert checked(s).controller.wrist.omega_pd == pytest.approx(omega, rel=1e-12)
    given = load_scenario(text="controller: {wrist: {omega_pd: 80.0}}")
    assert checked(given).controller.wrist.omega_pd == 80.0


def test_the_seek_closes_the_gap_at_the_ramps_speed_on_the_design_wall(paper):
    # v = F_final / (w k) = 90 / (0.5 x 2e5) = 0.9 mm/s; the push (1 + K_PF) F_0 = Lambda_nn
    # K_Dn v: F_0 = Lambda_nn x 149.5 x 0.9e-3 / 1.8 = 1.93 N with Lambda_nn = 25.8 kg.
    c = paper.scenario.controller
    lam = axis_inertia(paper.start)
    assert lam == pytest.approx(25.8, abs=0.05)
    assert c.seek_force == pytest.approx(lam * paper.K_Dn * 0.9e-3 / 1.8, rel=1e-12)
    assert c.seek_force == pytest.approx(1.93, abs=0.005)
    # a scenario's own seek force is kept; a ramp too slow for a push above the contact
    # threshold (w = 5 s: 0.09 mm/s, a 0.35 N push) is refused, one line naming the field
    own = Scenario()
    own = dc.replace(own, controller=dc.replace(own.controller, seek_force=1.5))
    assert operating_point(own).scenario.controller.seek_force == 1.5
    slow = dc.replace(Scenario(), task=dc.replace(Scenario().task, force_ramp_s=5.0))
    with pytest.raises(ScenarioError, match=r"controller.seek_force.*push of 0.347 N.*contact_force_threshold"):
        operating_point(slow)


def test_the_complete_scenario_runs_as_it_ran(paper):
    s = paper.scenario
    assert s.controller.K_Dn == paper.K_Dn and s.controller.wrist.omega_i == paper.omega_i
    assert checked(Scenario()) == s
    assert checked(s) == s  # complete: checked again, nothing changes


def test_a_start_solved_from_task_start_replaces_it():
    op = operating_point(load_scenario(SCENARIOS / "kuka_kr16_2_paper.yaml"))
    assert op.scenario.task.start == [] and op.scenario.arm.q0 == list(op.q0)
    # the scenario's task.start, to the inverse kinematics' constraint tolerance
    np.testing.assert_allclose(op.p_start, [1.43, 0.0, 1.2], atol=1e-5)


def test_the_joint_limits_the_guard_keeps(paper):
    limits = paper.joint_limits
    np.testing.assert_array_equal(paper.position_limits, np.c_[limits["lower"], limits["upper"]])
    narrow = [[-1.0, 1.0]] * 6
    s = Scenario()
    s = dc.replace(s, safety=dc.replace(s.safety, joint_position_limits=narrow))
    np.testing.assert_array_equal(operating_point(s).position_limits, narrow)


def test_a_variant_shares_the_model_and_is_not_checked(paper):
    s = paper.scenario
    stiff = dc.replace(s, controller=dc.replace(s.controller, wrist=dc.replace(
        s.controller.wrist, K_i=2.0)))  # M_i = K_i / omega_i^2 ten times less: feedthrough > 1
    with pytest.raises(ScenarioError, match="controller.wrist.K_i"):
        operating_point(stiff)
    variant = paper.variant(stiff)
    assert variant.model is paper.model
    np.testing.assert_allclose(variant.wrist_gains[2], paper.wrist_gains[2] / 10)
    other_arm = dc.replace(s, arm=dc.replace(s.arm, flange="link_5"))
    with pytest.raises(ValueError, match="arm"):
        paper.variant(other_arm)


def test_an_operating_point_passes_as_it_is(paper):
    assert as_operating_point(paper) is paper
    assert as_operating_point(Scenario()).scenario == paper.scenario
