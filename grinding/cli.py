"""The ``grinding`` command: list the shipped scenarios, run one (the paper's by default),
compare smooth and direct switching, run the fault matrix, sweep, check a scenario file,
compute the stability margins, drive a robot over LCM or draw the block diagram. Every
command that takes a scenario takes a shipped scenario's name or a file, ``--set`` and
``--seed``, and exits 2 with one line saying what is wrong when it is not a valid one."""

import argparse
import contextlib
import dataclasses as dc
import functools
import io
import sys
from pathlib import Path

import numpy as np

from grinding import console
from grinding.analysis.metrics import METRIC_DIGITS, write_json
from grinding.cli_options import (EXIT_CODES, add_scenario, add_verbosity, add_version,
                                  positive_seconds, whole)
from grinding.console import note, progress
from grinding.model.operating_point import checked, operating_point
from grinding.scenario import ScenarioError, load_scenario, writable_dir
from grinding.scenario.loader import parse_setting
from grinding.scenario.shipped import shipped, summary


@functools.cache
def _hidden_meshcat():
    """One Meshcat per process that only records the replays (nobody watches it live)."""
    from grinding.visualization import make_meshcat

    return make_meshcat(hidden=True)


def run_one(op, out: Path, label: str, end_time=None, reference=True, meshcat=None,
            lcm=None):
    """Simulates at the operating point ``op``, then writes metrics.json, logs.npz,
    scenario.yaml, replay.html and the figures; with an area task also removal.npz (and the
    removal figure).

    The run is recorded into replay.html (an offline Meshcat replay); with ``meshcat`` it
    is also drawn live there. With ``reference`` and the disturbance on, a second run
    without it, in a second process at the same time, gives joint 4's torque "without the
    disturbance" of Fig. 16 (logged as ``reference_tau_4``). ``lcm``: ``build_diagram``'s
    switch (None or memq://null: direct wiring; memq://: LCM between controller and world).
    Returns (metrics, run)."""
    from pydrake.common.yaml import yaml_dump_typed

    from grinding.analysis.bounds import judge
    from grinding.analysis.figures import write_figures
    from grinding.analysis.metrics import compute_metrics
    from grinding.simulate import reference_in_background, save_logs, save_removal, simulate

    scenario = op.scenario
    (out / "scenario.yaml").write_text(yaml_dump_typed(scenario))
    with (reference_in_background(scenario, end_time, lcm=lcm)
          if reference and scenario.disturbance.enabled
          else contextlib.nullcontext()) as reference_result:
        run = simulate(op, end_time=end_time, progress=progress(label),
                       meshcat=_hidden_meshcat() if meshcat is None else meshcat,
                       replay=out / "replay.html", live=meshcat is not None, lcm=lcm)
        if reference_result is not None and run.failure is None:
            tau_4, failure = reference_result()
            if failure:
                print(f"{label}, without the disturbance (Fig. 16): {failure}", file=sys.stderr)
            n = min(len(tau_4), len(run.t))
            run.logs["reference_tau_4"] = np.full((len(run.t), 1), np.nan)
            run.logs["reference_tau_4"][:n, 0] = tau_4[:n]
    save_logs(run, out / "logs.npz")
    if run.removal is not None:
        save_removal(run, out / "removal.npz")
    metrics = compute_metrics(run)
    metrics["bounds"] = judge(metrics)
    write_json(metrics, out / "metrics.json", digits=METRIC_DIGITS)
    write_figures(run, out)
    if run.failure:
        print(f"{label}: {run.failure} (logs up to then are in {out})", file=sys.stderr)
    elif metrics["failure"]:
        print(f"{label}: {metrics['failure']} (logs in {out})", file=sys.stderr)
    return metrics, run


SUMMARY = ("t_contact_s", "impact_force_overshoot_N", "peak_normal_force_N",
           "force_error_max_N", "force_error_rms_N", "position_error_free_max_mm",
           "position_error_contact_max_mm", "cop_offset_max_mm", "tool_tilt_error_max_deg",
           "real_time_factor")


REMOVAL_SUMMARY = ("coverage", "depth_uniformity", "overgrind_max_mm", "time_to_cover_s")


