"""CentreOfPressure: the centre of pressure's distance from the disc centre, against hand
numbers on the project's arm (the frame tcp 0.22 m along x_S from the sensor origin)."""

import math

import numpy as np
import pytest

from grinding.model.robot import make_arm_model
from grinding.systems.estimation.centre_of_pressure import CentreOfPressure


@pytest.fixture(scope="module")
def system():
    return CentreOfPressure(make_arm_model())


def _offset(system, wrench):
    context = system.CreateDefaultContext()
    system.GetInputPort("wrench").FixValue(context, wrench)
    return system.GetOutputPort("cop_offset").Eval(context)[0]


def test_tcp_read_from_the_model(system):
    assert system.p_S_tcp == pytest.approx([0.22, 0.0, 0.0])


def test_pressed_at_the_centre_is_zero(system):
    # 90 N along -x_S through Tcp: about So, r x f = (0.22, 0, 0) x (-90, 0, 0) = 0.
    assert _offset(system, [0, 0, 0, -90.0, 0, 0]) == pytest.approx(0.0, abs=1e-12)


def test_pressed_off_centre_by_hand(system):
    # 90 N at Tcp + (0, 0.02, -0.01) m: about So, r = (0.22, 0.02, -0.01) and
    # r x f = (0, 0.01 * 90, 0.02 * 90) = (0, 0.9, 1.8) N m: sqrt(0.02^2 + 0.01^2) = 22.4 mm.
    offset = _offset(system, [0, 0.9, 1.8, -90.0, 0, 0])
    assert offset == pytest.approx(math.hypot(0.02, 0.01))


def test_friction_in_the_face_moves_nothing(system):
    # 30 N of friction along y_S at Tcp: about So (0.22, 0, 0) x (0, 30, 0) = (0, 0, 6.6)
    # N m, all the lever's: about Tcp nothing in the disc plane. With 90 N at the centre.
    assert _offset(system, [0, 0, 6.6, -90.0, 30.0, 0]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("wrench", [
    [0, 0, 0, 0.0, 0, 0],  # nothing pushes
    [0, 0.9, 1.8, 5.0, 0, 0],  # pulled off the wall
    [0, 0.9, 1.8, math.nan, 0, 0],  # a dropped sample
    [math.inf, 0, 0, -90.0, 0, 0],
    [0, 0, 0, -1e308, 0, 1e308],  # huge but finite: a number, no NaN from an overflow
])
def test_no_centre_of_pressure_without_a_push_or_a_reading(system, wrench):
    offset = _offset(system, wrench)
    if np.isfinite(wrench).all() and -wrench[3] > 0:
        # m_y = 0 - (0 * f_x - 0.22 * 1e308) = 2.2e307: 0.22 m, the lever of f_z
        assert offset == pytest.approx(0.22)
    else:
        assert math.isnan(offset)
