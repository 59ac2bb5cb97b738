"""Joint encoders: the arm's measured joint positions and velocities."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from grinding.random_draws import BlockDraws


class JointEncoders(LeafSystem):
    """Measured joint state [q (rad); v (rad/s)] of the six arm joints.

    Positions are quantized to ``position_resolution`` (rad per count; 0 = ideal);
    velocities get Gaussian noise of ``velocity_noise_std``, redrawn every
    ``sample_period`` from a stream seeded by ``seed``. The draw is an unrestricted update,
    as the plant's step is: the noise changes with the arm's state, so between two steps the
    reading is one sample, the same for every reader (the controller's updates and the
    actuation the plant applies next are computed from the same reading).

    ``faults`` (a ``grinding.scenario.Faults``, or None): with ``encoders_frozen``, the
    reading of the first sample taken inside its window, repeated bit for bit while the
    window lasts (a stalled encoder bus); with ``encoders_frozen_joints``, only those
    joints' q_j and v_j (a stalled encoder), the others live.

    .. pydrake_system::

        name: JointEncoders
        input_ports:
        - arm_state
        output_ports:
        - measured_state
    """

    def __init__(self, num_joints: int = 6, *, position_resolution: float = 0.0,
                 velocity_noise_std: float = 0.0, sample_period: float = 1e-3, seed: int = 0,
                 faults=None):
        super().__init__()
        self._n = num_joints
        self._resolution = position_resolution
        self._noise_std = velocity_noise_std
        self._draws = BlockDraws(seed, lambda rng, n: (rng.standard_normal((n, num_joints)),))
        self._faults = None
        if faults is not None and (faults.encoders_frozen or faults.encoders_frozen_joints):
            self._faults = faults
            joints = (np.ones(num_joints, bool) if faults.encoders_frozen
                      else np.isin(np.arange(1, num_joints + 1), faults.encoders_frozen_joints))
            self._frozen_mask = np.r_[joints, joints]  # [q; v]
        self._state_in = self.DeclareVectorInputPort("arm_state", 2 * num_joints)
        self._noise = self.DeclareDiscreteState(num_joints + 1)  # [noise (n), counter]
        self._frozen = self.DeclareDiscreteState(2 * num_joints + 1)  # [frozen, reading]
        if velocity_noise_std > 0:
            self.DeclarePeriodicUnrestrictedUpdateEvent(sample_period, 0.0, self._draw)
        if self._faults is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._freeze)
        self._output = self.DeclareVectorOutputPort(
            "measured_state", 2 * num_joints, self._measure,
            prerequisites_of_calc={self._state_in.ticket(), self.xd_ticket()})

    def _draw(self, context, state):
        k = context.get_discrete_state(self._noise).get_value()[-1]
        (normal,) = self._draws(k)
        state.get_mutable_discrete_state(self._noise).SetFromVector(
            np.append(self._noise_std * normal, k + 1))
        return EventStatus.Succeeded()

    def _freeze(self, context, state):
        frozen = context.get_discrete_state(self._frozen).get_value()[0] != 0.0
        if not self._faults.in_window(context.get_time()):
            if frozen:
                state.set_value(self._frozen, np.zeros(2 * self._n + 1))
        elif not frozen:  # the reading this sample gives, held from now on
            state.set_value(self._frozen, np.r_[1.0, self._output.Eval(context)])

    def _measure(self, context, output: BasicVector):
        x = self._live(context)
        if self._faults is not None:
            frozen = context.get_discrete_state(self._frozen).get_value()
            if frozen[0] != 0.0:
                x = np.where(self._frozen_mask, frozen[1:], x)
        output.SetFromVector(x)

    def _live(self, context):
        """The reading as the healthy encoders give it."""
        if not self._noise_std and not self._resolution:  # ideal encoders
            return self._state_in.Eval(context)
        x = self._state_in.Eval(context).copy()
        if self._resolution > 0:
            x[:self._n] = self._resolution * np.round(x[:self._n] / self._resolution)
        x[self._n:] += context.get_discrete_state(self._noise).get_value()[:-1]
        return x
