"""Linear response coefficients from a one-at-a-time table (the paper's Table 3).

For each parameter, least-squares lines of peak load and of peak displacement against it, over
the rows where every other parameter sits at X0. Rows that are ensemble means carry standard
errors: the lines are then weighted by 1 / se^2, and each slope gets a standard error (from the
errors, scaled up by the scatter about the line when that is larger). A slope whose R^2 is below
the threshold is set to 0 (the paper's rule: the parameter is deemed to have no effect). The
constants follow the paper: a0 = F(X0) - sum a_i X0_i, b0 likewise. Pure functions of tables:
no LAMMPS needed, so a PFC or YADE user's sweep in the same columns fits the same way.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .ensemble import mean_se
from .study import PARAMETER_DEFAULTS, PARAMETERS, StudyError, unit_key

RESPONSES = ("peak_load_kN", "peak_displacement_mm")
RESPONSE_SE = {"peak_load_kN": "peak_load_se_kN", "peak_displacement_mm": "peak_displacement_se_mm"}
RESULT_COLUMNS = [*PARAMETERS, *RESPONSES]
# a table may leave out a microparameter with a default (beta: a PFC 3 or YADE sweep has none)
REQUIRED_COLUMNS = [c for c in RESULT_COLUMNS if c not in PARAMETER_DEFAULTS]


@dataclass(frozen=True)
class Fit:
    x0: dict
    coefficients: dict          # response -> parameter -> slope (0 where R^2 < threshold)
    slopes: dict                # response -> parameter -> slope as fitted
    r2: dict                    # response -> parameter -> R^2
    intercepts: dict            # response -> a0 / b0
    at_x0: dict                 # response -> value at X0
    threshold: float
    slope_se: dict = field(default_factory=dict)  # response -> parameter -> standard error
    at_x0_se: dict = field(default_factory=dict)  # response -> standard error at X0
    points: dict = field(default_factory=dict)   # parameter -> (x, F, d, se_F, se_d), for plots
    valid_fraction: dict = field(default_factory=dict)  # parameter -> [(x, valid fraction)]
    rule: str = "r2"            # how a slope was kept: "r2" (R^2 >= threshold) or "t" (2 se)

    @property
    def responses(self) -> tuple:
        """The fitted responses in order (peak load and displacement, or a joint study's)."""
        return tuple(self.coefficients)

    def as_json(self) -> dict:
        return {"coefficients": self.coefficients, "r2": self.r2, "intercepts": self.intercepts,
                "slopes_fitted": self.slopes, "slope_se": self.slope_se, "x0": self.x0,
                "at_x0": self.at_x0, "at_x0_se": self.at_x0_se, "r2_threshold": self.threshold,
                "rule": self.rule,
                "valid_fraction": {p: [list(v) for v in rows]
                                   for p, rows in self.valid_fraction.items()}}


def read_results_csv(path: Path) -> list[dict]:
    """A sweep table: columns E_c..tau_c, peak_load_kN, peak_displacement_mm, optional status
    (rows not `ok`, or with quasi_static False, are left out), optional standard errors
    (peak_load_se_kN, peak_displacement_se_mm) and an optional `seed` column: several
    packings' rows per state point, averaged here into the mean and its standard error (a
    state point with a member that is not ok is left out whole, so every mean is over the
    same seeds)."""
    path = Path(path)
    if not path.is_file():
        raise StudyError(path, "file", "does not exist")
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames or []
        missing = [c for c in REQUIRED_COLUMNS if c not in header]
        if missing:
            raise StudyError(path, missing[0],
                             f"missing column; need {','.join(REQUIRED_COLUMNS)}")
        defaults = {c: v for c, v in PARAMETER_DEFAULTS.items() if c not in header}
        extra = [c for c in ("seed", *RESPONSE_SE.values()) if c in header]
        rows = []
        for n, row in enumerate(reader, start=2):
            # a pycal table says whether a run was quasi-static: one that was not is no test
            ok = ("status" not in row or row["status"] in ("ok", None)) and \
                row.get("quasi_static") != "False"
            if not ok and "seed" not in header:
                continue
            parsed = {"ok": ok, **defaults}
            for c in (*(c for c in RESULT_COLUMNS if c not in defaults), *extra):
                if not ok and c in RESPONSES:
                    continue
                if row[c] == "" and c in PARAMETER_DEFAULTS:     # a column left empty
                    parsed[c] = PARAMETER_DEFAULTS[c]
                    continue
                try:
                    parsed[c] = float(row[c]) if (row[c] or c not in RESPONSE_SE.values()) \
                        else 0.0
                except (TypeError, ValueError):
                    raise StudyError(path, f"line {n}, column {c}",
                                     f"not a number: {row[c]!r}") from None
                if not math.isfinite(parsed[c]):
                    raise StudyError(path, f"line {n}, column {c}", "must be finite")
            if "valid_fraction" in header and "seed" not in header:   # pycal's sweep.csv
                try:
                    parsed["valid_fraction"] = _fraction(row["valid_fraction"])
                except ValueError:
                    raise StudyError(path, f"line {n}, column valid_fraction",
                                     f"not a number: {row['valid_fraction']!r}") from None
            rows.append(parsed)
    if "seed" in header:
        rows = _ensemble_means(rows)
    rows = [r for r in rows if r.pop("ok")]
    if not rows:
        raise StudyError(path, "rows", "no usable rows (status ok with numbers)")
    return rows


def _ensemble_means(rows: list[dict]) -> list[dict]:
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r[p] for p in PARAMETERS), []).append(r)
    out = []
    for key, members in groups.items():
        row = {**dict(zip(PARAMETERS, key, strict=True)), "ok": all(m["ok"] for m in members),
               "ensemble": len(members)}
        if row["ok"]:
            for resp in RESPONSES:
                row[resp], row[RESPONSE_SE[resp]] = mean_se(m[resp] for m in members)
            row["members"] = [{"seed": m["seed"], "status": "ok",
                               **{resp: m[resp] for resp in RESPONSES}} for m in members]
        out.append(row)
    return out


