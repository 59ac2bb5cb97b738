"""Statistics of a sensor's data sheet: how often a healthy sensor repeats its reading.

A frozen sensor (a driver or bus that keeps sending its last packet) repeats its reading bit
for bit; a healthy one with noise and a rounding step repeats now and then. The supervisor's
``ft_frozen_samples`` must lie above what a healthy sensor of the scenario's data sheet shows
(``grinding.scenario.ranges.check_supervisor``).
"""

import math

FALSE_REPEAT_PROBABILITY = 1e-9
"""Per sample: how rarely a healthy sensor may repeat often enough to look frozen."""

def frozen_samples_needed(noise_std, resolution, p_false=FALSE_REPEAT_PROBABILITY):
    """The fewest readings in a row, each bit for bit the one before, that a healthy sensor
    with this Gaussian ``noise_std`` and rounding ``resolution`` per component gives with
    probability below ``p_false`` per sample (inf: no count does). A component with noise
    and a step repeats with probability sum_j P_j^2 (P_j: of landing j steps off, the true
    value at a step's centre, the worst case); with noise and no step it never repeats; a
    noiseless one without a step follows the moving arm continuously and never repeats; a
    noiseless rounded one repeats always (it shows nothing). All components must repeat."""
    p = 1.0
    for sigma, step in zip(noise_std, resolution):
        if step > 0 and sigma > 0:
            x = step / (math.sqrt(2.0) * sigma)
            cdf = [0.5 * math.erf((j - 0.5) * x) for j in range(-40, 42)]
            p *= sum((b - a) ** 2 for a, b in zip(cdf, cdf[1:]))
        elif step == 0:
            p = 0.0
    if p >= 1.0:
        return math.inf
    return 2 if p == 0.0 else max(2, math.ceil(math.log(p_false) / math.log(p)))
