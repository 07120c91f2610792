"""How pycal prints a figure: 4 significant digits, "-" for no value. Every scene's result and
ensemble text, the CLI and the report print through here."""

from __future__ import annotations


def num(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def cov_text(cov) -> str:
    """A coefficient of variation as a percentage ("-" with one packing)."""
    return "-" if cov is None else format(cov, ".0%")
