"""The drives' own safe stop: gravity compensation and joint damping, no position stiffness
(``DriveSafeStop``), the hold the supervisor asks the drives for and the bridge's watchdogs
fall back to (``DampedHold``)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from grinding.model.robot import NUM_JOINTS
from grinding.systems.arguments import number
from grinding.model.arm_state import joint_state_indices


class DampedHold:
    r"""The joint torques (N m, joints 1-6) of the hold, from the arm's own model:

    .. math::

        \tau = g(q) - H(q)\, v / T

    g(q) = -tau_g(q) cancels gravity (``CalcGravityGeneralizedForces``) and H(q) v / T damps
    every joint so that, with no other force, v' = -v / T: the speeds decay with time
    constant T whatever the pose (per step h of a discrete plant, by 1 - h / T), the arm
    stops within |v| T of where it was, and nothing pulls it back anywhere. Pressed on a wall,
    the tool goes limp: the wall pushes it off, damped, instead of a position hold keeping
    the push. Coriolis terms are left out (second order in v, and the hold slows the arm).

    Not a system: a part of the watchdogs (``RobotWatchdog``, ``ControllerWatchdog``), which
    pass their ``system`` to keep a scratch context of ``model`` in its cache.

    Arguments: ``system`` (a LeafSystem under construction), ``model`` (the arm's finalized
    model, ``grinding.model.robot.make_arm_model()``), ``time_constant_s`` T (s, > 0).
    """

    def __init__(self, system, model, time_constant_s):
        self._T = number(time_constant_s, "time_constant_s", above=0.0, unit="s")
        self._model = model
        self._q_index, self._v_index = joint_state_indices(model)
        self._scratch = system.DeclareCacheEntry(
            description="damped hold: a scratch context of the arm's model",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(model.CreateDefaultContext()),
                calc=lambda context, value: None),
            prerequisites_of_calc={system.nothing_ticket()})

    def torque(self, context, measured_state) -> np.ndarray:
        """tau (6, N m, joint order) at ``measured_state`` [q (6, rad); v (6, rad/s)]."""
        model, n = self._model, len(self._q_index)
        plant_context = self._scratch.get_mutable_cache_entry_value(context) \
            .GetMutableValueOrThrow()
        q = model.GetPositions(plant_context).copy()
        v = np.zeros(model.num_velocities())
        q[self._q_index] = measured_state[:n]
        v[self._v_index] = measured_state[n:]
        model.SetPositions(plant_context, q)
        tau = (-model.CalcGravityGeneralizedForces(plant_context)
               - model.CalcMassMatrix(plant_context) @ v / self._T)
        return tau[self._v_index]


class DriveSafeStop(LeafSystem):
    """The drives' own safe stop, a block: ``actuation`` (6, N m) = the ``DampedHold`` at
    their own encoders' ``measured_state`` (12, [q (rad); v (rad/s)]; in the simulation the
    arm's true state, as a drive reads its motor encoders). What the robot does when its
    controller asks it to stop (the supervisor, when the controller's encoders fail:
    ``grinding.diagram.add_drive_stop``). Stateless, direct feedthrough.

    Arguments: ``model`` (the arm's finalized model), ``time_constant_s`` (s, > 0)."""

    def __init__(self, model, time_constant_s):
        super().__init__()
        self._hold = DampedHold(self, model, time_constant_s)
        self._state = self.DeclareVectorInputPort("measured_state", 2 * NUM_JOINTS)
        self.DeclareVectorOutputPort(
            "actuation", NUM_JOINTS, lambda context, out: out.SetFromVector(
                self._hold.torque(context, self._state.Eval(context))),
            prerequisites_of_calc={self._state.ticket()})
