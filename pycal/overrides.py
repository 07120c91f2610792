"""`--set NAME=VALUE`: a study's scalar fields overridden from the command line, applied to the
raw study before it is validated (so a bad value is judged as the file's own would be, and
reported against the --set that gave it)."""

from __future__ import annotations

import math
from dataclasses import fields

from .declarations import (
    PARAMETERS,
    SECTION_RULES,
    TARGET_QUANTITIES,
    Calibration,
    Strip,
    StudyError,
    target_keys,
    unknown,
)

# --set NAME=VALUE reaches every scalar field of the study by its dotted path (a bare
# microparameter is initial.NAME); these take text, calibration.require_valid true or false,
# the rest numbers
WORD_FIELDS = {"name", "scene", "loading.platens", "calibration.objective", "calibration.design",
               "target.displacement", "target.curve"}
FLAG_FIELDS = {f"calibration.{f.name}" for f in fields(Calibration)
               if f.metadata["rules"].get("boolean")}
_TARGET_KEYS = tuple(dict.fromkeys(k for scene in TARGET_QUANTITIES for k in target_keys(scene)
                                   if k != "error_displacements_mm"))


def _settable(section: str) -> tuple:
    """The keys `--set SECTION.KEY` may name."""
    if section in SECTION_RULES:
        return tuple(k for k in SECTION_RULES[section][1] if k != "strip")
    if section in ("initial", "steps", "fixed"):
        return PARAMETERS
    if section == "target":
        return _TARGET_KEYS
    if section == "calibration":
        return tuple(f.name for f in fields(Calibration))
    if section == "loading.strip":
        return tuple(f.name for f in fields(Strip))
    return ()


def _override_value(name: str, text: str):
    if name in FLAG_FIELDS:
        if text.lower() not in ("true", "false"):
            raise StudyError(f"--set {name}={text}", name, "must be true or false")
        return text.lower() == "true"
    try:
        value = float(text)
    except ValueError:
        if name not in WORD_FIELDS:
            raise StudyError(f"--set {name}={text}", name,
                             f"value must be a number, got {text!r}") from None
        return text                 # validated with the section, like the file's own value
    if not math.isfinite(value):
        raise StudyError(f"--set {name}={text}", name, f"value must be finite, got {text!r}")
    return text if name in WORD_FIELDS else value


def apply_overrides(raw: dict, overrides: list[str]) -> dict:
    """`--set NAME=VALUE`: a microparameter by bare name, any other scalar field of the study
    by its dotted path (`loading.strip.width_mm=35`, `target.peak_load_kN=20`,
    `calibration.tolerance_percent=5`, `steps.E_c=1`)."""
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in raw.items()}
    for item in overrides:
        if "=" not in item:
            raise StudyError("--set", item, "must be NAME=VALUE")
        name, text = (s.strip() for s in item.split("=", 1))
        name = override_key(name)
        if name in ("name", "scene"):
            raw[name] = text
            continue
        section, _, key = name.rpartition(".")
        if key not in _settable(section):
            if _settable(section):
                raise StudyError(f"--set {item}", name, unknown(
                    "name", name, [f"{section}.{k}" for k in _settable(section)]))
            raise StudyError(f"--set {item}", name, unknown(
                "name", name, PARAMETERS, "a microparameter (" + ", ".join(PARAMETERS) + ") or "
                "a dotted field such as loading.platen_speed_m_s, target.peak_load_kN, "
                "calibration.tolerance_percent"))
        value = _override_value(name, text)
        node = raw
        for part in section.split("."):          # loading.strip is a mapping in a mapping
            if not isinstance(node.get(part), dict):
                node[part] = {}
            else:
                node[part] = dict(node[part])
            node = node[part]
        node[key] = value
    return raw


def override_key(name: str) -> str:
    """The study key a `--set NAME` writes (a bare microparameter is `initial.NAME`)."""
    return f"initial.{name}" if name in PARAMETERS else name
