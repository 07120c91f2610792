"""The calibration report: report.md with its PNGs in one folder under runs/calibrations/."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .brazilian import DISPLACEMENT_LABEL, load_displacement, reading
from .calibrate import runs_text
from .ensemble import mean_label, valid_count
from .figures import num
from .fit import fit_markdown, plot_fit
from .optimize import misfit
from .predict import predictions_markdown
from .scene import SCENES
from .specimen import load_packing
from .study import PARAMETER_UNITS, PARAMETERS, shown_parameters


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def load_curve(run_dir: str | None) -> np.ndarray:
    if not run_dir or not (Path(run_dir) / "curve.csv").exists():
        return np.empty((0, 5))
    return np.loadtxt(Path(run_dir) / "curve.csv", delimiter=",", skiprows=1, ndmin=2)


def splitting_curve(run_dir: str | None, which: str, compliance_mm_per_kN: float = 0.0
                    ) -> np.ndarray:
    """A splitting run's (displacement mm, load kN) rows in the displacement `which` names
    (the platens' with the machine's compliance)."""
    return load_displacement(load_curve(run_dir), which, compliance_mm_per_kN)


def plot_run_curve(run_dir: str, which: str = "platens", compliance_mm_per_kN: float = 0.0
                   ) -> Path:
    """curve.png beside a run's curve.csv: load and the two platen loads against the
    displacement `which` names (a splitting run's target displacement; platens otherwise)."""
    plt = _plt()
    c = load_curve(run_dir)
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    if len(c):
        x = load_displacement(c, which, compliance_mm_per_kN)[:, 0]
        ax.plot(x, c[:, 2], color="0.6", lw=0.8, label="top platen")
        ax.plot(x, c[:, 3], color="0.8", lw=0.8, label="bottom platen")
        ax.plot(x, c[:, 1], "k", lw=1.5, label="load (mean)")
        p = int(np.argmax(c[:, 1]))
        ax.plot(x[p], c[p, 1], "r*", ms=12, label=f"peak {c[p, 1]:.4g} kN at {x[p]:.4g} mm")
    ax.set_xlabel(DISPLACEMENT_LABEL[which])
    ax.set_ylabel("load (kN)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = Path(run_dir) / "curve.png"
    tmp = out.with_name(".curve.png.tmp")
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    tmp.replace(out)          # a finished run folder never holds half a file
    return out


def curve_comparison(curve: np.ndarray, target_curve: tuple, at_mm: tuple) -> dict:
    """Curve R^2 against the target curve and relative load errors (%) at given displacements
    (the paper's Table 5), on the part of the target curve up to the simulated run's end.
    `curve` is (displacement, load) in the target's own displacement (`splitting_curve`)."""
    tgt = np.array(target_curve)
    if len(curve) < 2 or len(tgt) < 2:
        return {}
    inside = tgt[:, 0] <= curve[-1, 0]
    sim = np.interp(tgt[inside, 0], curve[:, 0], curve[:, 1])
    obs = tgt[inside, 1]
    ss_tot = float(np.sum((obs - obs.mean()) ** 2))
    r2 = 1 - float(np.sum((obs - sim) ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    errors = {}
    for d in at_mm:
        if d <= min(curve[-1, 0], tgt[-1, 0]):
            o = float(np.interp(d, tgt[:, 0], tgt[:, 1]))
            s = float(np.interp(d, curve[:, 0], curve[:, 1]))
            errors[f"{d:g}"] = abs(s - o) / abs(o) * 100 if o else float("nan")
    return {"curve_r2": r2, "relative_error_percent": errors}


def _plot_curves(out, path: Path) -> None:
    """All curves (left) and the same zoomed on the target (right); the best run bold."""
    plt = _plt()
    t = out.judge.main[1].target
    which, compliance = reading(out.judge.main[1])
    best = out.best
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for ax in axes:
        for n, step in enumerate(out.history):
            c = splitting_curve(step.result.get("run_dir"), which, compliance)
            if not len(c):
                continue
            colour, ls = {"initial": ("k", "-"), "jump": ("0.55", "--")}.get(
                step.kind, (f"C{n % 10}", "-"))
            ax.plot(c[:, 0], c[:, 1], color=colour, ls=ls,
                    lw=2.6 if step is best else 1.0,
                    label=f"{n}: {step.kind}{' (verified)' if step is best else ''}")
        if t.curve:
            tc = np.array(t.curve)
            ax.plot(tc[:, 0], tc[:, 1], "k:", lw=2, label="target curve")
        ax.plot([t.peak_displacement_mm], [t.peak_load_kN], "r*", ms=14, label="target peak")
        ax.set_xlabel(DISPLACEMENT_LABEL[which])
        ax.set_ylabel("load (kN)")
        ax.grid(alpha=0.3)
    axes[1].set_xlim(0, 1.4 * t.peak_displacement_mm)
    axes[1].set_ylim(0, 1.5 * t.peak_load_kN)
    axes[1].set_title("near the target", fontsize=9)
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_history(out, path: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    n = np.arange(len(out.history))
    labels = {"peak_load_kN": "peak load", "peak_displacement_mm": "displacement at peak"}
    for r in out.judge.responses:
        errors = [s.errors.get(r) for s in out.history]
        ax.semilogy(n, [np.nan if e is None else max(e, 1e-3) for e in errors], "o-",
                    label=labels.get(r, r))
    ax.axhline(out.study.calibration.tolerance_percent, color="k", ls=":", label="tolerance")
    ax.set_xticks(n, [s.kind for s in out.history], rotation=45, fontsize=7)
    ax.set_ylabel("error against target (%)")
    _finish(plt, fig, ax, path)


def _finish(plt, fig, ax, path: Path) -> None:
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_cracks(study, run_dir: str, path: Path, store_root: Path,
                title: str = "broken bonds of the verified run") -> dict:
    """Specimen discs with the broken bonds over them: tensile blue, shear red (Fig. 13)."""
    plt = _plt()
    from matplotlib.collections import EllipseCollection

    packing = load_packing(study.specimen, store_root)
    cracks = np.loadtxt(Path(run_dir) / "cracks.csv", delimiter=",", skiprows=1, ndmin=2)
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    d = 2e3 * packing.r_m
    ax.add_collection(EllipseCollection(d, d, np.zeros_like(d), offsets=packing.x_m * 1e3,
                                        units="x", offset_transform=ax.transData,
                                        facecolors="0.9", edgecolors="0.6", linewidths=0.3))
    counts = {"tensile": 0, "shear": 0}
    if cracks.size:
        for mode, colour, name in ((0, "tab:blue", "tensile"), (1, "tab:red", "shear")):
            sel = cracks[:, 3] == mode
            counts[name] = int(sel.sum())
            ax.plot(cracks[sel, 0], cracks[sel, 1], ".", color=colour, ms=5,
                    label=f"{name} ({counts[name]})")
    r = packing.disc_radius_m * 1e3
    if study.loading.platens == "jaws":
        from matplotlib.patches import Arc

        rj = study.loading.jaw_radius_ratio * packing.disc_radius_m
        span = np.degrees(np.arcsin(min(1.0, 0.45 * r / (rj * 1e3))))
        for yc, mid in zip(packing.jaw_centres_m(rj), (90.0, 270.0), strict=True):
            ax.add_patch(Arc((0.0, yc * 1e3), 2e3 * rj, 2e3 * rj, theta1=mid - span,
                             theta2=mid + span, color="k", lw=2))
    else:
        ax.axhline(packing.platen_top_m * 1e3, color="k", lw=2)
        ax.axhline(packing.platen_bottom_m * 1e3, color="k", lw=2)
    result = json.loads((Path(run_dir) / "result.json").read_text()) if (
        Path(run_dir) / "result.json").exists() else {}
    if result.get("initiation_y_mm") is not None:
        ax.plot(result["initiation_x_mm"], result["initiation_y_mm"], "*", color="orange",
                ms=16, mec="k", label="splitting crack started (valid test)" if result.get(
                    "valid") else "splitting crack started (invalid test)")
    ax.set_xlim(-1.1 * r, 1.1 * r)
    ax.set_ylim(-1.1 * r, 1.1 * r)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return counts


def band_members(result: dict, which: str, compliance_mm_per_kN: float = 0.0
                 ) -> list[tuple[np.ndarray, tuple[float, float]]]:
    """Each member's curve at the estimate in the displacement `which` names, with its peak
    (displacement, load) as the ensemble reports it: the band plots these, so each peak lies
    on its own curve."""
    out = []
    for m in result.get("members", []):
        c = splitting_curve(m.get("run_dir"), which, compliance_mm_per_kN)
        if len(c) and m.get("peak_load_kN") is not None:
            out.append((c, (m["peak_displacement_mm"], m["peak_load_kN"])))
    return out


def _plot_band(result: dict, target: dict, study, path: Path) -> None:
    """Every member's curve at the estimate, their mean and its +- 1 sd band, the target."""
    plt = _plt()
    which, compliance = reading(study)
    members = band_members(result, which, compliance)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    if members:
        grid = np.linspace(0, min(c[-1, 0] for c, _ in members), 200)   # while all still load
        loads = np.array([np.interp(grid, c[:, 0], c[:, 1]) for c, _ in members])
        for c, peak in members:
            ax.plot(c[:, 0], c[:, 1], color="0.7", lw=0.8)
            ax.plot(*peak, "o", color="0.5", ms=3)
        mean, sd = loads.mean(axis=0), loads.std(axis=0)
        ax.fill_between(grid, mean - sd, mean + sd, color="C0", alpha=0.25, label="mean +- 1 sd")
        ax.plot(grid, mean, color="C0", lw=2, label=f"mean of {len(members)} packings")
    ax.plot([target["peak_displacement_mm"]], [target["peak_load_kN"]], "r*", ms=14,
            label="target peak")
    ax.set_xlabel(DISPLACEMENT_LABEL[which])
    ax.set_ylabel("load (kN)")
    _finish(plt, fig, ax, path)




def prediction_members(prediction: dict, quantity: str) -> list[tuple[np.ndarray, float]]:
    """Each ok member's (reading mm, `quantity`) curve and its `quantity`: the load scaled by
    the run's own quantity over its peak load (a strength is the load over a section factor,
    w t for tension, 2 t d^2 / (3 l) for a beam), so its maximum is the value it reports."""
    column, _ = SCENES[prediction["scene"]].abscissa
    out = []
    for m in prediction.get("members") or []:
        path = Path(m.get("run_dir") or "") / "curve.csv"
        if m.get("status") != "ok" or not path.is_file():
            continue
        result = json.loads((path.parent / "result.json").read_text())
        value, peak = result.get(quantity), result.get("peak_load_kN")
        with open(path) as fh:
            header = fh.readline().strip().split(",")
        if value is None or not peak or column not in header:
            continue
        c = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        out.append((np.column_stack([c[:, header.index(column)],
                                     c[:, header.index("load_kN")] * value / peak]), value))
    return out


def plot_prediction(name: str, prediction: dict, path: Path) -> bool:
    """A prediction's ensemble at the estimate: every packing's curve in its first quantity's
    units, their mean +- 1 sd, the prediction's 95 % interval and the target. False (no file)
    when no packing gave a curve."""
    quantity, row = next(iter(prediction["quantities"].items()))
    members = prediction_members(prediction, quantity)
    if not members:
        return False
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    grid = np.linspace(0, min(c[-1, 0] for c, _ in members), 200)    # while all still load
    ys = np.array([np.interp(grid, c[:, 0], c[:, 1]) for c, _ in members])
    for c, value in members:
        ax.plot(c[:, 0], c[:, 1], color="0.7", lw=0.8)
        ax.plot(c[int(np.argmax(c[:, 1])), 0], value, "o", color="0.4", ms=3)
    mean, sd = ys.mean(axis=0), ys.std(axis=0)
    ax.fill_between(grid, mean - sd, mean + sd, color="C0", alpha=0.25, label="mean +- 1 sd")
    ax.plot(grid, mean, color="C0", lw=2, label=f"mean of {len(members)} packings")
    if row.get("interval"):
        ax.axhspan(*row["interval"], color="C1", alpha=0.15, label="95 % prediction interval")
    ax.axhline(row["target"], color="r", ls="--", label=f"target {row['target']:.4g}")
    _, label = SCENES[prediction["scene"]].abscissa
    ax.set_xlabel(label)
    ax.set_ylabel("load as " + quantity.replace("_MPa", " (MPa)").replace("_", " "))
    ax.set_title(f"{name} ({prediction['scene']}) at the estimate", fontsize=9)
    _finish(plt, fig, ax, path)
    return True


def se_against_n(result: dict) -> list[dict]:
    """Running mean of the first n members and the standard error an n-packing ensemble has
    (the full ensemble's sd / sqrt(n)), for n = 1 .. N."""
    peaks = [m["peak_load_kN"] for m in result.get("members", []) if m.get("peak_load_kN")]
    if len(peaks) < 2:
        return []
    sd = float(np.std(peaks, ddof=1))
    mean = float(np.mean(peaks))
    return [{"n": n, "running_mean_kN": float(np.mean(peaks[:n])),
             "se_kN": sd / np.sqrt(n), "se_percent": 100 * sd / np.sqrt(n) / mean}
            for n in range(1, len(peaks) + 1)]


def write_report(out, folder: Path, plotted: tuple = ()) -> Path:
    """report.md of a finished calibration, and its summary.json and history.json; with the
    summary's predictions (their curves `plotted` beside it), their section. It writes nothing
    into `summary`: what it measures itself (the curve match, the objective recomputed) goes
    into summary.json beside it. `out`: the calibration's outcome (calibrate.Outcome). One
    function per section below."""
    folder.mkdir(parents=True, exist_ok=True)
    summary, study = out.summary, out.study
    free = study.free()
    _plot_history(out, folder / "history.png")
    centre, steps, fit, rows, members = out.fits[0]
    plot_fit(fit, free, folder / "fit.png", members)
    (folder / "fit.json").write_text(json.dumps(fit.as_json(), indent=2, sort_keys=True))
    if out.judge.main is None:        # no splitting test: the tests' tables are the report
        return _write_tests_only(out, folder, fit, free, plotted)
    # the splitting test's own figures (its curves, crack map, ensemble band): in a study with
    # tests:, the first Brazilian test's
    main_result = out.best.result["tests"][out.judge.jump_test] if study.tests else out.best.result
    _plot_curves(out, folder / "curves.png")
    cracks = plot_cracks(out.judge.main[1], main_result["run_dir"], folder / "cracks.png",
                         out.store_root)
    figures = {}       # the report's own measurements, for summary.json
    lines = [*_result_lines(out, main_result), *_estimate_lines(summary),
             *_verified_lines(out, main_result, folder), *_jump_lines(out),
             *_fit_lines(fit, free), *_curve_match_lines(out, main_result, figures),
             *_cracks_lines(out, main_result, cracks), *_notes_lines(out)]
    return _finish_report(out, folder, lines, plotted, figures)


def _target_of(out) -> dict:
    """The splitting test's load and displacement targets, under the report's names."""
    load_key, disp_key = out.judge.load_keys
    return {"peak_load_kN": out.judge.target[load_key],
            "peak_displacement_mm": out.judge.target[disp_key]}


def _result_lines(out, main_result: dict) -> list[str]:
    """The title, the target, the held-out check and the result."""
    study, summary, best = out.study, out.summary, out.best
    load_key, disp_key = out.judge.load_keys
    target = _target_of(out)
    n = len(main_result.get("seeds") or [1])        # the verification's own packings
    hold = summary["holdout"]
    stopped = summary["stopped_by"]
    return [f"# Calibration of `{study.name}`", "",
            f"Target: peak load {target['peak_load_kN']:.4g} kN at "
            f"{target['peak_displacement_mm']:.4g} mm; objective "
            f"`{study.calibration.objective}`; tolerance "
            f"{study.calibration.tolerance_percent} %; ensemble of {n} packing(s) (seeds "
            f"{', '.join(map(str, best.result.get('seeds') or []))}).", "",
            f"**Held out** (seeds {', '.join(map(str, hold['seeds'] or []))}, never used in "
            f"the calibration): {num(hold['peak_load_kN'])} +- "
            f"{num(hold['peak_load_se_kN'])} kN at {num(hold['peak_displacement_mm'])} +- "
            f"{num(hold['peak_displacement_se_mm'])} mm, errors "
            f"{hold['error_percent']['load']:.1f} % (load) and "
            f"{hold['error_percent']['displacement']:.1f} % (displacement): "
            f"**{hold['verdict']}**. The held-out check is a prediction of the fitted tests on "
            "packings the calibration never saw and decided nothing by: its 95 % interval of "
            "the mean (Student's t on the Welch degrees of freedom of its parts) carries their "
            "scatter and the estimate's covariance through the fitted slopes; not known: "
            f"wider than {study.calibration.verdict_percent:g} % of the target "
            "(calibration.verdict_percent).", "",
            *(f"- {name}: {_check_cell(hold['checks'].get(key))}" for name, key in
              zip(("load", "displacement"), out.judge.load_keys, strict=True)), "",
            f"**Result:** {'converged' if summary['converged'] else 'NOT converged'}: "
            f"load error {summary['error_percent']['load']:.2f} %, displacement error "
            f"{summary['error_percent']['displacement']:.2f} % (of the {n}-packing mean; "
            f"bound held: load by the {stopped[load_key]}, displacement "
            f"by the {stopped[disp_key]}), after "
            f"{summary['iterations']} iteration(s) and {runs_text(summary)} "
            f"({summary['wall_s']:.0f} s wall).", ""]


def interval_cell(summary: dict, p: str) -> str:
    """Parameter `p`'s 95 % interval in a calibration's estimate, '[lo, hi]', or why it has
    none: fixed (never swept), not identified, or its ensemble measured no scatter."""
    iv = summary["interval"].get(p)
    if iv:
        return f"[{iv[0]:.4g}, {iv[1]:.4g}]"
    if p not in summary["interval"]:
        return "fixed"
    return "not identified" if not summary["identified"][p] else "no scatter measured"


def _estimate_lines(summary: dict) -> list[str]:
    """The estimate (the Table 4 analogue), what the data pins, the compliance, the tests'
    table and the stiffness a third target would add."""
    lines = ["## Estimate (the Table 4 analogue)", "",
             "| parameter | unit | initial X0 | after jump | estimate | 95 % interval |",
             "|---|---|---:|---:|---:|---|"]
    for p in shown_parameters(summary["estimate"], summary["interval"]):
        lines.append(f"| {p} | {PARAMETER_UNITS[p]} | {summary['jump']['from'][p]:.5g} | "
                     f"{summary['jump']['to'][p]:.5g} | {summary['estimate'][p]:.5g} | "
                     f"{interval_cell(summary, p)} |")
    lines += ["", "Singular values of the scaled response matrix: "
              f"{', '.join(f'{v:.3g}' for v in summary['singular_values'])}; the data pins "
              f"{'; '.join(summary['pinned_combinations']) or 'nothing'} (step units). "
              "Intervals propagate the ensemble's and the target's standard errors and the "
              "slopes' errors through the fitted model; a parameter outside the pinned "
              "directions has no interval.", ""]
    if summary["compliance"]["mode"] == "fit":
        lines += [f"**Machine compliance** (`calibration.compliance: fit`): "
                  f"{compliance_text(summary['compliance'])}. The crosshead's displacement at "
                  "the peak is the platens' travel plus C F, so the verified mean meets its "
                  "target by construction; the held-out packings, read with the same C, are "
                  "the check. The interval is the verified ensemble's scatter and the "
                  "target's; it does not carry the other parameters' uncertainty.", ""]
    lines += _pinning_lines(summary) + _tests_lines(summary)
    ws = summary.get("with_stiffness")
    if ws:
        pinned = [p for p, ok in ws["identified"].items() if ok]
        lines += [f"A third target, the initial stiffness ({ws['target_kN_per_mm']:.4g} kN/mm, "
                  f"from {ws['source']}), would add its row (slopes "
                  + ", ".join(f"{p} {v:.3g}" for p, v in ws["slopes"].items()) + " kN/mm per "
                  "unit): singular values "
                  + ", ".join(f"{v:.3g}" for v in ws["singular_values"])
                  + f"; identified: {', '.join(pinned) or 'none'}.", ""]
    return lines


def _verified_lines(out, main_result: dict, folder: Path) -> list[str]:
    """The verified ensemble against the target, and each packing of it (its band)."""
    summary, target = out.summary, _target_of(out)
    n = len(main_result.get("seeds") or [1])
    v = main_result
    lines = ["", "| | peak load (kN) | displacement at peak (mm) |", "|---|---:|---:|",
             f"| target | {target['peak_load_kN']:.4g} | {target['peak_displacement_mm']:.4g} |",
             f"| verified ({mean_label(n, summary['packings']['verified_counted'])} +- se) | "
             f"{num(v['peak_load_kN'])} +- "
             f"{num(v['peak_load_se_kN'])} | {num(v['peak_displacement_mm'])} +- "
             f"{num(v['peak_displacement_se_mm'])} |",
             f"| error (%) | {summary['error_percent']['load']:.2f} | "
             f"{summary['error_percent']['displacement']:.2f} |", ""]
    if n > 1:
        _plot_band(main_result, target, out.judge.main[1], folder / "band.png")
        lines += ["## The ensemble at the estimate", "",
                  "Each packing's curve (grey), the mean and +- 1 sd:", "",
                  "![band](band.png)", "",
                  "| packing seed | status | peak load (kN) | displacement (mm) | valid |",
                  "|---:|---|---:|---:|---|"]
        lines += [f"| {m['seed']} | {m['status']} | {num(m['peak_load_kN'])} | "
                  f"{num(m['peak_displacement_mm'])} | {m['valid']} |"
                  for m in main_result["members"]]
        lines += ["", "Standard error of the mean peak load against the number of packings "
                  "(the full ensemble's sd / sqrt(n)):", "",
                  "| n | running mean (kN) | se (kN) | se (%) |", "|---:|---:|---:|---:|"]
        lines += [f"| {r['n']} | {r['running_mean_kN']:.4g} | {r['se_kN']:.3g} | "
                  f"{r['se_percent']:.1f} |" for r in se_against_n(main_result)]
        lines.append("")
    return lines


def _jump_lines(out) -> list[str]:
    """The physics jump and every step measured."""
    load_key, disp_key = out.judge.load_keys
    jump_runs = sum(1 for s in out.history if s.kind == "jump")
    first = out.history[0].result
    lines = ["## The physics jump", "",
             f"The run at X0 peaked at {first['peak_load_kN']:.4g} kN, "
             f"{first['peak_displacement_mm']:.4g} mm. The jump (pycal/jump.py: "
             "the laws F ~ strength and d ~ strength / E_c, steps of at most 10x then 3x, a "
             "strength bracket bisected where the load stops following them) moved X0 to the "
             f"sweep centre above, its best run, in {jump_runs} run(s):", "",
             "| run | kind | E_c | sigma_c | tau_c | load (kN) | disp. (mm) | load err % | "
             "disp. err % | valid |", "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, s in enumerate(out.history):
        lines.append(f"| {n} | {s.kind} | {s.x['E_c']:.4g} | {s.x['sigma_c']:.4g} | "
                     f"{s.x['tau_c']:.4g} | {num(s.result.get('peak_load_kN'))} | "
                     f"{num(s.result.get('peak_displacement_mm'))} | "
                     f"{num(s.errors.get(load_key))} | {num(s.errors.get(disp_key))} | "
                     f"{_fraction(s.result)} |")
    return lines


def _fit_lines(fit, free) -> list[str]:
    """The response coefficients (the Table 3 analogue) and the plots."""
    return ["", "## Response coefficients around the sweep centre (the Table 3 analogue)", "",
            fit_markdown(fit, free), "![regression](fit.png)", "",
            "## Curves and history", "", "![curves](curves.png)", "",
            "![history](history.png)", ""]


def _curve_match_lines(out, main_result: dict, figures: dict) -> list[str]:
    """The lab curve's match (the Table 5 analogue), when the target has a curve; its figures
    go into `figures` (summary.json's "curve")."""
    study = out.study
    if not study.target.curve:
        return []
    how = reading(study)
    cmp_best = curve_comparison(splitting_curve(main_result["run_dir"], *how),
                                study.target.curve, study.target.error_displacements_mm)
    cmp_init = curve_comparison(splitting_curve(out.history[0].result["run_dir"], *how),
                                study.target.curve, study.target.error_displacements_mm)
    figures["curve"] = {"initial": cmp_init, "estimate": cmp_best}
    lines = ["## Curve match (the Table 5 analogue)", "",
             f"Curve R^2: initial {cmp_init.get('curve_r2', float('nan')):.3f}, estimate "
             f"{cmp_best.get('curve_r2', float('nan')):.3f}.", "",
             "| displacement (mm) | initial error % | estimate error % |", "|---:|---:|---:|"]
    for d in study.target.error_displacements_mm:
        k = f"{d:g}"
        lines.append(f"| {k} | {num(cmp_init.get('relative_error_percent', {}).get(k))} | "
                     f"{num(cmp_best.get('relative_error_percent', {}).get(k))} |")
    lines.append("")
    return lines


def _cracks_lines(out, main_result: dict, cracks: dict) -> list[str]:
    """The verified run's crack map and its validity."""
    r = main_result
    validity = ("a valid test: the splitting crack started "
                f"{r.get('initiation_offset_ratio') or 0:.2f} R from the centre and the disc "
                "split along the loaded diameter" if r.get("valid") else
                f"NOT a valid test: {r.get('invalid_reason')}")
    return ["## Crack map of the verified run", "",
            f"{cracks['tensile']} bonds broke in tension (tension plus bending dominated "
            f"their breaking sum), {cracks['shear']} in shear, by the end of the run (the "
            f"load {out.study.loading.drop_fraction:.0%} below its maximum); {validity}.",
            "", "![cracks](cracks.png)", "",
            f"Verified run folder: `{main_result['run_dir']}`", ""]


def _notes_lines(out) -> list[str]:
    """The calibration's notes, the sweep points left out, and the runs that were not valid."""
    summary = out.summary
    lines = []
    for note in summary.get("notes", []):
        lines += [f"Note: {note}.", ""]
    if summary.get("left_out_not_quasi_static"):
        lines += [f"{summary['left_out_not_quasi_static']} sweep point(s) were not quasi-static "
                  "and were left out of the fits.", ""]
    invalid = [(n, s) for n, s in enumerate(out.history) if s.result.get("valid") is False]
    if invalid:
        lines += ["## Runs that were not valid tests", "",
                  "| run | kind | peak load (kN) | why |", "|---:|---|---:|---|"]
        lines += [f"| {n} | {s.kind} | {num(s.result.get('peak_load_kN'))} | "
                  f"{s.result.get('invalid_reason')} |" for n, s in invalid]
        lines.append("")
    return lines


def _finish_report(out, folder: Path, lines: list[str], plotted: tuple,
                   figures: dict | None = None) -> Path:
    """report.md (with the predictions' section when the summary has predictions),
    summary.json (with the report's `figures` and the objective recomputed from the verified
    means) and history.json."""
    summary = out.summary
    if summary.get("predictions"):
        lines = [*lines, "", predictions_markdown(summary["predictions"], plotted)]
    (folder / "report.md").write_text("\n".join(lines))
    (folder / ESTIMATE_NAME).write_text(estimate_snippet(summary, out.study.name))
    summary = {**summary, **(figures or {}), "objective_check": misfit(
        {r: out.best.result[r] for r in out.judge.responses}, out.judge.target,
        out.study.calibration.objective)}
    (folder / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True,
                                                    default=str))
    with open(folder / "history.json", "w") as fh:
        json.dump([{"kind": s.kind, "x": s.x, "errors": s.errors,
                    "result": {k: s.result.get(k) for k in ("status", "peak_load_kN",
                                                             "peak_displacement_mm",
                                                             "valid_fraction", "run_dir")}}
                   for s in out.history], fh, indent=2)
    return folder / "report.md"


ESTIMATE_NAME = "estimate.yaml"      # the estimate as a study's initial: section


def estimate_snippet(summary: dict, name: str) -> str:
    """The estimate as a study's `initial:` section, ready to paste (each value to 6 digits,
    its unit and 95 % interval, or why it has none, as a comment)."""
    state = "converged" if summary["converged"] else "NOT converged"
    lines = [f"# pycal: the estimate of study {name} ({state}; calibration "
             f"{summary.get('calibration_key', '-')}), to paste into a study's initial:",
             "initial:"]
    for p in shown_parameters(summary["estimate"], summary["interval"]):
        why = ("95 % interval " if summary["interval"].get(p) else "") + interval_cell(summary, p)
        lines.append(f"  {p}: {summary['estimate'][p]:.6g}    # {PARAMETER_UNITS[p] or '-'}, "
                     f"{why}")
    if summary.get("compliance", {}).get("mode") == "fit":
        lines.append(f"# the fitted machine compliance, for the splitting test's loading: "
                     f"machine_compliance_mm_per_kN: {summary['compliance']['mm_per_kN']:.6g}")
    return "\n".join(lines) + "\n"


def compliance_text(compliance: dict) -> str:
    """'C = 0.0194 [0.0190, 0.0198] mm/kN' (a fitted compliance with its 95 % interval)."""
    iv = compliance.get("interval")
    return (f"C = {compliance['mm_per_kN']:.4g}"
            + (f" [{iv[0]:.4g}, {iv[1]:.4g}]" if iv else "") + " mm/kN")


def _pinning_lines(summary: dict) -> list[str]:
    """Which measured quantity pins which combination; what an unpinned parameter needs."""
    pin = summary.get("pinning") or {}
    lines = []
    if pin.get("directions"):
        lines += ["| pinned combination (step units) | singular value | pinned by (share) |",
                  "|---|---:|---|"]
        lines += [f"| {d['combination']} | {d['singular_value']:.3g} | "
                  + ", ".join(f"{q} ({v:.2f})" for q, v in d["pinned_by"].items()) + " |"
                  for d in pin["directions"]]
        lines.append("")
    lines += [f"- {text}" for text in pin.get("needs", {}).values()]
    return lines + ([""] if pin.get("needs") else [])


def _tests_lines(summary: dict) -> list[str]:
    """Per test and quantity: target, verified and held-out means, errors, consistency."""
    lines = ["## Every test's quantities", "",
             "| test | quantity | target +- se | verified +- se | error % | held out +- se | "
             "error % | 95 % interval of the held-out mean | verdict |",
             "|---|---|---:|---:|---:|---:|---:|---|---|"]
    for name, test in summary.get("tests", {}).items():
        for q, row in test["quantities"].items():
            lines.append(
                f"| {name} ({test['scene']}) | {q} | {num(row['target'])} +- "
                f"{num(row['target_se'])} | {num(row['verified'])} +- "
                f"{num(row['verified_se'])} | {num(row['verified_error_percent'])} | "
                f"{num(row['holdout'])} +- {num(row['holdout_se'])} | "
                f"{num(row['holdout_error_percent'])} | {_check_cell(row['holdout_check'])} "
                f"| {row['verdict']} |")
    return lines + [""]


def _check_cell(check: dict | None) -> str:
    """A held-out check's interval and the se of each of its parts (Judge.holdout_verdicts)."""
    if check is None:
        return "none (no scatter measured)"
    parts = ", ".join(f"{k} +- {num(v)}" for k, v in check["parts_se"].items())
    return (f"[{num(check['interval'][0])}, {num(check['interval'][1])}] ({parts}; "
            f"{check['dof']:.3g} degrees of freedom)")


def _write_tests_only(out, folder: Path, fit, free, plotted: tuple) -> Path:
    """The report of a calibration without a splitting test (compression targets alone)."""
    study, summary = out.study, out.summary
    lines = [f"# Calibration of `{study.name}`", "",
             f"**Result:** {'converged' if summary['converged'] else 'NOT converged'} after "
             f"{summary['iterations']} iteration(s) and {runs_text(summary)} "
             f"({summary['wall_s']:.0f} s wall).", "", "## Estimate", "",
             "| parameter | unit | estimate | 95 % interval |", "|---|---|---:|---|"]
    for p in shown_parameters(summary["estimate"], summary["interval"]):
        iv = summary["interval"].get(p)
        cell = (f"[{iv[0]:.4g}, {iv[1]:.4g}]" if iv else "fixed" if p not in summary["interval"]
                else "not identified")
        lines.append(f"| {p} | {PARAMETER_UNITS[p]} | {summary['estimate'][p]:.5g} | {cell} |")
    lines += ["", *_pinning_lines(summary), *_tests_lines(summary),
              "## Response coefficients", "", fit_markdown(fit, free), "![regression](fit.png)",
              "", "![history](history.png)", ""]
    return _finish_report(out, folder, lines, plotted)


def write_stopped(out, reason: str, folder: Path) -> Path:
    """The report of a calibration that stopped before its estimate: why, and every run it
    made (each in the store), so a user sees where the target led."""
    folder.mkdir(parents=True, exist_ok=True)
    load_key, disp_key = out.judge.load_keys
    lines = [f"# Calibration of {out.study.name}: stopped", "", reason, "",
             f"Target: {num(out.judge.target.get(load_key))} kN at "
             f"{num(out.judge.target.get(disp_key))} mm.",
             "", "| step | kind | " + " | ".join(PARAMETERS) +
             " | peak load (kN) | displacement (mm) | status | valid | run |",
             "|---:|---|" + "---:|" * len(PARAMETERS) + "---:|---:|---|---|---|"]
    for n, s in enumerate(out.history):
        r = s.result
        lines.append(f"| {n} | {s.kind} | " + " | ".join(num(s.x.get(p)) for p in PARAMETERS)
                     + f" | {num(r.get(load_key))} | {num(r.get(disp_key))} | "
                     f"{r.get('status', '-')} | {_fraction(r)} | {r.get('run_dir', '-')} |")
    (folder / "report.md").write_text("\n".join(lines) + "\n")
    (folder / "history.json").write_text(json.dumps(
        {"stopped": reason, "history": [{"kind": s.kind, "x": s.x, "errors": s.errors,
                                         "run_dir": s.result.get("run_dir"),
                                         "status": s.result.get("status")}
                                        for s in out.history]}, indent=2, default=str))
    return folder / "report.md"




def _fraction(result: dict) -> str:
    """A state point's valid tests as 'k/n' (its ensemble's valid fraction)."""
    n = len(result.get("seeds") or [1])
    f = result.get("valid_fraction")
    return "-" if f is None else f"{valid_count(f, n)}/{n}"
