"""Simulate a scenario's closed loop and collect its logs, keeping them if the run fails."""

import contextlib
import dataclasses as dc
import multiprocessing
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from grinding.diagram import build_diagram, make_trajectory, read_log
from grinding.diagram.controller import map_grid, mapped
from grinding.planning import raster
from grinding.model.operating_point import OperatingPoint, as_operating_point
from grinding.model.robot import set_arm_positions
from grinding.plant.world import world_plant
from grinding.scenario import Scenario
from grinding.systems.paper.trajectory_source import TrajectorySource
from grinding.systems.safety.supervisor import safe_state_s
from grinding.visualization import recording


@dc.dataclass
class Run:
    """What a simulation produced. ``logs[name]`` is (samples x size); ``t`` is shared, s."""

    op: OperatingPoint
    """The operating point it ran at (its ``scenario``, checked and complete)."""
    t: np.ndarray
    logs: dict
    wall_time_s: float
    failure: str | None = None
    """One line saying why the run stopped early, or None when it reached the end."""
    removal: dict | None = None
    """With an area task, the removal map at the run's end
    (``grinding.plant.removal_map.RemovalMap.removal``), else None."""

    @property
    def scenario(self) -> Scenario:
        """The scenario as it ran (``op.scenario``)."""
        return self.op.scenario


def duration(op_or_scenario) -> float:
    """s: the trajectory's length plus the scenario's settle time (of an operating point,
    or a scenario's), as planned before the run: for an area planned on the map, the scan's
    and the raster's on the nominal plane (the plan made on the map may take longer; a run
    ``simulate`` ends by itself goes on to its path's end)."""
    op = as_operating_point(op_or_scenario)
    planned = make_trajectory(op).duration() + op.scenario.task.settle_s
    if mapped(op):
        waypoints, dwell = raster.path(op.scenario.task, op.p_start)
        task = op.scenario.task
        planned += TrajectorySource(waypoints[1:], task.v_max, task.a_max, task.j_max,
                                    dwell_s=dwell[1:]).duration()
    return planned


def run_end(op: OperatingPoint, built, context) -> float:
    """s: when the run in ``context`` (``built``'s, the root's) ends as known now:
    ``task.settle_s`` after the trajectory's path ends (its ``path_end``: later by every
    hold, +inf while held or waiting for its plan), or, after a safe stop, after the safe
    state holds (the supervisor's trip plus ``safe_state_s``), whichever comes first."""
    controller = built.controller

    def output(system, name):
        sub = controller.GetSubsystemByName(system)
        return sub.GetOutputPort(name).Eval(sub.GetMyContextFromRoot(context))

    settle = op.scenario.task.settle_s
    cause, t_trip = output("supervisor", "status")
    end = output("trajectory_generator", "path_end")[0] + settle
    return min(end, t_trip + safe_state_s(op) + settle) if cause else end


def simulate(op_or_scenario, *, end_time: float | None = None, progress=None,
             meshcat=None, replay=None, live: bool = True, lcm: str | None = None,
             replace: dict | None = None) -> Run:
    """Runs a scenario at its operating point (a ``Scenario`` is checked against its arm:
    ``grinding.model.operating_point``; the start and the gains it leaves out filled in, as
    ``Run.scenario`` holds them), to ``end_time`` (default: ``duration``).

    ``progress(t, end_time)`` is called about every 0.05 s of simulated time. A solver
    failure ends the run early: ``Run.failure`` says why and the logs hold what came before.
    With a ``pydrake.geometry.Meshcat``, the scene and the contact forces are drawn in it
    (``live``: while running, else only into the recording), the recording is published at
    the end and, with a ``replay`` path, written there as one offline HTML file, also when
    the run stops early. ``lcm``: ``build_diagram``'s switch (None or memq://null: direct
    wiring; memq://: LCM between controller and world, in this process); ``replace``: the
    user's blocks in the controller (``build_controller``).
    """
    op = as_operating_point(op_or_scenario)
    built, simulator = make_simulator(op, meshcat, lcm, replace)
    end = ((lambda: run_end(op, built, simulator.get_context())) if end_time is None
           else end_time)
    record = (contextlib.nullcontext() if meshcat is None
              else recording(meshcat, replay, live=live))
    with record:
        start = time.perf_counter()
        failure = advance(simulator, end, progress)
        wall = time.perf_counter() - start
    return collect(op, built, simulator.get_context(), wall, failure)


