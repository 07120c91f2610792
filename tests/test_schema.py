"""The study file's JSON Schema and reference page, generated from the declarations in
study.py: the checked-in page is the generated one, every shipped study validates against the
schema, and studies the hand-written validation refuses for a type or bound are refused by the
schema too (the schema is what an editor checks a study.yaml with)."""

from __future__ import annotations

import copy

import jsonschema
import pytest
import yaml

from pycal.schema import json_schema, reference_markdown

from .conftest import ROOT, pycal

STUDIES = sorted((ROOT / "decks").glob("*/study.yaml"))
VALIDATOR = jsonschema.Draft202012Validator(json_schema())


def test_the_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(json_schema())


def test_the_checked_in_reference_page_is_the_generated_one():
    shipped = (ROOT / "docs" / "study-file.md").read_text()
    assert shipped == reference_markdown(), (
        "docs/study-file.md is stale: `pycal schema --markdown > docs/study-file.md`")


def test_pycal_schema_prints_the_schema():
    import json

    proc = pycal("schema")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == json_schema()


@pytest.mark.parametrize("path", STUDIES, ids=[p.parent.name for p in STUDIES])
def test_every_shipped_study_validates_against_the_schema(path):
    errors = sorted(VALIDATOR.iter_errors(yaml.safe_load(path.read_text())), key=str)
    assert not errors, [f"{'.'.join(map(str, e.path))}: {e.message}" for e in errors]


BAD = {
    "porosity above 1": (("specimen", "porosity"), 1.5),
    "beta zero": (("initial", "beta"), 0.0),
    "unknown key": (("specimen", "diametre_mm"), 100),
    "a word for a number": (("numerics", "timestep_factor"), "half"),
    "ensemble not whole": (("specimen", "ensemble"), 2.5),
    "platens not a bearing": (("loading", "platens"), "strips"),
    "require_valid not a flag": (("calibration", "require_valid"), "maybe"),
    "displacement not a gauge": (("target", "displacement"), "crosshead"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_a_bad_study_fails_the_schema_where_pycal_refuses_it(case, tmp_path):
    (section, key), value = BAD[case]
    raw = copy.deepcopy(yaml.safe_load((ROOT / "decks" / "c35" / "study.yaml").read_text()))
    raw.setdefault(section, {})[key] = value
    errors = list(VALIDATOR.iter_errors(raw))
    assert errors, case
    # and pycal's own validation refuses the same file, naming the key (exit 2)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(raw))
    proc = pycal("run", path)
    assert proc.returncode == 2 and f"{section}.{key}" in proc.stderr, proc.stderr


def test_a_missing_required_microparameter_fails_the_schema():
    raw = yaml.safe_load((ROOT / "decks" / "c35" / "study.yaml").read_text())
    del raw["initial"]["E_c"]
    assert list(VALIDATOR.iter_errors(raw))
