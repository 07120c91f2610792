"""Find and load the LAMMPS Python module, and check it has the styles pycal needs.

The PyPI wheel `lammps` links against mpich's `libmpi.so.12`, which lives in the `mpich` wheel
and is not on the loader path: it is loaded here, globally, before `lammps` is imported, so
users never set LD_LIBRARY_PATH.
"""

from __future__ import annotations

import ctypes
import functools
from importlib import metadata

REQUIRED_STYLES = [
    ("atom", "bpm/sphere"),
    ("bond", "bpm/rotational"),
    ("pair", "granular"),
    ("fix", "damping/cundall"),
    ("fix", "wall/gran/region"),
    ("fix", "nve/bpm/sphere"),
]

HOW_TO_GET = (
    "install the PyPI wheel with `pip install 'lammps[mpi]==2025.7.22.4.0'` (it bundles BPM and "
    "GRANULAR), or build LAMMPS with -D PKG_BPM=on -D PKG_GRANULAR=on; Debian 12's lammps "
    "package has no BPM"
)


class LammpsUnavailable(RuntimeError):
    """LAMMPS cannot be imported or lacks a style pycal needs."""


def _preload_mpich() -> None:
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return
    for f in files:
        if f.name == "libmpi.so.12":
            ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
            return


@functools.lru_cache(maxsize=1)
def lammps_module():
    """The `lammps` Python module, imported after mpich's libmpi is loaded."""
    _preload_mpich()
    try:
        import lammps
    except (ImportError, OSError) as exc:
        raise LammpsUnavailable(
            f"cannot import the LAMMPS Python module ({exc}): {HOW_TO_GET}") from exc
    return lammps


def new_lammps(args: list[str] | None = None):
    """A fresh LAMMPS instance, screen output off unless `args` says otherwise."""
    lammps = lammps_module()
    return lammps.lammps(cmdargs=args if args is not None else ["-screen", "none", "-log", "none"])


@functools.lru_cache(maxsize=1)
def lammps_info() -> dict:
    """Version of the LAMMPS in use, after checking it has every required style."""
    lmp = new_lammps()
    try:
        missing = [f"{cat} style {name}" for cat, name in REQUIRED_STYLES
                   if not lmp.has_style(cat, name)]
        version = lmp.version()
    finally:
        lmp.close()
    if missing:
        raise LammpsUnavailable(f"LAMMPS {version} lacks {', '.join(missing)}: {HOW_TO_GET}")
    try:
        wheel = metadata.version("lammps")
    except metadata.PackageNotFoundError:
        wheel = "source build"
    return {"version": version, "package": wheel}


def lmp_executable() -> str:
    """Path of the plain `lmp` binary that ships with the wheel (for overhead benchmarks)."""
    import os
    import shutil

    lammps = lammps_module()
    exe = os.path.join(os.path.dirname(lammps.__file__), "lmp")
    return exe if os.path.exists(exe) else (shutil.which("lmp") or "lmp")


def lmp_command() -> str:
    """What a user types to run a deck: the wheel's `lmp` script beside this Python (it finds
    mpich's libmpi itself; the bare binary of lmp_executable needs it on the loader path)."""
    import shutil
    import sys
    from pathlib import Path

    script = Path(sys.executable).parent / "lmp"
    return str(script) if script.exists() else (shutil.which("lmp") or lmp_executable())
