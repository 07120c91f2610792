"""The `pycal` command line. Exit codes: 0 done, 1 a run or step failed, 2 bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .figures import num
from .lammps_env import LammpsUnavailable
from .study import PARAMETERS, StudyError, load_study, shown_parameters


def _add_set(p):
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                   help="override a microparameter (E_c=7.5) or any other scalar field of "
                        "the study by its dotted path (loading.strip.width_mm=35, "
                        "target.peak_load_kN=20, calibration.tolerance_percent=5)")


def _print_json(obj) -> None:
    print(json.dumps(obj, sort_keys=True, default=str))


def _peak_text(result: dict) -> str:
    """A run's (or an ensemble mean's) figures at the peak, in its scene's words."""
    from .scene import SCENES

    if result.get("peak_load_kN") is None:
        return "no peak"
    return SCENES[result.get("scene") or "brazilian"].peak_text(result)


def _print_result(name: str, result: dict) -> None:
    where = _peak_text(result)
    print(f"{name}: status {result['status']}, {where}, {result['steps']} steps, "
          f"{result['wall_s']:.1f} s{' (stored)' if result.get('cached') else ''}")
    if result.get("quasi_static") is False:
        print(f"warning: not quasi-static at the peak (platen imbalance "
              f"{result['imbalance_at_peak']:.1%}, kinetic/work "
              f"{result['kinetic_to_work_at_peak']:.2%}): lower loading.platen_speed_m_s")
    if result.get("valid") is False and result["status"] == "ok":
        print(f"warning: not a valid {result.get('scene', 'brazilian')} test: "
              f"{result['invalid_reason']}")
    if result["reason"]:
        print(result["reason"], file=sys.stderr)


def cmd_run(args) -> int:
    # the study first: a bad file is refused before LAMMPS, scipy and jinja2 are imported
    study = load_study(args.study, args.overrides)
    from .ensemble import run_ensemble
    from .run import check_runnable
    from .store import Store

    if study.tests:
        return _run_tests(study, args)
    check_runnable(study)       # refused here (exit 2), not as a failed member in the pool
    result = run_ensemble(study, Store(), workers=args.workers, scheduler=args.scheduler,
                          progress=False)
    if study.specimen.ensemble == 1 and result.get("run_dir"):
        from .report import plot_run_curve
        from .scene import scene_of
        result["curve_png"] = str(plot_run_curve(result["run_dir"],
                                                 *scene_of(study).reading(study)))
    if not args.json:
        if study.specimen.ensemble == 1:
            _print_result(study.name, result)
            print(f"run folder: {result['run_dir']}" + (f" (plot: {result['curve_png']})"
                                                         if result.get("curve_png") else "")
                  if result.get("run_dir") else
                  f"run folder: none (a {result['status']} run is not stored; it runs again)")
        else:
            _print_ensemble(study, result)
    else:
        _print_json(result)
    if result["status"] != "ok" and not args.json:
        print(f"pycal: the run ended {result['status']}", file=sys.stderr)
    return 0 if result["status"] == "ok" else 1


def _print_ensemble(study, result: dict) -> None:
    for m in result["members"]:
        print(f"  seed {m['seed']}: {m['status']}, {_peak_text({**m, 'scene': study.scene})}"
              + ("" if m["valid"] else f" (invalid: {m['invalid_reason']})")
              + f"  {m['run_dir']}")
    from .scene import scene_of

    figures = scene_of(study).ensemble_text(result)
    print(f"{study.name}: ensemble of {result['ensemble']}, status {result['status']}: "
          f"{figures}; {result['valid_fraction']:.0%} valid; {result['wall_s']:.1f} s")
    invalid = [m for m in result["members"] if m["valid"] is not True]
    if invalid:
        print(f"warning: {len(invalid)} of {result['ensemble']} packing(s) are not valid "
              f"tests (seeds {', '.join(str(m['seed']) for m in invalid)})")
    if result["reason"]:
        print(result["reason"], file=sys.stderr)