def _line(x: np.ndarray, y: np.ndarray, se: np.ndarray | None = None):
    """slope, intercept, R^2 and the slope's standard error; weighted by 1 / se^2 when every
    row has a standard error (ensemble means). A flat response has R^2 = 0."""
    weighted = se is not None and np.all(se > 0)
    w = 1.0 / se**2 if weighted else np.ones_like(y)
    xm, ym = np.average(x, weights=w), np.average(y, weights=w)
    sxx = float(np.sum(w * (x - xm) ** 2))
    slope = float(np.sum(w * (x - xm) * (y - ym)) / sxx)
    intercept = ym - slope * xm
    ss_tot = float(np.sum(w * (y - ym) ** 2))
    ss_res = float(np.sum(w * (y - (slope * x + intercept)) ** 2))
    dof = max(len(x) - 2, 1)
    # known errors: 1 / sum w (x - xm)^2, scaled up when the scatter about the line exceeds
    # them (a rough response); unweighted: the residual variance
    scale = max(1.0, ss_res / dof) if weighted else ss_res / dof
    slope_se = math.sqrt(scale / sxx)
    if ss_tot <= 1e-24 * max(1.0, float(np.mean(y**2))) * float(np.sum(w)):
        return 0.0, float(ym), 0.0, slope_se
    return slope, float(intercept), max(0.0, 1.0 - ss_res / ss_tot), slope_se


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def _line_rows(rows: list[dict], x0: dict, p: str) -> list[dict]:
    """The rows of parameter p's line: every other parameter at X0 (a microparameter a row or
    X0 leaves out, beta, at its default)."""
    return [row for row in rows if all(_close(_value(row, q), _value(x0, q))
                                       for q in PARAMETERS if q != p)]


def _value(x: dict, p: str) -> float:
    return x[p] if p in x else PARAMETER_DEFAULTS[p]


T_MIN = 2.0        # the cheap design's rule: a slope counts when |slope| >= 2 se (95 %)


def _member_value(member: dict, response: str):
    """A packing's value of a (stacked) response: `test.quantity` is that test's member."""
    test, _, quantity = response.rpartition(".")
    if member.get("status") != "ok" or (test and member.get("test") != test):
        return None
    return member.get(quantity)


