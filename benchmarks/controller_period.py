"""The controller alone against its 1 ms period: each period timed on its own.

Run: .venv/bin/python benchmarks/controller_period.py [--out DIR] [--seconds S]
[--scenario FILE] [--no-blocks]

1. Records, from one closed-loop run of the scenario (default: the paper's), the sensor
   streams the controller reads (``measured_state``, ``wrench``, ``ranges``) and the
   ``actuation`` it wrote, one sample per control period.
2. Replays them into ``build_controller`` of the same scenario, alone in its own Simulator:
   each period k sets the inputs to sample k, reads ``actuation`` (what the plant applies
   over the period) and advances one period (the blocks' updates at t_k), timed on its own
   with ``time.perf_counter_ns``. The replay is the closed loop's controller period for
   period: its state follows the same path, and with ideal encoders its actuation equals
   the recorded one exactly (the largest difference is printed; with noisy encoders the
   closed loop's plant reads the actuation at the encoders' next sample, so it differs by
   that sample's noise).
3. Prints p50, p99, p99.9, max and the share of periods over the period, per phase
   (``approach``: before the impact; ``impact``: from 20 ms before the contact time to the
   end of the force ramp; ``contact``: the rest, holding and sliding) and overall, with the
   garbage collector as it is and frozen (``gc.freeze()`` after set-up, collections off
   while timed, as a real-time loop runs them in its idle time); writes the histogram
   ``controller_period.png`` to ``--out``.
4. Unless ``--no-blocks``: the replay once more in a child process whose Python blocks'
   callbacks are timed (``block_costs.instrument``): each block's exclusive time per period
   in contact, and its callbacks per period.
"""

import argparse
import gc
import json
import pathlib
import subprocess
import sys
import time

import numpy as np

PHASES = ("approach", "impact", "contact")
IMPACT_LEAD_S = 0.02
"""s: the impact phase starts this long before the force loop's contact time."""
STREAMS = ("measured_state", "wrench", "ranges")


def record(op, seconds):
    """The streams of one closed-loop run at the operating point ``op`` for ``seconds``:
    {stream: (periods x size)} of what the controller's updates at t_k read, 'initial':
    {stream: what its initialization read}, 'actuation' (periods x 6: the controller's output
    after the update at t_k, which the plant applies from t_k+1), 't' (s) and 't_impact' (s,
    NaN: none). The plant steps first at t_k (an unrestricted update), so the updates read
    the world after that step: a ZeroOrderHold samples the sensors there, as the
    controller's blocks read them."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, ZeroOrderHold

    from grinding.diagram import (add_grinding_process, build_controller, connect_controller,
                                  monitored_port, telemetry_groups)
    from grinding.diagram.telemetry import layout
    from grinding.model.robot import set_arm_positions
    from grinding.plant.world import build_world, world_plant

    scenario = op.scenario
    period = scenario.controller.control_period
    builder = DiagramBuilder()
    world = builder.AddNamedSystem("world", build_world(scenario))
    controller = builder.AddNamedSystem("controller", build_controller(op))
    connect_controller(builder, op, world, controller)
    add_grinding_process(builder, op, world)
    loggers, initial = {}, {}
    for name in STREAMS:
        port = world.GetOutputPort(name)
        initial[name] = LogVectorOutput(port, builder, period)
        hold = builder.AddSystem(ZeroOrderHold(period, port.size()))
        builder.Connect(port, hold.get_input_port())
        loggers[name] = LogVectorOutput(hold.get_output_port(), builder, period)
    for name in ("actuation", "telemetry"):
        loggers[name] = LogVectorOutput(controller.GetOutputPort(name), builder, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant = world_plant(world)
    set_arm_positions(plant, plant.GetMyMutableContextFromRoot(context), scenario.arm.q0)
    simulator.Initialize()
    simulator.AdvanceTo(seconds)
    # Sample k + 1 (at t_k+1) of each log holds what the updates at t_k read and wrote.
    logs = {name: logger.FindLog(context).data().T[1:].copy() for name, logger in loggers.items()}
    t = loggers["actuation"].FindLog(context).sample_times()[:-1].copy()
    names = telemetry_groups()["telemetry"]
    sizes = {n: monitored_port(controller.GetSubsystemByName, n).size() for n in names}
    t_impact = logs.pop("telemetry")[:, layout(sizes)["t_impact"]][:, 0]
    contact = t_impact[np.isfinite(t_impact)]
    return dict(t=t, t_impact=float(contact[0]) if contact.size else np.nan,
                initial={n: logger.FindLog(context).data()[:, 0].copy()
                         for n, logger in initial.items()}, **logs)


def save_streams(streams, path):
    """Writes ``record``'s streams as .npz (``load_streams`` reads them)."""
    np.savez(path, **{name: streams[name] for name in STREAMS + ("actuation",)},
             **{f"initial_{name}": value for name, value in streams["initial"].items()})


