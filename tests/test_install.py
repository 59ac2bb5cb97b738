"""A non-editable install works: the wheel ships the model and the scenario files,
and a short run from outside the source tree uses the installed package.

The wheel is built from a copy of the source tree without build isolation (the shared
environment's setuptools, no download) and installed into a fresh venv with ``--no-deps
--no-index``. The dependencies (drake, numpy, ...) come from the running interpreter's
site-packages, listed as a plain path in a ``.pth`` file of the new venv: a plain path line
is added to ``sys.path`` without processing the ``.pth`` files inside it, so the editable
install of the checkout that lives there is not picked up.

The installed package's commands run with ``NUMBA_DISABLE_JIT=1``: its kernels as plain
Python, for the few periods these runs take. Compiled, a fresh install's kernels take a
minute of compiling before the first period (numba caches by the source file's path, so the
checkout's cache does not serve the installed copy); every other test runs them compiled.
Where the installed package caches its kernels is checked on its own.
"""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("grinding/urdf/grinding_arm.urdf", "grinding/urdf/package.xml",
           "grinding/scenarios/paper.yaml", "grinding/scenarios/tilted_wall.yaml",
           "grinding/scenarios/curved_wall.yaml")


def _run(argv, cwd, timeout=300, **kwargs):
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "NUMBA_CACHE_DIR")}
    env["NUMBA_DISABLE_JIT"] = "1"
    return subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout, **kwargs)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(the venv's bin folder, a work folder outside the source tree, the wheel)."""
    root = tmp_path_factory.mktemp("install")
    source = root / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv", "out", "build", "*.egg-info", "__pycache__", ".pytest_cache",
        ".hypothesis", "notebooks", "tests", "benchmarks", "docs"))
    wheels = root / "wheels"
    built = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                  "--no-index", "--wheel-dir", str(wheels), str(source)], cwd=root)
    assert built.returncode == 0, built.stderr[-2000:]
    (wheel,) = wheels.glob("grinding-*.whl")
    env = root / "venv"
    venv.create(env, with_pip=False)
    bin_dir = env / "bin"
    python = bin_dir / "python"
    purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                   cwd=root).stdout.strip()
    (Path(purelib) / "shared_site_packages.pth").write_text(
        sysconfig.get_path("purelib") + "\n")
    done = _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                 "--no-index", str(wheel)], cwd=root)
    assert done.returncode == 0, done.stderr[-2000:]
    work = root / "elsewhere"
    work.mkdir()
    return bin_dir, work, wheel


def test_the_wheel_ships_the_model_and_the_scenarios(installed):
    _, _, wheel = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    assert set(SHIPPED) <= names, set(SHIPPED) - names


def test_the_installed_package_is_what_runs(installed):
    # Its modules, its model and its scenario files (a fault on the 1 m column merges
    # curved_wall.yaml) all come from the venv, none from the checkout.
    bin_dir, work, _ = installed
    found = _run([str(bin_dir / "python"), "-c",
                  "import grinding, grinding.model.robot as arm, grinding.analysis.faults as f; "
                  "from grinding.scenario import Scenario; "
                  "print(grinding.__file__, arm.MODELS_DIR, f.SCENARIOS_DIR); "
                  "print(f.apply_fault(Scenario(), 'curved_sliding_radar_noise').wall.shape)"],
                 cwd=work)
    assert found.returncode == 0, found.stderr
    paths, shape = found.stdout.splitlines()
    venv_dir = bin_dir.parent
    for path in map(Path, paths.split()):
        assert venv_dir in path.parents and ROOT not in path.parents, path
    assert shape == "cylinder"


def test_a_short_run_from_outside_the_source_tree(installed):
    bin_dir, work, _ = installed
    done = _run([str(bin_dir / "grinding"), "run", "--end-time", "0.05", "--no-reference",
                 "--out", "tmp"], cwd=work)
    assert done.returncode == 0, done.stderr[-2000:]
    metrics = json.loads((work / "tmp" / "metrics.json").read_text())
    assert metrics["completed"] and metrics["sim_time_s"] == pytest.approx(0.05)
    bounds = metrics["bounds"]  # 0.05 s in free space: judged before contact, not after
    assert bounds["position_error_free_max_mm"]["within"] is True
    assert bounds["force_error_max_N"] == {"value": None, "bound": 2.0, "within": None,
                                           "source": bounds["force_error_max_N"]["source"]}
    assert (work / "tmp" / "fig11_12_force.png").is_file()


def test_the_installed_package_caches_its_kernels_beside_itself(installed):
    # A writable site-packages: grinding/__pycache__/numba/<stamp> in the venv.
    bin_dir, work, _ = installed
    found = _run([str(bin_dir / "python"), "-c",
                  "import grinding, grinding.compiled as c; print(grinding.__file__); "
                  "print(c.cache_dir())"], cwd=work)
    assert found.returncode == 0, found.stderr
    package, cache = (Path(line).resolve() for line in found.stdout.splitlines())
    assert cache.parent == package.parent / "__pycache__" / "numba", cache


def test_shipped_scenarios_by_name_from_the_installed_package(installed):
    # Listed from the venv's site-packages, and one with a mesh wall (its walls/*.obj
    # shipped beside it) checked by name from a folder outside the source tree.
    bin_dir, work, _ = installed
    listed = _run([str(bin_dir / "grinding"), "scenarios"], cwd=work)
    assert listed.returncode == 0, listed.stderr
    assert {"paper", "wavy_wall", "realistic_sensors"} <= {
        line.split()[0] for line in listed.stdout.splitlines()}
    done = _run([str(bin_dir / "grinding"), "check", "wavy_wall", "--steps", "1"], cwd=work)
    assert done.returncode == 0, done.stderr[-2000:]


def test_every_package_is_in_the_package_list():
    # pyproject.toml lists the packages (a find would miss the mapped grinding.urdf):
    # each folder of grinding/ with an __init__.py, the scenarios' data folders, and urdf/
    # as grinding.urdf.
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {".".join(path.parent.relative_to(ROOT).parts)
               for path in (ROOT / "grinding").rglob("__init__.py")}
    scenarios = ROOT / "grinding" / "scenarios"
    data = {".".join(path.relative_to(ROOT).parts)
            for path in [scenarios, *scenarios.rglob("*")] if path.is_dir()}
    assert set(config["packages"]) == folders | data | {"grinding.urdf"}
    assert config["package-dir"] == {"grinding.urdf": "urdf"}
    assert (ROOT / "urdf" / "package.xml").is_file()

