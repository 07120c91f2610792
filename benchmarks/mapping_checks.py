"""Print the few-particle mapping checks against their analytic values (README table).

    .venv/bin/python benchmarks/mapping_checks.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from pycal.mapping import ALL_CHECKS
from pycal.study import Microparameters


def main() -> None:
    micro = Microparameters(E_c=9.0, kn_ks=1.0, mu=1.0, sigma_c=30.0, tau_c=45.0)
    print("| check | measured | analytic | unit | error % | wall (s) |")
    print("|---|---:|---:|---|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for check in ALL_CHECKS:
            start = time.perf_counter()
            results = check(Path(tmp) / check.__name__, micro)
            wall = time.perf_counter() - start
            for c in results:
                print(f"| {c.name} | {c.measured:.6g} | {c.expected:.6g} | {c.unit} | "
                      f"{100 * c.error:.3f} | {wall:.1f} |")


if __name__ == "__main__":
    main()
