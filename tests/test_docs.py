"""The documentation: the README stays a short entry point, the Sphinx site builds with
warnings as errors, and its generated references cover the code they are written from.

The build (``python -m sphinx -W -b html docs ...``) runs once for the module, into a
temporary folder; it writes the scenario, command-line and API references from the
dataclasses, the argument parser and the blocks' modules (``docs/_ext/references.py``).
"""

import dataclasses as dc
import pkgutil
import re
import subprocess
import sys
import typing
from pathlib import Path

import pytest

import grinding.systems
from grinding.cli import parser
from grinding.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-E", "-q", "-b", "html",
                           str(ROOT / "docs"), str(out)], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


def _text(html: Path) -> str:
    return re.sub(r"<[^>]+>", " ", html.read_text())


def dotted_fields(cls, prefix="") -> list:
    """Every leaf field of a scenario dataclass by its dotted name."""
    names = []
    hints = typing.get_type_hints(cls)
    for field in dc.fields(cls):
        name = prefix + field.name
        inner = [a for a in (hints[field.name], *typing.get_args(hints[field.name]))
                 if dc.is_dataclass(a)]
        names += dotted_fields(inner[0], name + ".") if inner else [name]
    return names


def test_the_readme_is_short_and_its_links_exist():
    text = README.read_text()
    assert len(text.splitlines()) <= 200
    links = re.findall(r"\]\(((?!https?:)[^)#]+)", text)
    assert links, "the README links into docs/"
    assert [link for link in links if not (ROOT / link).exists()] == []
    # the references are written at build time: not in a checkout, so not linked
    assert [link for link in links if link.startswith("docs/reference/")] == []


def test_no_issue_numbers_and_no_files_outside_the_repository():
    pages = [p for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts]
    code = [path for folder in ("grinding", "tests", "benchmarks", "scripts")
            for path in sorted((ROOT / folder).rglob("*.py"))
            if path != Path(__file__).resolve()]  # (this file holds the pattern)
    files = [README, *sorted(pages), *code, *sorted((ROOT / "notebooks").glob("*.ipynb"))]
    pattern = re.compile(r"\bissues? \d+|\bissue-\d+|DESIGN\.md|/work/shared")
    found = [f"{path.relative_to(ROOT)}: {match.group(0)}" for path in files
             for match in pattern.finditer(path.read_text())]
    assert found == []


def test_the_site_builds_and_the_scenario_reference_has_every_field(site):
    page = _text(site / "reference" / "scenario.html")
    fields = dotted_fields(Scenario)
    assert len(fields) > 100
    assert [name for name in fields if name not in page] == []
    # the allowed range comes from the loader's own check
    assert "controller.K_PF" in page and "must be in [0, 1)" in page.replace("Must", "must")


def test_the_cli_reference_has_every_command_and_option(site):
    page = _text(site / "reference" / "cli.html")
    main = parser()
    commands = next(a for a in main._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, sub in commands.choices.items():
        assert f"grinding {name}" in page
        for action in sub._actions:
            for option in action.option_strings:
                assert option in page, (name, option)


def test_the_api_reference_documents_every_block_module_with_its_ports(site):
    page = (site / "reference" / "api.html").read_text()
    modules = [m.name for m in pkgutil.walk_packages(grinding.systems.__path__,
                                                     "grinding.systems.")]
    assert [name for name in modules if f'id="module-{name}"' not in page] == []
    # each block's ".. pydrake_system::" port block is drawn as one, not left as text
    blocks = sum(path.read_text().count(".. pydrake_system::")
                 for path in (ROOT / "grinding" / "systems").rglob("*.py"))
    assert blocks >= 15
    assert page.count('class="pydrake-system') == blocks
    assert "pydrake_system::" not in page


def test_the_notebooks_are_rendered(site):
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert len(notebooks) >= 5
    assert [name for name in notebooks
            if not (site / "notebooks" / f"{name}.html").is_file()] == []


def test_every_figure_the_pages_show_is_regenerated_by_one_script():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import docs_figures
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    pages = [p for p in (ROOT / "docs").rglob("*.md") if "_build" not in p.parts]
    shown = {Path(image).name for page in pages
             for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text())}
    assert shown, "the pages show figures"
    assert shown <= set(docs_figures.FIGURES)
    assert all((ROOT / "docs" / name).is_file() for name in docs_figures.FIGURES)