def paired_slope_se(sel: list[dict], xs: np.ndarray, response: str) -> float | None:
    """The slope's standard error from the packings themselves: every seed that is ok at every
    point of the line gives its own slope, and the se is their sd / sqrt(n). With common seeds
    at every state point a packing's offset cancels in its slope, so this is far smaller than
    the error the means' own se imply (they treat the points as independent). None when fewer
    than two seeds have the whole line, or a row has no members (a table of means)."""
    per_seed: dict = {}
    for k, row in enumerate(sel):
        if not row.get("members"):
            return None
        for m in row["members"]:
            value = _member_value(m, response)
            if value is not None:
                per_seed.setdefault((m.get("test"), m["seed"]), {})[k] = value
    slopes = [np.polyfit(xs, [v[k] for k in range(len(sel))], 1)[0]
              for v in per_seed.values() if len(v) == len(sel)]
    if len(slopes) < 2:
        return None
    return float(np.std(slopes, ddof=1) / math.sqrt(len(slopes)))


def fit_table(rows: list[dict], x0: dict, parameters: list[str], threshold: float = 0.7,
              source: str = "results", responses: tuple = RESPONSES, rule: str = "r2") -> Fit:
    """Fit each parameter's line, for each response, over the rows where the others sit at X0
    (a response's standard error is its `unit_key(response, "se")` column). `rule`: "r2", the
    paper's (a slope with R^2 below `threshold` is 0), or "t" (the cheap design's: a slope
    smaller than T_MIN of its standard errors is 0; three points leave R^2 one degree of
    freedom, so it says little there)."""
    coefficients = {r: {p: 0.0 for p in PARAMETERS} for r in responses}
    slopes = {r: {} for r in responses}
    slope_se = {r: {} for r in responses}
    r2 = {r: {} for r in responses}
    points, valid = {}, {}
    x0 = {**PARAMETER_DEFAULTS, **x0}
    centre = [row for row in rows if all(_close(_value(row, q), x0[q]) for q in PARAMETERS)]
    for p in parameters:
        sel = _line_rows(rows, x0, p)
        xs = np.array([row[p] for row in sel])
        if len(np.unique(xs)) < 2:
            raise StudyError(source, p, f"fewer than two values of {p} with the other "
                                        "parameters at X0: not a one-at-a-time table around "
                                        "the study's initial values")
        ys = [np.array([row[r] for row in sel]) for r in responses]
        ses = [np.array([row.get(unit_key(r, "se"), 0.0) or 0.0 for row in sel])
               for r in responses]
        points[p] = (xs, *ys, *ses)
        valid[p] = [(float(row[p]), _fraction(row.get("valid_fraction"))) for row in sel]
        for k, resp in enumerate(responses):
            slope, _, rr, se = _line(xs, ys[k], ses[k])
            paired = paired_slope_se(sel, xs, resp)
            se = se if paired is None else paired
            slopes[resp][p], r2[resp][p], slope_se[resp][p] = slope, rr, se
            kept = abs(slope) >= T_MIN * se if rule == "t" else rr >= threshold
            coefficients[resp][p] = slope if kept else 0.0
    at_x0, at_x0_se = {}, {}
    for k, resp in enumerate(responses):
        if centre:
            at_x0[resp] = float(np.mean([row[resp] for row in centre]))
            at_x0_se[resp] = float(np.mean([row.get(unit_key(resp, "se"), 0.0) or 0.0
                                            for row in centre]))
        else:     # no centre row: the mean of each line's value at X0
            at_x0[resp] = float(np.mean([np.polyval(np.polyfit(points[p][0], points[p][1 + k],
                                                               1), x0[p]) for p in parameters]))
            at_x0_se[resp] = 0.0
    intercepts = {resp: at_x0[resp] - sum(coefficients[resp][p] * x0[p] for p in PARAMETERS)
                  for resp in responses}
    return Fit(x0=dict(x0), coefficients=coefficients, slopes=slopes, r2=r2,
               intercepts=intercepts, at_x0=at_x0, threshold=threshold, slope_se=slope_se,
               at_x0_se=at_x0_se, points=points, valid_fraction=valid, rule=rule)


def _fraction(value) -> float | None:
    """A row's valid fraction (a CSV cell or a number; empty when the simulator gave none)."""
    return None if value in (None, "") else float(value)