def _run_tests(study, args) -> int:
    """`pycal run` on a study with tests: every test at the initial values, in one pool."""
    from . import joint
    from .store import Store

    joint.check_tests(study)
    result = joint.run_points(study, [study.initial.as_dict()], Store(), workers=args.workers,
                              scheduler=args.scheduler, progress=False)[0]
    if args.json:
        _print_json(result)
    else:
        for name, test in study.tests:
            _print_ensemble(test, result["tests"][name])
    if result["status"] != "ok" and not args.json:
        print(f"pycal: the run ended {result['status']}", file=sys.stderr)
    return 0 if result["status"] == "ok" else 1


def _single_test(study, command: str):
    """sweep, fit, optimize and bench take one test's study (the paper's tables are of one)."""
    if study.tests:
        raise StudyError(study.path, "tests", f"pycal {command} takes a single-test study; a "
                         "study with tests: runs with pycal run and pycal calibrate")
    return study


def cmd_render(args) -> int:
    study = load_study(args.study, args.overrides)
    from .lammps_env import lmp_command
    from .render import BONDS_NAME, DATA_NAME
    from .run import check_runnable
    from .scene import scene_of
    from .specimen import load_packing
    from .store import Store

    check_runnable(study)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise StudyError("-o", str(out), "exists and is not a folder")
    # a study with tests: one folder per test, OUT/TEST
    for name, test in study.named_tests():
        folder = out if name is None else out / name
        check_runnable(test)
        packing = load_packing(test.specimen, Store().root)
        scene = scene_of(test)
        scene.render(test, packing, folder)
        print(f"wrote {folder / scene.deck_name}, {folder / DATA_NAME} and "
              f"{folder / BONDS_NAME} ({packing.particles} particles, {len(packing.bonds)} "
              f"bonds); run with: cd {folder} && {lmp_command()} -in {scene.deck_name}")
    return 0


def _sweep_table(study, store) -> Path:
    from .sweep import sweep_folder
    return sweep_folder(study, store, study.initial.as_dict(), study.steps) / "sweep.csv"


def cmd_sweep(args) -> int:
    study = _single_test(load_study(args.study, args.overrides), "sweep")
    from .store import Store
    from .sweep import sweep

    if not study.swept():
        raise StudyError(study.path, "steps", "no parameter to sweep: give steps")
    path, rows = sweep(study, Store(), workers=args.workers, scheduler=args.scheduler)
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"sweep of {len(rows)} runs ({len(failed)} not ok) -> {path}")
    for r in failed:
        print(f"  {r['status']}: {', '.join(f'{p}={r[p]:g}' for p in shown_parameters(r))}")
    return 0


def _fit_for(study, results: str | None):
    from .fit import fit_table, read_results_csv
    from .store import Store

    if results:
        path = Path(results)
    else:
        path = _sweep_table(study, Store())
        if not path.exists():
            raise StudyError(study.path, "steps", f"no sweep table at {path}: run `pycal sweep "
                                                  f"{study.path}` first, or pass --results CSV")
    rows = read_results_csv(path)
    members = path.parent / "members.csv"
    if not results and members.exists():
        # pycal's own sweep: each packing's runs too, so that a slope's se is that of the
        # packings' own slopes (the same seeds at every point), as a calibration has it
        by_point = {_point(r): r.get("members") for r in read_results_csv(members)}
        rows = [{**r, "members": by_point.get(_point(r))} for r in rows]
    # the rule calibrate applies to this design: the cheap design's three points leave R^2
    # one degree of freedom, so its slopes count by |t| (fit.T_MIN), as in a calibration
    fit = fit_table(rows, study.initial.as_dict(), study.swept(),
                    study.calibration.r2_threshold, source=str(path),
                    rule="t" if study.calibration.design == "cheap" else "r2")
    return fit, path


def _point(row: dict) -> tuple:
    return tuple(row[p] for p in PARAMETERS)


def cmd_fit(args) -> int:
    study = _single_test(load_study(args.study), "fit")
    from .fit import write_fit

    fit, source = _fit_for(study, args.results)
    out = write_fit(fit, study.swept(), source.parent / "fit")
    if args.json:
        # the same object as fit.json, so `pycal optimize --fit` takes either
        _print_json({**fit.as_json(), "outputs": {k: str(v) for k, v in out.items()}})
    else:
        print((out["markdown"]).read_text())
        print(f"tables and plots: {out['markdown']}, {out['json']}, {out['plot']}")
    return 0


