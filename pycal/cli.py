"""The `pycal` command line. Exit codes: 0 done, 1 a run or step failed, 2 bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .lammps_env import LammpsUnavailable
from .study import StudyError, load_study


def _add_set(p):
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                   help="override a microparameter (E_c=7.5) or a numeric study field "
                        "(loading.platen_speed_m_s=0.1)")


def _print_json(obj) -> None:
    print(json.dumps(obj, sort_keys=True, default=str))


def cmd_run(args) -> int:
    from .run import run_study
    from .store import Store

    study = load_study(args.study, args.overrides)
    result = run_study(study, Store())
    if not args.json:
        print(f"{study.name}: status {result['status']}, peak {result['peak_load_kN']} kN at "
              f"{result['peak_displacement_mm']} mm, {result['steps']} steps, "
              f"{result['wall_s']} s{' (stored)' if result.get('cached') else ''}")
        if result.get("quasi_static") is False:
            print(f"warning: not quasi-static at the peak (platen imbalance "
                  f"{result['imbalance_at_peak']:.1%}, kinetic/work "
                  f"{result['kinetic_to_work_at_peak']:.2%}): lower loading.platen_speed_m_s")
        if result["reason"]:
            print(result["reason"], file=sys.stderr)
        print(f"run folder: {result['run_dir']}")
    else:
        _print_json(result)
    return 0 if result["status"] in ("ok", "no_peak") else 1


def cmd_render(args) -> int:
    from .render import render_deck
    from .run import check_runnable
    from .specimen import load_packing
    from .store import Store

    study = load_study(args.study, args.overrides)
    check_runnable(study)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise StudyError("-o", str(out), "exists and is not a folder")
    packing = load_packing(study.specimen, Store().root)
    render_deck(study, packing, out)
    print(f"wrote {out / 'in.brazilian'} and {out / 'specimen.data'} "
          f"({packing.particles} particles, {len(packing.bonds)} bonds); "
          f"run with: cd {out} && lmp -in in.brazilian")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pycal", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run one Brazilian test at the study's microparameters")
    p.add_argument("study")
    _add_set(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON (last line)")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("render", help="write a deck runnable with `lmp -in in.brazilian`")
    p.add_argument("study")
    _add_set(p)
    p.add_argument("-o", "--output", required=True, help="folder to write the deck into")
    p.set_defaults(func=cmd_render)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except StudyError as exc:
        print(f"pycal: {exc}", file=sys.stderr)
        return 2
    except LammpsUnavailable as exc:
        print(f"pycal: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