def stiffness_slopes(rows: list[dict], x0: dict, parameters: list[str],
                     threshold: float = 0.7) -> dict:
    """Slopes of the initial stiffness (initial_slope_kN_per_mm) per parameter over the same
    one-at-a-time rows, with the R^2 rule: the row a lab curve's stiffness would add."""
    out = {}
    for p in parameters:
        sel = [row for row in _line_rows(rows, x0, p)
               if row.get("initial_slope_kN_per_mm") is not None]
        xs = np.array([row[p] for row in sel])
        if len(np.unique(xs)) < 2:
            out[p] = 0.0
            continue
        slope, _, r2, _ = _line(xs, np.array([row["initial_slope_kN_per_mm"] for row in sel]))
        out[p] = slope if r2 >= threshold else 0.0
    return out


def stiffness_target(study, last_sweep: tuple, verified: dict, model, target: dict
                     ) -> dict | None:
    """What the lab curve's initial stiffness, as a third target, would pin (`last_sweep`: the
    calibration's last (centre, steps, fit, rows, members); `model`: its linear model). The
    stiffness is the lab curve's (10-50 % of its maximum), or, with no curve, the `verified`
    ensemble's. (The splitting test's alone: a joint study has its other tests' quantities.)"""
    from .brazilian import initial_slope_kN_per_mm
    from .optimize import with_stiffness
    from .scene import scene_of
    from .sweep import usable_rows

    if study.tests or not scene_of(study).splitting:
        return None
    centre, steps, _, rows, _ = last_sweep
    slopes = stiffness_slopes(usable_rows(rows), centre, study.free(),
                              study.calibration.r2_threshold)
    curve = study.target.curve
    stiffness = (initial_slope_kN_per_mm(np.array(curve)) if curve
                 else verified.get("initial_slope_kN_per_mm"))
    if not stiffness:
        return None
    return {"target_kN_per_mm": stiffness,
            "source": "the lab curve" if curve else "the verified ensemble (no lab curve)",
            "slopes": slopes, **with_stiffness(model, slopes, study.free(), steps, target,
                                               stiffness)}


def fit_markdown(fit: Fit, parameters: list[str]) -> str:
    if fit.responses != RESPONSES:
        return _responses_markdown(fit, parameters)
    lines = ["| parameter | a_i (kN per unit) | fitted +- se | R^2 (load) | b_i (mm per unit) | "
             "fitted +- se | R^2 (disp.) |", "|---|---:|---:|---:|---:|---:|---:|"]
    for p in parameters:
        cells = []
        for r in RESPONSES:
            se = fit.slope_se.get(r, {}).get(p)
            cells.append(f"{fit.coefficients[r][p]:.6g} | {fit.slopes[r][p]:.4g} +- "
                         f"{'-' if se is None else format(se, '.2g')} | {fit.r2[r][p]:.3f}")
        lines.append(f"| {p} | {cells[0]} | {cells[1]} |")
    lines.append(f"| constant | a0 = {fit.intercepts['peak_load_kN']:.6g} | | | "
                 f"b0 = {fit.intercepts['peak_displacement_mm']:.6g} | | |")
    lines.append("")
    lines.append(_rule_text(fit))
    if any(f is not None for rows in fit.valid_fraction.values() for _, f in rows):
        lines += ["", "Valid fraction of each state point's packings (the fit's rows):", "",
                  "| parameter | values: valid fraction |", "|---|---|"]
        lines += [f"| {p} | " + ", ".join(f"{x:.4g}: {'-' if f is None else format(f, '.0%')}"
                                          for x, f in fit.valid_fraction.get(p, [])) + " |"
                  for p in parameters]
    return "\n".join(lines) + "\n"


def _responses_markdown(fit: Fit, parameters: list[str]) -> str:
    """Any responses (a joint study's test.quantity): one row per response and parameter."""
    lines = ["| response | parameter | coefficient | fitted +- se | R^2 |",
             "|---|---|---:|---:|---:|"]
    for r in fit.responses:
        for p in parameters:
            se = fit.slope_se.get(r, {}).get(p)
            lines.append(f"| {r} | {p} | {fit.coefficients[r][p]:.6g} | {fit.slopes[r][p]:.4g} "
                         f"+- {'-' if se is None else format(se, '.2g')} | {fit.r2[r][p]:.3f} |")
        lines.append(f"| {r} | constant | {fit.intercepts[r]:.6g} | | |")
    lines += ["", _rule_text(fit)]
    return "\n".join(lines) + "\n"


