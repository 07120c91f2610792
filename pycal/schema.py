"""The study file's JSON Schema and reference page, read off the declarations in declarations.py.

`pycal schema` prints the JSON Schema (draft 2020-12), so an editor's YAML plugin can complete
and check a study.yaml; `pycal schema --markdown` prints docs/study-file.md. The validation
that no schema can express stays in study.py and constraints.py (constraints, curve CSVs, a
test's scene rules, the cross-key rules: radii, strip width, fixed against steps), with its
one-line errors.
"""

from __future__ import annotations

import dataclasses
import json

from .declarations import (
    CURVE_DOCS,
    DISPLACEMENTS,
    NAME_PATTERN,
    PARAMETER_DEFAULTS,
    PARAMETERS,
    PREDICTION_PRECISION_RULES,
    REQUIRED_TARGETS,
    SCENE_KEYS,
    SCENES,
    SECTIONS,
    TARGET_DOCS,
    TARGET_QUANTITIES,
    Microparameters,
    Strip,
    unit_key,
)

SECTION_DOCS = {
    "specimen": "the packing: its outline (a disc, or a rectangle for compression), radii, "
                "porosity, seeds and bonds",
    "loading": "the bearings (jaws or flat platens, strips), the loading rate and the stop",
    "numerics": "the timestep, damping, outputs and limits of a run",
    "calibration": "the objective, the sweep's design, the stop rule, the packings a point is "
                   "verified and held out on",
    "initial": "the microparameters X0 (beta may be left out)"}


def _number_schema(rules: dict, nullable: bool) -> dict:
    """A key's JSON Schema from `_number`'s rules."""
    if rules.get("boolean"):
        out: dict = {"type": "boolean"}
    elif "choices" in rules:
        out = {"enum": list(rules["choices"])}
    else:
        out = {"type": "integer" if rules.get("integer") else "number"}
        if rules.get("positive"):
            out["exclusiveMinimum"] = 0
        if rules.get("nonnegative"):
            out["minimum"] = 0
        if rules.get("lo") is not None:
            out["exclusiveMinimum" if rules.get("open_lo") else "minimum"] = rules["lo"]
        if rules.get("hi") is not None:
            out["exclusiveMaximum" if rules.get("open_hi") else "maximum"] = rules["hi"]
    if nullable:
        out = {"anyOf": [out, {"type": "null"}]}
    return out


def _describe(f: dataclasses.Field) -> str:
    unit = f.metadata.get("unit")
    return f.metadata["doc"] + (f" [{unit}]" if unit and unit != "-" else "")


def section_schema(cls) -> dict:
    """A declared dataclass section as a JSON Schema object."""
    props, required = {}, []
    for f in dataclasses.fields(cls):
        if f.name == "strip":
            prop = {"anyOf": [section_schema(Strip), {"type": "null"}]}
        else:
            default = None if f.default is dataclasses.MISSING else f.default
            prop = _number_schema(f.metadata["rules"], nullable=f.default is None)
            if f.default is not dataclasses.MISSING:
                prop["default"] = default
            else:
                required.append(f.name)
        prop["description"] = _describe(f)
        props[f.name] = prop
    out = {"type": "object", "properties": props, "additionalProperties": False}
    if required:
        out["required"] = required
    return out


def _parameters(values: dict) -> dict:
    return {"type": "object", "additionalProperties": False,
            "properties": {p: {**values, "description": _describe(f)}
                           for p, f in zip(PARAMETERS, dataclasses.fields(Microparameters),
                                           strict=True)}}


def _measured(description: str) -> dict:
    value = {"type": "number"}
    return {"anyOf": [value, {"type": "array", "items": value, "minItems": 1}],
            "description": description + "; a list of specimens' values is their mean"}


def target_schema(scene: str) -> dict:
    props = {}
    for q in TARGET_QUANTITIES[scene]:
        props[q] = _measured(TARGET_DOCS[q])
        props[unit_key(q, "sd")] = {"type": "number", "minimum": 0,
                                    "description": f"the lab's scatter (sd) of {q}"}
    if SCENE_KEYS[scene].splitting:
        props["displacement"] = {"enum": list(DISPLACEMENTS), "default": "specimen",
                                 "description": CURVE_DOCS["displacement"]}
        props["curve"] = {"type": "string", "description": CURVE_DOCS["curve"]}
        props["error_displacements_mm"] = {
            "type": "array", "items": {"type": "number", "exclusiveMinimum": 0},
            "description": CURVE_DOCS["error_displacements_mm"]}
    out = {"type": "object", "properties": props, "additionalProperties": False}
    if REQUIRED_TARGETS[scene]:
        out["required"] = list(REQUIRED_TARGETS[scene])
    return out


