"""The closed loop's cost per step against the plant's own.

Run: .venv/bin/python benchmarks/realtime.py [--seconds 3] [--no-blocks]

In one process, for the same simulated seconds in full-face contact (from t = 2.0 s of the
paper's scenario, the force ramp done, through the hold and the start of the sliding):

- ``floor``: the plant alone, the arm, wall and contact settings of ``build_world``
  (``PLANT_CONFIG``, the scenario's contact), pressed on the wall at about F_final by
  Drake's C++ ``InverseDynamicsController``: no Python system at all;
- ``world``: ``build_world`` (the Python sensors, the grinding process's plumbing, the
  ground-truth contact monitor) and the same C++ hold;
- ``closed loop``: the paper's scenario as ``grinding.simulate`` builds it: every block of
  Figs. 2 and 3, the safety layer, the sensors, the grinding disturbance, the loggers and
  the ground truth the metrics read.

Prints each one's ms per 1 ms step, the real-time factor, the ratio to the floor, and then
the closed loop's cost per block by name (``benchmarks/block_costs.py``).
"""

import argparse
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from grinding.model.operating_point import checked
from grinding.model.robot import TCP_FRAME, add_arm, make_arm_model
from grinding.plant.wall import add_wall
from grinding.plant.world import (PLANT_CONFIG, build_world, disc_geometry_id, set_disc_contact,
                                  world_plant)
from grinding.scenario import Scenario
from grinding.simulate import make_simulator

START_S = 2.0
"""s: the paper's scenario is then in full-face contact at F_final (ramp done at ~1.8 s)."""
HOLD_GAINS = dict(kp=[400.0] * 6, ki=[0.0] * 6, kd=[40.0] * 6)
"""The C++ hold's joint PD (1/s^2, 1/s), on the model's inertia (inverse dynamics)."""


def pressed_hold_target(q, force):
    """[q_d; 0]: the hold's target that presses the disc on the wall with about ``force``
    (N) along the disc axis at ``q``: H kp (q_d - q) = J_tcp^T x_T force."""
    model = make_arm_model()
    context = model.CreateDefaultContext()
    model.SetPositions(context, q)
    tcp, world = model.GetFrameByName(TCP_FRAME), model.world_frame()
    J = model.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, tcp,
                                                np.zeros(3), world, world)
    x_T = tcp.CalcPoseInWorld(context).rotation().matrix()[:, 0]
    H = model.CalcMassMatrix(context)
    dq = np.linalg.solve(H, J.T @ (force * x_T)) / HOLD_GAINS["kp"][0]
    return np.r_[q + dq, np.zeros(6)]


def add_hold(builder, plant_state_port, actuation_port, target):
    hold = builder.AddNamedSystem("cpp_hold", InverseDynamicsController(
        make_arm_model(), HOLD_GAINS["kp"], HOLD_GAINS["ki"], HOLD_GAINS["kd"], False))
    builder.Connect(plant_state_port, hold.get_input_port_estimated_state())
    source = builder.AddSystem(ConstantVectorSource(target))
    builder.Connect(source.get_output_port(), hold.get_input_port_desired_state())
    builder.Connect(hold.get_output_port_control(), actuation_port)


