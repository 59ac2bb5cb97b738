"""The run's figures (grinding/analysis/figures.py) explain themselves: the first contact and
the metrics' windows marked, each bound drawn on what it judges, a note where the disc never
touched. One short run in free space (0.2 s), and the same logs with a contact written into
the ground truth from t = 0.1 s (the windows come from the logs alone)."""

import dataclasses as dc

import matplotlib.pyplot as plt
import numpy as np
import pytest

from grinding.analysis.figures import mark_windows, write_figures
from grinding.plant.contact_monitor import SIGNALS
from grinding.scenario import Scenario
from grinding.simulate import simulate

IN_CONTACT = SIGNALS.index("in_contact")


@pytest.fixture(scope="module")
def free_run():
    return simulate(Scenario(), end_time=0.2)


def _touched_at(run, t0):
    truth = run.logs["contact_truth"].copy()
    truth[:, IN_CONTACT] = run.t >= t0
    return dc.replace(run, logs={**run.logs, "contact_truth": truth})


def test_windows_marked_from_the_logs(free_run):
    fig, ax = plt.subplots()
    mark_windows(free_run, ax, legend=True)
    assert not ax.lines and not ax.patches  # no contact: nothing to mark
    mark_windows(_touched_at(free_run, 0.1), ax, legend=True)
    (line,) = ax.lines
    assert line.get_xdata()[0] == pytest.approx(0.1) and line.get_label() == "first contact"
    (impact,) = ax.patches  # 0.1 s to the end (0.2 s), inside the 0.5 s impact window
    x0, x1 = impact.get_x(), impact.get_x() + impact.get_width()
    assert (x0, x1) == (pytest.approx(0.1), pytest.approx(0.2))
    assert impact.get_label() == "impact window (metrics)"
    plt.close(fig)


def test_each_bound_on_what_it_judges_and_a_note_without_contact(free_run, tmp_path,
                                                                   monkeypatch):
    drawn = {}
    real_save = plt.Figure.savefig

    def keep(fig, path, **kwargs):
        drawn[path.name] = fig
        return real_save(fig, path, **kwargs)
    monkeypatch.setattr(plt.Figure, "savefig", keep)
    monkeypatch.setattr(plt, "close", lambda fig: None)
    write_figures(free_run, tmp_path)
    assert {p.name for p in tmp_path.glob("*.png")} == set(drawn)
    judged = drawn["fig08_position_error.png"].axes[1]  # before contact 1 mm, in it 5 mm
    assert sorted(line.get_ydata()[0] for line in judged.lines
                  if line.get_label().startswith("bound")) == [1.0, 5.0]
    error = drawn["fig11_12_force.png"].axes[1]
    assert sorted(line.get_ydata()[0] for line in error.lines if line.get_linestyle() == "--"
                  ) == [-2.0, 2.0]
    cop = drawn["fig15_centre_of_pressure.png"].axes[0]
    assert any("no contact" in text.get_text() for text in cop.texts)
    assert [p.get_radius() for p in cop.patches if p.get_label().startswith("target")] == [10.0]
