"""The SI units of the FMU's variables as FMI unit definitions (exponents of the base units)."""

from __future__ import annotations

#: FMI unit name -> exponents of kg, m, s, A, rad (FMI ``BaseUnit`` attributes).
BASE_UNITS: dict[str, dict[str, int]] = {
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "A": {"A": 1},
    "s": {"s": 1},
}