def _rule_text(fit: Fit) -> str:
    if fit.rule == "t":
        return (f"Slopes smaller than {T_MIN:g} of their standard errors are set to 0 (fitted "
                "slopes in fit.json). A slope's standard error is that of the packings' own "
                "slopes (the same seeds at every point), where the members are known.")
    return f"Slopes with R^2 below {fit.threshold} are set to 0 (fitted slopes in fit.json)."


def plot_fit(fit: Fit, parameters: list[str], path: Path, members: list | None = None) -> None:
    """The regression scatters: ensemble means with their standard errors, each packing's
    own peak as a small grey point beside them (`members`: rows with a seed), the lines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(fit.responses)
    fig, axes = plt.subplots(n, len(parameters), figsize=(3.2 * len(parameters), 2.8 * n),
                             squeeze=False)
    labels = {"peak_load_kN": "peak load (kN)", "peak_displacement_mm": "displacement at peak (mm)"}
    for j, p in enumerate(parameters):
        xs = fit.points[p][0]
        for i, resp in enumerate(fit.responses):
            ax = axes[i][j]
            ys, se = fit.points[p][1 + i], fit.points[p][1 + n + i]
            for m in _line_rows(members or [], fit.x0, p):
                if m.get("status") == "ok" and m.get(resp) is not None:
                    ax.plot(m[p], m[resp], ".", color="0.6", ms=4)
            ax.errorbar(xs, ys, yerr=se if np.any(se > 0) else None, fmt="o", color="C0",
                        capsize=3)
            grid = np.linspace(xs.min(), xs.max(), 10)
            slope = fit.slopes[resp][p]
            ax.plot(grid, fit.at_x0[resp] + slope * (grid - fit.x0[p]),
                    "-" if fit.coefficients[resp][p] else "--", color="C1")
            ax.set_title(f"R$^2$ = {fit.r2[resp][p]:.2f}", fontsize=9)
            ax.set_xlabel(p)
            if j == 0:
                ax.set_ylabel(labels.get(resp, resp), fontsize=8 if resp not in labels else 10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_fit(fit: Fit, parameters: list[str], folder: Path) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "fit.json").write_text(json.dumps(fit.as_json(), indent=2, sort_keys=True))
    (folder / "fit.md").write_text(fit_markdown(fit, parameters))
    plot_fit(fit, parameters, folder / "fit.png")
    return {"json": folder / "fit.json", "markdown": folder / "fit.md", "plot": folder / "fit.png"}


def load_fit_json(source: str | Path) -> Fit:
    """A fit from `pycal fit`'s JSON: a file's path, `-` for standard input, or the JSON text
    itself (the line `pycal fit --json` prints)."""
    text_given = isinstance(source, str) and source.lstrip().startswith("{")
    path = "--fit" if text_given else ("stdin" if str(source) == "-" else Path(source))
    try:
        text = (source if text_given else sys.stdin.read() if path == "stdin"
                else path.read_text())
        data = json.loads(text)
        # a fit from before beta (or another tool's) holds the paper's five: beta at its default
        x0 = {**PARAMETER_DEFAULTS, **data["x0"]}
        return Fit(x0=x0, coefficients=data["coefficients"],
                   slopes=data.get("slopes_fitted", data["coefficients"]), r2=data["r2"],
                   intercepts=data["intercepts"], at_x0=data.get("at_x0", {}),
                   threshold=data.get("r2_threshold", 0.7), slope_se=data.get("slope_se", {}),
                   at_x0_se=data.get("at_x0_se", {}))
    except OSError as exc:        # a missing file, a folder, a device that cannot be read
        if isinstance(exc, FileNotFoundError):
            raise StudyError(path, "file", "does not exist") from None
        raise StudyError(path, "file", f"cannot be read ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise StudyError(path, "fit", f"not a pycal fit JSON ({exc})") from None
