"""The one buffer that holds an ``ArmState``'s terms, and how compiled kernels read it.

``ArmDynamics.evaluate`` writes the terms into a buffer of ``SIZE`` floats in the order of
``LAYOUT``, each term C-ordered; ``ArmState`` keeps that buffer and shows the terms as
read-only views. A kernel takes the buffer (``ArmState.terms``) as one argument and reads
each term with the function of its name here (``arm_terms.H(a)``, a view, no copy): one
argument instead of a dozen, whose conversion numba pays per call.

The kernels of other modules call these functions, so the layout is compiled into them:
``grinding.compiled`` keys its cache on this file's text (a change here recompiles them).
"""

import numpy as np

from grinding.compiled import kernel

LAYOUT = (("H", (6, 6)), ("Cv", (6,)), ("tau_g", (6,)), ("R_WT", (3, 3)), ("p_WT", (3,)),
          ("v_WT", (3,)), ("J_WT", (3, 6)), ("Jdot_v_WT", (3,)), ("R_WS", (3, 3)),
          ("J_WS", (6, 6)), ("R_WP", (3, 3)), ("q", (6,)), ("v", (6,)))
"""(name, shape) of each term, in the buffer's order; names and frames of
``grinding.model.arm_state.ArmState``. The reading [q; v] comes last."""


def _parts():
    parts, start = {}, 0
    for name, shape in LAYOUT:
        size = int(np.prod(shape))
        parts[name] = (start, start + size, shape)
        start += size
    return parts, start


PARTS, SIZE = _parts()
"""PARTS: {name: (start, stop, shape)} in the buffer; SIZE: its length."""
_H, _CV, _TAU_G, _R_WT, _P_WT, _V_WT, _J_WT, _JDOT, _R_WS, _J_WS, _R_WP, _Q, _V = (
    PARTS[name][0] for name, _ in LAYOUT)


@kernel
def H(a):
    """The mass matrix H (6x6, kg m^2)."""
    return a[_H:_H + 36].reshape((6, 6))


@kernel
def Cv(a):
    """C(q, v) v (6, N m)."""
    return a[_CV:_CV + 6]


@kernel
def tau_g(a):
    """The gravity generalized forces (6, N m)."""
    return a[_TAU_G:_TAU_G + 6]


@kernel
def R_WT(a):
    """T's orientation in W (3x3)."""
    return a[_R_WT:_R_WT + 9].reshape((3, 3))


@kernel
def p_WT(a):
    """T's position in W (3, m)."""
    return a[_P_WT:_P_WT + 3]


@kernel
def v_WT(a):
    """T's translational velocity in W (3, m/s)."""
    return a[_V_WT:_V_WT + 3]


@kernel
def J_WT(a):
    """T's translational Jacobian in W (3x6, m/rad)."""
    return a[_J_WT:_J_WT + 18].reshape((3, 6))


@kernel
def Jdot_v_WT(a):
    """T's bias translational acceleration Jdot v (3, m/s^2)."""
    return a[_JDOT:_JDOT + 3]


@kernel
def R_WS(a):
    """S's orientation in W (3x3)."""
    return a[_R_WS:_R_WS + 9].reshape((3, 3))


@kernel
def J_WS(a):
    """S's spatial velocity Jacobian at So in W, rows [angular; translational] (6x6)."""
    return a[_J_WS:_J_WS + 36].reshape((6, 6))


@kernel
def R_WP(a):
    """P's orientation in W (3x3)."""
    return a[_R_WP:_R_WP + 9].reshape((3, 3))


@kernel
def q(a):
    """The measured joint positions (6, rad)."""
    return a[_Q:_Q + 6]


@kernel
def v(a):
    """The measured joint velocities (6, rad/s)."""
    return a[_V:_V + 6]
