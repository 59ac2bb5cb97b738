"""Linearize a Diagram's one-period update map by finite differences, with named ports.

For a discrete-time Diagram (no continuous state) and a Context at a tick t0 of its
period h, ``linearize`` returns, about the state x0 and the inputs u0 of that Context,

    x[k+1] = A x[k] + B u[k],    y[k] = C x[k] + D u[k],

with x the diagram's numeric discrete state (less the entries it holds, below), u the
named vector input ports (held over the period) and y the named vector output ports, by
central differences of the map x[k] -> x[k+1] that a Simulator computes in one period:
the events due at t0 in Drake's order (unrestricted updates, then the discrete updates,
which read the state the unrestricted ones left); the discrete state then holds until
the events due at t0 + h, so it is read halfway, at t0 + h / 2 (no publish event runs).
That order matters for a MultibodyPlant with sampled output ports (Drake's default): its
step is an unrestricted update, so at every tick the controllers read the state and the
contact forces of the step just taken. ``EvalUniquePeriodicDiscreteUpdate`` evaluates
all discrete updates at once instead, misses unrestricted ones, needs one period for all
events, and with live output ports describes a loop with one more sample of delay on
every kinematic sensor than the one simulated. Drake's ``Linearize`` needs one discrete
state group and scalar conversion; this needs neither: any Python block linearizes where
its update is differentiable.

Steps: entry v moves by +-step (1 + |v|). Where its column's forward and backward
differences disagree by more than ``LINEAR_TOLERANCE`` (relative), a kink may lie within
the step (a hydroelastic contact patch crossing its mesh, a branch): the step shrinks
tenfold, twice at most, and the step whose differences agree best is kept (a smaller one
agrees worse where the disagreement is the contact solver's tolerance, not a kink).

y[k] is an output port read after the events due at t0 (at t0 + h / 2). Fed from a
``ZeroOrderHold(h)``, that is the value the updates at t0 read, which is what a loop
broken at that signal needs (``u[k] = y[k]`` closes it as it was).

Which entries are held (kept at x0, not in x), with the reason recorded per entry:

- those named in ``hold`` (a system path, or ``path:port`` for the entries labelled with
  an output port, e.g. a unit vector whose update is undefined off the sphere);
- non-finite entries (NaN for "not yet", +inf for "no return"): no derivative exists;
- entries whose forward and backward differences still disagree by half at the smallest
  step: the update jumps there (an integer counter seeding a random stream, a threshold);
- after the differences, entries whose update is x+ = x (+ a constant) and no input: a
  parameter-like entry, a latch, a counter, a clock, or a sensor between its samples;
- entries that no other entry and no output reads (a log, an output's sample): they
  cannot act on the loop (their own eigenvalue is their diagonal, recorded).

Abstract state is restored from the Context before every evaluation: exact when it is
written before it is read in a period (a sampled MultibodyPlant's sample), otherwise it
is held.

Each entry is labelled with its system's path, its group and index and, where one can be
found, its meaning: a MultibodyPlant's state names, else the output port element that
reads the entry verbatim (a state output port) or, failing that, the one it moves most.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.systems.framework import Diagram, PortDataType


@dc.dataclass(frozen=True)
class StateEntry:
    """One entry of a Diagram's discrete state."""

    system: str
    """Path of the leaf system, its ancestors' names joined by '/' (the root excluded)."""
    group: int
    """The discrete state group, numbered within the leaf."""
    index: int
    """The element within the group."""
    meaning: str = ""
    """A MultibodyPlant's state name, ``port[i]`` for the output element that reads the
    entry verbatim, ``-> port[i]`` for the one it moves most, or empty."""

    def __str__(self) -> str:
        meaning = f" {self.meaning}" if self.meaning else ""
        return f"{self.system}[{self.group}][{self.index}]{meaning}"