def _print_summary(metrics: dict) -> None:
    """The summary's metrics, each with its bound and verdict where it has one."""
    rows = [(key, metrics[key]) for key in SUMMARY]
    rows += [(key, metrics["removal"][key]) for key in REMOVAL_SUMMARY if "removal" in metrics]
    bounds = metrics.get("bounds", {})
    for key, value in rows:
        known = value is not None and np.isfinite(value)
        line = f"  {key:32s} {value:10.3f}" if known else f"  {key:32s} {'-':>10s}"
        if key in bounds:
            verdict = {True: "ok", False: "OVER", None: ""}[bounds[key]["within"]]
            line += f"  <= {bounds[key]['bound']:g} {verdict}".rstrip()
        print(line)


def _load(args):
    """The scenario the command names (a shipped name or a file; the paper's by default),
    with ``--set`` and ``--seed`` applied."""
    overrides = dict(parse_setting(text) for text in args.set)
    if args.seed is not None:
        overrides["seed"] = args.seed
    return load_scenario(args.scenario, overrides=overrides)


def _out(args, suffix: str = "") -> Path:
    """``--out``, or ``out/<scenario name><suffix>`` (the name: a shipped scenario's, or the
    file's stem; ``paper`` by default)."""
    if args.out is not None:
        return Path(args.out)
    name = Path(args.scenario).stem if args.scenario is not None else "paper"
    return Path("out") / f"{name}{suffix}"


def cmd_run(args) -> int:
    op = operating_point(_load(args))
    scenario = op.scenario
    out = writable_dir(_out(args))
    meshcat = None
    if args.meshcat:
        from grinding.visualization import make_meshcat

        meshcat = make_meshcat()
        note(f"meshcat: live view at {meshcat.web_url()} (the replay goes to "
             f"{out}/replay.html)")
    if args.lcm is not None and not args.lcm.startswith("memq://"):
        raise ScenarioError(f"--lcm {args.lcm!r}: grinding run is one process, memq:// only "
                            "(two processes: grinding robot and grinding control)")
    metrics, _ = run_one(op, out, scenario.controller.transition, args.end_time,
                         reference=not args.no_reference, meshcat=meshcat, lcm=args.lcm)
    print(f"{scenario.controller.transition} transition -> {out}/metrics.json")
    _print_summary(metrics)
    return 0 if metrics["completed"] else 1


def cmd_compare(args) -> int:
    from grinding.analysis.figures import write_comparison

    scenario = checked(_load(args))
    out = writable_dir(_out(args, "_compare"))
    results, runs = {}, {}
    for transition in ("smooth", "direct"):
        variant = dc.replace(scenario, controller=dc.replace(scenario.controller,
                                                             transition=transition))
        results[transition], runs[transition] = run_one(
            operating_point(variant), writable_dir(out / transition), transition, args.end_time,
            reference=False)
    write_json(results, out / "metrics.json", digits=METRIC_DIGITS)
    write_comparison(runs, out)
    print(f"smooth and direct -> {out}/metrics.json, {out}/compare_force.png")
    for transition, metrics in results.items():
        print(transition)
        _print_summary(metrics)
    return 0 if all(m["completed"] for m in results.values()) else 1


def cmd_check(args) -> int:
    from grinding.simulate import simulate

    scenario = _load(args)
    period = scenario.controller.control_period
    run = simulate(scenario, end_time=args.steps * period)
    if run.failure:
        print(f"grinding: {run.failure}", file=sys.stderr)
        return 1
    print(f"scenario ok: built the closed loop and ran {args.steps} control periods "
          f"({args.steps * period:g} s)")
    return 0


def cmd_graph(args) -> int:
    from grinding.diagram import build_diagram
    from grinding.paper_graph import paper_graph_dot
    from grinding.visualization import (GRAPH_FORMATS, GraphvizMissing, find_system,
                                        render, write_graph)

    out = _out(args, "_graph.svg")
    if out.suffix.lower() not in GRAPH_FORMATS:
        raise ScenarioError(f"--out {str(out)!r}: the suffix must be one of "
                            + ", ".join(GRAPH_FORMATS))
    drake = args.drake or args.system is not None or args.depth is not None
    if args.logging and drake:
        raise ScenarioError("--logging: the paper's drawing only (Drake's shows every port)")
    system = build_diagram(operating_point(_load(args))).diagram
    try:  # the paper's drawing is the controller's; Drake's the whole loop or --system
        if args.system is not None or not drake:
            system = find_system(system, args.system or "controller")
    except LookupError as error:
        raise ScenarioError(f"--system: {error.args[0]}") from None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if drake:
            write_graph(system, out, max_depth=args.depth)
        else:
            out.write_bytes(render(paper_graph_dot(system, logging=args.logging),
                                   out.suffix[1:].lower()))
    except GraphvizMissing as error:
        raise ScenarioError(str(error)) from None
    except OSError as error:
        message = f"--out {str(out)!r}: cannot write there ({error.strerror})"
        raise ScenarioError(message) from None
    print(f"{system.get_name()} -> {out}")
    return 0


