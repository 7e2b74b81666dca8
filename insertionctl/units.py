"""Unit conversions used where values cross the YAML / CLI / report boundary.

Inside the package everything is SI: metres, radians, newtons, seconds, kilograms.
"""

import math

MM = 1e-3  # metres per millimetre
DEG = math.pi / 180.0  # radians per degree


def mm(value: float) -> float:
    """Millimetres -> metres."""
    return value * MM


def deg(value: float) -> float:
    """Degrees -> radians."""
    return value * DEG


def to_mm(value_m: float) -> float:
    """Metres -> millimetres."""
    return value_m / MM


def to_deg(value_rad: float) -> float:
    """Radians -> degrees."""
    return value_rad / DEG
