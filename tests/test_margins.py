"""The paper's closed loop linearized in contact (grinding.analysis.margins, stability_map):
stable, its loops where the physics puts them, and a gain past the predicted boundary
unstable in the simulation too. One settled contact is shared by the module (~3.3 s simulated)."""

import numpy as np
import pytest

from grinding.analysis import margins as M
from grinding.analysis import stability_map as S
from grinding.cli import main
from grinding.scenario import Scenario


@pytest.fixture(scope="module")
def settled():
    return M.settle(Scenario())


@pytest.fixture(scope="module")
def lin(settled):
    return M.linear_model(settled)


def test_the_papers_closed_loop_is_stable_in_contact(settled, lin):
    assert settled.world_output("f_norm")[0] == pytest.approx(90.0, abs=1.0)  # eq. (14)'s F_final
    assert M.spectral_radius(lin.A) < 1
    names = {entry.meaning for entry in lin.states}
    assert {f"joint_{j}_{x}" for j in range(1, 7) for x in "qw"} <= names  # the arm's state
    held = {str(entry).split("[")[0] for entry, _ in lin.held}
    assert "grinding/world/radars" in held  # between its 100 Hz samples, x+ = x


def test_a_decade_of_difference_step_changes_nothing(settled, lin):
    other = M.linear_model(settled, step=M.STEP / 10)
    assert M.spectral_radius(other.A) == pytest.approx(M.spectral_radius(lin.A), abs=1e-5)
    force = [M.loop_margins(M.loop(x, M.FORCE_COMMAND))["phase_margin_deg"] for x in (lin, other)]
    assert force[0] == pytest.approx(force[1], abs=0.1)


def test_breaking_and_closing_a_loop_gives_back_the_closed_loop(lin):
    for name in M.LOOPS:
        G = M.loop(lin, name)
        n = len(G.inputs)
        again = G.close([(i, i) for i in range(n)])  # u = y, as the diagram connects it
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(again.A)),
                                   np.sort_complex(np.linalg.eigvals(lin.A)), atol=1e-8)


def test_the_force_loop_at_low_frequency_is_its_integral_action(settled, lin):
    # Below the contact's dynamics the force follows its command (F = F_cmd), so broken at
    # F_cmd the loop is the law's own, L = K_PF + K_IF / (j omega) (eq. 7 with integral):
    # |L| = K_IF / omega at 0.1 rad/s.
    c = settled.scenario.controller
    G = M.loop(lin, M.FORCE_COMMAND)
    L = -G.frequency_response([0.1])[0, 0, 0]
    assert abs(L) == pytest.approx(abs(c.K_PF + c.K_IF / 0.1j), rel=0.02)
    margins = M.loop_margins(G)
    assert margins["phase_margin_deg"] > 0 and margins["open_loop_poles_outside_unit_circle"] == 0


def test_K_PF_past_the_predicted_boundary_is_unstable_in_simulation(settled):
    """The loader refuses K_PF >= 1; built in Python, K_PF 15 % above the model's largest
    stable value diverges in the simulation, 15 % below it does not."""
    A0, slopes, _ = S.gain_family(settled, gains=("K_PF",))
    k_star = S.largest_stable(A0, slopes["K_PF"], settled.scenario.controller.K_PF)
    assert k_star > 1
    inside, outside = (M.with_gains(settled, K_PF=f * k_star) for f in (0.85, 1.15))
    assert M.spectral_radius(M.linear_model(outside).A) > 1
    assert S.trial(outside).unstable
    assert M.spectral_radius(M.linear_model(inside).A) < 1
    assert not S.trial(inside).unstable