def cmd_optimize(args) -> int:
    study = _single_test(load_study(args.study), "optimize")
    from .fit import load_fit_json
    from .optimize import LinearModel, estimate_markdown, solve

    if study.target is None:
        raise StudyError(study.path, "target", "missing: optimize needs target.peak_load_kN "
                                               "and target.peak_displacement_mm")
    if args.fit:
        fit = load_fit_json(args.fit)
        given = Path(args.fit).resolve()     # /dev/stdin resolves to what it reads
        # beside a fit file; a fit given as text, on stdin or from a device goes to the store
        where = (given.parent if not args.fit.lstrip().startswith("{") and args.fit != "-"
                 and given.is_file() and given.parent != Path("/dev")
                 else _estimate_folder(fit, study))
    else:
        fit, source = _fit_for(study, None)
        where = source.parent
    model = LinearModel(fit.intercepts, fit.coefficients)
    target = {"peak_load_kN": study.target.peak_load_kN,
              "peak_displacement_mm": study.target.peak_displacement_mm}
    x0 = study.initial.as_dict()
    est = solve(model, x0, study.steps, study.free(), study.fixed, study.constraints, target,
                study.calibration.objective, source=str(study.path))
    if not est.reachable:
        raise StudyError(study.path, "target", "out of reach of the fitted model within "
                         "X0 +- 2 dX and the constraints: the closest it gets is "
                         f"{est.predicted['peak_load_kN']:.4g} kN, "
                         f"{est.predicted['peak_displacement_mm']:.4g} mm (widen steps, or run "
                         "`pycal calibrate`, which moves X0 first)")
    out = where / "estimate"
    out.mkdir(parents=True, exist_ok=True)
    (out / "estimate.md").write_text(estimate_markdown(est, x0, study.free()))
    (out / "estimate.json").write_text(json.dumps(est.as_json(), indent=2, sort_keys=True))
    if args.json:
        _print_json({**est.as_json(), "outputs": str(out)})
    else:
        print(estimate_markdown(est, x0, study.free()))
        print(f"tables: {out / 'estimate.md'}, {out / 'estimate.json'}")
    return 0


def _estimate_folder(fit, study) -> Path:
    """Where an estimate from a fit that is no file goes: the store, by the study's name and
    the fit's hash."""
    from .store import Store, state_hash

    return Store().root / "estimates" / f"{study.name}-{state_hash(fit.as_json())[:10]}"


def cmd_init(args) -> int:
    """Write a commented study for the user's tests (starter.py)."""
    from .starter import write_study

    if args.small and args.compression:
        raise StudyError(args.study, "--small", "writes the small twin alone: give --small or "
                                                "--compression")
    path = write_study(Path(args.study), args.name, args.compression, args.force, args.small)
    if args.small:
        print(f"wrote {path}: a small twin with a known truth (E_c 8, sigma_c 27), to try: "
              f"`pycal calibrate {path}`")
    else:
        print(f"wrote {path}: replace the values marked 'your lab', then `pycal check {path}`")
    return 0


def cmd_export(args) -> int:
    """The calibrated material as plain LAMMPS input (export.py)."""
    from .export import export

    paths = export(Path(args.calibration), Path(args.output), args.force)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def cmd_specimen(args) -> int:
    """A bonded packing of the user's outline at the calibration's rules (export.py)."""
    from .export import read_polygon, write_specimen

    outline = ({"disc": args.disc} if args.disc else
               {"polygon": read_polygon(Path(args.polygon))} if args.polygon else
               {"rectangle": tuple(args.rectangle)})
    if args.notch:
        if not args.rectangle:
            raise StudyError("--notch", "notch", "a notch needs --rectangle (a beam)")
        outline["notch"] = tuple(args.notch)
    outline["thickness"] = args.thickness_mm
    outline["radii"] = tuple(args.radii) if args.radii else None
    paths, warning = write_specimen(Path(args.calibration), Path(args.output), outline,
                                    args.seed, args.force)
    print("wrote " + ", ".join(str(p) for p in paths))
    if warning:
        print(f"pycal: warning: {warning}", file=sys.stderr)
    return 0


