"""Numbers in messages in engineering notation with their unit ("5.000 us", "1.000e300 s",
"182,700"), the same text as the C++ solvers' with_unit and count_text (core/src/units.cpp)."""

from __future__ import annotations

import math

_PREFIXED = ("s", "m", "Pa", "W", "J", "N", "B", "Hz")
_PREFIXES = ("f", "p", "n", "u", "m", "", "k", "M", "G", "T")


def _split(value: float, digits: int) -> tuple[str, int]:
    """The mantissa's text in [1, 1000) at `digits` significant digits and its exponent (a
    multiple of 3): 999.96 at 4 digits is "1.000" and 3."""
    scientific = "%.*e" % (digits - 1, abs(value))
    mantissa, exponent_text = scientific.split("e")
    decimal_exponent = int(exponent_text)
    exponent = decimal_exponent // 3 * 3 if decimal_exponent >= 0 else -((-decimal_exponent + 2) // 3) * 3
    shift = decimal_exponent - exponent
    significant = mantissa.replace(".", "")
    significant = significant.ljust(max(digits, shift + 1), "0")
    out = significant[: shift + 1]
    if shift + 1 < len(significant):
        out += "." + significant[shift + 1:]
    return ("-" + out if value < 0 else out), exponent


def with_unit(value: float, unit: str, digits: int = 4) -> str:
    suffix = " " + unit if unit else ""
    if math.isnan(value):
        return "nan" + suffix
    if math.isinf(value):
        return ("-inf" if value < 0 else "inf") + suffix
    number, exponent = _split(value, digits)
    if exponent == 0:
        return number + suffix
    if unit in _PREFIXED and -15 <= exponent <= 12:
        return f"{number} {_PREFIXES[exponent // 3 + 5]}{unit}"
    return f"{number}e{exponent}{suffix}"


def count_text(count: float, digits: int = 4) -> str:
    if abs(count) < 1e9 and count == round(count):
        return f"{int(round(count)):,}"
    return with_unit(count, "", digits)
