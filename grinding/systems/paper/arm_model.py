"""The controller's model of the arm, evaluated once per period at the measured joint state.

``ArmModel`` is the block that turns the encoders' reading into everything the model-based
blocks need (the direct kinematics, the hybrid law, the wrist admittance, the orientation
command and the joint-limit guard): the mass matrix, the bias and gravity terms, the tool
frames' poses, velocities and Jacobians. It computes them once for each new reading and
hands them on as one ``ArmState`` (``grinding.model.arm_state``), so no block repeats what
another has computed. It also holds what the model says about the arm once: its joint names
(base to flange) and the roles of its wrist joints (``WristRoles``).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from grinding.model.arm_state import ArmState, ArmStateEvaluator, WristRoles


class ArmModel(LeafSystem):
    r"""The controller's model of the arm at the measured joint state, once per reading.

    .. pydrake_system::

        name: ArmModel
        input_ports:
        - measured_state
        output_ports:
        - arm_state

    - ``measured_state`` (12): the encoders, [q (rad); v (rad/s)] of the arm's joints, base
      to flange (``joint_names``).
    - ``arm_state`` (abstract ``ArmState``): the model's terms at that reading (see
      ``ArmState``): H, C v, tau_g and the poses, velocities and Jacobians of the frames
      T, S and P, in joint order.

    A reading with a non-finite entry (a dropout, the SensorGate's NaN), or one whose terms
    overflow, gives an ArmState with ``finite`` False and only q and v: every reader holds
    or refuses on it (``ArmState.finite``); nothing of it is kept.

    Stateless, direct feedthrough. The output's only prerequisite is ``measured_state``:
    every reader of one reading shares one evaluation, as Drake's InverseDynamics shares
    its model context: one compiled call for a model of the arm alone in joint order
    (``ArmStateEvaluator.compiled``), pydrake's calls otherwise, on a scratch context of the
    model that lives in a cache entry of this system's context, never on ``self``.

    ``plant``: the controller's model (``grinding.model.robot.make_arm_model(arm)``), a
    finalized MultibodyPlant holding the arm (six one-dof joints from the base to the tool),
    the frame ``tcp`` and the body ``tool``; only read. ``roles``: the wrist's
    ``WristRoles`` at the working pose (default: ``wrist_roles(plant)``, at q = 0).
    """

    def __init__(self, plant, roles: WristRoles | None = None):
        super().__init__()
        self._arm = ArmStateEvaluator(plant, roles)
        n = self._arm.n
        self._state_port = self.DeclareVectorInputPort(name="measured_state", size=2 * n)
        # A scratch context of the model, in the context (never on self). It is never
        # Eval'd: it stays "out of date", the state in which Drake hands out a mutable value.
        self._scratch = self.DeclareCacheEntry(
            description="scratch context of the arm's model",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(plant.CreateDefaultContext()),
                calc=_never),
            prerequisites_of_calc={self.nothing_ticket()})
        self.DeclareAbstractOutputPort(
            "arm_state", lambda: AbstractValue.Make(ArmState(np.zeros(n), np.zeros(n))),
            self._calc, prerequisites_of_calc={self._state_port.ticket()})

    @property
    def plant(self):
        """The controller's model of the arm (read only)."""
        return self._arm.plant

    @property
    def joint_names(self) -> tuple:
        """The arm's joints, base to flange: the order of every joint vector."""
        return self._arm.joint_names

    @property
    def roles(self) -> WristRoles:
        """The wrist joints' roles (``WristRoles``)."""
        return self._arm.roles

    def evaluate(self, q, v) -> ArmState:
        """The ``ArmState`` at joint positions ``q`` (rad) and velocities ``v`` (rad/s), in
        joint order, on a fresh model context (a diagnostic; the port shares one)."""
        return self._arm.evaluate(q, v)

    def _calc(self, context, output):
        x = self._state_port.Eval(context)
        if self._arm.compiled:
            output.set_value(self._arm.at(x))
            return
        n = self._arm.n
        q, v = x[:n], x[n:]
        if not np.isfinite(x).all():
            output.set_value(ArmState(q, v))
            return
        plant_context = self._scratch.get_mutable_cache_entry_value(context) \
            .GetMutableValueOrThrow()
        self._arm.set_state(plant_context, x)
        output.set_value(self._arm.terms(q, v, plant_context))


def _never(context, value):
    raise RuntimeError("the scratch context is never computed, only written")
