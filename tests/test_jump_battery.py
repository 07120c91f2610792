"""The physics jump on real discs: a cheap subset of benchmarks/targets.py's battery. decks/c35
(ASTM strips on ISRM jaws) from the paper's Table 2 (sigma_c 200, E_c 9), where the disc fails
at the strip edges and its peak hardly follows the strengths (74 kN at sigma_c 200, 85 at 54),
aimed at two of the battery's targets on which the old rule (three Broyden steps) ended far off:
15 kN at 0.6 mm (a run went unstable and it stayed at X0, 395 % off) and 35 kN at 0.6 mm (85 %
off, its update having learned the flat response)."""

from __future__ import annotations

import pytest

from pycal.calibrate import Calibration
from pycal.study import load_study

from .conftest import C35


@pytest.mark.slow
@pytest.mark.parametrize("target", [(15.0, 0.6), (35.0, 0.6)], ids=["15kN-0.6mm", "35kN-0.6mm"])
def test_the_jump_lands_a_strip_loaded_c35_target_from_table_2(target, store):
    load, disp = target
    study = load_study(C35, [f"target.peak_load_kN={load}", f"target.peak_displacement_mm={disp}"])
    cal = Calibration(study, store, workers=1, progress=False)
    best = cal._jump_phase()[0]
    # the jump's own stop is 5 % on both; measured 2.2 % and 0.6 % (worse of the two) in 7 and 5
    # runs (benchmarks/targets.py --jump-only); 10 % leaves room for another machine's rounding
    # to flip a rough packing's crack path, and is far below the old rule's 85-395 %
    assert len(cal.lab.history) <= 8
    assert max(best.errors.values()) < 10.0, (len(cal.lab.history), best.x, best.errors)
