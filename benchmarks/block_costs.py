"""The closed loop's cost per 1 ms step, block by block.

Run: .venv/bin/python benchmarks/block_costs.py [--seconds 1] [--scenario FILE]
(``benchmarks/realtime.py`` runs it too, after its totals.)

Python blocks: every callback a Python LeafSystem declares (output ports, cache entries,
discrete, unrestricted and publish events) is wrapped, before the diagram is built, in a
timer that charges the block its *exclusive* CPU time (``CLOCK``): what runs inside the
callback, pydrake calls included (CalcMassMatrix, Jacobians, port evaluations of C++
systems), less the time of other blocks' callbacks it triggers through ``Eval``. The wrapping happens in a
child process, so the timings of ``realtime.py`` are of the unwrapped code; it adds
about a microsecond per call, which the table subtracts (measured below).

C++ blocks (the plant, the scene graph, multiplexers, gains, the logger): the plant's and
the scene graph's step is the floor of ``realtime.py``; for each other C++ leaf the table
gives the time of one ``CalcOutput`` of all its ports at the contact state, times one
evaluation per step. What remains of the total (the framework: event dispatch, caching,
the pybind11 calls into the Python callbacks) is printed as such.
"""

import argparse
import collections
import json
import subprocess
import sys
import time
import weakref

START_S = 2.0
CLOCK = time.thread_time
"""Every figure is CPU time of the simulating thread: on a shared machine the time other
processes take the core from it does not count (their cache traffic still does)."""
_DECLARATIONS = (
    "DeclareVectorOutputPort", "DeclareAbstractOutputPort", "DeclareStateOutputPort",
    "DeclarePeriodicDiscreteUpdateEvent", "DeclareInitializationDiscreteUpdateEvent",
    "DeclarePeriodicUnrestrictedUpdateEvent", "DeclarePeriodicPublishEvent",
    "DeclareForcedPublishEvent", "DeclarePerStepPublishEvent",
    "DeclareInitializationPublishEvent", "DeclareCacheEntry")


class _Timers:
    """Exclusive time and call count per Python system."""

    def __init__(self):
        self.seconds = collections.defaultdict(float)
        self.calls = collections.Counter()
        self.stack = []
        self.on = False

    def wrap(self, function, owner):
        timers, clock = self, CLOCK

        def timed(*args, **kwargs):
            if not timers.on:
                return function(*args, **kwargs)
            start = clock()
            timers.stack.append(0.0)
            try:
                return function(*args, **kwargs)
            finally:
                inner = timers.stack.pop()
                elapsed = clock() - start
                system = owner()
                timers.seconds[system] += elapsed - inner
                timers.calls[system] += 1
                if timers.stack:
                    timers.stack[-1] += elapsed
        return timed


def instrument():
    """Wraps every callback Python systems declare from now on; returns the timers."""
    import pydrake.systems.framework as framework

    timers = _Timers()
    producers = {}  # id(ValueProducer) -> (the holder its calc charges, the producer)
    real_producer = framework.ValueProducer

    def value_producer(*args, allocate=None, calc=None):
        if args:
            allocate, calc = args
        holder = [None]
        producer = real_producer(allocate=allocate,
                                 calc=timers.wrap(calc, lambda: holder[0]()))
        producers[id(producer)] = holder, producer  # kept alive: its id is not reused
        return producer

    framework.ValueProducer = value_producer
    for name in _DECLARATIONS:
        real = getattr(framework.LeafSystem, name)

        def declare(self, *args, __real=real, **kwargs):
            owner = weakref.ref(self)
            args = [timers.wrap(a, owner) if callable(a) and not isinstance(a, type) else a
                    for a in args]
            kwargs = {k: timers.wrap(v, owner) if callable(v) and not isinstance(v, type)
                      else v for k, v in kwargs.items()}
            for value in list(args) + list(kwargs.values()):
                if id(value) in producers:
                    producers[id(value)][0][0] = owner
            return __real(self, *args, **kwargs)

        setattr(framework.LeafSystem, name, declare)
    return timers


def overhead_per_call(timers):
    """s: what one wrapped call adds (an empty function, timed alone)."""
    class Owner:
        pass
    owner = Owner()
    f = timers.wrap(lambda: None, lambda: owner)
    n = 20000
    timers.on = True
    start = CLOCK()
    for _ in range(n):
        f()
    wrapped = CLOCK() - start
    timers.on = False
    start = CLOCK()
    for _ in range(n):
        f()
    bare = CLOCK() - start
    del timers.seconds[owner], timers.calls[owner]
    return (wrapped - bare) / n


