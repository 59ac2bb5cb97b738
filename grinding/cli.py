"""The ``grinding`` command: run the paper's scenario, compare smooth and direct switching,
run the fault matrix, sweep, check a scenario file, compute the stability margins, drive a
robot over LCM or draw the block diagram. Every command that takes a scenario exits 2 with
one line saying what is wrong when it is not a valid one."""

import argparse
import contextlib
import dataclasses as dc
import functools
import sys
from pathlib import Path

import numpy as np

from grinding.analysis.metrics import write_json
from grinding.model.operating_point import checked, operating_point
from grinding.scenario import ScenarioError, load_scenario, writable_dir


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number of seconds")
    return value


def _progress(label: str):
    """A progress bar on a terminal; a line every 10% of simulated time otherwise."""
    if not sys.stderr.isatty():
        shown = [-1]

        def report(t, end):
            tenth = int(10 * t / end)
            if tenth > shown[0]:
                shown[0] = tenth
                print(f"{label}: t = {t:.2f} / {end:.2f} s", file=sys.stderr, flush=True)
        return report
    from tqdm import tqdm

    bar = tqdm(total=round(100 * 1.0), desc=label, unit="%", file=sys.stderr,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {postfix} [{elapsed}<{remaining}]")

    def update(t, end):
        bar.n = round(100 * t / end)
        bar.set_postfix_str(f"t = {t:.2f} / {end:.2f} s", refresh=False)
        bar.refresh()
        if t >= end:
            bar.close()
    return update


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

    from grinding.analysis.figures import write_figures
    from grinding.analysis.metrics import compute_metrics
    from grinding.simulate import reference_in_background, save_logs, save_removal, simulate

    scenario = op.scenario
    (out / "scenario.yaml").write_text(yaml_dump_typed(scenario))
    with (reference_in_background(scenario, end_time, lcm=lcm)
          if reference and scenario.disturbance.enabled
          else contextlib.nullcontext()) as reference_result:
        run = simulate(op, end_time=end_time, progress=_progress(label),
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
    write_json(metrics, out / "metrics.json")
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
    rows = [(key, metrics[key]) for key in SUMMARY]
    rows += [(key, metrics["removal"][key]) for key in REMOVAL_SUMMARY if "removal" in metrics]
    for key, value in rows:
        known = value is not None and np.isfinite(value)
        print(f"  {key:32s} {value:10.3f}" if known else f"  {key:32s} {'-':>10s}")


def cmd_run(args) -> int:
    op = operating_point(load_scenario(args.scenario))
    scenario = op.scenario
    out = writable_dir(args.out)
    meshcat = None
    if args.meshcat:
        from grinding.visualization import make_meshcat

        meshcat = make_meshcat()
        print(f"meshcat: live view at {meshcat.web_url()} (the replay goes to "
              f"{out}/replay.html)", file=sys.stderr, flush=True)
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

    scenario = checked(load_scenario(args.scenario))
    out = writable_dir(args.out)
    results, runs = {}, {}
    for transition in ("smooth", "direct"):
        variant = dc.replace(scenario, controller=dc.replace(scenario.controller,
                                                             transition=transition))
        results[transition], runs[transition] = run_one(
            operating_point(variant), writable_dir(out / transition), transition, args.end_time,
            reference=False)
    write_json(results, out / "metrics.json")
    write_comparison(runs, out)
    print(f"smooth and direct -> {out}/metrics.json, {out}/compare_force.png")
    for transition, metrics in results.items():
        print(transition)
        _print_summary(metrics)
    return 0 if all(m["completed"] for m in results.values()) else 1


def cmd_check(args) -> int:
    from grinding.simulate import simulate

    scenario = load_scenario(args.scenario)
    period = scenario.controller.control_period
    run = simulate(scenario, end_time=args.steps * period)
    if run.failure:
        print(f"grinding: {run.failure}", file=sys.stderr)
        return 1
    print(f"scenario ok: built the closed loop and ran {args.steps} control periods "
          f"({args.steps * period:g} s)")
    return 0


def _steps(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 10000:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number in [1, 10000]")
    return value


def _depth(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number >= 0")
    return value


def cmd_graph(args) -> int:
    from grinding.diagram import build_diagram
    from grinding.visualization import (GRAPH_FORMATS, GraphvizMissing, find_system,
                                        write_graph)

    out = Path(args.out)
    if out.suffix.lower() not in GRAPH_FORMATS:
        raise ScenarioError(f"--out {args.out!r}: the suffix must be one of "
                            + ", ".join(GRAPH_FORMATS))
    system = build_diagram(operating_point(load_scenario(args.scenario))).diagram
    if args.system is not None:
        try:
            system = find_system(system, args.system)
        except LookupError as error:
            raise ScenarioError(f"--system: {error.args[0]}") from None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_graph(system, out, max_depth=args.depth)
    except GraphvizMissing as error:
        raise ScenarioError(str(error)) from None
    except OSError as error:
        message = f"--out {args.out!r}: cannot write there ({error.strerror})"
        raise ScenarioError(message) from None
    print(f"{system.get_name()} -> {out}")
    return 0


def cmd_faults(args) -> int:
    from grinding.analysis.fault_report import run_faults_command

    return run_faults_command(args.out, names=args.only, end_time=args.end_time,
                              scenario=args.scenario, save_logs=args.save_logs)


def _workers(text: str) -> int:
    value = int(text) if text.isdigit() else 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number >= 1")
    return value


def cmd_sweep(args) -> int:
    from grinding.analysis.sweep import check_sweep_command
    from grinding.analysis.sweep_run import run_sweep_command

    if args.check:
        return check_sweep_command(args.sweep)
    if args.out is None:
        raise ScenarioError("--out: a folder for the results is needed to run a sweep "
                            "(--check only validates the file)")
    return run_sweep_command(args.sweep, args.out, workers=args.workers,
                             scheduler=args.scheduler)


def _bridge_command(args, side: str) -> int:
    """``grinding robot`` and ``grinding control`` (grinding/lcm_processes.py)."""
    import logging

    from grinding.bridge.transport import BusError
    from grinding.bridge.wiring import periods
    from grinding.lcm_processes import run_control, run_robot
    from grinding.simulate import duration

    logging.basicConfig(format="grinding: %(message)s", level=logging.WARNING)
    op = operating_point(load_scenario(args.scenario))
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
                   progress=_progress(side))
    except BusError as error:
        raise ScenarioError(str(error)) from None
    if out is not None:
        print(f"{side}: logs in {out}/logs.npz", file=sys.stderr)
    return code

def cmd_margins(args) -> int:
    from grinding.analysis.margins_report import run

    scenario = load_scenario(args.scenario)
    out = writable_dir(args.out)

    def say(message):
        print(f"margins: {message}", file=sys.stderr, flush=True)

    try:
        report = run(scenario, out, with_map=args.map, say=say)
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



def _scenario_argument(parser, more: str = "", what: str = "scenario YAML") -> None:
    """The optional positional SCENARIO file every command that runs one takes."""
    parser.add_argument("scenario", nargs="?", default=None,
                        help=f"{what} (default: the paper's scenario{more})")


def _add_run_and_compare(sub) -> None:
    for name, helptext in (("run", "simulate one scenario: figures, metrics and logs"),
                           ("compare", "the same scenario with smooth and direct switching")):
        p = sub.add_parser(name, help=helptext)
        _scenario_argument(p)
        p.add_argument("--out", required=True, help="folder for the results")
        p.add_argument("--end-time", type=_positive_seconds, default=None, metavar="S",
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


def _add_bridge_commands(sub) -> None:
    for name, helptext in (("robot", "the simulated world as a robot on an LCM bus"),
                           ("control", "the controller driving a robot over LCM")):
        p = sub.add_parser(name, help=helptext)
        _scenario_argument(p, "; give both sides the same")
        p.add_argument("--lcm", required=True, metavar="URL",
                       help="zmq://127.0.0.1:PORT (two processes on this machine: the robot "
                            "binds PORT and PORT + 1) or udpm://GROUP:PORT?ttl=N (LCM "
                            "multicast, a robot network)")
        p.add_argument("--lockstep", action="store_true",
                       help="wait for the peer every cycle instead of keeping real time "
                            "(deterministic; give both sides)")
        p.add_argument("--end-time", type=_positive_seconds, default=None, metavar="S",
                       help="stop at S seconds (default: the whole path, then settle)")
        p.add_argument("--out", default=None, help="folder for logs.npz and scenario.yaml")
        p.add_argument("--connect-timeout", type=_positive_seconds, default=30.0, metavar="S",
                       help="wait this long for the other side to start (default 30)")
        p.add_argument("--peer-timeout", type=_positive_seconds, default=1.0, metavar="S",
                       help="after this long without a message from the other side, stop "
                            "waiting for it (default 1)")
        p.set_defaults(func=functools.partial(_bridge_command, side=name))


def _add_graph(sub) -> None:
    p = sub.add_parser("graph", help="draw the block diagram (the paper's Figs. 2 and 3)")
    _scenario_argument(p)
    p.add_argument("--out", required=True, metavar="FILE",
                   help="FILE.svg or FILE.png (the suffix chooses the format)")
    p.add_argument("--system", default=None, metavar="NAME",
                   help="draw only this subsystem, at any depth (e.g. controller, world, "
                        "wrist_admittance; default: the whole closed loop)")
    p.add_argument("--depth", type=_depth, default=None, metavar="N",
                   help="expand nested diagrams N levels (default: all)")
    p.set_defaults(func=cmd_graph)


def _add_faults(sub) -> None:
    p = sub.add_parser("faults", help="run the fault matrix: each fault against the "
                                      "requirements (faults.md, faults.json)")
    _scenario_argument(p, what="base scenario YAML")
    p.add_argument("--out", required=True, help="folder for faults.md and faults.json")
    p.add_argument("--only", nargs="+", default=None, metavar="FAULT",
                   help="run only these faults (names as in grinding/analysis/faults.py)")
    p.add_argument("--end-time", type=_positive_seconds, default=None, metavar="S",
                   help="simulated seconds per fault (default: each fault's end_s in "
                        "grinding/analysis/faults.py: its recovery deadline plus HOLD_S)")
    p.add_argument("--save-logs", action="store_true",
                   help="also write each fault's logs to DIR/logs/FAULT.npz")
    p.set_defaults(func=cmd_faults)


def _add_sweep(sub) -> None:
    p = sub.add_parser("sweep", help="many runs over scenario fields (grid and random draws), "
                                     "on a local process pool or a Dask cluster")
    p.add_argument("sweep", help="sweep YAML (see grinding/analysis/sweep.py; e.g. "
                                 "grinding/scenarios/sweeps/paper_robustness.yaml)")
    p.add_argument("--out", default=None, help="folder for results.csv, summary.json, the "
                                               "figures and the worst cases; the same folder "
                                               "resumes a sweep (needed unless --check)")
    p.add_argument("--check", action="store_true",
                   help="only validate the file: expand every case and check each as a "
                        "scenario against its arm, run nothing (exit 0, or 2 naming what is "
                        "wrong)")
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster whose scheduler is at ADDRESS "
                        "(tcp://host:port) instead of local processes")
    p.set_defaults(func=cmd_sweep)


def _add_margins_and_check(sub) -> None:
    p = sub.add_parser("margins", help="linearize the closed loop in contact: eigenvalues, "
                                       "loop margins, stability boundaries (margins.json)")
    _scenario_argument(p)
    p.add_argument("--out", required=True, help="folder for margins.json and the figures")
    p.add_argument("--map", action="store_true",
                   help="also the stability map against wall stiffness, F/T filter and "
                        "delay, validated by simulation (minutes)")
    p.set_defaults(func=cmd_margins)
    p = sub.add_parser("check", help="check a scenario file: load it, build the closed loop "
                                     "and run a few control periods")
    _scenario_argument(p)
    p.add_argument("--steps", type=_steps, default=10, metavar="N",
                   help="control periods to simulate (default 10)")
    p.set_defaults(func=cmd_check)


def _add_tune(sub) -> None:
    """``grinding tune``: gains with guaranteed margins over a range of walls."""

    def cmd_tune(args) -> int:
        from grinding.analysis.tune_run import tune_command

        return tune_command(args.scenario, args.out, args.stiffness, args.curvature,
                            args.workers, args.scheduler, args.end_time)

    p = sub.add_parser("tune", help="choose the force, position and wrist gains that "
                                    "maximise the force loop's bandwidth with guaranteed "
                                    "margins on every wall of a range (tune.json, tuned.yaml)")
    _scenario_argument(p)
    p.add_argument("--out", required=True, help="folder for tune.json, tuned.yaml, the figure "
                                                "and the linearizations; the same folder "
                                                "resumes a tune")
    p.add_argument("--stiffness", default="0.1:100", metavar="LOW:HIGH",
                   help="wall stiffness range, times the scenario's contact."
                        "pressure_stiffness (default 0.1:100; one wall per decade)")
    p.add_argument("--curvature", default=None, metavar="LOW:HIGH",
                   help="wall curvature range, 1/m: each end a vertical column of radius "
                        "1/curvature (0: flat; default: the scenario's wall)")
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster whose scheduler is at ADDRESS "
                        "(tcp://host:port) instead of local processes")
    p.add_argument("--end-time", type=_positive_seconds, default=None, metavar="S",
                   help="simulate the validation runs only S seconds (default: the whole "
                        "path)")
    p.set_defaults(func=cmd_tune)


def parser() -> argparse.ArgumentParser:
    """The ``grinding`` command's parser: one subcommand per kind of work."""
    result = argparse.ArgumentParser(
        prog="grinding",
        description="Smooth hybrid position/force control of a grinding arm "
                    "(Mohy El Dine et al., ROBIO 2017) on Drake.")
    sub = result.add_subparsers(dest="command", required=True)
    for add in (_add_run_and_compare, _add_bridge_commands, _add_graph, _add_faults,
                _add_sweep, _add_margins_and_check, _add_tune):
        add(sub)
    return result


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except ScenarioError as error:
        print("grinding: " + " ".join(str(error).split()), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
