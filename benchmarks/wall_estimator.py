"""The wall estimator's cost per control period (the controller's budget is 0.3 ms p50).

Run: .venv/bin/python benchmarks/wall_estimator.py [--periods 20000]

The block (as ``grinding.diagram`` builds it, with the radars' 1 mm noise) steps on a tool
sliding at 0.1 m/s over a plane with 5 mm waves, a new radar sample every 10th period; each
period's update (``EvalUniquePeriodicDiscreteUpdate``, the framework's dispatch included) is
timed alone. Prints the median and the 99th percentile, for the periods with a sample and
those without, and the mean over all, in microseconds.
"""

import argparse
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue

from grinding.model.arm_state import ArmState
from grinding.model.robot import make_arm_model, radar_geometry
from grinding.systems.estimation.wall_estimator import WallEstimator


def arm_at(y):
    z6, z3 = np.zeros(6), np.zeros(3)
    return ArmState(z6, z6, H=np.eye(6), Cv=z6.copy(), tau_g=z6.copy(), R_WT=np.eye(3),
                    p_WT=np.array([1.45, y, 1.2]), v_WT=np.array([0.0, 0.1, 0.0]),
                    J_WT=np.zeros((3, 6)), Jdot_v_WT=z3.copy(), R_WS=np.eye(3),
                    J_WS=np.zeros((6, 6)), R_WP=np.eye(3))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=20000)
    args = parser.parse_args(argv)
    setback, yz = radar_geometry(make_arm_model())
    block = WallEstimator(setback, yz, range_noise_std=1e-3, lead_s=0.2)
    context = block.CreateDefaultContext()
    rng = np.random.default_rng(0)
    k = 2 * math.pi / 0.3
    ranges_port, arm_port = block.GetInputPort("ranges"), block.GetInputPort("arm_state")
    fixed = arm_port.FixValue(context, AbstractValue.Make(arm_at(0.0)))
    with_sample, without = [], []
    ranges = np.zeros(4)
    for n in range(args.periods):
        y = 1e-4 * n
        context.SetTime(1e-3 * n)
        if n % 10 == 0:
            ranges = np.array([0.05 + 0.005 * math.sin(k * (y + a)) * math.sin(k * b)
                               for a, b in yz]) + 1e-3 * rng.standard_normal(4)
            ranges_port.FixValue(context, ranges)
        fixed.GetMutableData().set_value(arm_at(y))
        start = time.perf_counter()
        state = block.EvalUniquePeriodicDiscreteUpdate(context)
        elapsed = time.perf_counter() - start
        context.SetDiscreteState(state)
        if n >= 1000:  # after the first samples (and numba's cache loaded)
            (with_sample if n % 10 == 0 else without).append(1e6 * elapsed)
    for name, times in (("with a sample", with_sample), ("without", without)):
        print(f"{name:>14}: p50 {np.median(times):6.1f} us, p99 {np.percentile(times, 99):6.1f} us")
    print(f"{'mean, all':>14}: {np.mean(with_sample + without):6.1f} us per period")


if __name__ == "__main__":
    main()
