"""Checks of the blocks' constructor arguments, so that every block refuses a bad one alike.

A refusal is a ValueError naming the argument, the value given and what is allowed, with the
unit: ``K_Dn must be a finite number >= 0 (1/s), got -1.0``. A bool is not a number here.
"""

import math
import operator

import numpy as np

_COMPARE = {">=": operator.ge, ">": operator.gt, "<=": operator.le, "<": operator.lt}


def number(value, name, *, minimum=None, above=None, maximum=None, below=None,
           allow_inf=False, unit=None):
    """``value`` as a float, finite (or +-inf with ``allow_inf``; never NaN) and within bounds.

    Args:
        value: anything ``float()`` takes (a numeric string too), but not a bool.
        name: the argument's name, for the message.
        minimum, above: lower bound, inclusive (>=) or strict (>); at most one of them.
        maximum, below: upper bound, inclusive (<=) or strict (<); at most one of them.
        allow_inf: also accept +-inf, within the bounds.
        unit: the unit of the value and the bounds, for the message (None: dimensionless).

    Raises:
        ValueError: the message names ``name``, the value given and what is allowed.
    """
    bounds = [(op, bound) for op, bound in
              ((">=", minimum), (">", above), ("<=", maximum), ("<", below)) if bound is not None]
    try:
        x = math.nan if isinstance(value, (bool, np.bool_)) else float(value)
    except (TypeError, ValueError):
        x = math.nan
    if (math.isnan(x) or not (allow_inf or math.isfinite(x))
            or not all(_COMPARE[op](x, bound) for op, bound in bounds)):
        if len(bounds) == 2:
            (low, lower), (high, upper) = bounds
            opening, closing = "[" if low == ">=" else "(", "]" if high == "<=" else ")"
            limits = f" in {opening}{lower:.15g}, {upper:.15g}{closing}"
        else:
            limits = "".join(f" {op} {bound:.15g}" for op, bound in bounds)
        kind = "a number" if allow_inf else "a finite number"
        raise ValueError(f"{name} must be {kind}{limits}{_unit(unit)}, got {value!r}")
    return x


def radar_mounts(setback, radar_yz):
    """(setback, yz): the radars' origins in T, o_i = (-setback, y_i, z_i), checked: ``setback``
    a float (m, >= 0), ``radar_yz`` a new finite (4, 2) float array (m). Raises ValueError
    naming the argument."""
    setback = number(setback, "setback", minimum=0.0, unit="m")
    yz = np.array(radar_yz, dtype=float)
    if yz.shape != (4, 2) or not np.all(np.isfinite(yz)):
        raise ValueError(f"radar_yz must be a finite 4x2 array of (y, z) in m, "
                         f"got {radar_yz!r}")
    return setback, yz


def vector(value, name, size, *, allow_zero=False, unit=None):
    """``value``, one number for all ``size`` entries or ``size`` numbers, as a new (size,) float
    array, every entry finite and > 0 (>= 0 with ``allow_zero``).

    ``unit`` is for the message (None: dimensionless). Raises ValueError naming ``name``, the
    value given and what is allowed.
    """
    try:
        x = np.array(math.nan if np.asarray(value).dtype == bool else value, dtype=float)
    except (TypeError, ValueError):
        x = np.array(math.nan)
    if x.ndim == 0:
        x = np.full(size, x)
    if (x.shape != (size,) or not np.all(np.isfinite(x))
            or not np.all(x >= 0.0 if allow_zero else x > 0.0)):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {bound}{_unit(unit)} or {size} of them, "
                         f"got {value!r}")
    return x


def _unit(unit):
    return "" if unit is None else f" ({unit})"