@dc.dataclass
class Linearization:
    """x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] about (x0, u0), period h (s)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    period: float
    states: list
    """StateEntry per entry of x."""
    inputs: list
    """``port[i]`` per entry of u."""
    outputs: list
    """``port[i]`` per entry of y."""
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    held: list = dc.field(default_factory=list)
    """(StateEntry, reason) for each entry held at its value."""
    step: float = 0.0
    """The relative step of the differences (the step of entry v is step (1 + |v|))."""
    steps: np.ndarray = None
    """The step taken per entry of x (smaller than step (1 + |v|) where the map was not
    linear at that scale)."""
    mismatch: np.ndarray = None
    """Per entry of x, its column's forward-backward disagreement at the step taken."""

    def input_indices(self, port: str) -> list:
        """The entries of u that belong to input port ``port``."""
        return [i for i, name in enumerate(self.inputs) if name.rsplit("[", 1)[0] == port]

    def output_indices(self, port: str) -> list:
        """The entries of y that belong to output port ``port``."""
        return [i for i, name in enumerate(self.outputs) if name.rsplit("[", 1)[0] == port]

    def select(self, inputs, outputs) -> Linearization:
        """The system from the entries ``inputs`` of u to the entries ``outputs`` of y (the
        other inputs held at u0)."""
        inputs, outputs = list(inputs), list(outputs)
        return dc.replace(self, B=self.B[:, inputs], C=self.C[outputs],
                          D=self.D[np.ix_(outputs, inputs)],
                          inputs=[self.inputs[i] for i in inputs],
                          outputs=[self.outputs[j] for j in outputs],
                          u0=self.u0[inputs], y0=self.y0[outputs])

    def close(self, pairs, sign: float = 1.0) -> Linearization:
        """This system with input ``i`` fed from output ``j``, u_i = sign y_j + v_i, for each
        (i, j) in ``pairs``; those outputs are removed and v replaces those inputs."""
        pairs = list(pairs)
        ci, cj = [i for i, _ in pairs], [j for _, j in pairs]
        oj = [j for j in range(len(self.outputs)) if j not in cj]
        B, C, D = self.B, self.C, self.D
        S = np.zeros((B.shape[1], len(cj)))
        S[ci, range(len(cj))] = sign
        # u = S y_c + v, y_c = C_c x + D_c u  =>  u = N (S C_c x + v), N = (I - S D_c)^-1
        N = np.linalg.inv(np.eye(B.shape[1]) - S @ D[cj])
        A = self.A + B @ N @ S @ C[cj]
        return dc.replace(self, A=A, B=B @ N, C=C[oj] + D[oj] @ N @ S @ C[cj], D=D[oj] @ N,
                          outputs=[self.outputs[j] for j in oj], y0=self.y0[oj])

    def opened(self) -> Linearization:
        """For a loop closed through an injection, u = y + d, with d these inputs and y
        these outputs (the same signal): the loop opened there, the system from u to y.
        With M = (I + D)^-1: A - B M C, B M, M C, M D."""
        if self.B.shape[1] != self.C.shape[0]:
            raise ValueError("opened() needs as many inputs (injections) as outputs")
        M = np.linalg.inv(np.eye(self.C.shape[0]) + self.D)
        return dc.replace(self, A=self.A - self.B @ M @ self.C, B=self.B @ M, C=M @ self.C,
                          D=M @ self.D)

    def frequency_response(self, omega) -> np.ndarray:
        """G(e^{j omega h}) = C (zI - A)^-1 B + D at ``omega`` (rad/s), shape
        (outputs, inputs, len(omega))."""
        z = np.exp(1j * np.asarray(omega, float) * self.period)
        # One batched solve over all frequencies: (len(omega), n, n) @ (n, inputs).
        X = np.linalg.solve(z[:, None, None] * np.eye(len(self.A)) - self.A, self.B)
        return np.moveaxis(self.C @ X + self.D, 0, -1)


def leaves(system, path: str = ""):
    """(path, leaf system) for every leaf of ``system``, depth first in subsystem order,
    the order of a Diagram's discrete state groups."""
    if not isinstance(system, Diagram):
        yield path, system
        return
    for sub in system.GetSystems():
        yield from leaves(sub, f"{path}/{sub.get_name()}" if path else sub.get_name())


def state_layout(diagram, context) -> list:
    """(path, leaf, leaf group, first index in the flat discrete state, size) per discrete
    state group of ``diagram``, checked against the root's groups."""
    layout, start, root_group = [], 0, 0
    root = context.get_discrete_state()
    for path, leaf in leaves(diagram):
        sub = leaf.GetMyContextFromRoot(context)
        for g in range(sub.num_discrete_state_groups()):
            size = sub.get_discrete_state(g).size()
            if root.get_vector(root_group).size() != size:
                raise RuntimeError(f"discrete state layout: {path} group {g} does not match "
                                   f"the diagram's group {root_group}")
            layout.append((path, leaf, g, start, size))
            start += size
            root_group += 1
    if root_group != root.num_groups():
        raise RuntimeError("discrete state layout: the leaves do not cover the diagram's groups")
    return layout


