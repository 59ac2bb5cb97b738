"""grinding.model.checks: a scenario's arm checked against its model when it is run, the start
solved by inverse kinematics, the gains derived from the model; bad arms exit 2 with one
line naming what is wrong."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed

from grinding.model.checks import start_configuration, wrist_axes_offset
from grinding.model.operating_point import checked
from grinding.cli import main
from grinding.model.robot import MODELS_DIR, make_arm_model, set_arm_positions
from grinding.scenario import PROJECT_ARM_Q0, Scenario, ScenarioError, load_scenario
from grinding.model.arm_state import wrist_roles
from grinding.systems.paper.arm_model import ArmModel
from grinding.model.gains import admittance_gains, feedthrough_gain

SCENARIOS = Path(__file__).resolve().parents[1] / "grinding" / "scenarios"
ARM = (MODELS_DIR / "grinding_arm.urdf").read_text()
Q0 = "[0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 0.0]"


def _tcp(model, q):
    context = model.CreateDefaultContext()
    set_arm_positions(model, context, q)
    return model.GetFrameByName("tcp").CalcPoseInWorld(context)


def test_the_project_arm_and_its_gains():
    # The README's hand derivation: omega_i = 7 rad/s gives M_i = 20 / 49 = 0.408 kg m^2
    # and a feedthrough of 0.78 on joints 5-6 (0.268 kg m^2 each); K_Dn = 150 /s for
    # zeta = 0.78 on Lambda_nn = 26 kg. The derived gains land on those numbers.
    s = checked(Scenario())
    assert s.arm.q0 == list(PROJECT_ARM_Q0)
    assert s.controller.wrist.omega_i == pytest.approx(7.0, abs=1e-3)
    assert s.controller.K_Dn == pytest.approx(150.0, rel=0.01)
    w, h = s.controller.wrist, s.controller.control_period
    model = make_arm_model()
    H = ArmModel(model).evaluate(s.arm.q0, np.zeros(6)).H
    M, D, K = admittance_gains(w.omega_i, w.zeta_i, w.K_i / w.omega_i**2)
    gain = feedthrough_gain(H.diagonal()[3:], M, D, K, w.omega_pd**2, 2 * w.omega_pd, h)
    assert gain.max() == pytest.approx(w.feedthrough_gain, rel=1e-6)
    assert checked(s) == s  # a checked scenario is complete: checking it changes nothing


def test_start_solved_by_inverse_kinematics():
    # Without q0, the disc centre at task.start with the axis along +x: the project arm's
    # start is found again (its q0 points the axis 4e-6 rad off +x, hence 1e-5 rad).
    model = make_arm_model()
    start = _tcp(model, PROJECT_ARM_Q0).translation()
    s = load_scenario(text=f"arm: {{q0: []}}\ntask: {{start: {start.tolist()}}}")
    q0 = start_configuration(s, model)
    X = _tcp(model, q0)  # within the IK solver's feasibility tolerance, ~1e-6
    np.testing.assert_allclose(X.translation(), start, atol=1e-5)
    np.testing.assert_allclose(X.rotation().matrix()[:, 0], [1, 0, 0], atol=1e-5)
    np.testing.assert_allclose(q0, PROJECT_ARM_Q0, atol=1e-5)


def test_kuka_start_roles_and_gains():
    # The roll-bend-roll wrist meets at one point (A4-A6 through the wrist centre); the
    # start puts A5 well away from the wrist's singularity (A4 in line with A6), the tool
    # upright (A6 at mid-range); A6, the flange normal, is the disc axle.
    s = checked(load_scenario(SCENARIOS / "kuka_kr16_2_paper.yaml"))
    model = make_arm_model(s.arm)
    assert wrist_axes_offset(model)[0] < 1e-9
    X = _tcp(model, s.arm.q0)  # within the IK solver's feasibility tolerance, ~1e-6
    np.testing.assert_allclose(X.translation(), [1.43, 0, 1.2], atol=1e-5)
    np.testing.assert_allclose(X.rotation().matrix()[:, 0], [1, 0, 0], atol=1e-5)
    assert abs(s.arm.q0[4]) > math.radians(30) and abs(s.arm.q0[5]) < 1e-3
    roles = wrist_roles(model, s.arm.q0)
    assert (roles.names[roles.axle], roles.pointing) == ("joint_a6", (0, 1))
    assert s.controller.K_Dn > 0 and s.controller.wrist.omega_i > 0
    # written out, the checked scenario loads again as it is (what a run's scenario.yaml is)
    assert load_scenario(text=yaml_dump_typed(s)) == s


def _arm_file(tmp_path, text):
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    return path


BAD_ARMS = [
    # (what is changed in the project's arm file, q0 given, words of the one line)
    (lambda t: t.replace('<limit lower="-2.62" upper="2.62" velocity="2.5" effort="450"/>',
                         '<limit lower="-2.62" upper="2.62" velocity="2.5" effort="0"/>'),
     True, ["arm.urdf", "joint_3", "effort"]),
    (lambda t: t.replace('velocity="4.0" effort="120"/>\n    <dynamics damping="0.5"'
                         ' friction="0"/>\n  </joint>\n  <transmission type="SimpleTransmission"'
                         ' name="joint_5_transmission">',
                         'effort="120"/>\n    <dynamics damping="0.5" friction="0"/>\n  </joint>\n'
                         '  <transmission type="SimpleTransmission" name="joint_5_transmission">'),
     True, ["arm.urdf", "joint_5", "velocity limit"]),
    (lambda t: t.replace('<joint name="joint_6" type="revolute">\n    <parent link="link_5"/>\n'
                         '    <child link="link_6"/>\n    <origin xyz="0 0 0"',
                         '<joint name="joint_6" type="revolute">\n    <parent link="link_5"/>\n'
                         '    <child link="link_6"/>\n    <origin xyz="0 0.005 0"'),
     # joint 6's axis 5 mm off the others: the point nearest all three is 2.5 mm from it
     True, ["arm.urdf", "spherical wrist", "joint_4", "2.5 mm", "1 mm"]),
    (lambda t: t.replace('<joint name="joint_4" type="revolute">',
                         '<joint name="joint_4" type="fixed">'),
     False, ["arm.urdf", "six revolute joints"]),
    (lambda t: t, "flange", ["arm.flange", "'link_9'", "no body or frame"]),
]


@pytest.mark.parametrize("edit, q0, words", BAD_ARMS)
def test_bad_arms_exit_2_with_one_line(tmp_path, capsys, edit, q0, words):
    path = _arm_file(tmp_path, edit(ARM))
    flange = "link_9" if q0 == "flange" else "link_6"
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"arm: {{urdf: arm.urdf, flange: {flange}"
                        + (f", q0: {Q0}}}\n" if q0 else "}\ntask: {start: [1.43, 0, 1.2]}\n"))
    assert path.parent == scenario.parent  # the arm's file is found beside the scenario
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    for word in words:
        assert word in err, err


@pytest.mark.parametrize("text, words", [
    # The elbow stretched (q3 = -pi/2): joints 1-3 cannot move the tcp along the arm.
    ("arm: {q0: [0.0, 0.4, -1.5707963, 0.0, 0.3, 0.0]}",
     ["arm.q0", "singularity of ['joint_1', 'joint_2', 'joint_3']", "task.v_max"]),
    # Joint 5 at 90 deg: joint 6's axis in line with joint 4's, the wrist turns about two.
    ("arm: {q0: [0.0, 0.420849, -0.1475772, 0.0, 1.5707963, 0.0]}",
     ["arm.q0", "singularity of the wrist ['joint_4', 'joint_5', 'joint_6']"]),
    ("arm: {q0: [0.0, 0.420849, -0.1475772, 0.0, -0.2732677, 1.95]}",
     ["arm.q0", "joint_6 at 1.95", "[-2, 2]", "safety.position_margin = 0.1"]),
    # Out of reach (the arm reaches about 1.6 m from its shoulder).
    ("arm: {q0: []}\ntask: {start: [3.0, 0.0, 1.2]}", ["task.start", "cannot put the disc"]),
    ("task: {start: [1.4, 0.0, 1.2]}", ["task.start", "arm.q0 is given", "arm.q0: []"]),
    ("arm: {q0: []}", ["task.start", "arm.q0 is empty"]),
])
def test_bad_starts_name_the_field(text, words):
    with pytest.raises(ScenarioError) as error:
        checked(load_scenario(text=text))
    for word in words:
        assert word in str(error.value), str(error.value)
    assert "\n" not in str(error.value)


def test_an_arm_without_q0_has_none(tmp_path):
    # A file naming another arm and no q0 does not inherit the project arm's start.
    _arm_file(tmp_path, ARM)
    path = tmp_path / "s.yaml"
    path.write_text("arm: {urdf: arm.urdf}\ntask: {start: [1.43, 0, 1.2]}\n")
    s = load_scenario(path)
    assert s.arm.q0 == [] and s.arm.urdf == str((tmp_path / "arm.urdf").resolve())
    assert re.fullmatch(r"\[.*\]", str(checked(s).arm.q0))