def load_streams(path):
    with np.load(path) as data:
        streams = {name: data[name] for name in STREAMS + ("actuation",)}
        streams["initial"] = {name: data[f"initial_{name}"] for name in STREAMS}
    return streams


def phases(t, t_impact, ramp_s):
    """{phase: bool mask over the periods at times ``t``}."""
    if not np.isfinite(t_impact):
        return {"approach": np.ones(t.size, bool), "impact": np.zeros(t.size, bool),
                "contact": np.zeros(t.size, bool)}
    approach = t < t_impact - IMPACT_LEAD_S
    contact = t >= t_impact + ramp_s
    return {"approach": approach, "impact": ~approach & ~contact, "contact": contact}


class Replay:
    """``build_controller(op)`` alone in a Simulator, initialized on ``initial`` and fed
    ``streams`` period by period (``record``'s)."""

    def __init__(self, op, streams, initial):
        from pydrake.systems.analysis import Simulator

        from grinding.diagram import build_controller

        self.period = op.scenario.controller.control_period
        self.streams = streams
        self.controller = build_controller(op)
        self.simulator = Simulator(self.controller)
        context = self.simulator.get_mutable_context()
        self.inputs = [self.controller.GetInputPort(name).FixValue(context, initial[name])
                       for name in STREAMS]
        self.actuation = self.controller.GetOutputPort("actuation")
        self.context = context
        self.simulator.Initialize()

    def run(self, periods, start=0, clock=time.perf_counter_ns):
        """(ns per period (periods,), actuation read each period (periods x 6)): each period
        sets the inputs, advances one period (the updates) and reads ``actuation``; from
        period ``start`` on (the simulator's time)."""
        ns = np.empty(periods, dtype=np.int64)
        actuation = np.empty((periods, 6))
        data = [(fixed.GetMutableData, self.streams[name])
                for fixed, name in zip(self.inputs, STREAMS)]
        advance, read, context = self.simulator.AdvanceTo, self.actuation.Eval, self.context
        for i, k in enumerate(range(start, start + periods)):
            begin = clock()
            for value, stream in data:  # (GetMutableData: the readers see a new value)
                value().get_mutable_value().SetFromVector(stream[k])
            advance((k + 1) * self.period)
            actuation[i] = read(context)
            ns[i] = clock() - begin
        return ns, actuation


def percentiles(ms, period_ms):
    """p50, p99, p99.9, max (ms) and the share (%) over ``period_ms`` of ``ms``."""
    if ms.size == 0:
        return dict(n=0)
    p50, p99, p999 = np.percentile(ms, [50, 99, 99.9])
    return dict(n=int(ms.size), mean=float(ms.mean()), p50=float(p50), p99=float(p99),
                p999=float(p999), max=float(ms.max()),
                over=float(100.0 * np.mean(ms > period_ms)))


def timed_replay(op, streams, frozen):
    """ms per period of a fresh replay of every recorded period (gc frozen or not), and the
    largest difference of its actuation from the recorded one (N m)."""
    replay = Replay(op, streams, streams["initial"])
    periods = streams["actuation"].shape[0]
    gc.collect()
    if frozen:
        gc.freeze()
        gc.disable()
    try:
        ns, actuation = replay.run(periods)
    finally:
        if frozen:
            gc.enable()
            gc.unfreeze()
    return ns * 1e-6, float(np.max(np.abs(actuation - streams["actuation"][:periods])))


