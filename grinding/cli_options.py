"""The options the ``grinding`` command's subcommands share, and its argument types: each
bad value is refused in one line (argparse's usage line, exit 2)."""

import argparse

from grinding import console
from grinding.versions import versions

EXIT_CODES = """exit codes:
  0    done: the run completed, every fault met its requirements, the file is valid
  1    done, but it failed: a run stopped early or missed a requirement, a sweep case
       failed, the other side of a bridge was lost or tripped the safety layer
  2    bad input: one line on stderr names the field, value or file (nothing is run)
  130  interrupted (a sweep: the same command resumes it)"""


def version() -> str:
    """``grinding X (drake Y)``: the installed package's and Drake's versions."""
    installed = versions()
    return f"grinding {installed['grinding']} (drake {installed['drake']})"


class _Version(argparse.Action):
    """``--version``: looked up only when asked."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version())
        parser.exit()


def add_version(parser) -> None:
    parser.add_argument("--version", action=_Version,
                        help="print the package's and Drake's versions and exit")


def add_verbosity(parser, top: bool = False) -> None:
    """-q / -v, before or after the subcommand (``grinding -q run`` = ``grinding run -q``)."""
    group = parser.add_mutually_exclusive_group()
    default = console.NORMAL if top else argparse.SUPPRESS
    group.add_argument("-q", "--quiet", dest="verbosity", action="store_const",
                       const=console.QUIET, default=default,
                       help="print only errors (no progress, no summary)")
    group.add_argument("-v", "--verbose", dest="verbosity", action="store_const",
                       const=console.VERBOSE, default=default,
                       help="progress detail (also when stderr is not a terminal)")


def add_scenario(parser, more: str = "", what: str = "scenario") -> None:
    """The optional positional SCENARIO, ``--set`` and ``--seed`` of every command that
    takes a scenario."""
    parser.add_argument("scenario", nargs="?", default=None,
                        help=f"{what}: a shipped scenario's name (grinding scenarios lists "
                             f"them) or a YAML file (default: paper, the paper's "
                             f"scenario{more})")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="set one scenario field by its dotted name, the value read as "
                             "YAML (--set task.force=100 --set wall.yaw_deg=5); repeatable, "
                             "applied after the file")
    parser.add_argument("--seed", type=whole(0), default=None, metavar="N",
                        help="seed of every random draw of the run (the scenario's seed)")


def whole(low: int, high: int | None = None):
    """An argparse type: a whole number in [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low or high is not None and value > high:
            allowed = f">= {low}" if high is None else f"in [{low}, {high}]"
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number {allowed}")
        return value
    return parse


def positive_seconds(text: str) -> float:
    """An argparse type: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number of seconds")
    return value
