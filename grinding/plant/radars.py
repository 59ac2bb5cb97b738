"""Four 1D radars: the range along each beam to the wall, sampled at the sensor's rate."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from grinding.model.robot import RADAR_FRAMES
from grinding.random_draws import BlockDraws

NO_RETURN = np.inf
"""The reading of a beam that meets nothing within the maximum range."""


class Radars(LeafSystem):
    """Ranges along the four radar beams (+x of frames radar_1..4) to the wall's geometry.

    The range is found by sphere tracing along the beam with the scene graph's signed
    distance to a point, restricted to the wall's geometries (``target_ids``): step by the
    distance to the nearest wall point until it is below ``tolerance``. The step never
    crosses the surface, so the hit is the first one along the beam (exact for the convex
    shapes of ``grinding.plant.wall``), not the nearest point of the wall. The scene graph
    has no signed distance to a mesh: against a mesh wall (``wall_mesh``, a
    ``grinding.plant.wall_mesh.WallMesh``) each beam is cast exactly against its
    triangles instead. A beam that travels ``max_range`` without a hit reads
    ``NO_RETURN`` (+inf).

    Ranges are sampled every ``sample_period`` (a zero-order hold, as a real radar's bus),
    with Gaussian noise of ``noise_std`` from a stream seeded by ``seed``. A reading beyond
    ``max_range`` (a return near it pushed past by the noise or a spike) reads ``NO_RETURN``
    too: a radar reports nothing past its range.

    ``faults`` (a ``grinding.scenario.Faults``, or None) injects faults into the samples
    taken inside its window: extra Gaussian noise (``radar_noise_std``, m), spikes (each
    reading jumps by ``radar_spike_m`` with probability ``radar_spike_probability``, per
    radar and sample; a spike never makes a range negative) and dead radars
    (``radars_dead``, numbers 1-4, read ``NO_RETURN``), in that order. Sample k's draws are
    sample k of the seeded stream (``grinding.random_draws.BlockDraws``), separate ones for
    the noise and the faults, so a run repeats exactly, and without faults the readings are
    those of a sensor without them.

    .. pydrake_system::

        name: Radars
        input_ports:
        - query_object
        - body_poses
        output_ports:
        - ranges

    ``ranges`` (4): m, radar 1..4.
    """

    def __init__(self, plant: MultibodyPlant, target_ids, *, max_range: float = 1.0,
                 sample_period: float = 0.01, noise_std: float = 0.0, seed: int = 0,
                 tolerance: float = 1e-6, max_steps: int = 100, faults=None,
                 wall_mesh=None):
        super().__init__()
        frames = [plant.GetFrameByName(name) for name in RADAR_FRAMES]
        self._body_indices = [int(f.body().index()) for f in frames]
        self._X_BR = [f.GetFixedPoseInBodyFrame() for f in frames]
        self._targets = set(target_ids)
        self._max_range = max_range
        self._noise_std = noise_std
        self._draws = BlockDraws(seed, lambda rng, n: (
            rng.standard_normal((n, 4)), rng.standard_normal((n, 4)), rng.random((n, 4))))
        self._tolerance = tolerance
        self._max_steps = max_steps
        self._mesh = wall_mesh
        self._faults = None  # configuration only: the same for every simulation
        if faults is not None:
            self._dead = np.isin(np.arange(1, 5), list(faults.radars_dead))
            self._spike = (faults.radar_spike_m if faults.radar_spike_probability > 0
                           else 0.0)
            if self._dead.any() or self._spike != 0.0 or faults.radar_noise_std > 0:
                self._faults = faults
        self._query = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject()))
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()] * plant.num_bodies()))
        # Discrete state: the ranges (4, the output) and the sample counter.
        self._ranges = self.DeclareDiscreteState(np.full(4, NO_RETURN))
        self._counter = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)
        self.DeclareStateOutputPort("ranges", self._ranges)

    def beam_ranges(self, context) -> np.ndarray:
        """The noiseless ranges now, m (NO_RETURN where a beam misses)."""
        poses = self._poses.Eval(context)
        beams = [poses[b] @ X_BR for b, X_BR in zip(self._body_indices, self._X_BR)]
        if self._mesh is not None:
            return self._mesh.cast([X.translation() for X in beams],
                                   [X.rotation().matrix()[:, 0] for X in beams],
                                   self._max_range)[0]
        query = self._query.Eval(context)
        return np.array([self._trace(query, X_WR) for X_WR in beams])

    def _trace(self, query: QueryObject, X_WR: RigidTransform) -> float:
        origin, beam = X_WR.translation(), X_WR.rotation().matrix()[:, 0]
        t = 0.0
        for _ in range(self._max_steps):
            phi = self._distance(query, origin + t * beam)
            if phi < self._tolerance:
                return t if phi > -self._tolerance else 0.0
            t += phi
            if t > self._max_range:
                return NO_RETURN
        return NO_RETURN

    def _distance(self, query: QueryObject, p_WQ) -> float:
        threshold = self._max_range + 1.0
        distances = [d.distance for d in query.ComputeSignedDistanceToPoint(p_WQ, threshold)
                     if d.id_G in self._targets]
        return min(distances, default=threshold)

    def _sample(self, context, state):
        k = context.get_discrete_state(self._counter).GetAtIndex(0)
        ranges = self.beam_ranges(context)
        normal, fault_normal, uniform = self._draws(k)
        if self._noise_std > 0:
            ranges = ranges + self._noise_std * normal
        if self._faults is not None:
            ranges = self._inject(ranges, context.get_time(), fault_normal, uniform)
        state.set_value(self._ranges, np.where(ranges > self._max_range, NO_RETURN, ranges))
        state.set_value(self._counter, [k + 1])

    def _inject(self, ranges, t, normal, uniform):
        """The faults of a sample taken at time ``t`` (s), from its draws."""
        f = self._faults
        if not f.in_window(t):
            return ranges
        if f.radar_noise_std > 0:
            ranges = ranges + f.radar_noise_std * normal
        if self._spike != 0.0:
            jumps = uniform < f.radar_spike_probability
            ranges = np.maximum(ranges + np.where(jumps, self._spike, 0.0), 0.0)
        return np.where(self._dead, NO_RETURN, ranges)
