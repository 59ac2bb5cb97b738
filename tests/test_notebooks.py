"""The notebooks in notebooks/ run top to bottom, shortened, and are stored without outputs.

Each notebook starts with a cell tagged ``parameters`` that defines ``END_TIME`` (simulated
s). The test inserts a cell after it that caps END_TIME at SHORT_END_TIME, executes the
notebook in memory with nbclient (the stored file is not touched) and fails on any cell
error. A last cell per notebook checks that the shortened run still tells its story.
"""

import json
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
SHORT_END_TIME = 1.6
"""s: past the first contact in both transitions (direct ~0.9 s, smooth ~1.3 s)."""
SHORT_END_TIMES = {"04_stability_margins.ipynb": 2.6}
"""s, for the notebooks that need longer: the margins linearize a sliding contact, and the
dwell on the wall ends at 2.3 s."""
KERNEL_NAME = "grinding-tests"
CELL_TIMEOUT_S = 300

CHECKS = {
    "01_paper_scenario.ipynb": """
assert run.failure is None, run.failure
assert abs(run.t[-1] - END_TIME) < 2 * scenario.controller.control_period
assert np.isfinite(metrics["t_contact_s"]), "the shortened run must reach the wall"
""",
    "02_wrist_admittance.ipynb": """
assert worst < 1e-9 and others < 1e-12, (worst, others)
for _, zeta, overshoot, t_peak, overshoot_formula, t_peak_formula in rows:
    if zeta < 1:
        assert abs(overshoot - overshoot_formula) < 1e-3 and abs(t_peak - t_peak_formula) <= h
""",
    "04_stability_margins.ipynb": """
assert abs(op.context.get_time() - END_TIME) <= scenario.controller.control_period
assert M.spectral_radius(lin.A) < 1 and report["force"]["phase_margin_deg"] > 0
assert k_pf_max > K_PF and limits["+1 sample of F/T delay"]["K_PF"] < k_pf_max
assert len(filter_rows) == len(FILTER_HZ) and all(k > 0 for _, k in filter_rows)
""",
    "03_smooth_vs_direct.ipynb": """
assert all(run.failure is None for run in runs.values())
# From the logs, not from compute_metrics: the first sample in contact, the impact window
# (0.5 s) after it, the true normal force F and the force loop's reference F_d.
impact = {}
for name, run in runs.items():
    f = run.logs["contact_truth"][:, SIGNALS.index("f_normal")]
    touched = np.flatnonzero(run.logs["contact_truth"][:, SIGNALS.index("in_contact")] > 0.5)
    t0 = run.t[touched[0]]
    window = (run.t >= t0) & (run.t <= t0 + 0.5)
    overshoot = float(np.max(f[window] - run.logs["f_d"][window, 0]))  # not clamped at 0
    # The touch itself, a momentum transfer of a few ms: the largest force in its 20 ms.
    peak = float(np.max(f[(run.t >= t0) & (run.t <= t0 + 0.02)]))
    impact[name] = (overshoot, peak)
    # compute_metrics' overshoot is the same number, clamped at 0.
    assert abs(metrics[name]["impact_force_overshoot_N"] - max(overshoot, 0.0)) < 1e-9
print(impact)
(direct_overshoot, direct_peak), (smooth_overshoot, smooth_peak) = (impact["direct"],
                                                                    impact["smooth"])
assert smooth_overshoot < 5.0, impact  # negligible (paper, Fig. 11b), whatever its sign
assert smooth_peak > 0 and direct_peak > 5 * smooth_peak, impact  # a ratio of two touches
assert direct_overshoot > 50.0, impact  # the paper's is over 100 N (Fig. 11a)
""",
    # The user's impedance law ran in the force loop's place: it touched softly (the
    # paper's 5 N, Fig. 11b) and, sample by sample after contact, commanded its own law
    # (within the one ramp step its logged F_d is ahead by).
    "05_your_own_block.ipynb": """
assert all(run.failure is None for run in runs.values())
assert np.isfinite(metrics["impedance"]["t_contact_s"]), "the shortened run must reach the wall"
assert metrics["impedance"]["impact_force_overshoot_N"] <= 5.0, metrics["impedance"]
assert residual.size > 100
assert residual.max() <= Lambda_nn / M_d * ramp_rate * c.control_period + 1e-9, residual.max()
assert not np.array_equal(runs["impedance"].logs["f_cmd"], runs["paper"].logs["f_cmd"])
""",
}


@pytest.fixture(scope="module")
def kernel_name(tmp_path_factory):
    """A kernel spec that runs ipykernel in this interpreter (the venv's), found first.

    JUPYTER_PATH comes before the user's and the system's Jupyter directories, so a
    ``python3`` kernel of another Python elsewhere on the machine cannot be picked up.
    """
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / KERNEL_NAME
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "grinding tests",
        "language": "python",
    }))
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("JUPYTER_PATH", str(root))
        patch.setenv("JUPYTER_RUNTIME_DIR", str(root / "runtime"))  # connection files
        yield KERNEL_NAME


def _parameters_index(nb) -> int:
    tagged = [i for i, cell in enumerate(nb.cells)
              if "parameters" in cell.get("metadata", {}).get("tags", [])]
    assert len(tagged) == 1, "exactly one cell tagged 'parameters'"
    assert nb.cells[tagged[0]].cell_type == "code"
    assert "END_TIME" in nb.cells[tagged[0]].source
    return tagged[0]


def _shortened(path: Path):
    nb = nbformat.read(path, as_version=4)
    i = _parameters_index(nb)
    short = SHORT_END_TIMES.get(path.name, SHORT_END_TIME)
    nb.cells.insert(i + 1, nbformat.v4.new_code_cell(
        f"END_TIME = {short} if END_TIME is None else min(END_TIME, {short})",
        metadata={"tags": ["injected-parameters"]}))
    nb.cells.append(nbformat.v4.new_code_cell(CHECKS[path.name].strip()))
    return nb


def _outputs(nb):
    return [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]


@pytest.mark.parametrize("path", [
    pytest.param(p, id=p.stem, marks=pytest.mark.xdist_group(f"notebook {p.stem}"))
    for p in NOTEBOOKS])  # each its own group: the workers share them out
def test_notebook_runs(path, kernel_name):
    assert path.name in CHECKS, f"add a check for {path.name} to CHECKS"
    nb = _shortened(path)
    client = NotebookClient(nb, kernel_name=kernel_name, timeout=CELL_TIMEOUT_S,
                            resources={"metadata": {"path": str(path.parent)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    outputs = _outputs(nb)
    assert not [out for out in outputs if out.output_type == "error"]
    # The figures rendered inline (not swallowed by a non-interactive backend).
    assert any("image/png" in out.get("data", {}) for out in outputs), "no inline figure"
    warnings = [out.text for out in outputs
                if out.output_type == "stream" and out.name == "stderr"]
    assert not any("non-interactive" in text for text in warnings), warnings


def test_notebooks_are_stored_without_outputs():
    assert len(NOTEBOOKS) >= 4, f"expected at least 4 notebooks in {NOTEBOOK_DIR}"
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        nbformat.validate(nb)
        _parameters_index(nb)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [], f"{path.name}: a cell has stored outputs"
                assert cell.execution_count is None, f"{path.name}: a cell has an execution count"
