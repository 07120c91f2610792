"""Seed 1's packing of every shipped deck, to the bit: a packing is drawn from numpy's random
stream and relaxed in floating point, so a numpy, scipy or platform change that moved one bit
would move every run of every study. The digests were recorded on this project's machine
(numpy's SIMD dispatch on and off gave the same bytes, issue 33); the test hashes the arrays
itself (SHA-256 of the centres, radii and bonds, as stored), not through pycal's digest."""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import replace

import numpy as np
import pytest

from pycal.prefetch import LOWEST_PRIORITY, Prefetch
from pycal.specimen import load_packing, packing_path
from pycal.study import load_study

from .conftest import ROOT

# deck (/test) -> SHA-256 of x_m, r_m and bonds (C-contiguous bytes, in that order); the C35
# disc and the C35 rectangle recur (the same specimen keys give the same packing)
C35_DISC = "55c18def794e85854537fa4eb860ac8268df5904e9ba313afe2682173a848295"
C35_RECTANGLE = "40efdf0fbdcb742ee1f5b0504221cd2f31a2416d0dd5f9780c9db680a5db11d3"
DIGESTS = {
    "c35": C35_DISC,
    "c35-compression": C35_RECTANGLE,
    "c35-compromise/splitting": C35_DISC,
    "c35-compromise/compression": C35_RECTANGLE,
    "c35-compromise/tension": C35_RECTANGLE,
    "c35-flat": C35_DISC,
    "c35-joint/splitting": C35_DISC,
    "c35-joint/compression": C35_RECTANGLE,
    "c35-weakest/splitting": C35_DISC,
    "c35-weakest/compression": C35_RECTANGLE,
    "quick": "c038d47f4486d2d45a3f000ab4d032fc7b66e7b95adc3e4d61d31c280b06db25",
    "small": "c038d47f4486d2d45a3f000ab4d032fc7b66e7b95adc3e4d61d31c280b06db25",
    "small-bending": "8ef89a782188d0d96005556c9bd24d54641009b4de6f31f813f199dde925edb5",
    "small-biaxial": "5359d6a02b9fa5347f2722333c94a404f9c417c3b41ad085d64bb18442946be4",
    "small-compression": "5359d6a02b9fa5347f2722333c94a404f9c417c3b41ad085d64bb18442946be4",
    "small-tension": "5359d6a02b9fa5347f2722333c94a404f9c417c3b41ad085d64bb18442946be4",
}


def _shipped() -> dict:
    out = {}
    for path in sorted((ROOT / "decks").glob("*/study.yaml")):
        for name, test in load_study(path).named_tests():
            out[path.parent.name + ("" if name is None else f"/{name}")] = test
    return out


SHIPPED = _shipped()


def test_every_shipped_deck_has_a_recorded_digest():
    assert sorted(SHIPPED) == sorted(DIGESTS)


@pytest.mark.parametrize("deck", sorted(DIGESTS))
def test_seed_1_s_packing_is_the_recorded_one_to_the_bit(deck, store):
    packing = load_packing(SHIPPED[deck].specimen, store.root)
    h = hashlib.sha256()
    for a in (packing.x_m, packing.r_m, packing.bonds):
        h.update(np.ascontiguousarray(a).tobytes())
    assert h.hexdigest() == DIGESTS[deck]


def test_a_packing_is_kept_where_pycal_packings_names_else_in_the_store(tmp_path, monkeypatch):
    """PYCAL_PACKINGS names a folder of packings that several stores share (the suite's stores
    do, tests/conftest.py); unset, a store keeps its packings under specimens/."""
    spec = SHIPPED["small"].specimen
    monkeypatch.setenv("PYCAL_PACKINGS", str(tmp_path / "shared"))
    load_packing(spec, tmp_path / "a")
    assert len(list((tmp_path / "shared").glob("*.npz"))) == 1
    assert not (tmp_path / "a").exists()
    monkeypatch.delenv("PYCAL_PACKINGS")
    load_packing(spec, tmp_path / "b")
    assert [p.name for p in (tmp_path / "b" / "specimens").glob("*.npz")] == [
        p.name for p in (tmp_path / "shared").glob("*.npz")]


def _arrays(path):
    z = np.load(path)
    return [z[k] for k in ("x_m", "r_m", "bonds")]


def test_a_packing_built_ahead_is_the_one_a_batch_builds_and_its_builder_yields(tmp_path,
                                                                              monkeypatch):
    """The builder (prefetch.py) runs at nice 19, so it takes only a core the runs leave idle;
    what it builds is the packing a batch would have built, array for array; closed, it stops
    at once, not after what it was sent."""
    specs = [replace(SHIPPED["small"].specimen, seed=s) for s in (201, 202)]
    monkeypatch.setenv("PYCAL_PACKINGS", str(tmp_path / "ahead"))
    ahead = Prefetch()
    ahead.hint(specs, tmp_path)
    ahead.hint(specs, tmp_path)            # queued once
    assert os.getpriority(os.PRIO_PROCESS, ahead.proc.pid) == LOWEST_PRIORITY
    paths = [packing_path(s, tmp_path) for s in specs]
    proc = ahead.proc
    ahead.close(drain=True)               # once it has built what it was sent
    assert proc.poll() is not None
    monkeypatch.setenv("PYCAL_PACKINGS", str(tmp_path / "here"))
    for spec, path in zip(specs, paths, strict=True):
        load_packing(spec, tmp_path)
        for a, b in zip(_arrays(path), _arrays(packing_path(spec, tmp_path)), strict=True):
            assert np.array_equal(a, b)
    # closed as soon as it is sent two packings (its start alone takes about 0.5 s): it builds
    # neither, where a builder left to read to the end of what it was sent would build both
    monkeypatch.setenv("PYCAL_PACKINGS", str(tmp_path / "cut"))
    cut = Prefetch()
    cut.hint([replace(s, seed=s.seed + 10) for s in specs], tmp_path)
    cut.close()
    time.sleep(3.0)
    assert not (tmp_path / "cut").exists()