def cmd_check(args) -> int:
    """Validate everything `calibrate` needs (exit 2 on the first fault), then print the runs
    it plans and the time they should take on this machine (plan.py)."""
    import os

    from . import joint, plan
    from .calibrate import Calibration
    from .store import Store

    study = load_study(args.study, args.overrides)
    store = Store()
    Calibration(study, store, progress=False).lab.close()     # its pre-run checks
    targets = joint.targets(study)[0]
    free = study.free()
    print(f"{study.name} ({args.study}): valid; {len(free)} free parameters "
          f"({', '.join(free)}) against {len(targets)} targets ({', '.join(targets)})")
    stages = plan.stages(study)
    print("planned LAMMPS runs, fewest-most (the most: no stop comes early):")
    for s in stages:
        few, most = s.runs
        print(f"  {s.name:<13} {few:>4}-{most:<5} {s.what}")
    few = sum(s.runs[0] for s in stages)
    most = sum(s.runs[1] for s in stages)
    print(f"  {'total':<13} {few:>4}-{most}")
    if args.no_time:
        return 0
    workers = args.workers or os.cpu_count() or 1
    first = plan.time_first_runs(study, store)
    print("one run at X0 on its first packing, on this machine: " + ", ".join(
        f"{name or study.name} {wall:.1f} s" for name, wall in first.items())
        + " (stored: calibrate reads the fitted tests' back)")
    lo, hi = plan.expected_seconds(stages, first, workers)
    span = (f"{lo:.0f}-{hi:.0f} s" if hi < 120 else f"{lo / 60:.1f}-{hi / 60:.1f} minutes")
    print(f"expected: {span} of runs on {workers} workers, at X0's wall a run (runs near the "
          "target take other step counts: a guide, not a promise)")
    return 0


