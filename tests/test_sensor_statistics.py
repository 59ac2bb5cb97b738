"""How often a healthy sensor repeats its reading bit for bit (the supervisor's freeze count),
from its data sheet's noise and rounding."""

import math

import numpy as np
import pytest
from scipy.stats import norm

from grinding.scenario.sensor_statistics import frozen_samples_needed


def test_frozen_samples_needed_from_the_sensor_noise():
    # The ATI Mini45 of realistic_sensors.yaml: step r, noise r / 4. Two readings of one
    # component round alike with probability sum_j P_j^2, P_j the normal's mass in step j
    # around the true value at a step's centre; all six: its sixth power.
    r = np.array([1 / 376, 1 / 188, 1 / 188, 0.25, 0.25, 0.25])
    edges = (np.arange(-20, 22) - 0.5) * 4.0  # in sigmas
    p_one = np.sum(np.diff(norm.cdf(edges)) ** 2)
    p = p_one**6
    assert p_one == pytest.approx(0.912, abs=1e-3)
    assert frozen_samples_needed(r / 4, r) == math.ceil(math.log(1e-9) / math.log(p)) == 38
    assert frozen_samples_needed(np.zeros(6), np.zeros(6)) == 2  # continuous, moving
    assert frozen_samples_needed(np.zeros(6), r) == math.inf  # noiseless and rounded
    assert frozen_samples_needed(np.r_[0.0, r[1:] / 4], np.r_[0.0, r[1:]]) == 2  # one ideal
    assert frozen_samples_needed(np.r_[0.0, r[1:] / 4], r) \
        == math.ceil(math.log(1e-9) / math.log(p_one**5))  # one noiseless rounded: 46