def cmd_faults(args) -> int:
    from grinding.analysis.fault_report import run_faults_command

    scenario = _load(args)
    return run_faults_command(_out(args, "_faults"), names=args.only, end_time=args.end_time,
                              scenario=scenario, save_logs=args.save_logs,
                              workers=args.workers, scheduler=args.scheduler)


def cmd_sweep(args) -> int:
    from grinding.analysis.sweep import check_sweep_command
    from grinding.analysis.sweep_run import run_sweep_command

    if args.check:
        return check_sweep_command(args.sweep)
    out = Path(args.out) if args.out is not None else Path("out") / Path(args.sweep).stem
    return run_sweep_command(args.sweep, out, workers=args.workers,
                             scheduler=args.scheduler)


def _bridge_command(args, side: str) -> int:
    """``grinding robot`` and ``grinding control`` (grinding/lcm_processes.py)."""
    import logging

    from grinding.bridge.transport import BusError
    from grinding.bridge.wiring import periods
    from grinding.lcm_processes import run_control, run_robot
    from grinding.simulate import duration

    level = {console.QUIET: logging.ERROR, console.NORMAL: logging.WARNING,
             console.VERBOSE: logging.INFO}[console.verbosity()]
    logging.basicConfig(format="grinding: %(message)s", level=level)
    op = operating_point(_load(args))
    periods(op.scenario)
    if args.lcm.startswith("memq://"):
        raise ScenarioError(f"--lcm {args.lcm!r}: memq:// stays inside one process; between "
                            "two use zmq://127.0.0.1:PORT (or udpm:// on a robot network)")
    out = writable_dir(args.out) if args.out is not None else None
    end_time = duration(op) if args.end_time is None else args.end_time
    run = run_robot if side == "robot" else run_control
    try:
        code = run(op, args.lcm, end_time=end_time, lockstep=args.lockstep, out=out,
                   connect_timeout_s=args.connect_timeout, peer_timeout_s=args.peer_timeout,
                   progress=progress(side))
    except BusError as error:
        raise ScenarioError(str(error)) from None
    if out is not None:
        note(f"{side}: logs in {out}/logs.npz")
    return code

def cmd_margins(args) -> int:
    from grinding.analysis.margins_report import run

    scenario = _load(args)
    out = writable_dir(_out(args, "_margins"))

    def say(message):
        note(f"margins: {message}", detail=True)

    try:
        report = run(scenario, out, with_map=args.map, say=say,
                     progress=progress("margins", unit="stages", digits=1, name=None))
    except RuntimeError as error:
        lines = str(error).strip().splitlines() or ["unknown error"]
        print(f"grinding margins: {lines[0]} (what was done is in {out})", file=sys.stderr)
        return 1
    force = report["loops"]["force"]
    print(f"margins -> {out}/margins.json: spectral radius "
          f"{report['eigenvalues']['spectral_radius']:.5f}, force loop phase margin "
          f"{force['phase_margin_deg']:.1f} deg at {force['gain_crossover_rad_s']:.0f} rad/s, "
          f"largest stable K_PF {report['boundaries']['as_simulated']['K_PF']:.4g}")
    return 0



def _add_run_and_compare(sub, common) -> None:
    for name, helptext in (("run", "simulate one scenario: figures, metrics and logs"),
                           ("compare", "the same scenario with smooth and direct switching")):
        p = sub.add_parser(name, help=helptext, parents=[common])
        add_scenario(p)
        p.add_argument("--out", default=None,
                       help="folder for the results (default: out/SCENARIO"
                            + ("_compare" if name == "compare" else "") + ")")
        p.add_argument("--end-time", type=positive_seconds, default=None, metavar="S",
                       help="simulate only S seconds (default: the whole path, then settle)")
        p.set_defaults(func={"run": cmd_run, "compare": cmd_compare}[name])
    run = sub.choices["run"]
    run.add_argument("--no-reference", action="store_true",
                     help="skip the second run without the disturbance (Fig. 16's reference)")
    run.add_argument("--meshcat", action="store_true",
                     help="draw the run live in Meshcat (its URL is printed); every run also "
                          "writes replay.html, an offline replay")
    run.add_argument("--lcm", default=None, metavar="URL",
                     help="memq://null (the default): controller wired to the world; "
                          "memq://: LCM between them, in this process")


