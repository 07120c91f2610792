"""The loading protocol (templates/travel.lmp.j2 and run.lmp.j2): the bearings move fast_factor
times faster until the switch, then at the quasi-static speed. The switch comes past slow_from
of the expected peak's travel, or once more than 0.2 % of the bonds have broken. Both rules are
checked on the small disc's real runs against what LAMMPS itself wrote: the travel column of
curve.txt, and the steps of broken_bonds.txt."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pycal.brazilian import render_deck
from pycal.run import run_study
from pycal.specimen import load_packing
from pycal.store import Store
from pycal.study import load_study

from .conftest import SMALL

# the small disc's expected peak travel, by the Brazilian peak law 2.1 D sigma_c / E_c
# (docs/model.md) with decks/small's D 30 mm, sigma_c 30 MPa and E_c 9 GPa, beta 1
EXPECTED_MM = 2.1 * 30 * 30 / 9000
SWITCH_BROKEN_SHARE = 0.002          # more than 0.2 % of the bonds broken: the latest switch


def _travel(run_dir: str) -> np.ndarray:
    """curve.txt's travel column, less the switch's sample, which both runs write (the fast
    one at its end, the slow one at its start): the only repeated travel."""
    travel = np.loadtxt(Path(run_dir) / "curve.txt", comments="#", ndmin=2)[:, 0]
    repeat = np.flatnonzero(np.diff(travel) == 0)
    assert len(repeat) == 1, repeat
    return np.delete(travel, repeat[0] + 1)


def _switch_row(steps: np.ndarray) -> int:
    """The sample from which the travel grows by the slow increment: the increments are
    fast_factor times the slow one before it, and the slow one after."""
    # curve.txt's 15 significant digits of a travel near 0.1 mm leave an increment of 1e-3 mm
    # good to about 1e-10 of itself
    fast, slow = steps[0], steps[-1]
    assert math.isclose(fast, 4 * slow, rel_tol=1e-9), (fast, slow)
    changed = np.flatnonzero(~np.isclose(steps, fast, rtol=1e-9))
    assert np.allclose(steps[changed[0]:], slow, rtol=1e-9)   # one switch, never back
    return int(changed[0])


def test_the_bearings_slow_down_past_slow_from_of_the_expected_peak_s_travel(store):
    study = load_study(SMALL, ["loading.fast_factor=4", "loading.slow_from=0.3"])
    result = run_study(study, store)
    travel = _travel(result["run_dir"])
    row = _switch_row(np.diff(travel))
    # the halt check runs at every sample: the switch is the first sample past 0.3 of the
    # expected travel (no bond has broken by then on this packing, see below)
    assert travel[row] > 0.3 * EXPECTED_MM >= travel[row - 1], (travel[row - 1: row + 1])
    first_break = np.loadtxt(Path(result["run_dir"]) / "broken_bonds.txt", ndmin=2)[:, 2].min()
    assert first_break > row * study.numerics.output_every
    # the reader's travel at the switch is the deck's (rounding of the printed speeds: 1e-12)
    assert math.isclose(result["slow_from_mm"], travel[row], rel_tol=1e-12)
    # the steps of both runs: the run stops at a sample, so they are the samples' span
    assert result["steps"] == (len(travel) - 1) * study.numerics.output_every


def test_the_bearings_slow_down_once_more_than_0_2_percent_of_the_bonds_have_broken(store):
    # slow_from 0.99: the travel rule comes late, so the broken bonds decide
    study = load_study(SMALL, ["loading.fast_factor=4", "loading.slow_from=0.99"])
    result = run_study(study, store)
    travel = _travel(result["run_dir"])
    row = _switch_row(np.diff(travel))
    every = study.numerics.output_every
    breaks = np.sort(np.loadtxt(Path(result["run_dir"]) / "broken_bonds.txt", ndmin=2)[:, 2])
    enough = math.floor(SWITCH_BROKEN_SHARE * result["bonds"]) + 1      # more than 0.2 %
    # the check runs at every sample: the first sample at or after that many breaks
    assert row == math.ceil(breaks[enough - 1] / every), (row, breaks[:enough])
    assert travel[row] < 0.99 * EXPECTED_MM
    # a bond's displacement in cracks.csv is the travel at its step, which the curve samples
    cracks = np.loadtxt(Path(result["run_dir"]) / "cracks.csv", delimiter=",", skiprows=1,
                        ndmin=2)
    late = breaks > row * every
    steps_of_rows = np.arange(len(travel)) * every
    assert np.allclose(np.sort(cracks[:, 2])[late],
                       np.interp(breaks[late], steps_of_rows, travel), rtol=1e-9)


def test_a_given_platen_speed_is_one_speed_unless_a_fast_factor_is_given_too(tmp_path):
    # decks/small asks for fast_factor 4; a speed in m/s given on top of it keeps it, and a
    # speed alone (its raw file without the factor) loads at that speed throughout
    assert load_study(SMALL, ["loading.platen_speed_m_s=0.1"]).loading.fast_factor == 4
    raw = SMALL.read_text().replace("  fast_factor: 4", "  platen_speed_m_s: 0.1  #")
    path = tmp_path / "study.yaml"
    path.write_text(raw)
    study = load_study(path)
    assert study.loading.platen_speed_m_s == 0.1 and study.loading.fast_factor == 1
    render_deck(study, load_packing(study.specimen, Store(tmp_path / "runs").root), tmp_path)
    deck = (tmp_path / "in.brazilian").read_text()
    assert "fix             to_slow" not in deck and "*time*1.0e3" in deck
