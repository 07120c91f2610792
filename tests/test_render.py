"""Deck generation: deterministic, strict, numbers only; checked-in decks match a fresh render."""

from __future__ import annotations

import re

import jinja2
import pytest

from pycal.brazilian import DECK_NAME, deck_context, render_deck
from pycal.render import BONDS_NAME, DATA_NAME, SHIPPED_TEMPLATES, environment, num
from pycal.scene import scene_of
from pycal.specimen import load_packing
from pycal.study import load_study

from .conftest import SMALL


def test_render_is_deterministic(small_study, store, tmp_path):
    packing = load_packing(small_study.specimen, store.root)
    render_deck(small_study, packing, tmp_path / "a")
    render_deck(small_study, packing, tmp_path / "b")
    for name in (DECK_NAME, DATA_NAME):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


DECKS = sorted((SMALL.parent.parent).glob("*/study.yaml"))


@pytest.mark.parametrize("study_path", DECKS, ids=[p.parent.name for p in DECKS])
def test_checked_in_deck_matches_fresh_render(study_path, store, tmp_path):
    study = load_study(study_path)
    for test_name, test in study.named_tests():     # a study with tests: one folder each
        where = "" if test_name is None else test_name
        scene = scene_of(test)
        scene.render(test, load_packing(test.specimen, store.root), tmp_path / where)
        for name in (scene.deck_name, DATA_NAME, BONDS_NAME):
            shipped = (study_path.parent / where / name).read_text()
            assert shipped == (tmp_path / where / name).read_text(), (
                f"{study_path.parent / where / name} is stale: re-render with "
                f"`pycal render {study_path} -o {study_path.parent}`")


def test_missing_value_is_an_error_not_an_empty_string(small_study, store):
    ctx = deck_context(small_study, load_packing(small_study.specimen, store.root))
    del ctx["sigma_c"]
    with pytest.raises(jinja2.UndefinedError):
        environment().get_template("in.brazilian.j2").render(ctx)


def test_every_index_variable_is_a_number(small_study, store, tmp_path):
    render_deck(small_study, load_packing(small_study.specimen, store.root), tmp_path)
    deck = (tmp_path / DECK_NAME).read_text()
    values = re.findall(r"^variable\s+(\S+)\s+index\s+(\S+)", deck, re.M)
    # the small disc's loading rate follows the scene: transit_times is its index variable
    assert {"E_c", "kn_ks", "mu", "sigma_c", "tau_c", "transit_times"} <= {k for k, _ in values}
    for _name, value in values:
        float(value)     # raises if anything but a number reached the deck


def test_deck_refuses_text_in_place_of_a_number(small_study, store):
    ctx = deck_context(small_study, load_packing(small_study.specimen, store.root))
    ctx["sigma_c"] = "30\nshell touch pwned"
    with pytest.raises(TypeError):
        environment().get_template("in.brazilian.j2").render(ctx)
    with pytest.raises(TypeError):
        num("1; shell rm -rf /")
    with pytest.raises(ValueError):
        num(float("nan"))


def test_the_loading_rate_law_follows_the_moment_factor_and_is_unchanged_at_1():
    """The expected peak that sets the loading rate: the disc's own travel 2.1 D s / E_c with
    s = sigma_c beta^-0.25 (splitting; strips add their indentation under 0.5 s D t), and the
    rectangle's strain 1.9 g sigma_c / E_c with g = beta^-0.75, at most 0.8 tau_c / sigma_c and
    at least 1. By hand for the small disc (D 30 mm, bare jaws) and rectangle (H 40 mm)."""
    from pycal import brazilian, compression

    root = SMALL.parent.parent
    disc = load_study(root / "small" / "study.yaml")
    rect = load_study(root / "small-compression" / "study.yaml")
    for beta, gain_s in ((1.0, 1.0), (0.5, 0.5 ** -0.25), (0.1, 0.1 ** -0.25)):
        x = {"E_c": 3.0, "sigma_c": 10.0, "tau_c": 110.0, "beta": beta}
        assert brazilian.expected_peak_mm(disc.with_microparameters(**x)) == pytest.approx(
            2.1 * 30 * 10.0 * gain_s / 3000.0, rel=1e-12)
    for beta, tau, gain_c in ((1.0, 110.0, 1.0), (0.5, 110.0, 0.5 ** -0.75),
                              (0.1, 110.0, 0.1 ** -0.75),     # 5.62 < 0.8 x 11 = 8.8
                              (0.1, 30.0, 0.8 * 3.0),         # capped: 0.8 x 3 = 2.4 < 5.62
                              (1.0, 10.0, 1.0)):              # never below the beta-1 law
        x = {"E_c": 3.0, "sigma_c": 10.0, "tau_c": tau, "beta": beta}
        assert compression.expected_peak_mm(rect.with_microparameters(**x)) == pytest.approx(
            1.9 * 10.0 * gain_c / 3000.0 * 40.0, rel=1e-12)


@pytest.mark.parametrize("scene", ["brazilian", "compression", "tension", "bending"])
def test_every_template_a_scene_s_deck_includes_is_in_its_run_key(scene):
    """The run key hashes the templates the scene names (scene.templates): every template its
    deck includes, directly or through another, must be among them, or a changed template
    would leave stored runs of the old deck standing (travel.lmp.j2 and run.lmp.j2 were left
    out when the two speeds came in)."""
    from pycal.scene import SCENES

    folder = SHIPPED_TEMPLATES
    seen, todo = set(), [SCENES[scene].template]
    while todo:
        name = todo.pop()
        seen.add(name)
        text = (folder / name).read_text()
        todo += [n for n in re.findall(r'{%-?\s*include\s+"([^"]+)"', text) if n not in seen]
    assert seen <= set(SCENES[scene].templates), seen - set(SCENES[scene].templates)
