"""The start-up check of the LAMMPS build, against the real LAMMPS."""

from __future__ import annotations

import pytest

from pycal import lammps_env


def test_a_missing_style_is_named_with_how_to_get_it(monkeypatch):
    # pair granular/omp is not in the wheel (the OPENMP package has no granular/omp): asking
    # for it must fail the check, name exactly that style, and say how to get a build
    lammps_env.lammps_info.cache_clear()
    monkeypatch.setattr(lammps_env, "REQUIRED_STYLES",
                        [*lammps_env.REQUIRED_STYLES, ("pair", "granular/omp")])
    try:
        with pytest.raises(lammps_env.LammpsUnavailable) as err:
            lammps_env.lammps_info()
    finally:
        lammps_env.lammps_info.cache_clear()
    text = str(err.value)
    assert "lacks pair style granular/omp:" in text      # only the missing one is named
    assert "bond style" not in text and "PKG_BPM=on" in text


def test_the_wheel_has_every_required_style():
    lammps_env.lammps_info.cache_clear()
    info = lammps_env.lammps_info()
    assert info["package"] == "2025.7.22.4.0" and info["version"] == 20250722