def floor_diagram(scenario, target):
    """The plant alone (no Python system), held pressed by the C++ hold."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=scenario.plant.time_step, **PLANT_CONFIG), builder)
    arm, _ = add_arm(plant)
    add_wall(plant, scenario.wall, scenario.contact)
    plant.Finalize()
    set_disc_contact(plant, scene_graph, disc_geometry_id(plant), scenario)
    add_hold(builder, plant.get_state_output_port(arm), plant.get_actuation_input_port(arm),
             target)
    return builder.Build(), plant


def world_diagram(scenario, target):
    """``build_world`` (its Python sensors and monitor), held pressed by the C++ hold."""
    builder = DiagramBuilder()
    world = builder.AddNamedSystem("world", build_world(scenario))
    add_hold(builder, world.GetOutputPort("arm_state"), world.GetInputPort("actuation"),
             target)
    zero = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(zero.get_output_port(), world.GetInputPort("disc_torque"))
    # Something reads the sensors every step, as the controller would.
    for name in ("measured_state", "wrench", "ranges", "contact_truth"):
        LogVectorOutput(world.GetOutputPort(name), builder, scenario.controller.control_period)
    return builder.Build(), world_plant(world)


CHUNK_S = 0.05
"""s simulated per timed chunk: the three simulations take turns chunk by chunk, so a
machine whose speed drifts (other jobs) slows them alike and their ratio holds."""


def closed_loop(scenario):
    """The paper's scenario's closed loop, advanced to START_S: (simulator, q there)."""
    built, simulator = make_simulator(scenario)
    plant = world_plant(built.world)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    simulator.Initialize()
    simulator.AdvanceTo(START_S)
    return simulator, plant.GetPositions(plant_context).copy()


def held(make, scenario, q, settle_s=0.3):
    """``make``'s diagram held pressed at ``q``, settled: (simulator, plant, its context)."""
    diagram, plant = make(scenario, pressed_hold_target(q, scenario.task.force))
    simulator = Simulator(diagram)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, q)
    simulator.Initialize()
    simulator.AdvanceTo(settle_s)
    return simulator, plant, plant_context


def pressing_force(plant, plant_context):
    """N: the disc's push on the wall."""
    results = plant.get_contact_results_output_port().Eval(plant_context)
    return float(np.linalg.norm(sum(results.hydroelastic_contact_info(i).F_Ac_W().translational()
                                    for i in range(results.num_hydroelastic_contacts()))))


def take_turns(simulators, seconds, clock=time.perf_counter):
    """{name: [ms per 1 ms step of each chunk]}: each simulator advances ``CHUNK_S`` in
    turn until each has done ``seconds``."""
    costs = {name: [] for name in simulators}
    for _ in range(max(1, round(seconds / CHUNK_S))):
        for name, simulator in simulators.items():
            t = simulator.get_context().get_time()
            start = clock()
            simulator.AdvanceTo(t + CHUNK_S)
            costs[name].append((clock() - start) / CHUNK_S)
    return costs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0,
                        help="simulated seconds timed in contact (default 3)")
    parser.add_argument("--no-blocks", action="store_true",
                        help="skip the per-block costs")
    args = parser.parse_args()
    scenario = checked(Scenario())
    loop, q = closed_loop(scenario)
    floor, floor_plant, floor_context = held(floor_diagram, scenario, q)
    world, world_plant_, world_context = held(world_diagram, scenario, q)
    costs = take_turns({"floor": floor, "world": world, "closed loop": loop}, args.seconds)
    median = {name: float(np.median(c)) for name, c in costs.items()}
    print(f"{args.seconds:g} s simulated in full-face contact from t = {START_S} s of the "
          f"paper's scenario, in turns of {CHUNK_S} s; wall-clock ms per 1 ms step, "
          "median (min) over the turns")
    print(f"{'':36s} {'ms/step':>14s} {'RTF':>6s} {'x floor':>8s}")
    rows = ((f"floor: plant + C++ hold ({pressing_force(floor_plant, floor_context):.0f} N)",
             "floor"),
            (f"world + C++ hold ({pressing_force(world_plant_, world_context):.0f} N)", "world"),
            ("closed loop (the paper's scenario)", "closed loop"))
    for label, name in rows:
        print(f"{label:36s} {median[name]:7.3f} ({min(costs[name]):.3f}) "
              f"{1 / median[name]:6.2f} {median[name] / median['floor']:8.2f}")
    if not args.no_blocks:
        from block_costs import print_block_costs
        print_block_costs(seconds=min(args.seconds, 1.0))


if __name__ == "__main__":
    main()