def _add_bridge_commands(sub, common) -> None:
    for name, helptext in (("robot", "the simulated world as a robot on an LCM bus"),
                           ("control", "the controller driving a robot over LCM")):
        p = sub.add_parser(name, help=helptext, parents=[common])
        add_scenario(p, "; give both sides the same")
        p.add_argument("--lcm", required=True, metavar="URL",
                       help="zmq://127.0.0.1:PORT (two processes on this machine: the robot "
                            "binds PORT and PORT + 1) or udpm://GROUP:PORT?ttl=N (LCM "
                            "multicast, a robot network)")
        p.add_argument("--lockstep", action="store_true",
                       help="wait for the peer every cycle instead of keeping real time "
                            "(deterministic; give both sides)")
        p.add_argument("--end-time", type=positive_seconds, default=None, metavar="S",
                       help="stop at S seconds (default: the whole path, then settle)")
        p.add_argument("--out", default=None,
                       help="folder for logs.npz and scenario.yaml (default: none written)")
        p.add_argument("--connect-timeout", type=positive_seconds, default=30.0, metavar="S",
                       help="wait this long for the other side to start (default 30)")
        p.add_argument("--peer-timeout", type=positive_seconds, default=1.0, metavar="S",
                       help="after this long without a message from the other side, stop "
                            "waiting for it (default 1)")
        p.set_defaults(func=functools.partial(_bridge_command, side=name))


def _add_executor(p) -> None:
    """The sweep executor's options: local processes or a Dask cluster."""
    p.add_argument("--workers", type=whole(1), default=None, metavar="N",
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster whose scheduler is at ADDRESS "
                        "(tcp://host:port) instead of local processes")


def _add_graph(sub, common) -> None:
    p = sub.add_parser("graph", help="draw the controller as the paper's Figs. 2 and 3 (or "
                       "Drake's full block diagram)", parents=[common])
    add_scenario(p)
    p.add_argument("--out", default=None, metavar="FILE",
                   help="FILE.svg or FILE.png, the suffix chooses the format (default: "
                        "out/SCENARIO_graph.svg)")
    p.add_argument("--logging", action="store_true",
                   help="also the blocks that gather signals for the logs")
    p.add_argument("--drake", action="store_true",
                   help="Drake's own drawing, every block and port (default: the whole "
                        "closed loop)")
    p.add_argument("--system", default=None, metavar="NAME",
                   help="Drake's drawing of this subsystem only, at any depth (e.g. "
                        "controller, world, wrist_admittance)")
    p.add_argument("--depth", type=whole(0), default=None, metavar="N",
                   help="Drake's drawing with nested diagrams expanded N levels (default: "
                        "all)")
    p.set_defaults(func=cmd_graph)


def _add_faults(sub, common) -> None:
    p = sub.add_parser("faults", help="run the fault matrix: each fault against the "
                                      "requirements (faults.md, faults.json)",
                       parents=[common])
    add_scenario(p, what="the scenario every fault is applied to")
    p.add_argument("--out", default=None,
                   help="folder for faults.md and faults.json (default: out/SCENARIO_faults)")
    p.add_argument("--only", nargs="+", default=None, metavar="FAULT",
                   help="run only these faults (the names of faults.md's first column)")
    p.add_argument("--end-time", type=positive_seconds, default=None, metavar="S",
                   help="simulated seconds per fault (default: each fault's own: its "
                        "recovery deadline plus the time it must then hold)")
    p.add_argument("--save-logs", action="store_true",
                   help="also write each fault's logs to DIR/logs/FAULT.npz")
    _add_executor(p)
    p.set_defaults(func=cmd_faults)


