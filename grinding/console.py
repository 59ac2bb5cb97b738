"""What the ``grinding`` command shows on stderr besides errors: progress and notes.

The verbosity is one of QUIET (errors only), NORMAL and VERBOSE (progress detail). A bar
with its ETA goes to a terminal; on anything else (a log file, a pipe) there is none unless
VERBOSE, which writes a line every tenth of the way instead.
"""

import sys

QUIET, NORMAL, VERBOSE = 0, 1, 2
_level = [NORMAL]


def set_verbosity(level: int) -> None:
    """QUIET, NORMAL or VERBOSE for the rest of the process."""
    _level[0] = level


def verbosity() -> int:
    return _level[0]


def note(message: str, detail: bool = False) -> None:
    """``message`` on stderr unless QUIET (with ``detail``: only when VERBOSE)."""
    if _level[0] >= (VERBOSE if detail else NORMAL):
        if "tqdm" in sys.modules:  # above a bar that is being drawn, not through it
            sys.modules["tqdm"].tqdm.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr, flush=True)


def _shown() -> str | None:
    """'bar', 'lines' or None: how progress is shown now."""
    if _level[0] == QUIET:
        return None
    if sys.stderr.isatty():
        return "bar"
    return "lines" if _level[0] == VERBOSE else None


def progress(label: str, unit: str = "s", digits: int = 2, name: str | None = "t"):
    """``report(done, total, extra="")`` for work measured in ``unit`` (by default
    simulated seconds, ``t = 1.00 / 9.50 s``; cases, stages; shown with ``digits``
    decimals, after ``name =``): a bar with its ETA on a terminal, a line every tenth of
    the way when VERBOSE elsewhere, else nothing. The bar closes when ``done`` reaches
    ``total``."""
    shown = _shown()
    if shown is None:
        return lambda done, total, extra="": None

    def status(done, total, extra):
        text = f"{done:.{digits}f} / {total:.{digits}f} {unit}"
        return (f"{name} = " if name else "") + text + (f", {extra}" if extra else "")

    if shown == "lines":
        tenths = [-1]

        def line(done, total, extra=""):
            tenth = int(10 * done / total) if total else 10
            if tenth > tenths[0]:
                tenths[0] = tenth
                print(f"{label}: {status(done, total, extra)}", file=sys.stderr, flush=True)
        return line
    from tqdm import tqdm

    bar = tqdm(total=100, desc=label, file=sys.stderr, dynamic_ncols=True,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {postfix} [{elapsed}<{remaining}]")

    def update(done, total, extra=""):
        bar.n = round(100 * done / total) if total else 100
        bar.set_postfix_str(status(done, total, extra), refresh=False)
        bar.refresh()
        if done >= total:
            bar.close()
    return update
