"""The bonds' strength scatter (initial.strength_scatter, 1 / m of a Weibull law): its mapping,
proven with the real LAMMPS and against the law itself, and its absence, byte for byte."""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import replace

import numpy as np
import pytest
from scipy import stats

from pycal import mapping
from pycal.study import Microparameters

from .conftest import pycal

MICRO = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=30.0, tau_c=45.0)
WEIGHT = re.compile(r"\*\(([0-9.e+-]+)\^v_strength_scatter\)")


@pytest.mark.parametrize("scatter", [0.25, 0.5])
def test_a_chain_pulled_apart_breaks_at_its_weakest_bond(tmp_path, scatter):
    """Two 8-disc chains in the tension scene: the grips carry both until the weakest of the
    14 bonds breaks, at 2 f sigma_c A (f its factor, recomputed from the bonds' weights); a
    factor missing from F_rc, or applied to another bond, is off by 10-60 % (the chains'
    weakest factors at 0.25 are 0.40 and 0.88)."""
    stiffness, peak = mapping.tension_chains(tmp_path, replace(MICRO, strength_scatter=scatter))
    # measured as without a scatter: the stiffness to 2e-13 (the bonds' stiffness is not
    # scaled), the peak +1.7e-5 (the sample after the break's step, one of 40,000)
    assert stiffness.error < 1e-6, stiffness
    assert peak.error < 5e-5, peak


def _weights(folder) -> np.ndarray:
    """Each bond's Weibull weight, read back from a rendered bonds.lmp (four strengths a
    line, one weight)."""
    lines = [line for line in (folder / "bonds.lmp").read_text().splitlines()
             if line.startswith("bond_coeff")]
    per_line = [WEIGHT.findall(line) for line in lines]
    assert all(len(w) == 4 and len(set(w)) == 1 for w in per_line)
    return np.array([float(w[0]) for w in per_line])


def test_a_packing_s_bond_factors_follow_the_weibull_law_at_every_scatter(tmp_path):
    """decks/c35's first packing (1,930 bonds) at m 4: the factors w^0.25 against a Weibull
    law of modulus 4 and median 1 (scipy's weibull_min, not pycal's formula): their median and
    CoV within 3 of their sampling errors, found by drawing the same number of factors 2,000
    times from that law, and a Kolmogorov-Smirnov test. The weights are the same at another
    scatter (common random numbers)."""
    for s in (0.25, 0.1):
        pycal("render", "decks/c35", "--set", f"strength_scatter={s}", "-o", tmp_path / str(s),
              check=True)
    weights = _weights(tmp_path / "0.25")
    assert np.array_equal(weights, _weights(tmp_path / "0.1"))
    m = 4.0
    law = stats.weibull_min(c=m, scale=math.log(2) ** (-1 / m))     # median 1
    factors = weights ** (1 / m)
    draws = law.rvs(size=(2000, len(factors)), random_state=np.random.default_rng(7))
    medians, covs = np.median(draws, axis=1), draws.std(axis=1, ddof=1) / draws.mean(axis=1)
    cov = factors.std(ddof=1) / factors.mean()
    # 3 sampling errors (0.0082 of the median, 0.0047 of the CoV): a law of median 1 and CoV
    # 28 % is told from m 3.5 (CoV 32 %: 7.5 of them) or a median 2.5 % off; measured 1.0 and
    # 0.4 of them off (median 0.991, CoV 28.2 % against 28.1 %), KS p 0.31
    assert abs(np.median(factors) - 1.0) < 3 * medians.std(), np.median(factors)
    assert abs(cov - law.std() / law.mean()) < 3 * covs.std(), cov
    assert stats.kstest(factors, law.cdf).pvalue > 0.01


# sha256 of the decks of every scene, rendered before the strength scatter existed: without a
# scatter pycal renders them byte for byte (a template change that alters a deck at no
# scatter must renew these, and says so in its commit)
BEFORE_SCATTER = {
    ("decks/c35", "in.brazilian"):
        "38c1cc6da894ccb49a9e13979d4af3234ce6e4aa1687594d8d29b124e7675bd4",
    ("decks/c35", "bonds.lmp"): "fec088ac635ed3943eaf990b725f13af5e88032f3a43ed6651c521d9d203aa53",
    ("decks/small-compression", "in.compression"):
        "994244fe5df45ddad0de0b844bb74a269b1bd854de2149ee4f0751910f3de2d2",
    ("decks/small-tension", "in.tension"):
        "885af2076ac8b698d933c44f5b85098c35e77dfc21c217668fa1db23e80ca565",
    ("decks/small-bending", "in.bending"):
        "d25a0015df8c43d59f9e3cd54422a750a50fead9042bce2eac707ac91ac31739",
    ("decks/small-bending", "bonds.lmp"):
        "d17bfa9e20f40b909128360c1acc2fc541a2db7f91686d29c032f6416587f4c0",
}


@pytest.mark.parametrize("deck", sorted({d for d, _ in BEFORE_SCATTER}))
def test_without_a_scatter_the_decks_are_those_before_it(tmp_path, deck):
    pycal("render", deck, "-o", tmp_path, check=True)
    for (d, name), digest in BEFORE_SCATTER.items():
        if d == deck:
            assert hashlib.sha256((tmp_path / name).read_bytes()).hexdigest() == digest, name
