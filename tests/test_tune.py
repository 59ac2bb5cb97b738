"""The tune on a reduced range: one wall, the paper's contact settled once with one extra F/T
sample, its family of linearizations shared by every test."""


import numpy as np
import pytest

from grinding.analysis import margins as M
from grinding.analysis import tune as T
from grinding.analysis.tune_run import gains_of, with_gains
from grinding.cli import main
from grinding.scenario import Scenario, ScenarioError


@pytest.fixture(scope="module")
def contact():
    op = M.settle(Scenario())
    return M.variant(op, op.scenario, extra_delay=1)


def linearized(contact, gains):
    return M.linear_model(M.variant(contact, with_gains(contact.scenario, gains)))


@pytest.fixture(scope="module")
def family(contact):
    points = T.family_points(gains_of(contact.scenario))
    return T.make_family(points, [linearized(contact, g) for g in points])


def test_the_family_gives_the_loop_at_other_gains(contact, family):
    # K_PF, K_IF, K_Dn and the position loop's gains each far from the family's base.
    gains = {**family.base, "K_PF": 0.3, "K_IF": 60.0, "K_Dn": 300.0,
             "position_bandwidth": 15.0}
    direct = T.loop_report(linearized(contact, gains))
    affine = T.loop_report(family.at(gains))
    assert affine["spectral_radius"] == pytest.approx(direct["spectral_radius"], abs=1e-6)
    for key in ("phase_margin_deg", "gain_margin_dB", "bandwidth_rad_s"):
        assert affine["force"][key] == pytest.approx(direct["force"][key], rel=1e-3)


def test_the_tuned_gains_meet_every_requirement_on_the_direct_model(contact, family):
    found = T.search([family], family.base, maxiter=8)
    assert found["feasible"]
    report = T.loop_report(linearized(contact, found["gains"]))
    slack = T.slacks(report, contact.period)
    assert min(slack.values()) >= 0, slack
    assert report["force"]["phase_margin_deg"] >= 45.0
    assert report["spectral_radius"] <= np.exp(-contact.period / 0.5)
    start = T.loop_report(family.at(family.base))
    if min(T.slacks(start, contact.period).values()) >= 0:
        # The defaults are a feasible candidate: the search cannot end slower.
        assert found["bandwidth_rad_s"] >= start["force"]["bandwidth_rad_s"] * 0.999


def test_margins_of_a_known_loop():
    # L = k z^-2: |L| = k at every frequency (no gain crossover), phase -2 omega h, which
    # reaches -180 deg at omega h = pi / 2, where L = -k: a gain margin of 1 / k.
    h = 1e-3
    omega = M.frequencies(h, 4000)
    m = T.margins(0.5 * np.exp(-2j * omega * h), omega)
    assert m["gain_margin_dB"] == pytest.approx(20 * np.log10(2.0), abs=1e-3)
    assert m["phase_margin_deg"] is None and m["lower_gain_margin_dB"] is None
    # |S| = 1 / |1 + L| reaches 1 / sqrt(2) where |1 + 0.5 z^-2| = sqrt(2):
    # 1.25 + cos(2 omega h) = 2, omega h = acos(0.75) / 2.
    assert m["bandwidth_rad_s"] == pytest.approx(np.arccos(0.75) / 2 / h, rel=1e-3)


def test_a_range_is_checked():
    assert T.stiffness_points(0.1, 100.0) == pytest.approx([0.1, 1.0, 10.0, 100.0])
    assert T.stiffness_points(2.0, 2.0) == [2.0]
    for text in ("3:1", "a", "1:2:3", "nan:1", "-1:2"):
        with pytest.raises(ScenarioError, match="--stiffness"):
            T.parse_range("--stiffness", text)


@pytest.mark.parametrize("args, says", [
    (["--stiffness", "0:10"], "--stiffness"),
    (["--stiffness", "10:1"], "--stiffness"),
    (["--curvature", "2:x"], "--curvature"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, says):
    assert main(["tune", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err


def test_an_unknown_field_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {K_PFF: 0.5}\n")
    assert main(["tune", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "K_PFF" in err