def cmd_calibrate(args) -> int:
    study = load_study(args.study, args.overrides)
    from .calibrate import Calibration, CalibrationStopped, calibration_key, runs_text
    from .ensemble import mean_label
    from .report import ESTIMATE_NAME, compliance_text, write_report, write_stopped
    from .store import Store, state_hash

    store = Store()
    cal = Calibration(study, store, workers=args.workers, scheduler=args.scheduler,
                      progress=not args.json)
    key = calibration_key(study)
    if args.iterations is not None:       # the folder of a run with --iterations is its own
        key = state_hash({"calibration": key, "iterations": args.iterations})
    folder = store.root / "calibrations" / f"{study.name}-{key[:10]}"
    try:
        outcome = cal.run(args.iterations)
    except CalibrationStopped as exc:
        # a valid study whose target this model cannot reach: exit 1, what was run kept
        report = write_stopped(cal.outcome(), str(exc), folder)
        if args.json:
            _print_json({"converged": False, "stopped": str(exc), "runs": cal.lab.runs,
                         "report": str(report)})
        print(f"pycal: {exc} (report: {report})", file=sys.stderr)
        return 1
    summary = outcome.summary
    summary["report"] = str(folder / "report.md")
    summary["calibration_key"] = calibration_key(study)   # what `pycal predict` matches
    # what `pycal export` reloads, and checks against that key
    summary["study"], summary["overrides"] = str(Path(study.path).resolve()), args.overrides
    plotted = ()
    if study.predictions:
        # after the held-out check, at the estimate: never fitted (predict.py)
        summary["predictions"], plotted = _predictions(study, store, summary, folder, args)
    # report.md, and summary.json once
    report = write_report(outcome, folder, plotted)
    if args.json:
        _print_json(summary)
    else:
        e, v, h = summary["error_percent"], summary["verified"], summary["holdout"]
        n = summary["packings"]["verified"]           # the verification's own count
        if summary["validity_warning"]:
            print(f"warning: {summary['validity_warning']}")
        print(f"{study.name}: estimate " + ", ".join(
            f"{p}={val:.4g}" + (f" [{iv[0]:.4g}, {iv[1]:.4g}]" if (iv := summary["interval"].get(
                p)) else " (not identified)" if not summary["identified"].get(p, True) else "")
            for p, val in summary["estimate"].items()
            if p in shown_parameters(summary["estimate"], summary["interval"])))
        mean_of = mean_label(n, summary["packings"]["verified_counted"])
        spread = (f"({mean_of}) {num(v['peak_load_kN'])} +- {num(v['peak_load_se_kN'])}"
                  f" kN at {num(v['peak_displacement_mm'])} +- "
                  f"{num(v['peak_displacement_se_mm'])} mm" if n > 1 else
                  f"(one packing) {num(v['peak_load_kN'])} kN at "
                  f"{num(v['peak_displacement_mm'])} mm")
        print(f"verified {spread}; errors load {e['load']:.2f} %, "
              f"displacement {e['displacement']:.2f} %; {runs_text(summary)}, "
              f"{summary['iterations']} iterations, {summary['wall_s']:.0f} s")
        held_counted, held_n = summary["packings"]["holdout_counted"], len(h["seeds"] or [])
        print(f"held out (seeds {', '.join(map(str, h['seeds'] or []))}"
              + ("" if held_counted == held_n else f"; the {held_counted} valid tests") + "): "
              f"{num(h['peak_load_kN'])} +- {num(h['peak_load_se_kN'])} kN at "
              f"{num(h['peak_displacement_mm'])} +- {num(h['peak_displacement_se_mm'])} mm; "
              f"errors load {h['error_percent']['load']:.1f} %, displacement "
              f"{h['error_percent']['displacement']:.1f} %: {_verdict_words(h['verdict'])}")
        if not study.tests:
            print("95 % interval of the held-out mean: " + "; ".join(
                _check_text(name, h["checks"].get(key), unit) for name, key, unit in
                zip(("load", "displacement"), summary["responses"], ("kN", "mm"), strict=True)))
        if (c := summary["compliance"])["mode"] == "fit":
            print("machine compliance, fitted to the crosshead's displacement: "
                  + compliance_text(c))
        hw, packs = summary["half_width_percent"], summary["packings"]
        print(f"95 % half-width of the mean load: verified +-{hw['verified']:.1f} % "
              f"({packs['verified']} packings), held out +-{hw['holdout']:.1f} % "
              f"({packs['holdout']} packings)")
        members = v.get("members") or [v]
        print(f"valid tests: {_valid_counts(members)} verified, "
              f"{_valid_counts(h.get('members') or [])} held out")
        print("valid fraction, both ensembles (95 % interval): "
              + _valid_fractions([*members, *(h.get("members") or [])]))
        if study.tests:
            for name, test in summary["tests"].items():
                print(f"{name} ({test['scene']}): " + "; ".join(
                    f"{q} target {num(r['target'])}, verified {num(r['verified'])} +- "
                    f"{num(r['verified_se'])}, held out {num(r['holdout'])} +- "
                    f"{num(r['holdout_se'])} "
                    f"({_interval_text(r['holdout_check']) + ', ' if r['holdout_check'] else ''}"
                    f"{r['verdict']})"
                    for q, r in test["quantities"].items()))
        for text in summary["pinning"]["needs"].values():
            print(f"not identified: {text}")
        bad = [m for m in members if m.get("valid") is False]
        if bad and not summary["validity_warning"]:
            print(f"note: {len(bad)} of {len(members)} packing(s) at the estimate are not "
                  f"valid tests (first: {bad[0].get('invalid_reason')}); see the report")
        _print_predictions(summary)
        print(f"report: {report}")
        print(f"estimate, as a study's initial: section: {report.parent / ESTIMATE_NAME}")
    if study.calibration.require_valid and summary["validity_warning"]:
        print("pycal: calibration.require_valid is set and the estimate is not a calibration "
              "of valid tests", file=sys.stderr)
        return 1
    return 0 if summary["converged"] else 1


def _verdict_words(word: str) -> str:
    """A held-out check's verdict (verdict.py) as the CLI says it."""
    return {"consistent": "consistent with the target",
            "not consistent": "NOT consistent with the target",
            "not known": "not known (the interval is wider than calibration.verdict_percent)"
            }[word]


def _interval_text(check: dict) -> str:
    return f"[{num(check['interval'][0])}, {num(check['interval'][1])}]"