def plot(results, masks, period_ms, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 4), squeeze=False)
    for axis, (label, ms) in zip(axes[0], results.items()):
        top = max(2 * period_ms, float(np.percentile(ms, 99.9)))
        bins = np.linspace(0.0, top, 121)
        for phase in PHASES:
            part = ms[masks[phase][:ms.size]]
            if part.size:
                axis.hist(np.minimum(part, top), bins=bins, histtype="step", label=phase)
        axis.axvline(period_ms, color="k", linestyle="--", label=f"period {period_ms:g} ms")
        axis.set_yscale("log")
        axis.set_xlabel("wall-clock time of one period (ms)")
        axis.set_ylabel("periods")
        axis.set_title(f"controller alone, {label}")
        axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def block_breakdown(streams_path, scenario_path, start, periods):
    """{block: (ms per period, callbacks per period)} of the replay's periods
    [start, start + periods), in a child process that times each Python block's
    callbacks."""
    command = [sys.executable, __file__, "--child-blocks", str(streams_path),
               "--child-range", str(start), str(periods)]
    if scenario_path:
        command += ["--scenario", str(scenario_path)]
    out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _child_blocks(streams_path, scenario_path, start, periods):
    sys.path.insert(0, str(pathlib.Path(__file__).parent))
    import pydrake.all  # noqa: F401  (pydrake's bindings first, then the wrappers)
    from block_costs import CLOCK, instrument, overhead_per_call
    timers = instrument()
    overhead = overhead_per_call(timers)
    from grinding.model.operating_point import operating_point
    from grinding.scenario import load_scenario

    op = operating_point(load_scenario(scenario_path))
    streams = load_streams(streams_path)
    replay = Replay(op, streams, streams["initial"])
    replay.run(start)
    timers.on = True
    begin = CLOCK()
    replay.run(periods, start)
    total = CLOCK() - begin
    timers.on = False
    blocks = {system.get_name(): [1e3 * (t - overhead * timers.calls[system]) / periods,
                                  timers.calls[system] / periods]
              for system, t in timers.seconds.items()}
    print(json.dumps(dict(blocks=blocks, total_ms=1e3 * total / periods,
                          overhead_us=1e6 * overhead)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="controller_period", help="folder for the figure "
                        "and the recorded streams (default ./controller_period)")
    parser.add_argument("--seconds", type=float, default=6.0,
                        help="simulated seconds recorded and replayed (default 6)")
    parser.add_argument("--scenario", default=None, help="a scenario file (default: the "
                        "paper's scenario)")
    parser.add_argument("--no-blocks", action="store_true", help="skip the per-block costs")
    parser.add_argument("--child-blocks", help=argparse.SUPPRESS)
    parser.add_argument("--child-range", nargs=2, type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child_blocks:
        _child_blocks(args.child_blocks, args.scenario, *args.child_range)
        return
    from grinding.model.operating_point import operating_point
    from grinding.scenario import load_scenario

    op = operating_point(load_scenario(args.scenario))
    scenario = op.scenario
    period_ms = 1e3 * scenario.controller.control_period
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    streams = record(op, args.seconds)
    streams_path = out / "streams.npz"
    save_streams(streams, streams_path)
    print(f"recorded {args.seconds:g} s of the closed loop in {time.perf_counter() - start:.1f} s"
          f" (contact at t = {streams['t_impact']:.3f} s)")
    masks = phases(streams["t"], streams["t_impact"], scenario.task.force_ramp_s)
    results = {}
    for label, frozen in (("gc on", False), ("gc frozen", True)):
        ms, error = timed_replay(op, streams, frozen)
        results[label] = ms
        print(f"\n{label}: {ms.size} periods replayed, actuation vs the closed loop's: "
              f"max |difference| {error:.3g} N m")
        print(f"  {'phase':10s} {'periods':>7s} {'mean':>6s} {'p50':>6s} {'p99':>6s} "
              f"{'p99.9':>6s} {'max':>6s} {'over':>7s}   (ms; over: share > "
              f"{period_ms:g} ms)")
        for phase in PHASES + ("all",):
            mask = np.ones(ms.size, bool) if phase == "all" else masks[phase][:ms.size]
            f = percentiles(ms[mask], period_ms)
            if f["n"]:
                print(f"  {phase:10s} {f['n']:7d} {f['mean']:6.3f} {f['p50']:6.3f} "
                      f"{f['p99']:6.3f} {f['p999']:6.3f} {f['max']:6.3f} {f['over']:6.1f}%")
    plot(results, masks, period_ms, out / "controller_period.png")
    print(f"\nhistogram: {out / 'controller_period.png'}")
    if not args.no_blocks:
        contact = np.flatnonzero(masks["contact"])
        first = int(contact[0]) if contact.size else 0
        count = min(2000, streams["actuation"].shape[0] - first)
        figures = block_breakdown(streams_path, args.scenario, first, count)
        print(f"\nper block, {count} periods in contact, instrumented ({figures['overhead_us']:.2f}"
              " us of instrumentation per call subtracted):")
        print(f"  {'Python block':32s} {'ms/period':>9s} {'calls':>6s}")
        blocks = sorted(figures["blocks"].items(), key=lambda kv: -kv[1][0])
        for name, (ms, calls) in blocks:
            print(f"  {name:32s} {ms:9.4f} {calls:6.1f}")
        python = sum(ms for ms, _ in figures["blocks"].values())
        print(f"  {'all Python blocks':32s} {python:9.4f} "
              f"{sum(c for _, c in figures['blocks'].values()):6.1f}")
        print(f"  instrumented total {figures['total_ms']:.3f} ms/period; the rest (C++ "
              f"primitives, the framework) {figures['total_ms'] - python:.3f}")


if __name__ == "__main__":
    main()
