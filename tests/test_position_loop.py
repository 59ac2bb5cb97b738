"""PositionLoop (eq. 8) checked against hand-computed numbers."""

import numpy as np
import pytest

from grinding.model.gains import gains_from_bandwidth
from grinding.systems.paper.position_loop import PositionLoop

INPUTS = dict(
    r_d=[0.5, 0.1, 0.8],
    dr_d=[0.1, 0.0, -0.2],
    ddr_d=[0.3, -0.1, 0.0],
    p_measured=[0.49, 0.12, 0.78],
    v_measured=[0.05, 0.01, -0.1],
)


def _alpha_v(system, **inputs):
    context = system.CreateDefaultContext()
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.array(value, dtype=float))
    return system.GetOutputPort("alpha_v").Eval(context)


def test_alpha_v_diagonal_gains_by_hand():
    system = PositionLoop(K_Pr=[100.0, 400.0, 25.0], K_Dr=[20.0, 40.0, 10.0])
    # alpha_v = ddr_d + K_Dr (dr_d - v) + K_Pr (r_d - p), axis by axis:
    # x:  0.3 + 20 * (0.1 - 0.05)  + 100 * (0.5 - 0.49) =  0.3 + 1.0 + 1.0 =  2.3
    # y: -0.1 + 40 * (0.0 - 0.01)  + 400 * (0.1 - 0.12) = -0.1 - 0.4 - 8.0 = -8.5
    # z:  0.0 + 10 * (-0.2 + 0.1)  + 25 * (0.8 - 0.78)  =  0.0 - 1.0 + 0.5 = -0.5
    np.testing.assert_allclose(_alpha_v(system, **INPUTS), [2.3, -8.5, -0.5], atol=1e-12)


def test_alpha_v_scalar_gains_by_hand():
    system = PositionLoop(K_Pr=4.0, K_Dr=4.0)
    # x:  0.3 + 4 * 0.05 + 4 * 0.01  =  0.3 + 0.2 + 0.04 =  0.54
    # y: -0.1 + 4 * -0.01 + 4 * -0.02 = -0.1 - 0.04 - 0.08 = -0.22
    # z:  0.0 + 4 * -0.1 + 4 * 0.02  = -0.4 + 0.08 = -0.32
    np.testing.assert_allclose(_alpha_v(system, **INPUTS), [0.54, -0.22, -0.32], atol=1e-12)


def test_zero_error_gives_feedforward_acceleration():
    system = PositionLoop(K_Pr=100.0, K_Dr=20.0)
    inputs = dict(INPUTS, p_measured=INPUTS["r_d"], v_measured=INPUTS["dr_d"])
    np.testing.assert_allclose(_alpha_v(system, **inputs), INPUTS["ddr_d"], atol=1e-12)


def test_ports_and_feedthrough():
    system = PositionLoop(K_Pr=1.0, K_Dr=1.0)
    alpha_v = system.GetOutputPort("alpha_v")
    assert alpha_v.size() == 3
    for name in INPUTS:
        port = system.GetInputPort(name)
        assert port.size() == 3
        assert system.HasDirectFeedthrough(
            input_port=port.get_index(), output_port=alpha_v.get_index()
        )
    assert system.num_input_ports() == 5
    assert system.num_output_ports() == 1
    np.testing.assert_allclose(system.K_Pr, [1.0, 1.0, 1.0])


def test_gains_from_bandwidth():
    # omega = 10 rad/s, zeta = 1: K_Pr = 100, K_Dr = 2 * 1 * 10 = 20
    assert gains_from_bandwidth(10.0) == pytest.approx((100.0, 20.0))
    # omega = 10, zeta = 0.7: K_Dr = 2 * 0.7 * 10 = 14
    assert gains_from_bandwidth(10.0, zeta=0.7) == pytest.approx((100.0, 14.0))
    # per axis: omega = (1, 2, 3) -> K_Pr = (1, 4, 9), K_Dr = (2, 4, 6)
    K_Pr, K_Dr = gains_from_bandwidth([1.0, 2.0, 3.0])
    np.testing.assert_allclose(K_Pr, [1.0, 4.0, 9.0])
    np.testing.assert_allclose(K_Dr, [2.0, 4.0, 6.0])
    # the result is accepted by the constructor
    PositionLoop(*gains_from_bandwidth([1.0, 2.0, 3.0]))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(K_Pr=0.0, K_Dr=1.0), "K_Pr"),
        (dict(K_Pr=-1.0, K_Dr=1.0), "K_Pr"),
        (dict(K_Pr=[1.0, 2.0], K_Dr=1.0), "K_Pr"),
        (dict(K_Pr=np.nan, K_Dr=1.0), "K_Pr"),
        (dict(K_Pr="stiff", K_Dr=1.0), "K_Pr"),
        (dict(K_Pr=1.0, K_Dr=[1.0, -1.0, 1.0]), "K_Dr"),
        (dict(K_Pr=1.0, K_Dr=np.eye(3)), "K_Dr"),
    ],
)
def test_bad_gains_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PositionLoop(**kwargs)


@pytest.mark.parametrize(
    "args, name", [((0.0,), "omega_n"), ((-1.0,), "omega_n"), ((10.0, 0.0), "zeta")]
)
def test_bad_bandwidth_raises(args, name):
    with pytest.raises(ValueError, match=name):
        gains_from_bandwidth(*args)


def test_equals_the_numpy_formula_at_random_inputs():
    rng = np.random.default_rng(3)
    K_Pr, K_Dr = rng.uniform(1.0, 900.0, 3), rng.uniform(1.0, 60.0, 3)
    loop = PositionLoop(K_Pr, K_Dr)
    context = loop.CreateDefaultContext()
    values = {name: rng.normal(size=3) for name in
              ("r_d", "dr_d", "ddr_d", "p_measured", "v_measured")}
    for name, value in values.items():
        loop.GetInputPort(name).FixValue(context, value)
    np.testing.assert_allclose(
        loop.GetOutputPort("alpha_v").Eval(context),
        values["ddr_d"] + K_Dr * (values["dr_d"] - values["v_measured"])
        + K_Pr * (values["r_d"] - values["p_measured"]), rtol=1e-14, atol=1e-13)