def _check_text(name: str, check: dict | None, unit: str) -> str:
    """'load [25.1, 29.4] kN (held out +- 0.64, estimate +- 0.97)': the interval of a held-out
    mean and the se of each of its parts."""
    if check is None:
        return f"{name}: none (no scatter measured)"
    parts = ", ".join(f"{k} +- {num(v)}" for k, v in check["parts_se"].items())
    return f"{name} {_interval_text(check)} {unit} ({parts})"


def _per_test(members: list[dict], text) -> str:
    """`text(valid, packings)` for each test's packings among `members` (named in a study with
    tests), joined; '-' for none."""
    out = []
    for t in dict.fromkeys(m.get("test") for m in members):
        mine = [m for m in members if m.get("test") == t]
        out.append((f"{t} " if t is not None else "")
                   + text(sum(m.get("valid") is True for m in mine), len(mine)))
    return ", ".join(out) or "-"


def _valid_counts(members: list[dict]) -> str:
    """'7 of 8', or per test in a study with tests: 'splitting 7 of 8, compression 8 of 8'."""
    return _per_test(members, lambda k, n: f"{k} of {n}")


def _valid_fractions(members: list[dict]) -> str:
    """'0.88 [0.76, 0.94]' of the pooled packings (per test in a study with tests): every one
    ran at the estimate, so verified and held out are one sample of the valid fraction."""
    from .validity import fraction_interval

    def text(k: int, n: int) -> str:
        lo, hi = fraction_interval(k, n)
        return f"{k / n:.2f} [{lo:.2f}, {hi:.2f}]"

    return _per_test(members, text)


def _add_to_summary_json(folder: Path, keys: dict) -> None:
    path = folder / "summary.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), **keys}, indent=2,
                               sort_keys=True, default=str))


def _predictions(study, store, summary: dict, folder: Path, args) -> tuple[dict, tuple]:
    """The study's predictions at the summary's estimate, and the names of those whose curves
    were plotted into the folder (prediction-NAME.png)."""
    from .predict import run_predictions
    from .report import plot_prediction

    predictions = run_predictions(study, store, summary, workers=args.workers,
                                  scheduler=args.scheduler)
    folder.mkdir(parents=True, exist_ok=True)
    return predictions, tuple(name for name, p in predictions.items()
                              if plot_prediction(name, p, folder / f"prediction-{name}.png"))


def _predict_into(study, store, summary: dict, folder: Path, args) -> dict:
    """`pycal predict`: the study's predictions at a finished calibration's estimate, their
    section put into its report.md (the callers print their lines)."""
    from .predict import predictions_markdown

    predictions, plotted = _predictions(study, store, summary, folder, args)
    report = folder / "report.md"
    text = report.read_text().split("\n## Predictions\n")[0]     # a second predict replaces it
    report.write_text(text.rstrip("\n") + "\n\n" + predictions_markdown(predictions, plotted))
    return predictions


def _print_predictions(summary: dict) -> None:
    from .predict import prediction_lines

    for line in prediction_lines(summary.get("predictions") or {}):
        print(line)


def cmd_predict(args) -> int:
    """`pycal predict CALIBRATION_DIR STUDY`: the study's predictions at a finished
    calibration's estimate, without calibrating again."""
    study = load_study(args.study)
    from .calibrate import calibration_key
    from .export import calibration_summary
    from .store import Store

    folder = Path(args.calibration)
    path = folder / "summary.json"
    summary = calibration_summary(folder)
    if summary.get("calibration_key") != calibration_key(study):
        raise StudyError(str(folder), "calibration_key", f"this calibration is not of "
                         f"{args.study} (another study, target, steps or calibration section; "
                         "its predictions may differ)")
    if not study.predictions:
        raise StudyError(study.path, "predict", "missing: the study has nothing to predict")
    for key in ("estimate", "covariance", "covariance_parts", "pinned", "slope_steps"):
        if key not in summary:
            raise StudyError(str(path), key, "missing: calibrate again with this pycal")
    summary["predictions"] = _predict_into(study, Store(), summary, folder, args)
    _add_to_summary_json(folder, {"predictions": summary["predictions"]})
    if args.json:
        _print_json({"predictions": summary["predictions"]})
    else:
        _print_predictions(summary)
        print(f"report: {folder / 'report.md'}")
    return 0


