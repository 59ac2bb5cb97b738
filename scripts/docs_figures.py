"""Regenerates every figure the documentation shows, into docs/.

Each figure is a file a ``grinding`` command writes: the command runs with its ``--out`` in
a folder of its own under this script's ``--out`` (default ``out/docs_figures``) and the
file is copied to ``docs/``. The figures: ``docs/stability_map.png``, the stability map of
the paper's scenario (``grinding margins --map``, a few minutes on 2 cores), and
``docs/controller_graph.svg``, the controller as the paper's Figs. 2 and 3 (``grinding
graph``, seconds). ``tests/test_docs.py`` checks that every image the pages show is listed
here.

Run: .venv/bin/python scripts/docs_figures.py [--out DIR] [FIGURE ...] (default: all)
"""

import argparse
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = {
    # file in docs/: (grinding command, its options with {out} its folder, the file written)
    "stability_map.png": (["margins", "--map", "--out", "{out}"], "{out}/stability_map.png"),
    "controller_graph.svg": (["graph", "--out", "{out}/controller_graph.svg"],
                             "{out}/controller_graph.svg"),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "out" / "docs_figures"),
                        help="folder for the commands' outputs (default out/docs_figures)")
    parser.add_argument("figures", nargs="*", metavar="FIGURE",
                        help="the figures to regenerate: " + ", ".join(FIGURES)
                        + " (default: all)")
    args = parser.parse_args(argv)
    unknown = [name for name in args.figures if name not in FIGURES]
    if unknown:
        parser.error(f"no figure {unknown[0]!r}: one of " + ", ".join(FIGURES))
    from grinding.cli import main as grinding

    for name in args.figures or FIGURES:
        command, written = FIGURES[name]
        out = str(Path(args.out) / command[0])
        command = [word.format(out=out) for word in command]
        code = grinding(command)
        if code:
            print(f"grinding {' '.join(command)} exited {code}; docs/{name} not replaced",
                  file=sys.stderr)
            return code
        shutil.copyfile(written.format(out=out), ROOT / "docs" / name)
        print(f"docs/{name} <- grinding {' '.join(command)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