def test_a_slow_divergence_below_50_hz_is_unstable_in_simulation(settled):
    """An undamped wrist admittance (zeta_i = 0) behind a 5 Hz F/T filter: the model's least
    stable mode, at 3.8 Hz, grows at sigma = ln|z| / h (5.0 1/s); run as long as a growth
    of e^8 needs (8 / sigma = 1.6 s), the kick's deviation grows from the second quarter to
    the last (a stable loop's decays, as at 0.85 K* of K_PF above). The kicked force's part
    above ~50 Hz (minus its 20 ms moving mean) stays below the kick over the first half,
    while the mode grows there unseen: a check on it alone, over a run that long, calls the
    divergence stable."""
    undamped = M.with_gains(settled, wrench_filter_hz=5.0, wrist={"zeta_i": 0.0})
    z = S.least_stable_mode(undamped)
    assert abs(z) > 1 and abs(np.angle(z)) / (2 * np.pi * settled.period) < 50
    duration = S.validation_duration(z, settled.period)
    assert duration == pytest.approx(8 * settled.period / np.log(abs(z)))
    diverging = S.trial(undamped, duration)
    assert diverging.unstable and diverging.late > diverging.middle
    t, force = S.normal_force(undamped, S.kicked_context(undamped, 1.0), duration)
    n = round(0.02 / settled.period)
    above_50_hz = force[n - 1:] - np.convolve(force, np.ones(n) / n, mode="valid")
    first_half = (t[n - 1:] >= duration / 4) & (t[n - 1:] < duration / 2)
    assert np.abs(above_50_hz[first_half]).max() < diverging.kick


def test_a_band_narrower_than_the_grid_is_found():
    """A(K) = [[K - c, 1], [-(1 + eps), c - K]]: complex eigenvalues with |z|^2 = det =
    1 + eps - (K - c)^2 while |K - c| < 1, so unstable only for |K - c| < sqrt(eps) = 1e-4
    (a band 2e-4 wide at c = 10), stable on both sides up to |K - c| = sqrt(2 + eps)
    (real eigenvalues +-sqrt((K - c)^2 - 1 - eps) then)."""
    c, eps, k0 = 10.0, 1e-8, 9.0
    A = lambda k: np.array([[k - c, 1.0], [-(1 + eps), c - k]])  # noqa: E731
    dA = A(k0 + 1) - A(k0)
    assert M.spectral_radius(A(c)) == pytest.approx(np.sqrt(1 + eps), rel=1e-15)
    # the 400 geometric points from k0 to 1e4 step 1.8 % (0.18 at K = 10): none in the band
    grid = np.geomspace(k0 * 1.001, 1e4, 400)
    assert not np.any(np.abs(grid - c) < np.sqrt(eps))
    assert all(M.spectral_radius(A(k)) < 1 for k in grid if k < c + np.sqrt(2))
    assert S.largest_stable(A(k0), dA, k0) == pytest.approx(c - np.sqrt(eps), rel=1e-12)
    # without the band (eps < 0: the dome stays below 1), the boundary where the real
    # eigenvalue leaves the unit circle, |K - c| = sqrt(2 + eps)
    stable_dome = lambda k: np.array([[k - c, 1.0], [-(1 - eps), c - k]])  # noqa: E731
    assert S.largest_stable(stable_dome(k0), dA, k0) == pytest.approx(c + np.sqrt(2 - eps),
                                                                        rel=1e-12)


def test_margins_command_rejects_a_bad_scenario_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {K_PF: 1.5}\n")
    assert main(["margins", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "controller.K_PF" in err[0]


def test_with_noisy_sensors_the_quiet_world_trips_no_frozen_watch():
    # The loops are linearized in a world without sensor noise; the supervisor's watch of
    # each F/T component (armed by the Mini45's noise) would read its repeats as a frozen
    # sensor at 0.25 s and stop the approach: the linearization point turns it off.
    from pydrake.systems.analysis import Simulator

    from grinding.model.robot import set_arm_positions
    from grinding.plant.world import world_plant
    from grinding.scenario import load_scenario
    from grinding.visualization import find_system

    point = M.linearization_point(load_scenario("realistic_sensors"))
    assert point.scenario.safety.supervisor.ft_channel_frozen_samples == 0
    diagram, built = M.loop_diagram(point)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    M._close_injections(diagram, context)
    plant = world_plant(built.world)
    set_arm_positions(plant, plant.GetMyMutableContextFromRoot(context), point.q0)
    simulator.AdvanceTo(0.4)  # past the watch's 250 samples after the tare
    supervisor = find_system(diagram, "supervisor")
    assert supervisor.GetOutputPort("status").Eval(
        supervisor.GetMyContextFromRoot(context))[0] == 0