def cmd_schema(args) -> int:
    from .schema import reference_markdown, schema_text

    print(reference_markdown() if args.markdown else schema_text(), end="")
    return 0


def cmd_bench(args) -> int:
    study = _single_test(load_study(args.study, args.overrides), "bench")
    from .bench import bench
    from .store import Store

    folder = bench(study, Store(), quick=args.quick, workers=args.workers)
    print((folder / "bench.md").read_text())
    print(f"tables and plot: {folder / 'bench.md'}, {folder / 'bench.csv'}, "
          f"{folder / 'bench.png'}")
    return 0


def _count_arg(minimum: int):
    """An argparse type: a whole number of at least `minimum` (exit 2 otherwise)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value
    return parse


def _positive_arg(text: str) -> float:
    """An argparse type: a finite number above 0, in mm (exit 2 otherwise)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number above 0, got {text!r}")
    return value


def _add_calibration_folder(p, what: str) -> None:
    """The arguments of a command that reads a finished calibration: its folder, the output
    folder and --force."""
    p.add_argument("calibration", help="the calibration's folder (runs/calibrations/NAME-KEY)")
    p.add_argument("-o", "--output", required=True, help=f"folder to write {what} into")
    p.add_argument("--force", action="store_true",
                   help="use a calibration that did not converge (the files say so)")


def _add_scheduler(p) -> None:
    p.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    p.add_argument("--scheduler-timeout", type=float, default=10.0, metavar="S",
                   help="give up on an unreachable scheduler after S seconds (default 10)")


def _reach_scheduler(args) -> None:
    if getattr(args, "scheduler", None):
        from .execution import check_scheduler
        check_scheduler(args.scheduler, args.scheduler_timeout)


