"""A sweep's report: summary.json, the figures and the worst cases' scenarios.

``summary.json``: the number of cases, completed, failed (the simulation stopped early) and
errors (the task raised); for every numeric metric of results.csv its ``n`` (cases with a
value), median, p95 and max over the completed cases, for a true/false one the fraction true;
and for each of ``PAPER_BOUNDS`` the fraction of *all* cases within the bound (a failed case,
or one without a value, counts as outside) with the bound's source.

Figures: ``hist_<metric>.png``, a histogram per headline metric (the bound drawn where the
paper gives one), and ``vs_<field>.png``, each headline metric against each swept field.
``worst/<metric>/<rank>_case<N>.yaml``: the ``keep_worst`` completed cases with the largest
value of each headline metric; ``failed/case<N>.yaml``: every case that did not complete.
Each is the case's full scenario, runnable as ``grinding run FILE``.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from grinding.analysis.bounds import PAPER_BOUNDS  # noqa: E402
from grinding.analysis.metrics import write_json  # noqa: E402

HEADLINE = ("impact_force_overshoot_N", "force_error_max_N", "force_error_rms_N",
            "position_error_contact_max_mm", "cop_offset_max_mm", "tool_tilt_error_max_deg")
"""The metrics a design review asks for."""
NOT_METRICS = ("case", "digest", "completed", "failure", "worker")


def _finite(values) -> np.ndarray:
    x = np.array([v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)
                  and math.isfinite(v)], float)
    return x


def summarize(rows: list, fields: list) -> dict:
    """The summary (module docstring) of ``rows`` (results.csv's, parsed), ``fields`` the
    swept fields."""
    completed = [r for r in rows if r["completed"]]
    errors = [r for r in rows if str(r.get("failure") or "").startswith("error:")]
    columns = list(dict.fromkeys(c for r in rows for c in r))
    metrics = {}
    for column in columns:
        if column in NOT_METRICS or column in fields:
            continue
        values = [r.get(column) for r in completed]
        if any(isinstance(v, bool) for v in values):
            flags = [v for v in values if isinstance(v, bool)]
            metrics[column] = {"n": len(flags),
                               "fraction_true": float(np.mean(flags)) if flags else None}
            continue
        x = _finite(values)
        if x.size == 0 and not any(isinstance(v, (int, float)) for v in values):
            continue
        metrics[column] = {"n": int(x.size),
                           "median": float(np.median(x)) if x.size else None,
                           "p95": float(np.percentile(x, 95)) if x.size else None,
                           "max": float(np.max(x)) if x.size else None}
    bounds = {}
    for metric, (bound, source) in PAPER_BOUNDS.items():
        within = sum(1 for r in completed if _finite([r.get(metric)]).size
                     and r[metric] <= bound)
        bounds[metric] = {"bound": bound, "source": source, "n_within": within,
                          "n_cases": len(rows),
                          "fraction_within": within / len(rows) if rows else None}
    return {
        "cases": len(rows), "completed": len(completed),
        "failed": len(rows) - len(completed) - len(errors), "errors": len(errors),
        "swept_fields": fields,
        "note": "median/p95/max over the completed cases; fraction_within over all cases, a "
                "case that did not complete or has no value counting as outside",
        "metrics": metrics, "paper_bounds": bounds,
    }


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _slug(name: str) -> str:
    return name.replace(".", "_")


def write_figures(rows: list, fields: list, out: Path) -> list:
    """The histograms and the metric-against-field plots of the completed ``rows``."""
    completed = [r for r in rows if r["completed"]]
    paths = []
    for metric in HEADLINE:
        x = _finite(r.get(metric) for r in completed)
        fig, ax = plt.subplots(figsize=(5, 3.4))
        if x.size:
            ax.hist(x, bins=max(5, min(30, int(np.sqrt(x.size)) * 2)))
        if metric in PAPER_BOUNDS:
            ax.axvline(PAPER_BOUNDS[metric][0], color="r", ls="--", label="paper's bound")
            ax.legend(fontsize=8)
        ax.set(xlabel=metric, ylabel="cases",
               title=f"{metric}: {x.size} of {len(rows)} cases")
        ax.grid(True, alpha=0.3)
        paths.append(_save(fig, out / f"hist_{metric}.png"))
    for field in fields:
        fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
        for ax, metric in zip(axes.flat, HEADLINE):
            pairs = [(r.get(field), r.get(metric)) for r in completed
                     if r.get(field) is not None and _finite([r.get(metric)]).size]
            xs = [p[0] for p in pairs]
            ys = [p[1] for p in pairs]
            if xs and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs):
                ax.plot(xs, ys, "o", ms=4, alpha=0.7)
                if min(xs) > 0 and max(xs) >= 10 * min(xs):  # a decade or more: log-scaled
                    ax.set_xscale("log")
            elif xs:
                labels = sorted({str(v) for v in xs})
                ax.plot([labels.index(str(v)) for v in xs], ys, "o", ms=4, alpha=0.7)
                ax.set_xticks(range(len(labels)), labels)
            if metric in PAPER_BOUNDS:
                ax.axhline(PAPER_BOUNDS[metric][0], color="r", ls="--", lw=1)
            ax.set(xlabel=field, ylabel=metric)
            ax.grid(True, alpha=0.3)
        fig.suptitle(f"headline metrics against {field} ({len(completed)} completed cases)")
        paths.append(_save(fig, out / f"vs_{_slug(field)}.png"))
    return paths


def keep_worst(rows: list, cases: list, k: int, out: Path) -> list:
    """Writes the worst ``k`` completed cases per headline metric and every case that did not
    complete as scenario files (module docstring); returns their paths."""
    for folder in ("worst", "failed"):
        shutil.rmtree(out / folder, ignore_errors=True)
    paths = []
    for metric in HEADLINE:
        ranked = sorted((r for r in rows if r["completed"] and _finite([r.get(metric)]).size),
                        key=lambda r: r[metric], reverse=True)[:k]
        for rank, r in enumerate(ranked, 1):
            path = out / "worst" / metric / f"{rank}_case{r['case']}.yaml"
            header = f"# sweep case {r['case']}: {metric} = {r[metric]:.6g}, worst {rank}\n"
            paths.append(_write(path, header + cases[r["case"]].yaml))
    for r in rows:
        if not r["completed"]:
            header = f"# sweep case {r['case']} did not complete: {r['failure']}\n"
            paths.append(_write(out / "failed" / f"case{r['case']}.yaml",
                                header + cases[r["case"]].yaml))
    return paths


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def write_report(rows: list, cases: list, sweep, out: Path) -> dict:
    """summary.json, the figures and the kept scenarios of a finished sweep."""
    summary = summarize(rows, sweep.fields)
    write_json(summary, out / "summary.json")
    write_figures(rows, sweep.fields, out)
    keep_worst(rows, cases, sweep.keep_worst, out)
    return summary