def _add_sweep(sub, common) -> None:
    p = sub.add_parser("sweep", help="many runs over scenario fields (grid and random draws), "
                                     "on a local process pool or a Dask cluster",
                       parents=[common])
    p.add_argument("sweep", help="sweep YAML: a base scenario and axes over its fields by "
                                 "dotted name (examples in the package's scenarios/sweeps/)")
    p.add_argument("--out", default=None, help="folder for results.csv, summary.json, the "
                                               "figures and the worst cases; the same folder "
                                               "resumes a sweep (default: out/SWEEP, the "
                                               "file's name)")
    p.add_argument("--check", action="store_true",
                   help="only validate the file: expand every case and check each as a "
                        "scenario against its arm, run nothing (exit 0, or 2 naming what is "
                        "wrong)")
    _add_executor(p)
    p.set_defaults(func=cmd_sweep)


def _add_margins_and_check(sub, common) -> None:
    p = sub.add_parser("margins", help="linearize the closed loop in contact: eigenvalues, "
                                       "loop margins, stability boundaries (margins.json)",
                       parents=[common])
    add_scenario(p)
    p.add_argument("--out", default=None,
                   help="folder for margins.json and the figures (default: "
                        "out/SCENARIO_margins)")
    p.add_argument("--map", action="store_true",
                   help="also the stability map against wall stiffness, F/T filter and "
                        "delay, validated by simulation (minutes)")
    p.set_defaults(func=cmd_margins)
    p = sub.add_parser("check", help="check a scenario file: load it, build the closed loop "
                                     "and run a few control periods", parents=[common])
    add_scenario(p)
    p.add_argument("--steps", type=whole(1, 10000), default=10, metavar="N",
                   help="control periods to simulate (default 10)")
    p.set_defaults(func=cmd_check)


def cmd_scenarios(args) -> int:
    for name, path in shipped().items():
        print(f"{name:20s} {summary(path)}")
    return 0


def _add_tune(sub, common) -> None:
    """``grinding tune``: gains with guaranteed margins over a range of walls."""

    def cmd_tune(args) -> int:
        from grinding.analysis.tune_run import tune_command

        return tune_command(_load(args), _out(args, "_tune"), args.stiffness, args.curvature,
                            args.workers, args.scheduler, args.end_time,
                            say=lambda message: note(f"tune: {message}"))

    p = sub.add_parser("tune", help="choose the force, position and wrist gains that "
                                    "maximise the force loop's bandwidth with guaranteed "
                                    "margins on every wall of a range (tune.json, tuned.yaml)",
                       parents=[common])
    add_scenario(p)
    p.add_argument("--out", default=None,
                   help="folder for tune.json, tuned.yaml, the figure and the "
                        "linearizations; the same folder resumes a tune (default: "
                        "out/SCENARIO_tune)")
    p.add_argument("--stiffness", default="0.1:100", metavar="LOW:HIGH",
                   help="wall stiffness range, times the scenario's contact."
                        "pressure_stiffness (default 0.1:100; one wall per decade)")
    p.add_argument("--curvature", default=None, metavar="LOW:HIGH",
                   help="wall curvature range, 1/m: each end a vertical column of radius "
                        "1/curvature (0: flat; default: the scenario's wall)")
    _add_executor(p)
    p.add_argument("--end-time", type=positive_seconds, default=None, metavar="S",
                   help="simulate the validation runs only S seconds (default: the whole "
                        "path)")
    p.set_defaults(func=cmd_tune)


def parser() -> argparse.ArgumentParser:
    """The ``grinding`` command's parser: one subcommand per kind of work."""
    result = argparse.ArgumentParser(
        prog="grinding", epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Smooth hybrid position/force control of a grinding arm "
                    "(Mohy El Dine et al., ROBIO 2017) on Drake.")
    add_version(result)
    add_verbosity(result, top=True)
    common = argparse.ArgumentParser(add_help=False)
    add_verbosity(common)
    sub = result.add_subparsers(dest="command", required=True)
    sub.add_parser("scenarios", help="list the shipped scenarios, one line each",
                   parents=[common]).set_defaults(func=cmd_scenarios)
    for add in (_add_run_and_compare, _add_bridge_commands, _add_graph, _add_faults,
                _add_sweep, _add_margins_and_check, _add_tune):
        add(sub, common)
    return result


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    console.set_verbosity(args.verbosity)
    try:
        with (contextlib.redirect_stdout(io.StringIO()) if args.verbosity == console.QUIET
              else contextlib.nullcontext()):
            return args.func(args)
    except ScenarioError as error:
        print("grinding: " + " ".join(str(error).split()), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
