"""The notched beam's load against the roller's travel, from its curve.txt.

    python examples/notched-beam/plot.py RUN_FOLDER docs/notched-beam.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(folder: str, out: str) -> None:
    travel_mm, load_kN = np.loadtxt(Path(folder) / "curve.txt", comments="#", unpack=True)
    peak = int(np.argmax(load_kN))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(travel_mm, load_kN, "b-")
    ax.plot(travel_mm[peak], load_kN[peak], "r*", ms=12,
            label=f"peak {load_kN[peak]:.3g} kN at {travel_mm[peak]:.3g} mm")
    ax.set_xlabel("roller travel (mm)")
    ax.set_ylabel("load (kN)")
    ax.set_title("Notched C35 beam 100 x 100 x 400 mm, span 300 mm")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"peak {load_kN[peak]:.4g} kN at {travel_mm[peak]:.4g} mm; wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
