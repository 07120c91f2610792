"""A run's load curve, whatever the scene: read it, and judge whether its loading was
quasi-static. Columns 0-4 are common to every scene (platen displacement mm, load kN, top and
bottom platen loads kN, kinetic energy J); the scene's own gauges follow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

# A run is quasi-static when the platens carry the same load and little of the work done
# is kinetic: thresholds at the peak, see docs/measurements.md "Numerics".
IMBALANCE_LIMIT = 0.05
KINETIC_RATIO_LIMIT = 0.01
COLUMNS = 7                   # every scene writes seven columns (its CURVE_COLUMNS)


def read_curve(folder: Path, columns: int = COLUMNS) -> np.ndarray:
    """curve.txt as rows of `columns` numbers (a line LAMMPS wrote as text is a row of NaN).
    The sample at the switch to the quasi-static speed is written twice, at the end of the fast
    run and at the start of the slow one (same step, same travel): the second is dropped."""
    path = Path(folder) / "curve.txt"
    if not path.exists() or path.stat().st_size == 0:
        return np.empty((0, columns))
    rows = []
    for line in path.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        try:
            rows.append([float(v) for v in line.split()])
        except ValueError:
            rows.append([float("nan")] * columns)
    curve = np.array(rows, dtype=float).reshape(-1, columns)
    repeat = np.r_[False, curve[1:, 0] == curve[:-1, 0]]
    return curve[~repeat]


def work_J(curve: np.ndarray) -> np.ndarray:
    """Work done by the platens up to each sample (trapezoidal load x displacement), J."""
    return np.concatenate([[0.0], np.cumsum(np.diff(curve[:, 0] * 1e-3) * 0.5e3 *
                                            (curve[1:, 1] + curve[:-1, 1]))])


def steadiness(curve: np.ndarray, peak: int) -> dict:
    """The platens' load imbalance and the kinetic energy over the work done, at the peak, and
    whether both are below their limits (quasi-static)."""
    disp = curve[peak, 0]
    work_to_peak = float(work_J(curve)[peak])
    # systematic imbalance: the platen loads' means over the last 10 % of the displacement to
    # the peak (at least 3 samples), so the ringing that each bond break sets off, equal and
    # opposite on the two platens, does not count as inertia of the loading
    window = curve[: peak + 1][curve[: peak + 1, 0] >= 0.9 * disp]
    if len(window) < 3:
        window = curve[max(0, peak - 2): peak + 1]
    imbalance = abs(float(np.mean(window[:, 2]) - np.mean(window[:, 3]))) / max(
        abs(float(np.mean(window[:, 1]))), 1e-30)
    # kinetic energy while loading: the window's median, so the burst of the failure itself (at
    # the peak sample) does not count as inertia of the loading
    kinetic_ratio = float(np.median(window[:, 4])) / work_to_peak if work_to_peak > 0 else 0.0
    return {"imbalance_at_peak": float(imbalance), "kinetic_to_work_at_peak": float(kinetic_ratio),
            "quasi_static": bool(imbalance <= IMBALANCE_LIMIT and
                                 kinetic_ratio <= KINETIC_RATIO_LIMIT)}
