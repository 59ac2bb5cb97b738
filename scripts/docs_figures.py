"""Regenerates every figure the documentation shows, into docs/.

Each figure is a file a ``grinding`` command writes: the command runs into ``--out`` (default
``out/docs_figures``) and the file is copied to ``docs/``. Today one figure:
``docs/stability_map.png``, the stability map of the paper's scenario (``grinding margins
--map``, a few minutes on 2 cores). ``tests/test_docs.py`` checks that every image the pages
show is listed here.

Run: .venv/bin/python scripts/docs_figures.py [--out DIR]
"""

import argparse
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = {
    # file in docs/: (grinding command and options, the file it writes into --out)
    "stability_map.png": (["margins", "--map"], "stability_map.png"),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "out" / "docs_figures"),
                        help="folder for the commands' outputs (default out/docs_figures)")
    args = parser.parse_args(argv)
    from grinding.cli import main as grinding

    for name, (command, written) in FIGURES.items():
        out = Path(args.out) / command[0]
        code = grinding([command[0], "--out", str(out), *command[1:]])
        if code:
            print(f"grinding {' '.join(command)} exited {code}; docs/{name} not replaced",
                  file=sys.stderr)
            return code
        shutil.copyfile(out / written, ROOT / "docs" / name)
        print(f"docs/{name} <- grinding {' '.join(command)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