class _Parser(argparse.ArgumentParser):
    """Bad command-line input is one line on stderr and exit 2, like a bad study."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


STUDY_HELP = "the study file (YAML), or a folder holding study.yaml"
JSON_HELP = "print the result as one JSON line (last line)"


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="pycal", description=__doc__)
    parser.add_argument("--version", action="version", version=f"pycal {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run the study's test (or each of its tests) at its "
                                   "microparameters, on its ensemble of packings")
    p.add_argument("study", help=STUDY_HELP)
    _add_set(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON (last line)")
    p.add_argument("--workers", type=_count_arg(1), default=None,
                   help="parallel runs of an ensemble's packings (default: one per core)")
    _add_scheduler(p)
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("render", help="write the study's deck, runnable with `lmp -in DECK` "
                                      "(in.brazilian, in.compression, ...)")
    p.add_argument("study", help=STUDY_HELP)
    _add_set(p)
    p.add_argument("-o", "--output", required=True, help="folder to write the deck into")
    p.set_defaults(func=cmd_render)
    for name, func, text in (("sweep", cmd_sweep, "one-at-a-time sweep around X0"),
                             ("calibrate", cmd_calibrate, "jump, sweep, fit, estimate, verify, "
                                                          "iterate, report")):
        p = sub.add_parser(name, help=text)
        p.add_argument("study", help=STUDY_HELP)
        _add_set(p)
        p.add_argument("--workers", type=_count_arg(1), default=None,
                       help="local parallel runs (default: one per core)")
        _add_scheduler(p)
        if name == "calibrate":
            p.add_argument("--iterations", type=_count_arg(0), default=None,
                           help="iterations after the first estimate (default: study's)")
            p.add_argument("--json", action="store_true", help=JSON_HELP)
        p.set_defaults(func=func)
    p = sub.add_parser("init", help="write a commented study for your tests, to fill in")
    p.add_argument("study", help="the study file to write (e.g. mylab/study.yaml)")
    p.add_argument("--compression", action="store_true",
                   help="a splitting and a compression test of one mix (default: splitting)")
    p.add_argument("--small", action="store_true",
                   help="decks/quick's small twin instead, to try the pipeline in about a "
                        "minute")
    p.add_argument("--name", help="the study's name (default: the folder's or the file's)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=cmd_init)
    p = sub.add_parser("export", help="write a calibration's material as LAMMPS input to "
                                      "include in your own deck")
    _add_calibration_folder(p, "material.lmp")
    p.set_defaults(func=cmd_export)
    p = sub.add_parser("specimen", help="build a bonded packing of your outline at a "
                                        "calibration's radii, porosity and bonds")
    _add_calibration_folder(p, "the files")
    shape = p.add_mutually_exclusive_group(required=True)
    shape.add_argument("--disc", type=_positive_arg, metavar="D_MM", help="a disc of diameter D")
    shape.add_argument("--rectangle", type=_positive_arg, nargs=2, metavar=("W_MM", "H_MM"),
                       help="a rectangle W wide and H high")
    shape.add_argument("--polygon", metavar="FILE",
                       help="a polygon: a file of 'x y' vertex lines, mm")
    p.add_argument("--notch", type=_positive_arg, nargs=2, metavar=("DEPTH_MM", "WIDTH_MM"),
                   help="a notch sawn into the rectangle's bottom edge at mid-span")
    p.add_argument("--thickness-mm", type=_positive_arg, default=None,
                   help="the specimen's thickness (default: the calibration's)")
    p.add_argument("--radii", type=_positive_arg, nargs=2, metavar=("RMIN_MM", "RMAX_MM"),
                   help="other disc radii than the calibration's (it warns: a set holds at "
                        "its radii)")
    p.add_argument("--seed", type=_count_arg(1), default=1, help="the packing's seed")
    p.set_defaults(func=cmd_specimen)
    p = sub.add_parser("check", help="validate a study as calibrate will, and print the runs "
                                     "it plans and the time they should take here")
    p.add_argument("study", help="the study file (YAML)")
    _add_set(p)
    p.add_argument("--workers", type=_count_arg(1), default=None,
                   help="the workers the time is shared over (default: one per core)")
    p.add_argument("--no-time", action="store_true",
                   help="plan only: run nothing (the time needs one run of each test)")
    p.set_defaults(func=cmd_check)
    p = sub.add_parser("bench", help="wall time against peak error for the numerical knobs")
    p.add_argument("study", help=STUDY_HELP)
    _add_set(p)
    p.add_argument("--quick", action="store_true",
                   help="a reduced grid of knobs and a cheaper reference, on any study "
                        "(the small disc: about half a minute)")
    p.add_argument("--workers", type=_count_arg(1), default=None,
                   help="local parallel runs (default: one per core)")
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("fit", help="linear response coefficients from a sweep table")
    p.add_argument("study", help=STUDY_HELP)
    p.add_argument("--results", help="a results CSV from any simulator (same columns)")
    p.add_argument("--json", action="store_true", help=JSON_HELP)
    p.set_defaults(func=cmd_fit)
    p = sub.add_parser("optimize", help="constrained estimate from the fitted responses")
    p.add_argument("study", help=STUDY_HELP)
    p.add_argument("--fit", help="a fit.json to optimise on (no LAMMPS needed); '-' reads it "
                                 "from stdin, and `pycal fit --json`'s line is taken as it is")
    p.add_argument("--json", action="store_true", help=JSON_HELP)
    p.set_defaults(func=cmd_optimize)
    p = sub.add_parser("predict", help="a study's predictions at a finished calibration's "
                                       "estimate")
    p.add_argument("calibration", help="the calibration's folder (runs/calibrations/NAME-KEY)")
    p.add_argument("study", help=STUDY_HELP)
    p.add_argument("--workers", type=_count_arg(1), default=None,
                   help="local parallel runs (default: one per core)")
    _add_scheduler(p)
    p.add_argument("--json", action="store_true", help=JSON_HELP)
    p.set_defaults(func=cmd_predict)
    p = sub.add_parser("schema", help="the study file's JSON Schema (or its reference page)")
    p.add_argument("--markdown", action="store_true",
                   help="the reference page (docs/study-file.md) instead of the JSON Schema")
    p.set_defaults(func=cmd_schema)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        _reach_scheduler(args)
        return args.func(args)
    except StudyError as exc:
        print(f"pycal: {exc}", file=sys.stderr)
        return 2
    except LammpsUnavailable as exc:
        print(f"pycal: {exc}", file=sys.stderr)
        return 1
    except RuntimeError as exc:       # a step that could not go on (a failed run, no fit)
        print(f"pycal: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