def _cpp_leaves(system, prefix=""):
    from pydrake.systems.framework import Diagram
    for sub in system.GetSystems():
        path = f"{prefix}{sub.get_name()}"
        if isinstance(sub, Diagram):
            yield from _cpp_leaves(sub, path + "/")
        elif type(sub).__module__.startswith("pydrake"):
            yield path, sub


def _measure(seconds, scenario_path=None):
    """In this (instrumented) process: {block path: ms per step} and the totals."""
    # pydrake's modules first (they extend LeafSystem's bindings when loaded), then the
    # wrappers, then grinding (whose modules bind ValueProducer when imported).
    import pydrake.all  # noqa: F401
    from pydrake.systems.framework import Diagram
    timers = instrument()
    overhead = overhead_per_call(timers)

    from grinding.model.operating_point import checked
    from grinding.scenario import load_scenario
    from grinding.simulate import make_simulator

    scenario = checked(load_scenario(scenario_path))
    built, simulator = make_simulator(scenario)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    simulator.AdvanceTo(START_S)
    timers.on = True
    start = CLOCK()
    simulator.AdvanceTo(START_S + seconds)
    total = CLOCK() - start
    timers.on = False
    steps = seconds / scenario.controller.control_period

    def path(system):
        names = []
        while system is not None and system is not built.diagram:
            names.append(system.get_name())
            system = _parents.get(id(system))
        return "/".join(reversed(names))

    _parents = {}

    def index(diagram):
        for sub in diagram.GetSystems():
            _parents[id(sub)] = diagram
            if isinstance(sub, Diagram):
                index(sub)
    index(built.diagram)
    python = {path(system): dict(ms=1e3 * (t - overhead * timers.calls[system]) / steps,
                                 calls=timers.calls[system] / steps)
              for system, t in timers.seconds.items()}
    cpp = {}
    for name, leaf in _cpp_leaves(built.diagram):
        if leaf.get_name() in ("plant", "scene_graph"):
            continue
        leaf_context = leaf.GetMyContextFromRoot(context)
        output = leaf.AllocateOutput()
        n = 2000
        start = CLOCK()
        for _ in range(n):
            leaf.CalcOutput(leaf_context, output)
        cpp[name] = 1e3 * (CLOCK() - start) / n
    calls = sum(timers.calls.values())  # the instrumentation's own time taken off the total
    return dict(total_ms=1e3 * (total - overhead * calls) / steps, python=python, cpp=cpp,
                overhead_us=1e6 * overhead,
                wrapped_calls=calls / steps)


def block_costs(seconds=1.0, scenario_path=None):
    """Runs the instrumented closed loop (of ``scenario_path``, default the paper's scenario)
    in a child process; returns its figures."""
    extra = ["--scenario", str(scenario_path)] if scenario_path else []
    out = subprocess.run([sys.executable, __file__, "--child", "--seconds", str(seconds)]
                         + extra, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def print_block_costs(scenario=None, seconds=1.0):
    """Prints the per-block table; ``scenario``: a scenario file (default: the paper's)."""
    figures = block_costs(seconds, scenario)
    python, cpp = figures["python"], figures["cpp"]
    print(f"\nper block, {seconds:g} s in contact, instrumented (CPU ms per 1 ms step; "
          f"{figures['overhead_us']:.2f} us of instrumentation per call subtracted):")
    print(f"  {'Python block':46s} {'ms/step':>8s} {'calls/step':>10s}")
    for name, f in sorted(python.items(), key=lambda kv: -kv[1]["ms"]):
        print(f"  {name:46s} {f['ms']:8.3f} {f['calls']:10.1f}")
    python_ms = sum(f["ms"] for f in python.values())
    print(f"  {'all Python blocks':46s} {python_ms:8.3f} "
          f"{figures['wrapped_calls']:10.1f}")
    print(f"  {'C++ block (one CalcOutput)':46s} {'ms/call':>8s}")
    for name, ms in sorted(cpp.items(), key=lambda kv: -kv[1]):
        print(f"  {name:46s} {ms:8.4f}")
    print(f"  instrumented total {figures['total_ms']:.3f} ms/step; Python blocks "
          f"{python_ms:.3f}, C++ primitives {sum(cpp.values()):.3f}; the rest (the plant "
          f"and scene graph, the framework) {figures['total_ms'] - python_ms:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--scenario", default=None,
                        help="a scenario file (default: the paper's scenario)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_measure(args.seconds, args.scenario)))
    else:
        print_block_costs(args.scenario, seconds=args.seconds)


if __name__ == "__main__":
    main()
