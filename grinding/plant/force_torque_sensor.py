"""The wrist force/torque sensor: the weld joint's reaction, the tool's inertia removed as
a driver does, its weight left in as on a real sensor."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from grinding.compiled import kernel
from grinding.plant import tool_state
from grinding.model.robot import FT_JOINT, TOOL_BODY
from grinding.random_draws import BlockDraws


class ForceTorqueSensor(LeafSystem):
    """The wrench the environment applies on the tool, measured by the wrist F/T sensor.

    The sensor is the weld joint ``ft_sensor`` between flange and tool; its frame S is the
    joint's child frame (the tool body frame, at the flange face). The plant reports the
    flange's force on the tool, F_flange_So_S (``get_reaction_forces_output_port``).
    Newton-Euler for the tool about So::

        F_ext + F_gravity + F_flange = M_So (A_WT) + b(w)

    with b the velocity-dependent terms. The sensor's driver removes the tool's inertial
    wrench M_So A_WT + b, known from its mass properties and its motion (here the plant's
    body accelerations, the tool's part of ``tool_state``); the weight stays in the reading,
    as on a real sensor: it reads F_ext + F_gravity, and the controller removes the weight,
    predicted from its model and the encoders, and the offset it tares in free space
    (``grinding.systems.safety.ft_tare``). Output = that in S plus bias and noise, with the
    noise redrawn every ``sample_period`` from a stream seeded by ``seed``, then rounded to
    the nearest multiple of ``resolution`` per component (the converter's step, [N m; N];
    0 = not rounded): a step r leaves an error within +-r / 2. The draws are an
    unrestricted update, as the plant's step is: between two steps the reading is one
    sample, the same for every reader.

    ``faults`` (a ``grinding.scenario.Faults``, or None) injects faults into the samples
    taken inside its window (a sample at t_k holds until t_k + ``sample_period``): the
    reading plus ``ft_bias`` plus Gaussian noise of ``ft_noise_std``, then clipped to
    +-``ft_saturation_N`` (forces, N) and +-0.1 m x ``ft_saturation_N`` (torques, N m) when
    that is > 0, and with probability ``ft_dropout_probability`` a dropped sample: all six
    components NaN; with ``ft_frozen`` the reading of the first sample in the window,
    repeated bit for bit while the window lasts (with ``ft_frozen_components`` only those
    components, the others live). Sample k's draws are sample k of the seeded stream
    (``grinding.random_draws.BlockDraws``), separate ones for the noise and the faults, so a
    run repeats exactly, and without faults the readings are those of a sensor without them.

    .. pydrake_system::

        name: ForceTorqueSensor
        input_ports:
        - reaction_forces
        - tool_state
        output_ports:
        - wrench

    ``wrench`` (6): [torque (N m); force (N)] on the tool, at So, expressed in S: the
    environment's wrench plus the tool's weight. A tool pushing on a wall with 90 N along
    +x_S reads a force of -90 N along x_S (and its weight, m g expressed in S, with its
    moment p_SoScm x m g).
    """

    def __init__(self, plant: MultibodyPlant, *, bias=np.zeros(6), noise_std=np.zeros(6),
                 resolution=np.zeros(6), sample_period: float = 1e-3, seed: int = 0,
                 faults=None):
        super().__init__()
        tool = plant.GetBodyByName(TOOL_BODY)
        joint = plant.GetJointByName(FT_JOINT)
        self._joint_index = int(joint.index())
        X_TJc = joint.frame_on_child().GetFixedPoseInBodyFrame()
        if not X_TJc.IsExactlyIdentity():
            raise ValueError("ft_sensor: the sensor frame must be the tool's body frame")
        M = tool.default_spatial_inertia()
        self._mass = M.get_mass()
        self._p_ToTcm_T = M.get_com()
        self._I_To_T = M.CalcRotationalInertia().CopyToFullMatrix3()
        x, y, z = self._p_ToTcm_T
        self._p_cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])  # p x (.)
        self._bias = np.asarray(bias, float)
        self._noise_std = np.asarray(noise_std, float)
        self._draws = BlockDraws(seed, lambda rng, n: (
            rng.standard_normal((n, 6)), rng.standard_normal((n, 6)), rng.random(n)))
        self._resolution = np.asarray(resolution, float)
        self._rounded = self._resolution > 0
        self._any_rounded = bool(self._rounded.any())
        self._steps = np.where(self._rounded, self._resolution, 1.0)
        self._reactions = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * plant.num_joints()))
        self._tool_state = self.DeclareVectorInputPort("tool_state", tool_state.SIZE)
        self._faults = None  # configuration only: the same for every simulation
        if faults is not None and (
                np.any(np.asarray(faults.ft_bias) != 0) or np.any(faults.ft_noise_std)
                or faults.ft_dropout_probability > 0 or faults.ft_saturation_N > 0
                or faults.ft_frozen or faults.ft_frozen_components):
            self._faults = faults
            self._frozen_mask = (np.ones(6, bool) if faults.ft_frozen
                                 else np.isin(np.arange(1, 7), faults.ft_frozen_components))
            self._fault_bias = np.asarray(faults.ft_bias, float)
            self._fault_noise_std = np.asarray(faults.ft_noise_std, float)
            s = faults.ft_saturation_N
            self._saturation = np.array([0.1 * s] * 3 + [s] * 3)
        # Discrete state: [sample counter, noise (6), fault offset (6), dropped (0/1),
        # saturated (0/1)]; the last three stay 0 without faults. [frozen (0/1), the frozen
        # reading (6)]: the F/T's freeze.
        self._state = self.DeclareDiscreteState(15)
        self._frozen = self.DeclareDiscreteState(7)
        if np.any(self._noise_std > 0) or self._faults is not None:
            self.DeclarePeriodicUnrestrictedUpdateEvent(sample_period, 0.0, self._draw_noise)
        if self._faults is not None and self._frozen_mask.any():
            self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._freeze)
        self._wrench = self.DeclareVectorOutputPort(
            "wrench", 6, self._calc_wrench,
            prerequisites_of_calc={self.xd_ticket(), self._reactions.ticket(),
                                   self._tool_state.ticket()})

    def _draw_noise(self, context, state):
        k = context.get_discrete_state(self._state).get_value()[0]
        normal, fault_normal, uniform = self._draws(k)
        noise = self._noise_std * normal
        faults = np.zeros(8)
        if self._faults is not None and self._faults.in_window(context.get_time()):
            faults[:6] = self._fault_bias + self._fault_noise_std * fault_normal
            faults[6] = float(uniform < self._faults.ft_dropout_probability)
            faults[7] = float(self._faults.ft_saturation_N > 0)
        state.get_mutable_discrete_state(self._state).SetFromVector(
            np.concatenate([[k + 1], noise, faults]))
        return EventStatus.Succeeded()

    def _freeze(self, context, state):
        """The reading of the first sample in the window (what the readers get at this
        update), held from then on; released after the window."""
        frozen = context.get_discrete_state(self._frozen).get_value()
        if self._faults.in_window(context.get_time()):
            if frozen[0] == 0.0:
                state.set_value(self._frozen, np.r_[1.0, self._wrench.Eval(context)])
        elif frozen[0] != 0.0:
            state.set_value(self._frozen, np.zeros(7))

    def _calc_wrench(self, context, output: BasicVector):
        if self._faults is not None:
            frozen = context.get_discrete_state(self._frozen).get_value()
            if frozen[0] != 0.0:
                if self._frozen_mask.all():
                    output.SetFromVector(frozen[1:])
                else:
                    output.SetFromVector(np.where(self._frozen_mask, frozen[1:],
                                                  self._reading(context)))
                return
        output.SetFromVector(self._reading(context))

    def _reading(self, context):
        """The sample's reading, every injected fault but the freeze applied."""
        x = context.get_discrete_state(self._state).get_value()
        wrench = _wrench(self._tool_state.Eval(context),
                         self._reactions.Eval(context)[self._joint_index].get_coeffs(),
                         self._mass, self._p_ToTcm_T, self._p_cross, self._I_To_T, self._bias,
                         x[1:7])
        if self._any_rounded:
            r = self._steps
            wrench = np.where(self._rounded, r * np.round(wrench / r), wrench)
        if self._faults is not None:
            wrench = wrench + x[7:13]
            if x[14] > 0.5:
                wrench = np.clip(wrench, -self._saturation, self._saturation)
            if x[13] > 0.5:
                wrench = np.full(6, np.nan)  # a dropped sample
        return wrench


@kernel
def _wrench(x, F_flange, m, p, p_cross, I, bias, noise):
    """[torque; force] (N m; N, at So in S = T): F_ext + F_gravity from the tool's state
    ``x`` (``tool_state``) and the flange's force on the tool F_flange ([torque; force] in
    S), less the tool's inertial wrench (mass m, centre of mass p and rotational inertia I
    about To in T; p_cross = p x), plus ``bias`` and ``noise``.

    The rate of change of the tool's spatial momentum about To, in T (its inertial wrench,
    which the driver removes): m (a + alpha x p + w x (w x p)) and I alpha + w x (I w) +
    p x m a, with w x (w x p) = w (w . p) - p (w . w); less the flange's force, it is
    F_ext + F_gravity."""
    R = x[:9].reshape(3, 3)  # R_WT, row-major
    w, alpha, a = np.empty(3), np.empty(3), np.empty(3)  # in T: R_TW v_W
    for i in range(3):
        w[i] = R[0, i] * x[12] + R[1, i] * x[13] + R[2, i] * x[14]
        alpha[i] = R[0, i] * x[18] + R[1, i] * x[19] + R[2, i] * x[20]
        a[i] = R[0, i] * x[21] + R[1, i] * x[22] + R[2, i] * x[23]
    wp = w[0] * p[0] + w[1] * p[1] + w[2] * p[2]
    ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    Iw = np.empty(3)
    for i in range(3):
        Iw[i] = I[i, 0] * w[0] + I[i, 1] * w[1] + I[i, 2] * w[2]
    out = np.empty(6)
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3  # (a x b)_i = a_j b_k - a_k b_j
        p_alpha = p_cross[i, 0] * alpha[0] + p_cross[i, 1] * alpha[1] + p_cross[i, 2] * alpha[2]
        p_a = p_cross[i, 0] * a[0] + p_cross[i, 1] * a[1] + p_cross[i, 2] * a[2]
        I_alpha = I[i, 0] * alpha[0] + I[i, 1] * alpha[1] + I[i, 2] * alpha[2]
        out[3 + i] = m * (a[i] - p_alpha + wp * w[i] - ww * p[i]) - F_flange[3 + i]
        out[i] = I_alpha + (w[j] * Iw[k] - w[k] * Iw[j]) + m * p_a - F_flange[i]
    for i in range(6):
        out[i] = out[i] + bias[i] + noise[i]
    return out