def make_simulator(op_or_scenario, meshcat=None, lcm: str | None = None,
                   replace=None) -> tuple:
    """(``build_diagram``'s Built, a Simulator of its diagram with the arm at the start
    ``q0``) of an operating point (or a scenario's)."""
    op = as_operating_point(op_or_scenario)
    built = build_diagram(op, meshcat, lcm, replace=replace)
    simulator = Simulator(built.diagram)
    plant = world_plant(built.world)
    set_arm_positions(plant, plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()),
                      op.q0)
    return built, simulator


def advance(simulator: Simulator, end_time, progress=None) -> str | None:
    """Initializes ``simulator`` and advances it to ``end_time`` (s, or a function giving it
    as known now, asked again after every step) in 0.05 s steps, calling ``progress(t,
    end_time)`` after each; returns why it stopped early, or None."""
    context = simulator.get_context()
    end = end_time if callable(end_time) else (lambda: end_time)
    try:
        simulator.Initialize()
        t = 0.0
        while t < end():
            t = min(end(), t + 0.05)
            simulator.AdvanceTo(t)
            if progress:
                progress(t, end())
    except RuntimeError as error:
        lines = str(error).strip().splitlines() or ["unknown error"]
        return f"simulation failed at t = {context.get_time():.3f} s: {lines[0]}"
    return None


def collect(op: OperatingPoint, built, context, wall_time_s: float, failure=None) -> Run:
    """The Run of ``built`` (``make_simulator``'s) in its root ``context``: its logs and,
    with an area task, the removal map."""
    t, logs = read_log(built.logger, built.signals, context)
    removal = None
    if built.world.HasSubsystemNamed("removal_map"):
        system = built.world.GetSubsystemByName("removal_map")
        removal = system.removal(system.GetMyContextFromRoot(context))
        if built.controller.HasSubsystemNamed("removal_estimate"):
            estimate = built.controller.GetSubsystemByName("removal_estimate")
            grid = map_grid(op)
            removal.update(
                estimate_depth=estimate.GetOutputPort("depth").Eval(
                    estimate.GetMyContextFromRoot(context)).reshape(grid.shape).copy(),
                estimate_corner_W=grid.corner_W, estimate_cell=grid.cell)
    return Run(op, t, logs, wall_time_s, failure, removal)


def _joint_4_torque_without_disturbance(scenario: Scenario, end_time, lcm) -> tuple:
    quiet = dc.replace(scenario, disturbance=dc.replace(scenario.disturbance, enabled=False))
    run = simulate(quiet, end_time=end_time, lcm=lcm)
    return run.logs["actuation"][:, 3], run.failure


@contextlib.contextmanager
def reference_in_background(scenario: Scenario, end_time=None, lcm=None):
    """In a second (spawned) process, the run of ``scenario`` without the grinding
    disturbance whose joint 4 torque is Fig. 16's reference, so that the two runs take a
    core each. Yields a function that waits for it and returns (tau_4 (N m, one per logged
    sample), failure or None); leaving the block stops the process if it still runs."""
    pool = multiprocessing.get_context("spawn").Pool(1)
    try:
        result = pool.apply_async(_joint_4_torque_without_disturbance,
                                  (scenario, end_time, lcm))
        yield result.get
    finally:
        pool.terminate()
        pool.join()


def save_logs(run: Run, path) -> None:
    """Writes the logs as .npz: ``t`` (s) and one (samples x size) array per signal."""
    np.savez_compressed(path, t=run.t, **run.logs)


def save_removal(run: Run, path) -> None:
    """Writes the removal map as .npz (see ``RemovalMap.removal``)."""
    np.savez_compressed(path, **run.removal)