def _flat(values) -> np.ndarray:
    return np.concatenate([values.get_vector(i).CopyToVector()
                           for i in range(values.num_groups())] or [np.zeros(0)])


def label_states(diagram, context) -> list:
    """StateEntry for every entry of the flat discrete state of ``diagram`` at ``context``."""
    labels = []
    for path, leaf, g, _, size in state_layout(diagram, context):
        meanings = [""] * size
        if isinstance(leaf, MultibodyPlant):
            names = leaf.GetStateNames(False)
            if len(names) == size:
                meanings = list(names)
        else:
            meanings = _meanings_from_outputs(leaf, leaf.GetMyMutableContextFromRoot(context),
                                              g, size)
        labels += [StateEntry(path, g, i, m) for i, m in enumerate(meanings)]
    return labels


def _meanings_from_outputs(leaf, sub, group, size) -> list:
    """Per entry of ``group``: the output element that copies it, else the one it moves
    most (relative to the entry's change), else ""."""
    ports = [leaf.get_output_port(i) for i in range(leaf.num_output_ports())
             if leaf.get_output_port(i).get_data_type() == PortDataType.kVectorValued]
    x0 = sub.get_discrete_state(group).CopyToVector()
    y0 = [port.Eval(sub).copy() for port in ports]
    meanings = []
    try:
        for i in range(size):
            if not np.isfinite(x0[i]):
                meanings.append("")
                continue
            delta = 1e-3 * (1.0 + abs(x0[i]))
            x = x0.copy()
            x[i] += delta
            sub.SetDiscreteState(group, x)
            best, best_gain = "", 1e-6
            for port, before in zip(ports, y0):
                with np.errstate(invalid="ignore"):
                    gain = np.abs(np.nan_to_num(port.Eval(sub) - before)) / delta
                copies = np.flatnonzero((before == x0[i]) & (np.abs(gain - 1.0) < 1e-6))
                if copies.size and np.count_nonzero(gain > 1e-9) == 1:
                    best, best_gain = f"{port.get_name()}[{copies[0]}]", np.inf
                elif gain.size and gain.max() > best_gain:
                    best, best_gain = f"-> {port.get_name()}[{int(gain.argmax())}]", gain.max()
            meanings.append(best)
    finally:
        sub.SetDiscreteState(group, x0)
    return meanings


def linearize(diagram, context, period: float, *, inputs=(), outputs=(), hold=(),
              step=1e-6) -> Linearization:
    """The Linearization of ``diagram``'s one-period map about ``context`` (at a tick of
    ``period``, s; see the module docstring).

    ``inputs``, ``outputs``: names of vector ports of ``diagram`` (u and y, in that order);
    every input port the updates read must hold a value in ``context`` (u0 for those
    named). ``hold``: entries to hold (module docstring). ``step``: relative step of the
    central differences: entry v moves by +-step (1 + |v|), less where the map is not
    linear at that scale (module docstring). ``context`` is not changed.
    """
    if context.num_continuous_states():
        raise ValueError("the diagram has continuous state: only discrete updates linearize here")
    t0 = context.get_time()
    if not abs(t0 / period - round(t0 / period)) < 1e-6:
        raise ValueError(f"the context's time {t0} s is not a tick of the period {period} s")
    one_period = _PeriodMap(diagram, context, period, outputs)
    labels = label_states(diagram, one_period.work)
    x0 = _flat(context.get_discrete_state())
    held, free = [], []
    for i, entry in enumerate(labels):
        if any(_matches(entry, h) for h in hold):
            held.append((entry, "held: asked to be"))
        elif not np.isfinite(x0[i]):
            held.append((entry, f"held: not finite ({x0[i]})"))
        else:
            free.append(i)
    one_period.free = free
    in_ports = [diagram.GetInputPort(name) for name in inputs]
    u0 = [port.Eval(context).copy() for port in in_ports]
    input_names = [f"{name}[{j}]" for name, u in zip(inputs, u0) for j in range(u.size)]
    output_names = [f"{name}[{j}]" for name, port in zip(outputs, one_period.out_ports)
                    for j in range(port.size())]
    base = one_period()
    n = len(free)
    state_columns, mismatch, steps = _state_columns(one_period, base, x0, free, step)
    input_columns = _input_columns(one_period, in_ports, u0, step)
    J = np.column_stack(state_columns + input_columns) if n + len(input_names) \
        else np.zeros((len(base), 0))
    A, B, C, D = J[:n, :n], J[:n, n:], J[n:, :n], J[n:, n:]
    jumps = mismatch > JUMP_TOLERANCE
    constant, unread = _trivial(A, B, C)
    drop = jumps | constant | unread
    for col in np.flatnonzero(drop):
        reason = ("held: not differentiable at x0, the one-sided differences disagree (an "
                  "integer, a switch)" if jumps[col] else
                  "held: its update is x+ = x (+ a constant): a parameter, latch, counter, "
                  "clock or a sensor between samples" if constant[col] else
                  f"dropped: nothing else reads it (its own eigenvalue {A[col, col]:.4g})")
        held.append((labels[free[col]], reason))
    keep = np.flatnonzero(~drop)
    return Linearization(
        A=A[np.ix_(keep, keep)], B=B[keep], C=C[:, keep], D=D, period=period,
        states=[labels[free[c]] for c in keep], inputs=input_names, outputs=output_names,
        x0=x0[[free[c] for c in keep]], u0=np.concatenate(u0 or [np.zeros(0)]),
        y0=base[n:], held=held, step=step, steps=steps[keep], mismatch=mismatch[keep])


