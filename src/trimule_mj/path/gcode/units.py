"""A program's length units (G21 mm, G20 inches) in SI, and lengths written back in them."""

from __future__ import annotations

from dataclasses import dataclass

INCH = 0.0254
"""One inch (m)."""


def fmt(v: float) -> str:
    """``v`` to six significant digits, for messages."""
    return f"{v:.6g}"


@dataclass(frozen=True)
class Units:
    """The units of a program's lengths: millimetres (G21) or inches (G20).

    Attributes:
        inch: G20 is in effect.
    """

    inch: bool = False

    def to_m(self, value: float) -> float:
        """A length as written (mm or in) in m; F (per minute) converts the same way."""
        return value * INCH if self.inch else value / 1000.0

    def length_text(self, metres: float) -> str:
        """A length in the program's units: "4.94 mm", or "0.2 in (5.08 mm)" in G20."""
        mm = f"{fmt(metres * 1e3)} mm"
        return f"{fmt(metres / INCH)} in ({mm})" if self.inch else mm
