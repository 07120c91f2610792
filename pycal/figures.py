"""How pycal prints a figure: 4 significant digits, "-" for no value. Every scene's result and
ensemble text, the CLI and the report print through here."""

from __future__ import annotations

from .declarations import unit_key


def num(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def cov_text(cov) -> str:
    """A coefficient of variation as a percentage ("-" with one packing)."""
    return "-" if cov is None else format(cov, ".0%")


def mean_text(result: dict, quantity: str, unit: str = "") -> str:
    """An ensemble's mean and its standard error: "36.9 +- 3.11 MPa"."""
    return (f"{num(result[quantity])} +- {num(result[unit_key(quantity, 'se')])}"
            + (f" {unit}" if unit else ""))