class _PeriodMap:
    """The map x[k] -> (x[k+1] of the ``free`` entries, y[k]) a Simulator computes in one
    period from ``context`` (the events due at t0, read halfway, no publish), with one entry
    of the discrete state changed (``__call__(entry, value)``); the inputs as fixed in
    ``work``."""

    def __init__(self, diagram, context, period: float, outputs):
        self.context, self.period = context, period
        self.simulator = Simulator(diagram, context.Clone())
        self.work = self.simulator.get_mutable_context()
        self.layout = state_layout(diagram, self.work)
        self.x0 = _flat(context.get_discrete_state())
        self.group_of = np.concatenate([np.full(size, k, dtype=int)
                                        for k, (*_, size) in enumerate(self.layout)]
                                       or [np.zeros(0, int)])
        self.first = np.array([start for *_, start, _ in self.layout], dtype=int)
        self.out_ports = [diagram.GetOutputPort(name) for name in outputs]
        self.free = []
        self.params = InitializeParams(suppress_initialization_events=True)

    def __call__(self, entry=None, value=None) -> np.ndarray:
        work = self.work
        work.SetTimeStateAndParametersFrom(self.context)
        if entry is not None:
            k = self.group_of[entry]
            g = self.x0[self.first[k]:self.first[k] + self.layout[k][4]].copy()
            g[entry - self.first[k]] = value
            work.SetDiscreteState(k, g)
        self.simulator.Initialize(self.params)
        # the state of the whole period, no publish
        self.simulator.AdvanceTo(self.context.get_time() + self.period / 2)
        y = np.concatenate([port.Eval(work) for port in self.out_ports] or [np.zeros(0)])
        return np.r_[_flat(work.get_discrete_state())[self.free], y]


def _state_columns(one_period, base, x0, free, step) -> tuple:
    """(the columns of the free entries, their forward-backward mismatch, the step taken).

    Central differences where the map is linear at the step's scale. Where the forward and
    backward differences disagree, either a kink lies within the step (a contact patch's
    mesh, a branch: a smaller step agrees better) or the solver's tolerance shows (a smaller
    step agrees worse): the step shrinks tenfold, twice at most, and the one that agrees
    best is kept."""
    columns, mismatch, steps = [], np.zeros(len(free)), np.zeros(len(free))
    for col, i in enumerate(free):
        delta = step * (1.0 + abs(x0[i]))
        best = None
        for _ in range(3):
            plus, minus = one_period(i, x0[i] + delta), one_period(i, x0[i] - delta)
            found = _one_sided_mismatch(plus, base, minus)
            if best is None or found < best[0]:
                best = (found, delta, (plus - minus) / (2 * delta))
            if found <= LINEAR_TOLERANCE:
                break
            delta /= 10
        mismatch[col], steps[col] = best[0], best[1]
        columns.append(best[2])
    return columns, mismatch, steps


