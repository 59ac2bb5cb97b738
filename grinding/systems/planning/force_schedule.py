"""The task's force along the path: the full force over the area, lighter past its ends."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from grinding.planning import raster
from grinding.planning.surface_raster import SurfacePlan
from grinding.systems.arguments import number


class ForceSchedule(LeafSystem):
    r"""The force the task asks at the trajectory's reference: ``force`` where the disc's
    centre is over the area along its passes, falling linearly to ``force_beside`` over
    ``overlap`` past either end of the area (the lead-in, the turns and the landing lie
    there), ``force_beside`` beyond.

    .. pydrake_system::

        name: ForceSchedule
        input_ports:
        - r_d
        - plan
        output_ports:
        - f_task

    **Ports.** ``r_d`` (3, m, in W): the trajectory's reference position of the tcp.
    ``plan`` (abstract ``SurfacePlan``, with ``planned``): the plan made on the map (the
    SurfacePlanner's). ``f_task`` (1, N): F_final of eq. (14) at that point, for the force
    loop and the plan's clock.

    **Why.** Preston's law removes in proportion to the pressure and the time a cell spends
    under the disc. Where the pass stops to step over, the disc stands on the cells beside
    the area (a standing disc cuts fastest near its rim, at the rim speed omega R), and the
    landing's ramp dwells there too; the two passes' own swaths overlap beside the area as
    they do inside it. Lightening the force past the area's ends takes off the turn's and the
    landing's part there, and much of the passes' own, without shortening any pass over the
    area: a cell on the area's end line is under the disc at the full force until the disc's
    centre has passed over it.

    From ``task`` (``grinding.scenario.Task``): its ``force``, its ``area`` (the origin,
    and the passes' direction and length from ``along``), ``overlap`` and ``force_beside``
    (at most ``force``). With a = (r_d - origin) . u (u along the passes, unit) and p =
    max(-a, a - |along|, 0) the distance past the area's ends, f_task = force - (force -
    force_beside) min(p / overlap, 1) (``overlap`` 0: ``force_beside`` at once past the
    ends). Without an area, or with ``force_beside`` null, f_task = force everywhere: a
    constant, a state port read without a Python callback.

    **A round's force** (``planned``): a round of re-passes asks its own force, at most the
    task's (``SurfacePlan.force``: what its passes need). f_task is at most a ceiling that
    moves towards the plan's force (the task's for the raster) at half eq. (14)'s ramp rate,
    ``task.force / (2 task.force_ramp_s)`` N/s, in a periodic update every
    ``control_period_s``: the disc eases off where the raster ends and the round begins.
    Unlike the landing's ramp this one is not paced by the force (``controller.ramp_lead``):
    at eq. (14)'s own rate the force rising from 20 N on the dome lagged 2.5 N behind F_d,
    over the paper's 2 N; the lag of a ramp is in proportion to its rate.
    The ceiling is the block's state; with ``force_beside`` null, f_task is that state.
    """

    def __init__(self, task, planned: bool = False, control_period_s: float = 1e-3):
        super().__init__()
        self._force = number(task.force, "task.force", above=0.0, unit="N")
        self._r_d = self.DeclareVectorInputPort("r_d", 3)
        self._along = None  # the passes' unit direction in W; None: the same force everywhere
        self._ceiling = self.DeclareDiscreteState([self._force])
        if planned:
            self._plan = self.DeclareAbstractInputPort("plan",
                                                       AbstractValue.Make(SurfacePlan()))
            h = number(control_period_s, "control_period_s", above=0.0, unit="s")
            self._step = 0.5 * h * self._force / number(
                task.force_ramp_s, "task.force_ramp_s", above=0.0, unit="s")
            self.DeclarePeriodicDiscreteUpdateEvent(h, 0.0, self._ease)
        if task.area is None or task.force_beside is None:
            self.DeclareStateOutputPort("f_task", self._ceiling)
            return
        self._origin = np.asarray(task.area.origin, float)
        self._along = raster.axes(task.area)[0]
        self._length = float(np.linalg.norm(task.area.along))
        self._beside = min(number(task.force_beside, "task.force_beside", above=0.0,
                                  unit="N"), self._force)
        self._overlap = number(task.overlap, "task.overlap", minimum=0.0, unit="m")
        self.DeclareVectorOutputPort("f_task", 1, self._calc)

    def force_at(self, r_d) -> float:
        """N: the schedule's force at the reference position ``r_d`` (m, in W): ``f_task``
        but for a round's ceiling."""
        if self._along is None:
            return self._force
        a = float((np.asarray(r_d, float) - self._origin) @ self._along)
        past = max(-a, a - self._length, 0.0)
        if past == 0.0:
            return self._force
        share = 1.0 if self._overlap == 0.0 else min(past / self._overlap, 1.0)
        return self._force - (self._force - self._beside) * share

    def _ease(self, context, discrete_state):
        asked = self._plan.Eval(context).force
        asked = self._force if asked is None else min(asked, self._force)
        now = context.get_discrete_state(self._ceiling).GetAtIndex(0)
        discrete_state.get_mutable_vector(self._ceiling).SetAtIndex(
            0, now + float(np.clip(asked - now, -self._step, self._step)))

    def _calc(self, context, output):
        output.SetAtIndex(0, min(self.force_at(self._r_d.Eval(context)),
                                 context.get_discrete_state(self._ceiling).GetAtIndex(0)))


__all__ = ["ForceSchedule"]
