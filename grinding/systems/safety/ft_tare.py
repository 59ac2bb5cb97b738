"""The wrist F/T sensor tared in free space, the tool's weight removed from the model."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem

from grinding.compiled import kernel
from grinding.model import arm_terms
from grinding.model.arm_state import ArmState
from grinding.model.robot import FT_JOINT
from grinding.systems.arguments import number

def tool_gravity(plant):
    """(6x3 matrix G, g_W): the weight of everything the F/T sensor carries, as the wrench
    [torque (N m); force (N)] about So in S that it puts on the reading: G @ (R_WS^T g_W)
    (g_W the model's gravity, m/s^2 in W). Read from the controller's ``plant``: the total
    mass m and centre of mass p_SoScm (in S) of the sensor joint's child body and every body
    outboard of it (at the model's default configuration: bodies carried below the sensor
    must be welded, or have their centre of mass on their joint's axis, like a disc)."""
    joint = plant.GetJointByName(FT_JOINT)
    child = joint.child_body().index()
    parent = {plant.get_joint(j).child_body().index(): plant.get_joint(j).parent_body().index()
              for j in plant.GetJointIndices()}

    def carried(body):
        while body in parent:
            if body == child:
                return True
            body = parent[body]
        return body == child

    bodies = [b for b in map(BodyIndex, range(plant.num_bodies())) if carried(b)]
    M = plant.CalcSpatialInertia(plant.CreateDefaultContext(), joint.frame_on_child(), bodies)
    m, (x, y, z) = M.get_mass(), M.get_com()
    p_cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.vstack([m * p_cross, m * np.eye(3)]), plant.gravity_field().gravity_vector()


class FtTare(LeafSystem):
    r"""The F/T reading less the tool's weight and the sensor's offset, which it tares in
    free space at the start of the task, as a cell's controller does before the approach.

    .. pydrake_system::

        name: FtTare
        input_ports:
        - wrench
        - arm_state
        - d_wall
        output_ports:
        - wrench_tared
        - tare

    - ``wrench`` (6): the sensor's reading u, [torque (N m); force (N)] about So in S: the
      environment's wrench, plus the tool's weight, plus the sensor's offset b (bias,
      drift). NaN = a dropped sample.
    - ``arm_state`` (abstract ``ArmState``, ``ArmModel``): R_WS, the sensor frame's
      orientation from the encoders.
    - ``d_wall`` (1, m): the radars' distance to the wall (eq. 9); +inf: no return.
    - ``wrench_tared`` (6): F_Se_S = u - W(R_WS) - b_hat, the environment's wrench (what
      the wrist admittance, the force loop and the safety layer read), direct feedthrough.
    - ``tare`` (9): [b_hat (6, while taring the running sum); samples averaged; 1 once
      done; 1 if it was refused].

    **Weight.** W(R_WS) = G (R_WS^T g_W) (``tool_gravity``): m g_S and p_SoScm x m g_S with
    g_S = R_WS^T g_W, the mass and centre of mass read from the controller's model of the
    arm, never copied.

    **Tare.** At each periodic update (``control_period_s`` h) after t = 0 (the reading at
    t = 0 precedes the first plant step; over LCM it is the robot's status before its own
    initialization) while the radars see no wall nearer than ``d_far`` (the blending range
    d_final: the tool in free space, nothing touches), the block adds u - W(R_WS) of every
    finite reading to a sum; the tare is done when it holds ``tare_s`` / h samples or,
    earlier, when the wall comes within ``d_far``, and then b_hat = sum / n (0 if no sample
    was taken: untared). Until it is done the output is 0 (the free space the tare
    assumes); after, u - W - b_hat. A bias present from the start is tared away; one that
    appears later (drift, a knock) is not.

    **Never in contact.** A sample whose force (u - W) differs from the mean of those
    before it by more than ``contact_force_N`` (the force that shows contact, above the
    sensor's noise and the tool model's error) is something touching: the tare is refused
    and done untared (b_hat = 0, the ``tare`` output's last entry 1), so the readers see
    the contact at once instead of a tared-away press. (A press already there at the first
    sample and constant over the window cannot be told from an offset by the reading
    alone: the radars, which see the wall within ``d_far``, are what keep the tare off
    then.)

    A non-finite reading or encoder state gives NaN, while taring too (the readers hold,
    the supervisor counts it).

    Arguments: ``plant`` (the controller's finalized model of the arm, with the F/T joint
    ``ft_sensor``), ``d_far`` (m, >= 0), ``tare_s`` (s, > 0), ``control_period_s`` (s, > 0),
    ``contact_force_N`` (N, > 0).
    """

    def __init__(self, plant, d_far, tare_s=0.1, control_period_s=1e-3, contact_force_N=1.0):
        super().__init__()
        self._G, self._g_W = tool_gravity(plant)
        self._d_far = number(d_far, "d_far", minimum=0.0, unit="m")
        h = number(control_period_s, "control_period_s", above=0.0, unit="s")
        self._samples = max(1, round(number(tare_s, "tare_s", above=0.0, unit="s") / h))
        self._contact = number(contact_force_N, "contact_force_N", above=0.0, unit="N")
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self._arm = self.DeclareAbstractInputPort(
            "arm_state", AbstractValue.Make(ArmState(np.zeros(6), np.zeros(6))))
        self._d_wall = self.DeclareVectorInputPort("d_wall", 1)
        self._tare = self.DeclareDiscreteState(9)
        self.DeclarePeriodicDiscreteUpdateEvent(h, 0.0, self._update)
        self._out = self.DeclareVectorOutputPort(
            "wrench_tared", 6, self._calc,
            prerequisites_of_calc={self.xd_ticket(), self._wrench.ticket(), self._arm.ticket()})
        self.DeclareStateOutputPort("tare", self._tare)

    def weight(self, R_WS) -> np.ndarray:
        """The tool's weight on the reading at the sensor orientation R_WS (N m; N)."""
        return _weight(self._G, self._g_W, R_WS)

    def _update(self, context, discrete_state):
        tare = context.get_discrete_state(self._tare)
        if tare.GetAtIndex(7) != 0.0 or context.get_time() <= 0.0:
            return  # done, or the reading before the first step
        tare = tare.get_value().copy()
        if self._d_wall.Eval(context)[0] > self._d_far:  # free space (False for NaN)
            u, arm = self._wrench.Eval(context), self._arm.Eval(context)
            if arm.finite and math.isfinite(u.sum()):
                sample = u - self.weight(arm.R_WS)
                if tare[6] > 0 and np.linalg.norm(
                        sample[3:] - tare[3:6] / tare[6]) > self._contact:
                    discrete_state.set_value(self._tare, np.r_[np.zeros(6), 0.0, 1.0, 1.0])
                    return  # something touches: refused, untared
                tare[:6] += sample
                tare[6] += 1.0
            if tare[6] < self._samples:
                discrete_state.set_value(self._tare, tare)
                return
        discrete_state.set_value(self._tare, np.r_[tare[:6] / max(tare[6], 1.0), tare[6], 1.0,
                                                   0.0])

    def _calc(self, context, output):
        arm = self._arm.Eval(context)
        _tared(self._wrench.Eval(context), self._G, self._g_W, arm.terms, arm.finite,
               context.get_discrete_state(self._tare).get_value(), output.get_mutable_value())


@kernel
def _weight(G, g_W, R_WS):
    return G @ (g_W @ R_WS)


@kernel
def _tared(u, G, g_W, a, finite, tare, out):
    """out = u - W(R_WS) - b_hat (b_hat = tare[:6]) at the ArmState's ``terms`` a; zeros
    while taring (free space, nothing touches); NaN without a finite reading or encoder
    state."""
    if not finite or not np.isfinite(np.sum(u)):
        out[:] = np.nan
    elif tare[7] == 0.0:
        out[:] = 0.0
    else:
        out[:] = u - _weight(G, g_W, arm_terms.R_WS(a)) - tare[:6]


__all__ = ["FtTare", "tool_gravity"]