def json_schema() -> dict:
    """The JSON Schema of a study.yaml."""
    initial = _parameters({"type": "number"})
    initial["required"] = [p for p in PARAMETERS if p not in PARAMETER_DEFAULTS]
    for p, f in zip(PARAMETERS, dataclasses.fields(Microparameters), strict=True):
        initial["properties"][p].update(_number_schema(f.metadata["rules"], nullable=False))
        if p in PARAMETER_DEFAULTS:       # the reference page then shows it, not "required"
            initial["properties"][p]["default"] = PARAMETER_DEFAULTS[p]
    sections = {name: section_schema(cls) for name, cls in SECTIONS.items()}
    either_target = {"anyOf": [target_schema(s) for s in SCENES],
                     "description": "what the lab measured (a Brazilian test needs "
                                    "peak_load_kN and peak_displacement_mm)"}
    test = {"type": "object", "additionalProperties": False, "required": ["target"],
            "properties": {"scene": {"enum": list(SCENES), "default": "brazilian"},
                           "specimen": sections["specimen"], "loading": sections["loading"],
                           "target": either_target}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "pycal study file", "type": "object", "additionalProperties": False,
        "required": ["initial"],
        "properties": {
            "name": {"type": "string", "pattern": NAME_PATTERN.pattern,
                     "description": "the study's name (default: its folder's)"},
            "scene": {"enum": list(SCENES), "default": "brazilian",
                      "description": "the lab test: a Brazilian splitting test, a uniaxial "
                                     "compression test, a direct tension test or three-point "
                                     "bending"},
            **{name: {**schema, "description": SECTION_DOCS[name]}
               for name, schema in sections.items()},
            "initial": {**initial, "description": SECTION_DOCS["initial"]},
            "steps": {**_parameters({"type": "number", "exclusiveMinimum": 0}),
                      "description": "the sweep's step of each free parameter"},
            "fixed": {**_parameters({"type": "number"}),
                      "description": "values held in the estimate"},
            "constraints": {"type": "array", "items": {"type": "string"},
                            "description": "linear inequalities over the microparameters, "
                                           "e.g. \"tau_c - sigma_c >= 100\""},
            "target": either_target,
            "tests": {"type": "object", "minProperties": 1, "additionalProperties": test,
                      "propertyNames": {"pattern": NAME_PATTERN.pattern},
                      "description": "several tests of one material: name -> {scene, "
                                     "specimen, loading, target}"},
            "predict": {"type": "object", "minProperties": 1,
                        "additionalProperties": _prediction(test),
                        "propertyNames": {"pattern": NAME_PATTERN.pattern},
                        "description": "tests the calibration never fits, run at its "
                                       "estimate: name -> {scene, specimen, loading, target "
                                       "(with its source)}"},
        }}


def _prediction(test: dict) -> dict:
    """A prediction: a test whose target also says where it comes from (`source`)."""
    targets = [{**t, "properties": {**t["properties"], "source": {
        "type": "string", "minLength": 1, "description": "where the target comes from"}},
        "required": [*t.get("required", []), "source"]}
        for t in test["properties"]["target"]["anyOf"]]
    precision = _number_schema(PREDICTION_PRECISION_RULES, nullable=False)
    return {**test, "properties": {**test["properties"], "target": {
        "anyOf": targets, "description": "what the prediction is compared with, and its "
                                         "source"},
        "precision_percent": {**precision, "description": "this prediction's own calibration."
                              "prediction_precision_percent"}}}


def _bounds(prop: dict) -> str:
    if "anyOf" in prop and "enum" not in prop:
        prop = next(p for p in prop["anyOf"] if p.get("type") != "null")
    if "enum" in prop:
        return " or ".join(map(str, prop["enum"]))
    parts = []
    for word, key in ((">", "exclusiveMinimum"), (">=", "minimum"), ("<", "exclusiveMaximum"),
                      ("<=", "maximum")):
        if key in prop:
            parts.append(f"{word} {prop[key]:g}")
    return ", ".join(parts) or prop.get("type", "")


def _row(name: str, prop: dict) -> str:
    kind = prop.get("type") or next((p.get("type") for p in prop.get("anyOf", [])
                                     if p.get("type") != "null"), "")
    if "enum" in prop or any("enum" in p for p in prop.get("anyOf", [])):
        kind = "word"
    default = prop.get("default", "")
    default = "none" if default is None else ("required" if default == "" else default)
    return f"| `{name}` | {kind} | {default} | {_bounds(prop)} | {prop.get('description', '')} |"


def reference_markdown() -> str:
    """docs/study-file.md: every section's keys with type, default, bounds and description."""
    schema = json_schema()
    head = "| key | type | default | allowed | what it is [unit] |\n|---|---|---|---|---|"
    lines = ["# Study-file reference", "",
             "Generated from the declarations in `pycal/declarations.py` by "
             "`pycal schema --markdown`;",
             "`pycal schema` prints the same as a JSON Schema an editor's YAML plugin can use",
             "(for example a `# yaml-language-server: $schema=study.schema.json` first line).",
             "A bad value is one line naming the file, the key and what is wrong, and exit 2.",
             ""]
    for name in ("specimen", "loading", "numerics", "initial", "calibration"):
        section = schema["properties"][name]
        lines += [f"## {name}", "", section["description"] + ".", "", head]
        for key, prop in section["properties"].items():
            if key == "strip":
                strip = prop["anyOf"][0]
                lines.append(_row("strip", {"type": "object", "default": None,
                                            "description": prop["description"]}))
                lines += [_row(f"strip.{k}", p) for k, p in strip["properties"].items()]
            else:
                lines.append(_row(key, prop))
        lines.append("")
    for scene in SCENES:
        lines += [f"## target ({scene})", "", head]
        for key, prop in target_schema(scene)["properties"].items():
            lines.append(_row(key, {**prop, "default": prop.get("default", "none")}))
        lines.append("")
    lines += ["## steps, fixed, constraints, tests", "",
              "`steps` and `fixed` take the microparameters above by name (a step is positive);",
              "`constraints` is a list of linear inequalities such as `tau_c - sigma_c >= 100`;",
              "`tests` maps a test's name to its own `scene`, `specimen`, `loading` and `target`",
              "(required), the rest being shared.", ""]
    return "\n".join(lines)


def schema_text() -> str:
    return json.dumps(json_schema(), indent=2) + "\n"