def _input_columns(one_period, in_ports, u0, step) -> list:
    """The columns of the inputs' entries: central differences, each input fixed back at
    u0 after its entries."""
    columns = []
    for port, u in zip(in_ports, u0):
        for j in range(u.size):
            delta = step * (1.0 + abs(u[j]))
            sides = []
            for sign in (1.0, -1.0):
                v = u.copy()
                v[j] += sign * delta
                port.FixValue(one_period.work, v)
                sides.append(one_period())
            columns.append((sides[0] - sides[1]) / (2 * delta))
        port.FixValue(one_period.work, u)
    return columns


def _matches(entry: StateEntry, spec: str) -> bool:
    """``spec`` is a system path (or its prefix), optionally ``:port`` for the entries
    labelled with that output port (read verbatim by it, or moving it most)."""
    path, _, port = spec.partition(":")
    if not (entry.system == path or entry.system.startswith(path + "/")):
        return False
    return not port or entry.meaning.lstrip("-> ").split("[")[0] == port


LINEAR_TOLERANCE = 1e-3
"""The largest relative disagreement of a column's forward and backward differences at
which the central difference is taken as the derivative (smooth: O(step))."""
JUMP_TOLERANCE = 0.5
"""Above it, at the smallest step, the entry is held: the update jumps there (an int(),
a threshold makes one side zero and the other 1/step)."""


def _one_sided_mismatch(plus, zero, minus) -> float:
    """max |forward - backward| difference over the larger of the two (0 if both 0)."""
    forward, backward = plus - zero, zero - minus
    scale = max(np.abs(forward).max(initial=0.0), np.abs(backward).max(initial=0.0))
    return 0.0 if scale == 0.0 else float(np.abs(forward - backward).max() / scale)


def _trivial(A, B, C):
    """(constant, unread) per entry: whether its update is x+ = x (+ a constant), with no
    other entry and no input in it; whether no other entry and no output reads it."""
    off = A - np.diag(np.diag(A))
    constant = ((off == 0).all(axis=1) & (B == 0).all(axis=1)
                & (np.abs(np.diag(A) - 1.0) < 1e-6))
    unread = (off == 0).all(axis=0) & (C == 0).all(axis=0)
    return constant, unread & ~constant


def copy_state(source, source_context, target, target_context, sample_steps: int = 3) -> list:
    """Copies time and, per leaf path found in both diagrams, the state: all of it when
    it has the same structure, else the discrete groups of equal size. A MultibodyPlant's
    sample (sampled output ports) names the geometries of its own SceneGraph, so it is not
    copied but made again at the copied state: the plant's forced step, its state then
    restored, ``sample_steps`` times (what reads the sample before the step, e.g. a
    process torque from the contact force, sees the sample of the previous pass).
    Returns the target's leaf paths whose state was not, or only partly, copied."""
    target_context.SetTime(source_context.get_time())
    found = dict(leaves(source))
    missed, samples = [], []
    for path, leaf in leaves(target):
        sub = leaf.GetMyMutableContextFromRoot(target_context)
        if sub.is_stateless():
            continue
        if path not in found:
            missed.append(path)
            continue
        src = found[path].GetMyContextFromRoot(source_context)
        partial = False
        for g in range(sub.num_discrete_state_groups()):
            if (g < src.num_discrete_state_groups()
                    and src.get_discrete_state(g).size() == sub.get_discrete_state(g).size()):
                sub.SetDiscreteState(g, src.get_discrete_state(g).CopyToVector())
            else:
                partial = True
        if isinstance(leaf, MultibodyPlant) and leaf.has_sampled_output_ports():
            samples.append((leaf, sub))
        elif src.num_abstract_states() == sub.num_abstract_states() > 0:
            sub.get_mutable_abstract_state().SetFrom(src.get_abstract_state())
        elif sub.num_abstract_states():
            partial = True
        if sub.num_continuous_states() or partial:
            missed.append(path)
    for _ in range(sample_steps):
        for leaf, sub in samples:
            discrete = sub.get_discrete_state().Clone()
            leaf.ExecuteForcedEvents(sub, publish=False)
            sub.get_mutable_discrete_state().SetFrom(discrete)
    return missed


__all__ = ["Linearization", "StateEntry", "copy_state", "label_states", "leaves", "linearize",
           "state_layout"]
