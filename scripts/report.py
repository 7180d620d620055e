#!/usr/bin/python3
"""Writes the reproduction report of the seed paper (issue 5) from jumpsim's outputs.

Reads what scripts/reproduce.sh leaves in results/ (the run JSONs with and without the EPJ,
the sweep CSVs and their manifests, the zero-crossing and trace JSONs) and the model that
was run (configs/prototype.json), and writes

  docs/reproduction.md    the report: the issue's target table (paper, tolerance, jumpsim,
                          deviation, within tolerance), the paper's trends each checked from
                          the sweep CSVs with its verdict and the numbers behind it, which body
                          the "leg" is, the figures, failed-status counts, jumpsim's version,
                          and what does not match and why;
  docs/reproduction.json  the same rows and trends, machine-readable; tests/test_reproduction.cpp
                          re-simulates them and checks the report's claims.

Every number in the report is computed here from those files; only the explanations are
prose. Standard library only. Missing inputs are reported (in the report and on stderr), not
fatal; exit 2 for bad arguments or unreadable files.
"""

import argparse
import csv
import json
import math
import os
import sys

FORMAT = "jumpsim-reproduction-1"

# The target table: (quantity, case, output, paper, tolerance, unit).
# Run rows: case "epj" (the model as is) or "no_epj" (--set /epj/enabled=false).
# Zero-crossing rows: case = the zero_*.json study (omega_final = 0 against its parameter).
TARGETS = [
    ("omega_final without EPJ", "no_epj", "omega_final", -3.46, 0.05, "rad/s"),
    ("jump_height without EPJ", "no_epj", "jump_height", 0.4968, 0.005, "m"),
    ("jump_distance without EPJ", "no_epj", "jump_distance", 1.46, 0.02, "m"),
    ("omega_final with EPJ (baseline)", "epj", "omega_final", -0.37, 0.05, "rad/s"),
    ("jump_height with EPJ", "epj", "jump_height", 0.4929, 0.005, "m"),
    ("jump_distance with EPJ", "epj", "jump_distance", 1.50, 0.02, "m"),
    ("omega_takeoff_body with EPJ", "epj", "omega_takeoff_body", -0.02, 0.05, "rad/s"),
    ("omega_takeoff_leg with EPJ", "epj", "omega_takeoff_leg", 29.99, 1.0, "rad/s"),
    ("zero-crossing in stiffness", "zero_stiffness", "omega_final", 1566.0, 0.01 * 1566.0, "N/m"),
    ("zero-crossing in joint x", "zero_joint_x", "omega_final", 0.03035, 0.0003, "m"),
    ("zero-crossing in joint y", "zero_joint_y", "omega_final", 0.0037, 0.0003, "m"),
]
TOLERANCE_TEXT = {"zero_stiffness": "1 %"}
RUN_SET = {"epj": {}, "no_epj": {"/epj/enabled": False}}
# The jumps at the paper's three zero crossings, each one value moved from the baseline
# (scripts/reproduce.sh runs them as results/run_<name>.json).
CROSSING_SET = {"k_zero": ("/epj/stiffness", 1566.0), "x_zero": ("/epj/joint_x", 0.03035), "y_zero": ("/epj/joint_y", 0.0037)}

# How a value is shown in the Markdown (SI in the JSON): scale, unit, decimals.
DISPLAY = {"rad/s": (1.0, "rad/s", 3), "m_height": (100.0, "cm", 2), "m_distance": (1.0, "m", 3),
           "N/m": (1.0, "N/m", 1), "m_joint": (1000.0, "mm", 2)}

# Trend criteria (the paper's words made numeric).
OMEGA_TOL = 0.05        # rad/s: the table's omega tolerance, the noise allowed in "rises"/"falls"
DISTANCE_TOL = 0.02     # m: the table's distance tolerance, for "grows"
C_ON_OUTLINE_TOL = 1e-4  # m: how far outside its module's outline the spring's end C may lie (check 5)
HEIGHT_CENTRE, HEIGHT_HALF = 0.49, 0.01   # m: "about 49 cm" = 49 cm +- 1 cm (twice the height tolerance)
LITTLE_RATIO = 0.10     # "little": the no-EPJ spread at most 10 % of the EPJ spread over the same sweep
CHECK_POINTS = 5        # evenly spaced points of each series re-simulated by the test (plus extremes)


def warn(msg):
    print(f"report.py: {msg}", file=sys.stderr)


def fail(msg):
    print(f"report.py: {msg}", file=sys.stderr)
    sys.exit(2)


def read_json(path, missing):
    if not os.path.isfile(path):
        missing.append(path)
        warn(f"{path}: missing")
        return None
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: not readable JSON: {e}")


def num(s):
    t = s.strip().lower()
    if t == "true":
        return True
    if t == "false":
        return False
    try:
        return float(t)
    except ValueError:
        return None


def finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class Sweep:
    """A jumpsim sweep CSV with its manifest (FILE.csv.json)."""

    def __init__(self, name, path, missing):
        self.name, self.path = name, path
        self.rows, self.manifest = [], None
        if not os.path.isfile(path):
            missing.append(path)
            warn(f"{path}: missing")
            return
        with open(path, newline="", encoding="utf-8") as f:
            self.rows = list(csv.DictReader(f))
        self.manifest = read_json(path + ".json", missing)
        study = (self.manifest or {}).get("study") or {}
        self.params = {a["name"]: a["param"] for a in study.get("axes", [])}
        self.study_file = (self.manifest or {}).get("study_file")

    def ok(self):
        return bool(self.rows)

    def series(self, x, output, fixed):
        """[(x, value, status, index)] of the rows whose axes have the fixed values, in x order."""
        out = []
        for r in self.rows:
            if all(num(r[k]) == v for k, v in fixed.items()):
                out.append((num(r[x]), num(r[output]), r["status"], int(r["index"])))
        out.sort(key=lambda t: t[0])
        return out

    def statuses(self):
        counts = {}
        for r in self.rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        return counts


# ---------------------------------------------------------------------------------------------
# formatting

def display_of(unit, output):
    if unit == "m":
        if output in ("jump_height", "apex_height"):
            return DISPLAY["m_height"]
        if output == "jump_distance":
            return DISPLAY["m_distance"]
        return DISPLAY["m_joint"]
    return DISPLAY[unit]


def show(v, disp, signed=False, unit=True):
    if v is None or not finite(v):
        return "n/a"
    scale, u, dec = disp
    text = f"{v * scale:+.{dec}f}" if signed else f"{v * scale:.{dec}f}"
    return f"{text} {u}" if unit else text


def g(v, digits=4):
    """A number for prose: 4 significant digits."""
    if v is None or not finite(v):
        return "n/a"
    return f"{v:.{digits}g}"


def mm(v):
    return "n/a" if v is None or not finite(v) else f"{v * 1000:.2f} mm"


def cm(v):
    return "n/a" if v is None or not finite(v) else f"{v * 100:.2f} cm"


# ---------------------------------------------------------------------------------------------
# the target table

def run_rows(runs):
    rows = []
    for quantity, case, output, paper, tol, unit in TARGETS:
        if case not in RUN_SET:
            continue
        run = runs.get(case)
        value = run.get(output) if run else None
        status = run.get("status") if run else "missing"
        if status != "ok":
            value = None
        rows.append(dict(quantity=quantity, case=case, output=output, paper=paper, tolerance=tol, unit=unit,
                         kind="run", model="configs/prototype.json", set=RUN_SET[case], status=status,
                         source=f"results/run_{case}.json"))
        rows[-1]["value"] = value if finite(value) else None
    return rows


def zero_rows(zeros, studies):
    rows = []
    for quantity, case, output, paper, tol, unit in TARGETS:
        if case in RUN_SET:
            continue
        z = zeros.get(case)
        row = dict(quantity=quantity, case=case, output=output, paper=paper, tolerance=tol, unit=unit,
                   kind="zero_crossing", study=f"configs/{case}.json", source=f"results/{case}.json")
        if z is None:
            row.update(value=None, status="missing", roots=[], note="not run")
            rows.append(row)
            continue
        spec = studies.get(case) or {}
        row.update(param=z.get("param"), bounds=z.get("bounds"), scan=spec.get("scan"),
                   xtol_abs=spec.get("xtol_abs"), failed_scan_points=z.get("failed_scan_points", 0))
        roots = z.get("roots", [])
        crossings = [r for r in roots if r.get("kind") == "crossing"]
        row["roots"] = [{"value": r.get("value"), "kind": r.get("kind")} for r in roots]
        if crossings:
            best = min(crossings, key=lambda r: abs(r["value"] - paper))
            row.update(value=best["value"], status="ok", root_kind="crossing", root_output=best.get("output"),
                       refined_bracket=best.get("refined_bracket"))
            notes = []
            if len(crossings) > 1:
                notes.append(f"{len(crossings)} crossings in the range; the one nearest the paper's value is taken")
            disc = [r for r in roots if r.get("kind") != "crossing"]
            if disc:
                notes.append(", ".join(f"{r['kind']} at {g(r['value'], 6)}" for r in disc) + " also found")
            row["note"] = "; ".join(notes)
        else:
            row.update(value=None, status="no_crossing",
                       note=(z.get("message") or "no zero crossing") +
                            ("; " + ", ".join(f"{r['kind']} at {g(r['value'], 6)}" for r in roots) if roots else ""))
        rows.append(row)
    return rows


def finish_rows(rows):
    for r in rows:
        v = r.get("value")
        if finite(v):
            r["deviation"] = v - r["paper"]
            r["within"] = abs(r["deviation"]) <= r["tolerance"]
        else:
            r["value"], r["deviation"], r["within"] = None, None, False
    return rows


# ---------------------------------------------------------------------------------------------
# trends

def drawdown(values, rising):
    """The largest drop from an earlier to a later point (rising) or rise (falling); 0 if none."""
    worst, best = 0.0, None
    for v in values:
        if best is None:
            best = v
            continue
        worst = max(worst, (best - v) if rising else (v - best))
        best = max(best, v) if rising else min(best, v)
    return worst


def ok_points(series):
    return [(x, v, i) for x, v, s, i in series if s == "ok" and finite(v)]


def failed_counts(series):
    counts = {}
    for _, _, s, _ in series:
        if s != "ok":
            counts[s] = counts.get(s, 0) + 1
    return counts


def pick(n, extra=()):
    """Indices of CHECK_POINTS evenly spaced points (ends included) plus the extra ones."""
    if n == 0:
        return []
    idx = {round(i * (n - 1) / (CHECK_POINTS - 1)) for i in range(CHECK_POINTS)} if n > 1 else {0}
    return sorted(idx | set(extra))


def check_series(label, sweep, fixed, x, output, points, idx):
    """A series of the test's re-check: the model, what is fixed, the parameter and the points."""
    set_ = {sweep.params[k]: v for k, v in fixed.items()}
    study = {}
    if sweep.study_file and os.path.isfile(sweep.study_file):
        with open(sweep.study_file, encoding="utf-8") as f:
            study = json.load(f)
    set_.update(study.get("set", {}))
    model = (sweep.manifest or {}).get("model_file", "configs/prototype.json")
    return {"label": label, "study": sweep.study_file, "model": model, "set": set_, "param": sweep.params[x],
            "output": output, "x": [points[i][0] for i in idx], "values": [points[i][1] for i in idx]}


def evaluate_check(kind, series, p):
    """The criterion on the check series (the same as the test's); True/False."""
    vals = [s["values"] for s in series]
    if any(len(v) == 0 for v in vals):
        return False
    if kind in ("rises", "falls"):
        v = vals[0]
        rising = kind == "rises"
        change = (v[-1] - v[0]) if rising else (v[0] - v[-1])
        good = len(v) >= 2 and drawdown(v, rising) <= p["tolerance"] and change > p["tolerance"]
        if p.get("sign_change"):
            good = good and (v[0] < 0 < v[-1] if rising else v[0] > 0 > v[-1])
        return good
    if kind == "band":
        return all(p["lo"] <= x <= p["hi"] for x in vals[0])
    if kind == "below":
        return len(vals[0]) == len(vals[1]) and all(a < b for a, b in zip(vals[0], vals[1]))
    if kind == "little":
        return (max(vals[1]) - min(vals[1])) <= p["ratio"] * (max(vals[0]) - min(vals[0]))
    if kind == "negative":
        return all(x < 0 for v in vals for x in v)
    raise ValueError(kind)


def trend(name, claim, criterion, holds, numbers, kind, params, series, text):
    check = dict(kind=kind, series=series, **params)
    check_holds = evaluate_check(kind, series, params) if series else False
    if holds and not check_holds:
        warn(f"trend {name}: holds on the sweep but not on its check points (a bug in report.py)")
    return dict(name=name, claim=claim, criterion=criterion, holds=bool(holds), numbers=numbers,
                check=check, text=text)


def monotone_trend(name, claim, sweep, x, output, fixed, rising, tol, unit_fmt, sign_change, label):
    series = sweep.series(x, output, fixed) if sweep.ok() else []
    pts = ok_points(series)
    vals = [v for _, v, _ in pts]
    n = len(pts)
    numbers = {"ok_points": n, "failed_points": failed_counts(series)}
    if n < 2:
        return trend(name, claim, "", False, numbers, "rises" if rising else "falls",
                     {"tolerance": tol, "sign_change": sign_change}, [], f"{n} ok points: cannot be checked")
    dd = drawdown(vals, rising)
    change = vals[-1] - vals[0]
    sign_changes = sum(1 for a, b in zip(vals, vals[1:]) if (a < 0) != (b < 0))
    numbers.update(sweep_range=[series[0][0], series[-1][0]], ok_range=[pts[0][0], pts[-1][0]],
                   first={"x": pts[0][0], "value": vals[0]}, last={"x": pts[-1][0], "value": vals[-1]},
                   change=change, drawdown=dd, sign_changes=sign_changes,
                   steps_up=sum(1 for a, b in zip(vals, vals[1:]) if b > a),
                   steps_down=sum(1 for a, b in zip(vals, vals[1:]) if b < a))
    good = dd <= tol and (change if rising else -change) > tol
    if sign_change:
        good = good and (vals[0] < 0 < vals[-1] if rising else vals[0] > 0 > vals[-1])
        zero = None
        for (xa, va, _), (xb, vb, _) in zip(pts, pts[1:]):
            if (va < 0) != (vb < 0):
                zero = xa + (xb - xa) * (0 - va) / (vb - va)
                break
        numbers["zero_interpolated"] = zero
    word = "rises" if rising else "falls"
    crit = (f"over the ok points of the sweep, no later point {'below' if rising else 'above'} an earlier one by more "
            f"than {unit_fmt(tol, False)} (the table's tolerance) and the last {'above' if rising else 'below'} the first "
            f"by more than that" + ("; the first negative (forward flip) and the last positive (backward flip)"
                                    if sign_change else ""))
    fx = fmt_axis(x)
    text = (f"{n} ok points, {fx(pts[0][0])} .. {fx(pts[-1][0])}: {unit_fmt(vals[0])} -> {unit_fmt(vals[-1])} "
            f"(change {unit_fmt(change)}); largest move against the trend {unit_fmt(dd, False)}; "
            f"{numbers['steps_up']} steps up, {numbers['steps_down']} down")
    if sign_change:
        text += f"; {sign_changes} sign change(s)" + (f", first near {fx(numbers['zero_interpolated'])}"
                                                      if numbers.get("zero_interpolated") is not None else "")
    if numbers["failed_points"]:
        text += "; not ok (left out): " + status_text(numbers["failed_points"])
    extra = [0, n - 1]
    series_check = [check_series(label, sweep, fixed, x, output, pts, pick(n, extra))]
    return trend(name, claim, crit, good, numbers, word, {"tolerance": tol, "sign_change": sign_change},
                 series_check, text)


def fmt_axis(x):
    if x == "stiffness":
        return lambda v: "n/a" if v is None else f"{v:.0f} N/m"
    return mm


def status_text(counts):
    return ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))


def omega_fmt(v, signed=True):
    return f"{v:+.3f} rad/s" if signed else f"{v:.3f} rad/s"


def dist_fmt(v, signed=True):
    return f"{v:+.3f} m" if signed else f"{v:.3f} m"


def paired(a, b):
    """Points of two series at the same x, both ok."""
    bx = {x: (v, i) for x, v, i in ok_points(b)}
    return [(x, v, bx[x][0]) for x, v, _ in ok_points(a) if x in bx]


def trends(sw):
    out = []
    k, jx, jy = sw["sweep_stiffness"], sw["sweep_joint_x"], sw["sweep_joint_y"]
    on, off = {"epj": True}, {"epj": False}

    out.append(monotone_trend(
        "omega_rises_with_stiffness", "omega_final rises with stiffness: forward flip, zero, backward flip",
        k, "stiffness", "omega_final", on, True, OMEGA_TOL, omega_fmt, True, "with EPJ"))

    # jump height about 49 cm over the stiffness range
    s = k.series("stiffness", "jump_height", on) if k.ok() else []
    pts = ok_points(s)
    lo, hi = HEIGHT_CENTRE - HEIGHT_HALF, HEIGHT_CENTRE + HEIGHT_HALF
    if pts:
        vals = [v for _, v, _ in pts]
        imin, imax = vals.index(min(vals)), vals.index(max(vals))
        numbers = {"ok_points": len(pts), "min": min(vals), "max": max(vals), "spread": max(vals) - min(vals),
                   "sweep_range": [s[0][0], s[-1][0]], "ok_range": [pts[0][0], pts[-1][0]],
                   "band": [lo, hi], "failed_points": failed_counts(s)}
        text = (f"{len(pts)} ok points, {pts[0][0]:.0f} .. {pts[-1][0]:.0f} N/m: height {cm(min(vals))} .. "
                f"{cm(max(vals))} (spread {cm(max(vals) - min(vals))})")
        if numbers["failed_points"]:
            text += "; not ok (left out): " + status_text(numbers["failed_points"])
        out.append(trend("height_about_49cm", "jump height stays about 49 cm over the stiffness range",
                         f"every ok point of the EPJ stiffness sweep within {cm(lo)} .. {cm(hi)} "
                         "(49 cm +- 1 cm, twice the table's height tolerance)",
                         all(lo <= v <= hi for v in vals), numbers, "band", {"lo": lo, "hi": hi},
                         [check_series("with EPJ", k, on, "stiffness", "jump_height", pts,
                                       pick(len(pts), [imin, imax]))], text))
    else:
        out.append(trend("height_about_49cm", "jump height stays about 49 cm over the stiffness range", "", False,
                         {"ok_points": 0}, "band", {"lo": lo, "hi": hi}, [], "no ok points"))

    # below / above the no-EPJ value at the same stiffness
    for name, claim, output, epj_below in (
            ("height_below_no_epj", "jump height with the EPJ below the no-EPJ height at every stiffness",
             "jump_height", True),
            ("distance_above_no_epj", "jump distance with the EPJ above the no-EPJ distance at every stiffness "
             "(the paper's summary: EPJ sacrifices a little height and gains distance)", "jump_distance", False)):
        a = k.series("stiffness", output, on) if k.ok() else []
        b = k.series("stiffness", output, off) if k.ok() else []
        pp = paired(a, b)
        f = cm if output == "jump_height" else (lambda v: f"{v:.3f} m")
        fm = (lambda v: f"{v * 100:.3g} cm") if output == "jump_height" else (lambda v: f"{v:.3g} m")
        if not pp:
            out.append(trend(name, claim, "", False, {"pairs": 0}, "below", {}, [], "no pairs of ok points"))
            continue
        margins = [(e - n) if epj_below else (n - e) for _, e, n in pp]   # < 0 where the claim holds
        worst = max(range(len(pp)), key=lambda i: margins[i])
        numbers = {"pairs": len(pp), "worst_margin": margins[worst], "worst_at": pp[worst][0],
                   "epj_range": [min(e for _, e, _ in pp), max(e for _, e, _ in pp)],
                   "no_epj_range": [min(n for _, _, n in pp), max(n for _, _, n in pp)]}
        rel = "below" if epj_below else "above"
        text = (f"{len(pp)} stiffnesses with both ok: with EPJ {f(numbers['epj_range'][0])} .. "
                f"{f(numbers['epj_range'][1])}, without {f(numbers['no_epj_range'][0])} .. "
                f"{f(numbers['no_epj_range'][1])}; closest approach {fm(abs(margins[worst]))} "
                f"{rel if margins[worst] < 0 else 'on the wrong side'} at {pp[worst][0]:.0f} N/m")
        idx = pick(len(pp), [worst])
        pts_e = [(x, e, 0) for x, e, _ in pp]
        pts_n = [(x, n, 0) for x, _, n in pp]
        lower, upper = (pts_e, pts_n) if epj_below else (pts_n, pts_e)
        series = [check_series("lower" + (" (with EPJ)" if epj_below else " (without EPJ)"), k,
                               on if epj_below else off, "stiffness", output, lower, idx),
                  check_series("upper" + (" (without EPJ)" if epj_below else " (with EPJ)"), k,
                               off if epj_below else on, "stiffness", output, upper, idx)]
        out.append(trend(name, claim, f"at every stiffness where both jumps are ok, the EPJ {output} strictly "
                         f"{rel} the no-EPJ one", all(m < 0 for m in margins), numbers, "below", {}, series, text))

    out.append(monotone_trend(
        "distance_grows_with_stiffness", "jump distance grows with stiffness",
        k, "stiffness", "jump_distance", on, True, DISTANCE_TOL, dist_fmt, False, "with EPJ"))
    out.append(monotone_trend(
        "omega_rises_with_joint_x", "omega_final rises with joint x (with EPJ)",
        jx, "joint_x", "omega_final", on, True, OMEGA_TOL, omega_fmt, False, "with EPJ"))
    out.append(monotone_trend(
        "omega_falls_with_joint_y", "omega_final falls with joint y (with EPJ)",
        jy, "joint_y", "omega_final", on, False, OMEGA_TOL, omega_fmt, False, "with EPJ"))

    # without EPJ the joint position changes omega_final little
    for axis, sweep in (("joint_x", jx), ("joint_y", jy)):
        name = f"no_epj_{axis}_little"
        claim = f"without EPJ, {axis.replace('_', ' ')} changes omega_final little"
        a = ok_points(sweep.series(axis, "omega_final", on)) if sweep.ok() else []
        b = ok_points(sweep.series(axis, "omega_final", off)) if sweep.ok() else []
        if not a or not b:
            out.append(trend(name, claim, "", False, {}, "little", {"ratio": LITTLE_RATIO}, [], "no ok points"))
            continue
        va, vb = [v for _, v, _ in a], [v for _, v, _ in b]
        sa, sb = max(va) - min(va), max(vb) - min(vb)
        numbers = {"spread_epj": sa, "spread_no_epj": sb, "ratio": sb / sa if sa > 0 else None,
                   "no_epj_range": [min(vb), max(vb)], "epj_range": [min(va), max(va)],
                   "ok_points_epj": len(a), "ok_points_no_epj": len(b)}
        text = (f"without EPJ omega_final spans {omega_fmt(min(vb))} .. {omega_fmt(max(vb))} (spread {sb:.3f} rad/s, "
                f"{len(b)} ok points); with EPJ {omega_fmt(min(va))} .. {omega_fmt(max(va))} (spread {sa:.3f} rad/s, "
                f"{len(a)} ok points): ratio " + (f"{sb / sa:.3f}" if sa > 0 else "n/a"))
        series = [check_series("with EPJ", sweep, on, axis, "omega_final", a,
                               pick(len(a), [va.index(min(va)), va.index(max(va))])),
                  check_series("without EPJ", sweep, off, axis, "omega_final", b,
                               pick(len(b), [vb.index(min(vb)), vb.index(max(vb))]))]
        out.append(trend(name, claim, f"the spread (max - min) of omega_final without EPJ over the {axis} sweep is at "
                         f"most {LITTLE_RATIO:.0%} of its spread with EPJ over the same sweep",
                         sa > 0 and sb <= LITTLE_RATIO * sa, numbers, "little", {"ratio": LITTLE_RATIO}, series, text))

    # without EPJ always a forward flip (the paper's Fig. 4 text)
    series, worst, n = [], None, 0
    for axis, sweep in (("joint_x", jx), ("joint_y", jy)):
        b = ok_points(sweep.series(axis, "omega_final", off)) if sweep.ok() else []
        if not b:
            continue
        vb = [v for _, v, _ in b]
        n += len(b)
        imax = vb.index(max(vb))
        worst = max(worst, (max(vb), axis, b[imax][0])) if worst else (max(vb), axis, b[imax][0])
        series.append(check_series(f"without EPJ, {axis}", sweep, off, axis, "omega_final", b, pick(len(b), [imax])))
    if series:
        text = (f"{n} ok no-EPJ points over the joint x and y sweeps; the highest omega_final {omega_fmt(worst[0])} "
                f"at {worst[1]} = {mm(worst[2])}")
        out.append(trend("no_epj_always_forward_flip",
                         "without EPJ the robot always flips forward (omega_final < 0), whatever the joint position",
                         "every ok no-EPJ point of the joint x and y sweeps has omega_final < 0", worst[0] < 0,
                         {"points": n, "max": worst[0], "max_at": {worst[1]: worst[2]}}, "negative", {}, series, text))
    return out


# ---------------------------------------------------------------------------------------------
# the Markdown

def leg_text(model, run_epj):
    outs = model.get("outputs", {})
    leg, body = outs.get("leg"), outs.get("body")
    epj = model.get("epj", {})
    info = {"leg": leg, "body": body, "epj_module": epj.get("module"), "same_rate_at_takeoff": []}
    lines = [f"The model's `outputs.leg` is **`{leg}`** (`outputs.body` is `{body}`); "
             f"`epj.module`, the rear frame that turns about O, is `{epj.get('module')}`."]
    rates = (run_epj or {}).get("omega_takeoff_bodies") or {}
    if leg in rates and finite(rates[leg]):
        w = rates[leg]
        group = sorted(b for b, v in rates.items() if finite(v) and abs(v - w) <= 1e-9 * max(1.0, abs(w)))
        info["same_rate_at_takeoff"] = group
        info["omega_takeoff_leg"] = w
        lines.append("At take-off with the EPJ the bodies turn at " +
                     ", ".join(f"`{b}` {omega_fmt(v)}" for b, v in sorted(rates.items())) + ".")
        if len(group) > 1:
            lines.append(f"{', '.join(f'`{b}`' for b in group)} turn together ({omega_fmt(w)}): the leg stop has "
                         "locked the knee at take-off and the six-bar coupling ties the hip to the knee, so the "
                         "rear frame and the leg links are one rigid part, the paper's mechanism A "
                         "(leg + rear frame, CoM_A, its Fig. 2(b)); the body is mechanism B. That rigid part is the "
                         "\"leg\" whose rate the paper quotes in Fig. 3(b), and the table's omega_takeoff_leg is "
                         f"`{leg}`'s rate.")
    return "\n".join(lines), info


def spring_facts(model):
    epj = model.get("epj", {})
    try:
        cd = math.sqrt(epj["l_oc"] ** 2 + epj["l_od"] ** 2 - 2 * epj["l_oc"] * epj["l_od"] * math.cos(epj["phi0"]))
    except (KeyError, TypeError):
        return {}
    return {"cd_shut": cd, "natural_length": epj.get("natural_length"),
            "preload": "compression" if epj.get("natural_length", 0) > cd else "tension or slack",
            "opens": epj.get("opens", "counterclockwise"), "module_origin": epj.get("module_origin")}


def opening_facts(model, run_epj, trajectory_csv):
    """How far and how long the baseline's EPJ opens, and what limits the opening.

    The opening is phi - phi0 over the rows of the jump's trajectory (its samples and every event
    instant); the limit is a joint stop on the EPJ's joint ("epj"), if the model has one.
    """
    epj = model.get("epj") or {}
    stops = [s for s in model.get("stops", []) if s.get("joint") == "epj"]
    facts = {"stop": None}
    if stops:
        s = stops[0]
        facts["stop"] = {"name": s.get("name"), "opening": abs(s.get("min", s.get("max", 0.0))), "lock": s.get("lock", True)}
    phi0 = epj.get("phi0")
    if phi0 is not None and os.path.isfile(trajectory_csv):
        with open(trajectory_csv, newline="", encoding="utf-8") as f:
            phis = [float(r["phi"]) for r in csv.DictReader(f) if r.get("phi") not in (None, "")]
        if phis:
            facts["max_opening"] = max(phis) - phi0
    run = run_epj or {}
    if isinstance(run.get("t_release"), (int, float)) and isinstance(run.get("t_relock"), (int, float)):
        facts["open_time"] = run["t_relock"] - run["t_release"]
    return facts


def opening_text(facts):
    parts = []
    if "max_opening" in facts:
        text = (f"the baseline jump's EPJ opens by {math.degrees(facts['max_opening']):.3f} deg at most on its "
                "trajectory's rows (the output step and every event instant)")
        if "open_time" in facts:
            text += f", for {1e3 * facts['open_time']:.3f} ms from release to relock"
        parts.append(text)
    st = facts.get("stop")
    if st:
        how = ("a module that reaches it is locked there" if st["lock"] else
               "a module resting on it with the leg locked makes the robot rigid (`epj_end` `on_stop`: "
               "the switch never relocked)")
        parts.append(f"its opening is limited to {st['opening']:.3g} rad ({math.degrees(st['opening']):.0f} deg) "
                     f"by the {'locking' if st['lock'] else 'one-sided'} stop `{st['name']}`: {how}")
    else:
        parts.append("nothing limits its opening")
    return "; ".join(parts)


def _rows(trajectory_csv):
    if not os.path.isfile(trajectory_csv):
        return []
    with open(trajectory_csv, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def spring_length(epj, phi):
    return math.sqrt(epj["l_oc"] ** 2 + epj["l_od"] ** 2 - 2 * epj["l_oc"] * epj["l_od"] * math.cos(phi))


def point_c(epj):
    """C, the spring's end on the module, in the module's frame (its origin is module_origin, or O)."""
    o = [epj["joint_x"], epj["joint_y"]]
    origin = epj.get("module_origin") or o
    sense = -1.0 if epj.get("opens") == "clockwise" else 1.0
    a = epj["d_angle"] + sense * epj["phi0"]
    return [o[0] - origin[0] + epj["l_oc"] * math.cos(a), o[1] - origin[1] + epj["l_oc"] * math.sin(a)]


def distance_to_polygon(p, poly):
    """0 inside (or on) the polygon, else the distance to its nearest edge."""
    inside = False
    n = len(poly)
    best = math.inf
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]) and p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
            inside = not inside
        ex, ey = b[0] - a[0], b[1] - a[1]
        t = max(0.0, min(1.0, ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (ex * ex + ey * ey or 1.0)))
        best = min(best, math.hypot(p[0] - a[0] - t * ex, p[1] - a[1] - t * ey))
    return 0.0 if inside else best


def edge_distance(p, poly):
    """The distance from p to the polygon's nearest edge, inside or outside."""
    best = math.inf
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        ex, ey = b[0] - a[0], b[1] - a[1]
        t = max(0.0, min(1.0, ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (ex * ex + ey * ey or 1.0)))
        best = min(best, math.hypot(p[0] - a[0] - t * ex, p[1] - a[1] - t * ey))
    return best


def aerial_model(model, run, rows):
    """The paper's aerial model (its Eqs. 1-6) from jumpsim's state at take-off.

    Mechanism A (the rear frame with the leg, rigid once the leg has hit its stop) and B (the body)
    turn about O, each with its inertia about O at take-off, under the spring's torque M(phi)
    (Eq. 3). Read as an internal torque it acts on A and B with opposite signs (Eq. 4 prints the
    same sign, which with Eq. 5's phi = phi(t0) - dtheta_A - dtheta_B means theta_B is counted the
    other way round), so J_A omega_A + J_B omega_B is conserved in the air, and the switch's
    impact at phi = phi0 (Eq. 6) leaves omega_end = (J_A omega_A + J_B omega_B) / (J_A + J_B).
    """
    epj = model.get("epj") or {}
    if not rows or not run or not finite(run.get("t_takeoff")):
        return None
    t0 = run["t_takeoff"]
    after = [r for r in rows if abs(float(r["t"]) - t0) <= 1e-12]
    if not after:
        return None
    r0 = after[-1]  # the row after take-off's reset
    bodies = {b["name"]: b for b in model["bodies"]}
    body, module = epj["body"], epj["module"]
    group_a = [b for b in bodies if b != body]
    th_b = float(r0[f"{body}.theta"])
    com_b = bodies[body]["com"]
    rel = [epj["joint_x"] - com_b[0], epj["joint_y"] - com_b[1]]
    ox = float(r0[f"{body}.x"]) + math.cos(th_b) * rel[0] - math.sin(th_b) * rel[1]
    oy = float(r0[f"{body}.y"]) + math.sin(th_b) * rel[0] + math.cos(th_b) * rel[1]

    def about_o(names):
        return sum(float(bodies[n]["inertia"]) + float(bodies[n]["mass"]) *
                   ((float(r0[f"{n}.x"]) - ox) ** 2 + (float(r0[f"{n}.y"]) - oy) ** 2) for n in names)

    ja, jb = about_o(group_a), about_o([body])
    wa, wb = float(r0[f"{module}.omega"]), float(r0[f"{body}.omega"])
    sense = -1.0 if epj.get("opens") == "clockwise" else 1.0
    phi0, phi = epj["phi0"], float(r0["phi"])
    k, l0 = epj["stiffness"], epj["natural_length"]

    def torque(ph):  # Eq. 3: the spring's torque, closing (towards phi0) when stretched
        length = spring_length(epj, ph)
        return k * (length - l0) * epj["l_oc"] * epj["l_od"] * math.sin(ph) / length

    # dphi/dt = s (w_A - w_B); J_A dw_A/dt = -s M; J_B dw_B/dt = +s M
    def deriv(state):
        ph, a, b = state
        m = torque(ph)
        return (sense * (a - b), -sense * m / ja, sense * m / jb)

    state, t, dt, t_end = (phi, wa, wb), 0.0, 2e-6, None
    if phi - phi0 > 1e-12 or sense * (wa - wb) > 0:
        while t < 1.0:
            k1 = deriv(state)
            k2 = deriv(tuple(x + 0.5 * dt * d for x, d in zip(state, k1)))
            k3 = deriv(tuple(x + 0.5 * dt * d for x, d in zip(state, k2)))
            k4 = deriv(tuple(x + dt * d for x, d in zip(state, k3)))
            nxt = tuple(x + dt / 6 * (a + 2 * b + 2 * c + d) for x, a, b, c, d in zip(state, k1, k2, k3, k4))
            if nxt[0] - phi0 <= 0 and sense * (nxt[1] - nxt[2]) < 0:
                frac = (state[0] - phi0) / (state[0] - nxt[0]) if state[0] != nxt[0] else 1.0
                state = tuple(x + frac * (y - x) for x, y in zip(state, nxt))
                t_end = t + frac * dt
                break
            state, t = nxt, t + dt
    else:
        t_end = 0.0
    w_end = (ja * state[1] + jb * state[2]) / (ja + jb)
    return {"J_A": ja, "J_B": jb, "omega_A0": wa, "omega_B0": wb, "phi0_takeoff": phi, "t_end": t_end,
            "omega_end": w_end if t_end is not None else None,
            "jumpsim_omega_final": run.get("omega_final"),
            "jumpsim_t_relock_after_takeoff": (run["t_relock"] - t0) if finite(run.get("t_relock")) else None}


def mechanism_checks(model, run, rows):
    """The EPJ of the baseline jump against the paper's mechanism (issue 19's checks 1-3 and 5).

    From the jump's trajectory rows (every output step and both rows of every event instant) and its
    result: whether the spring is in tension whenever the EPJ is open, how far and how long it opens,
    whether its opening passes a maximum in the air and it relocks while closing, whether a stop on
    the EPJ is reached, when it is released, and where the spring's end C sits on the module.
    """
    epj = model.get("epj") or {}
    if not epj or not run:
        return []
    t_rel, t_to, t_lock = run.get("t_release"), run.get("t_takeoff"), run.get("t_relock")
    checks = []

    def add(name, requirement, value, holds):
        checks.append({"name": name, "requirement": requirement, "value": value, "holds": bool(holds)})

    open_rows = [r for r in rows if finite(t_rel) and float(r["t"]) >= t_rel and
                 (not finite(t_lock) or float(r["t"]) < t_lock) and float(r["phi"]) > epj["phi0"] + 1e-12]
    forces = [float(r["spring_force"]) for r in open_rows]
    lengthens = 0 < epj["phi0"] < math.pi and all(0 < float(r["phi"]) < math.pi for r in open_rows)
    add("tension", "whenever the EPJ is open the spring is longer than its natural length, and opening lengthens it",
        f"spring force {g(min(forces), 3)} N at least while open" if forces else "never open",
        bool(forces) and min(forces) > 0 and lengthens)
    widest = run.get("epj_max_opening")
    add("widest opening", ">= 5 deg", f"{math.degrees(widest):.2f} deg" if finite(widest) else "never open",
        finite(widest) and math.degrees(widest) >= 5)
    air = (t_lock - t_to) if finite(t_lock) and finite(t_to) else None
    add("open in the air", ">= 10 ms from take-off to relock",
        f"{1e3 * air:.2f} ms" if air is not None else "no relock", air is not None and air >= 0.010)
    t_w = run.get("t_epj_max_opening")
    add("widest in the air", "phi passes its maximum after take-off",
        f"widest at {1e3 * t_w:.3f} ms, take-off at {1e3 * t_to:.3f} ms" if finite(t_w) and finite(t_to) else "-",
        finite(t_w) and finite(t_to) and t_w > t_to)
    closing = None
    if finite(t_lock):
        before = [r for r in rows if float(r["t"]) < t_lock - 1e-12]
        at = [r for r in rows if abs(float(r["t"]) - t_lock) <= 1e-12]
        if before and at:
            closing = float(before[-1]["phi"]) > float(at[0]["phi"])
    add("relocks while closing", "the switch relocks at phi0 with phi falling",
        "no relock" if closing is None else ("phi falling at the relock" if closing else "phi not falling"), bool(closing))
    hit = epj_stops_reached(model, run)
    add("no EPJ stop", "no stop on the EPJ is reached", ", ".join(hit) if hit else "none reached", not hit)
    frac = t_rel / t_to if finite(t_rel) and finite(t_to) and t_to > 0 else None
    add("release", "near the start of the jump (the paper: the moment the jump begins)",
        f"at {1e3 * t_rel:.3f} ms, {100 * frac:.0f} % of the stance" if frac is not None else "never released",
        frac is not None and frac <= 0.2)
    module = next((b for b in model["bodies"] if b["name"] == epj.get("module")), None)
    pts = (module or {}).get("points") or {}
    poly = [pts[v] if isinstance(v, str) else v for v in (module or {}).get("outline") or []]
    c = point_c(epj)
    if len(poly) >= 3:
        outside = distance_to_polygon(c, poly)
        if outside == 0:
            where = f"inside the outline, {mm(edge_distance(c, poly))} from its edge"
        elif outside <= C_ON_OUTLINE_TOL:
            where = f"on the outline's edge ({1e6 * outside:.1f} um outside it)"
        else:
            where = f"{mm(outside)} outside the outline: the module needs an arm of that length"
        holds = outside <= C_ON_OUTLINE_TOL
    else:
        where, holds = "the module has no outline polygon", False
    add("spring end C on its body", f"C on the module's outline (its arm included), within {C_ON_OUTLINE_TOL * 1e3:g} mm",
        f"{where}; C is {mm(epj.get('l_oc'))} from O", holds)
    return checks


def epj_stops_reached(model, run):
    """The names of the stops on the EPJ that a jump's events reach."""
    names = {st.get("name") for st in model.get("stops", []) if st.get("joint") == "epj"}
    return [e["name"] for e in (run or {}).get("events", []) if e["name"].split(":", 1)[-1] in names]


def relocks_in_air(run):
    t_to, t_lock = (run or {}).get("t_takeoff"), (run or {}).get("t_relock")
    return finite(t_to) and finite(t_lock) and t_lock >= t_to


def crossing_checks(model, runs):
    """At each of the paper's zero crossings: whether the jump reaches a stop on the EPJ and relocks in the air."""
    out = []
    for name, (param, value) in CROSSING_SET.items():
        run = runs.get(name)
        if not run:
            out.append({"case": name, "param": param, "value": value, "status": None, "stops": None, "relocks_in_air": None})
            continue
        out.append({"case": name, "param": param, "value": value, "status": run.get("status"),
                    "stops": epj_stops_reached(model, run), "relocks_in_air": relocks_in_air(run),
                    "epj_max_opening": run.get("epj_max_opening"), "omega_final": run.get("omega_final")})
    return out


def relock_counts(sweeps):
    """For each sweep, how its points with the EPJ end (the `epj_end` column): relocked in the air, never
    released (`shut`: the rigid robot's jump), resting on a stop (`on_stop`), still
    open at landing (`open`), or not landed at all (a failed status). `on_stop` is also a module that the
    stance holds on the switch's stop at phi0 after the release."""
    out = {}
    for name in ("sweep_stiffness", "sweep_joint_x", "sweep_joint_y", "sweep_grid_xyk"):
        s = sweeps.get(name)
        if not s or not s.ok() or "epj_end" not in s.rows[0]:
            continue
        rows = [r for r in s.rows if "epj" not in r or num(r["epj"]) in (True, 1.0)]
        count = lambda pred: sum(1 for r in rows if pred(r))
        out[name] = {
            "points": len(rows),
            "relock_in_air": count(lambda r: r["epj_end"] == "relocked" and
                                   relocks_in_air({"t_takeoff": num(r["t_takeoff"]), "t_relock": num(r["t_relock"])})),
            "never_opened": count(lambda r: r["epj_end"] == "shut"),
            "on_stop": count(lambda r: r["epj_end"] == "on_stop"),
            "open_at_landing": count(lambda r: r["epj_end"] == "open"),
            "not_landed": count(lambda r: r["status"] != "ok"),
        }
    return out


def beyond_baseline_text(crossings, relocks):
    lines = ["Beyond the baseline jump (generated from `results/run_k_zero.json`, `run_x_zero.json`, `run_y_zero.json`, "
             "each the baseline with one value at the paper's zero crossing, and from the sweeps' `t_takeoff` and "
             "`t_relock` columns):", ""]
    rows = []
    for c in crossings:
        if c["status"] is None:
            rows.append([c["case"], f"`{c['param']}` = {g(c['value'])}", "not run", "-", "-"])
            continue
        rows.append([c["case"], f"`{c['param']}` = {g(c['value'])}", c["status"],
                     ", ".join(c["stops"]) if c["stops"] else "none",
                     "yes" if c["relocks_in_air"] else "**no**"])
    lines.append(md_table(["crossing", "value", "status", "EPJ stops reached", "relocks in the air"], rows))
    lines.append("")
    share = []
    for name, c in relocks.items():
        pct = lambda n: f"{n} ({100 * n / c['points']:.1f} %)" if c["points"] else str(n)
        share.append([f"`configs/{name}.json`", c["points"], pct(c["relock_in_air"]), pct(c["never_opened"]),
                      pct(c["on_stop"]), pct(c["open_at_landing"]), pct(c["not_landed"])])
    if share:
        lines.append(md_table(["sweep", "points with the EPJ", "relock in the air", "never released", "land on a stop (held at phi0, or on the opening stop)",
                               "land open", "did not land"], share))
        lines.append("")
        lines.append("The issue's goals: every point of the three paper sweeps relocks in the air, and at least 90 % "
                     "of the xyk grid. A point whose EPJ is never released, or stays held at phi0 after its release, jumps as the rigid robot.")
    return "\n".join(lines)


def mechanism_text(checks, aerial, spring):
    lines = ["The baseline jump's EPJ against the paper's mechanism (generated from `results/run_epj.csv` and "
             "`run_epj.json`): the paper releases the switch the moment the jump begins, rotates the EPJ open "
             "during take-off while its spring is stretched, and the spring's tension pulls it shut in the air, "
             "where the switch relocks at phi = phi0.", ""]
    lines.append(md_table(["check", "the paper's mechanism", "this prototype", "holds"],
                          [[c["name"], c["requirement"], c["value"], "yes" if c["holds"] else "**no**"] for c in checks]))
    lines.append("")
    held = sum(1 for c in checks if c["holds"])
    lines.append(f"**{held} of {len(checks)} checks hold.** The spring is preloaded in {spring.get('preload', '?')} "
                 f"(natural length {mm(spring.get('natural_length'))}, {mm(spring.get('cd_shut'))} shut) and the "
                 f"EPJ opens {spring.get('opens', '?')}.")
    if aerial:
        lines.append("")
        te, tr = aerial["t_end"], aerial.get("jumpsim_t_relock_after_takeoff")
        model_says = (f"t_end = {1e3 * te:.3f} ms after take-off, omega_end = {omega_fmt(aerial['omega_end'])}"
                      if te is not None else "the EPJ does not close within 1 s")
        jumpsim_says = (f"relock {1e3 * tr:.3f} ms after take-off" if tr is not None else "no relock") + \
            f", omega_final = {omega_fmt(aerial['jumpsim_omega_final'])}"
        lines.append("**The paper's own aerial model** (Eqs. 1-6) from jumpsim's state at take-off: mechanism A (rear "
                     f"frame and leg, J_A = {g(aerial['J_A'], 3)} kg m^2 about O) at {omega_fmt(aerial['omega_A0'])} "
                     f"and B (the body, J_B = {g(aerial['J_B'], 3)} kg m^2) at {omega_fmt(aerial['omega_B0'])}, "
                     f"phi = {aerial['phi0_takeoff']:.4f} rad, turned about a fixed O by the spring's torque until phi = "
                     f"phi0, then the switch's impact conserving J_A omega_A + J_B omega_B: {model_says}; jumpsim: "
                     f"{jumpsim_says}.")
        lines.append("")
        lines.append("Eq. 4 as printed applies M(t) with the same sign to A and B; the spring's torque is internal, so "
                     "it acts on them with opposite signs (Eq. 5's phi = phi(t0) - dtheta_A - dtheta_B counts theta_B "
                     "the other way round, which makes the two readings one). Either way J_A omega_A + J_B omega_B is "
                     "conserved about the fixed O, so the model's omega_end is fixed at take-off. What it leaves out: O "
                     "itself moves (the pin's force accelerates both parts), the parts' CoMs move relative to the "
                     "system's, so translation couples to rotation (jumpsim conserves the angular momentum about the "
                     "moving system CoM, not about O), and the inertias about O change as the parts turn.")
    return "\n".join(lines)


def inertia_rows(model):
    """Each body's inertia against the largest a body of its mass can have within its extent.

    A mass m whose every particle lies within r_max of the CoM has an inertia about the CoM of at
    most m r_max^2 (all of it on the rim). r_max is the farthest of the body's named points and
    outline vertices from its CoM, so a model inertia above that bound cannot be built.
    """
    rows = []
    for b in model.get("bodies", []):
        try:
            m, inertia, com = float(b["mass"]), float(b["inertia"]), b["com"]
        except (KeyError, TypeError, ValueError):
            continue
        named = b.get("points") or {}
        # an outline vertex is [x, y] or the name of one of the body's points
        pts = list(named.values()) + [named.get(v, com) if isinstance(v, str) else v for v in b.get("outline") or []]
        r_max = max((math.hypot(p[0] - com[0], p[1] - com[1]) for p in pts), default=0.0)
        bound = m * r_max ** 2
        rows.append({"body": b.get("name"), "mass": m, "inertia": inertia, "r_max": r_max, "bound": bound,
                     "ratio": inertia / bound if bound > 0 else math.inf, "realisable": inertia <= bound})
    return rows


def inertia_text(rows):
    lines = ["A body of mass m whose material lies within r_max of its CoM has an inertia of at most m r_max^2 "
             "(all of it on the rim); r_max is the farthest of the body's named points and outline vertices from "
             "its CoM (generated from the model):", ""]
    lines.append(md_table(["body", "mass", "inertia (kg m^2)", "r_max", "m r_max^2 (kg m^2)", "inertia / bound", "realisable"],
                          [[f"`{r['body']}`", f"{1000 * r['mass']:.2f} g", g(r["inertia"], 3), mm(r["r_max"]), g(r["bound"], 3),
                            f"{r['ratio']:.2f}", "yes" if r["realisable"] else "**no**"] for r in rows]))
    bad = [r["body"] for r in rows if not r["realisable"]]
    lines.append("")
    lines.append("Every inertia is realisable by its body's mass and size." if not bad else
                 "Not realisable: " + ", ".join(f"`{b}`" for b in bad) + " (more inertia than its mass can have within its extent).")
    return "\n".join(lines)


PAPER_MASSES = {"total": 0.15226, "body": 0.1188, "leg": 0.03346}  # kg, the paper's Sec. III


def mass_text(model):
    """The model's masses against the paper's: the total, the EPJ's body, and the rest (the leg module)."""
    masses = {b.get("name"): float(b.get("mass", 0)) for b in model.get("bodies", [])}
    body = (model.get("epj") or {}).get("body")
    if body not in masses:
        return "No EPJ body: the masses are not compared with the paper's."
    ours = {"total": sum(masses.values()), "body": masses[body], "leg": sum(v for k, v in masses.items() if k != body)}
    same = all(abs(ours[k] - PAPER_MASSES[k]) <= 5e-6 for k in ours)
    parts = ", ".join(f"{k} {1000 * ours[k]:.2f} g (paper {1000 * PAPER_MASSES[k]:.2f} g)" for k in ("total", "body", "leg"))
    return (f"Masses: {parts}; the leg module is every body but `{body}`. " +
            ("They are the paper's." if same else "**They are not the paper's.**"))


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def write_md(path, ctx):
    rows, trs, model = ctx["rows"], ctx["trends"], ctx["model"]
    figdir = os.path.relpath(ctx["figures"], os.path.dirname(os.path.abspath(path)) or ".")
    epj = model.get("epj", {})
    L = []
    L.append("# Reproducing the seed paper with jumpsim")
    L.append("")
    L.append("<!-- Generated by scripts/report.py from jumpsim's outputs (scripts/reproduce.sh). Do not edit: "
             "re-run scripts/reproduce.sh. -->")
    L.append("")
    L.append("Li et al., *Modeling and Simulation of an Elastic Passive Joint for Non-flipping Jumping Robot*: "
             "issue 5's target table and trends, checked against jumpsim on "
             f"`{ctx['model_file']}`. Generated by `scripts/reproduce.sh` (which runs every study, then "
             "`scripts/report.py`); every number below is read from jumpsim's outputs in `results/`, none is typed. "
             "The machine-readable twin is [`reproduction.json`](reproduction.json), which "
             "`tests/test_reproduction.cpp` re-simulates.")
    L.append("")
    vers = ctx["versions"]
    L.append("**jumpsim**: " + ("unknown (no manifests)" if not vers else "") + "; ".join(f"version {v} commit `{c}` ({n} output files)" for (v, c), n in vers.items())
             + (" - outputs from more than one build!" if len(vers) > 1 else "") + ".")
    L.append(f"**Model**: `{ctx['model_file']}` ({model.get('name', '')}): baseline EPJ stiffness "
             f"{g(epj.get('stiffness'))} N/m, joint O at x = {mm(epj.get('joint_x'))}, y = {mm(epj.get('joint_y'))}.")
    if ctx["missing"]:
        L.append("")
        L.append("**Missing inputs** (not run; their rows and trends are marked n/a): " +
                 ", ".join(f"`{m}`" for m in ctx["missing"]))
    L.append("")

    # target table
    L.append("## Target table")
    L.append("")
    trows = []
    n_in = 0
    for r in rows:
        disp = display_of(r["unit"], r["output"] if r["kind"] == "run" else "joint")
        tol = TOLERANCE_TEXT.get(r["case"], show(r["tolerance"], disp))
        if r["case"] == "zero_stiffness":
            tol = f"1 % ({show(r['tolerance'], disp)})"
        val = show(r["value"], disp) if r["value"] is not None else f"n/a ({r.get('status')})"
        dev = show(r["deviation"], disp, signed=True)
        if r["deviation"] is not None and abs(r["paper"]) > r["tolerance"]:
            dev += f" ({100 * r['deviation'] / abs(r['paper']):+.1f} %)"
        n_in += bool(r["within"])
        trows.append([r["quantity"], show(r["paper"], disp), tol, val, dev, "yes" if r["within"] else "**no**"])
    L.append(md_table(["quantity", "paper", "tolerance", "jumpsim", "deviation", "within tolerance"], trows))
    L.append("")
    L.append(f"**{n_in} of {len(rows)} rows within tolerance.** Rows 1-8 are one jump each "
             "(`jumpsim run configs/prototype.json --json`, with `--set /epj/enabled=false` for the rows without "
             "EPJ: `results/run_no_epj.json`, `results/run_epj.json`); heights are jump_height (the CoM's rise from "
             "the crouched start), distances jump_distance (the CoM's travel to landing). Rows 9-11 are the zero "
             "crossings of omega_final found by `jumpsim optimize configs/zero_*.json` (scan, then NLopt inside the "
             "bracket), each with the other parameters at the baseline:")
    L.append("")
    for r in rows:
        if r["kind"] != "zero_crossing":
            continue
        b = r.get("bounds") or [None, None]
        disp = display_of(r["unit"], "joint")
        t = (f"- {r['quantity']} (`{r['study']}`, `{r.get('param')}` in {show(b[0], disp)} .. {show(b[1], disp)}, "
             f"{r.get('scan')} scan points, xtol {g(r.get('xtol_abs'))}): ")
        if r["value"] is not None:
            t += f"crossing at {show(r['value'], (disp[0], disp[1], disp[2] + 3))}"
        else:
            t += "no crossing"
        if r.get("failed_scan_points"):
            t += f"; {r['failed_scan_points']} scanned points failed"
        if r.get("note"):
            t += f"; {r['note']}"
        L.append(t + ".")
    L.append("")
    L.append("The test `tests/test_reproduction.cpp` re-runs these rows in-process and fails if a row marked within "
             "tolerance leaves it, or if any value moves from the one above by more than 1e-6 relative "
             "(one jump) or 1e-4 relative (zero crossings).")
    L.append("")

    # leg
    L.append("## Which body is the \"leg\"")
    L.append("")
    L.append(ctx["leg_text"])
    L.append("")

    L.append("## Are the inertias realisable?")
    L.append("")
    L.append(inertia_text(ctx["inertias"]))
    L.append("")
    L.append(mass_text(model))
    L.append("")

    L.append("## The EPJ's mechanism against the paper's")
    L.append("")
    L.append(mechanism_text(ctx["mechanism"], ctx["aerial"], ctx["spring"]))
    L.append("")
    L.append(beyond_baseline_text(ctx["crossings"], ctx["relocks"]))
    L.append("")

    # trends
    L.append("## The paper's trends")
    L.append("")
    L.append("Each checked on the ok rows of the sweep CSVs (`results/sweep_stiffness.csv`, `sweep_joint_x.csv`, "
             "`sweep_joint_y.csv`; rows that failed are left out and counted). A few points of each (listed in "
             "`reproduction.json` under `check`) are re-simulated by the test, which re-applies the same criterion.")
    L.append("")
    L.append(md_table(["trend", "holds", "numbers"],
                      [[t["claim"], "yes" if t["holds"] else "**no**", t["text"]] for t in trs]))
    L.append("")
    L.append("Criteria (the paper's words made numeric):")
    L.append("")
    for t in trs:
        if t["criterion"]:
            L.append(f"- *{t['name']}*: {t['criterion']}.")
    L.append("")

    # figures
    L.append("## Figures")
    L.append("")
    grid = ctx["sweeps"]["sweep_grid_xyk"]
    kslice = nearest_axis(grid, "stiffness", epj.get("stiffness"))
    yslice = nearest_axis(grid, "joint_y", epj.get("joint_y"))
    figs = [
        ("fig3_trajectory.png", "Fig. 3: the jump with (a-c) and without (d-f) the EPJ: the sequence, the take-off "
         "stage with the paths of the joints, and every body's angular velocity against time "
         "(`results/run_epj.csv`, `results/run_no_epj.csv`)."),
        ("fig4_joint_x.png", "Fig. 4(a): omega_final against the x of the EPJ joint O, with and without EPJ "
         "(`results/sweep_joint_x.csv`); the paper's 30.35 mm and the prototype's x marked."),
        ("fig4_joint_y.png", "Fig. 4(b): omega_final against the y of O (`results/sweep_joint_y.csv`); the paper's "
         "3.7 mm and the prototype's y marked."),
        ("fig5_stiffness.png", "Fig. 5: omega_final, jump height and distance against the EPJ stiffness, with and "
         "without EPJ (`results/sweep_stiffness.csv`); the paper's 1566 N/m and the prototype's stiffness marked."),
        ("k_vs_joint_x.png", "Not in the paper: the non-flipping design curve k*(joint_x) (`results/trace_k_vs_x.csv`, "
         "dashed) over the heat map of omega_final against joint x and stiffness from `results/sweep_grid_xyk.csv` "
         f"at the grid's joint y nearest the prototype's ({mm(yslice)}; the trace is at {mm(epj.get('joint_y'))})."),
        ("heatmap_xy.png", "Not in the paper: omega_final over joint x and y at the grid's stiffness nearest the "
         f"baseline ({g(kslice)} N/m; baseline {g(epj.get('stiffness'))} N/m), with its zero contour "
         "(`results/sweep_grid_xyk.csv`)."),
        ("landing_pitch_robustness.png", "Not in the paper: landing pitch under manufacturing scatter "
         f"(`results/robustness.csv`): {ctx['robust_text']}."),
        ("landing_pitch_xy.png", f"Not in the paper: landing pitch over joint x and y at {g(kslice)} N/m "
         "(`results/sweep_grid_xyk.csv`)."),
    ]
    trace = ctx.get("trace_text")
    for f, cap in figs:
        ok = os.path.isfile(os.path.join(ctx["figures"], f))
        L.append(f"![{f}]({figdir}/{f})" if ok else f"*(figure {f} missing)*")
        L.append("")
        L.append(cap + (f" {trace}" if f == "k_vs_joint_x.png" and trace else ""))
        L.append("")

    # statuses
    L.append("## Failed points")
    L.append("")
    srows = []
    for name, s in ctx["sweeps"].items():
        if not s.ok():
            srows.append([f"`{name}`", "missing", "", ""])
            continue
        st = s.statuses()
        bad = {k: v for k, v in st.items() if k != "ok"}
        srows.append([f"`configs/{name}.json`", len(s.rows), st.get("ok", 0), status_text(bad) or "none"])
    for name, z in ctx["zeros"].items():
        if z is None:
            continue
        if "curve" in z:
            failed = sum(c.get("failed_scan_points", 0) for c in z["curve"])
            scanned = sum(len(c.get("scan", [])) for c in z["curve"])
            none = sum(1 for c in z["curve"] if not c.get("roots"))
            srows.append([f"`configs/{name}.json`", f"{z.get('simulations')} simulations ({scanned} scanned)",
                          scanned - failed, f"{failed} scanned points failed; {none} trace values without a root"])
        else:
            bad = {}
            for p in z.get("scan", []):
                if p.get("status") != "ok":
                    bad[p.get("status")] = bad.get(p.get("status"), 0) + 1
            srows.append([f"`configs/{name}.json`", f"{z.get('simulations')} simulations ({len(z.get('scan', []))} scanned)",
                          len(z.get("scan", [])) - sum(bad.values()), (status_text(bad) or "none") + " (scan)"])
    L.append(md_table(["study", "points", "ok", "not ok, by status"], srows))
    L.append("")
    L.append("A failed point is a result: `invalid_model` means that the point's geometry is refused (a body below "
             "the ground), `slip` that the foot slid, `no_takeoff`/`timeout` that the jump did not complete. A jump "
             "that lands is `ok` whatever its EPJ did; how the EPJ ended is in the table beside the mechanism checks.")
    L.append("")

    # calibration
    if ctx.get("calibration") is not None:
        L.append("## Calibration (`--calibrate`)")
        L.append("")
        L.append(ctx["calibration"])
        L.append("")

    # what does not match
    L.append("## What does not match, and why")
    L.append("")
    bad_rows = [r for r in rows if not r["within"]]
    bad_trends = [t for t in trs if not t["holds"]]
    if not bad_rows and not bad_trends:
        L.append("Every row is within tolerance and every trend holds.")
    else:
        L.append("Generated from the table and the trends above:")
        L.append("")
        for r in bad_rows:
            disp = display_of(r["unit"], r["output"] if r["kind"] == "run" else "joint")
            if r["value"] is None:
                L.append(f"- **{r['quantity']}**: no value ({r.get('status')}{'; ' + r['note'] if r.get('note') else ''}).")
            else:
                L.append(f"- **{r['quantity']}**: {show(r['value'], disp)} against {show(r['paper'], disp)}, off by "
                         f"{show(abs(r['deviation']), disp)} = {abs(r['deviation']) / r['tolerance']:.1f} x the tolerance.")
        for t in bad_trends:
            L.append(f"- trend **{t['claim']}** does not hold: {t['text']}.")
    partial = [t for t in trs if t["holds"] and t["numbers"].get("failed_points")]
    if partial:
        L.append("")
        L.append("Trends that hold only on part of their sweep (the other points failed, generated):")
        L.append("")
        for t in partial:
            nb = t["numbers"]
            fx = fmt_axis(t["check"]["series"][0]["param"].split("/")[-1]) if t["check"]["series"] else g
            L.append(f"- **{t['claim']}**: checked on {fx(nb['ok_range'][0])} .. {fx(nb['ok_range'][1])} of the sweep's "
                     f"{fx(nb['sweep_range'][0])} .. {fx(nb['sweep_range'][1])}; not ok: {status_text(nb['failed_points'])}.")
    L.append("")
    sf = ctx["spring"]
    L.append("Facts of the model that the explanation below refers to (generated): the EPJ spring is "
             + (f"{mm(sf.get('natural_length'))} long unloaded and {mm(sf.get('cd_shut'))} long (CD) with the EPJ "
                f"shut, so it is preloaded in **{sf.get('preload')}**; the EPJ opens **{sf.get('opens')}**; "
                if sf else "")
             + ("`epj.module_origin` is **set** " + f"({mm(sf['module_origin'][0])}, {mm(sf['module_origin'][1])}): "
                "moving O moves only the axis" if sf.get("module_origin") else
                "`epj.module_origin` is **not set**: moving O moves the whole rear frame and the leg with it")
             + "; " + opening_text(ctx["opening"]) + ".")
    L.append("")
    L.append(EXPLANATION)
    L.append("")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(L))


EXPLANATION = """Why (hand-written; the numbers it rests on are in the tables above and in the commands named):

- **The flight cannot change omega_final.** After take-off only internal forces act, so the angular momentum
  about the CoM is fixed; the relock at phi0 is a plastic impact between body and rear frame that keeps it, and
  the relocked robot has the rigid robot's shape. So omega_final = H_takeoff / I_rigid: the EPJ acts only through
  the stance, by letting the body turn against the leg while the ground pushes. Its visible swing in the air,
  open, widest and pulled shut by the spring, changes the body's and the leg's rates (the paper's Fig. 3(c)),
  not the final rate.
- **The sense of the opening.** The prototype's EPJ opens clockwise: in stance the ground force's moment about
  O turns the leg clockwise against the body (the body pitches up against the leg) and stretches the spring;
  the leg-stop impact at take-off slows that opening without reversing it, so the EPJ is still opening in the air,
  is widest there, and is pulled shut by the spring. A counter-clockwise EPJ, as the paper's "counterclockwise
  moment M_A on the leg" reads in a frame facing right, is pushed onto the switch through the whole stance by
  that same moment, and opens only at the take-off impact: then the stance is the rigid robot's and omega_final
  stays the rigid robot's (a least-squares fit of every row with a counter-clockwise tension EPJ ends with
  omega_final the same with and without the EPJ in every case).
- **The take-off rates conflict with the paper's own mechanism.** The paper's leg at +29.99 rad/s and body at
  -0.02 rad/s at take-off is a counter-clockwise rate of the leg against the body of 30 rad/s. On a clockwise EPJ
  that is closing at take-off, so its widest opening would be in stance, not in the air; on a counter-clockwise
  one it is opening, but that sense cannot suppress the flip (above). The paper's aerial model says the same
  from the other side: with both mechanisms' rates positive or near zero at take-off, Eqs. 4-6 conserve
  J_A omega_A + J_B omega_B and cannot end at -0.37 rad/s. The fit keeps the mechanism and pays with the
  leg's rate row. Weighting that row 100 times more in `configs/calibrate_prototype.json` (the only change,
  from the committed prototype, 6,512 simulations) moved the leg's take-off rate only from -4.5 to -2.3 rad/s,
  while the EPJ's opening fell to 4.1 deg, its spring's tension to 0.30 N and the rigid robot's omega_final to
  -2.38 rad/s against the paper's -3.46 (objective 109,679 against the committed fit's 1,285).
- **The stiffness trend has the other sign.** A tension spring resists the opening: the stiffer it is, the less
  the EPJ opens in stance and the closer the robot comes to the rigid one, so omega_final falls with the
  stiffness (Fig. 5 above). The paper has it rise through zero at 1566 N/m to a backward flip above it, which
  needs a spring that helps the opening the harder the stiffer it is: a spring in compression, the mechanism of
  `configs/alternatives/prototype_compression.json`. With tension the crossing near 1566 N/m is one from a
  backward flip below it to a forward flip above it.
- **Where the EPJ does not relock in the air.** The tension EPJ's opening in stance grows fast as O moves
  forward or down from the baseline, and with it the backward spin: a few millimetres past the crossings the
  robot flips backward at several rad/s, the module swings open onto its 1 rad stop (or is still swinging when
  the robot lands) and the switch never relocks (the sweep table beside the mechanism checks). The paper's
  Fig. 4 shows the EPJ working over the whole 20-60 mm range; a spring stiff enough to hold the far positions
  shut would be rigid at the baseline.
- **The joint-y trend's one step against it is that boundary.** Below y = 0.5 mm the module ends on its 1 rad
  stop and the robot flies rigid in that opened shape, whose inertia is larger than the relocked robot's
  (at y = 0: 2.03e-4 kg m^2 from angular_momentum_takeoff / omega_final, against 1.73e-4 relocked at 0.5 mm), so
  the angular momentum it takes off with gives it a smaller rate: omega_final steps up by 0.13 rad/s where the
  relock begins (`results/sweep_joint_y.csv`, its `epj_end` column) and falls with y on either side.
- **Moving O moves only the axis (`epj.module_origin`).** The paper's Fig. 4 has the joint position change
  omega_final little without the EPJ. If moving O moves the rear frame, the leg and the foot (jumpsim's default),
  the rigid robot itself changes: a small shift of the foot across the thrust line changes its spin a lot.
  In a CAD-derived multibody model moving a revolute joint moves its frames, not the parts; `module_origin`
  models that (O is only the axis, the spring's C and D move with it, no mass moves). The signs of the Fig. 4
  trends are the paper's: O forward makes the EPJ turn the robot backward (omega_final rises with x), O up
  forward (falls with y).
- **Distance is where the CoM is at the first touch, so it depends on the landing pitch.** jump_distance is the
  CoM's travel until the first outline point reaches the ground; a robot that lands steeply touches with its CoM
  high and early, one that lands flat touches later and further on, as the paper itself warns for a robot that
  lands leaning back.
- **The compression alternative.** `configs/alternatives/prototype_compression.json` meets every row of the
  table with a spring preloaded in compression, released late in the stance, that opens the EPJ a fraction of a
  degree and relocks it a fraction of a millisecond after take-off: almost all of its effect is the leg-stop
  impact on a briefly free module. It matches the paper's numbers by a mechanism the paper's text contradicts
  (a spring that pushes, no visible swing, no pull shut in the air), so it is kept only to compare against;
  `jumpsim optimize configs/alternatives/calibrate_prototype_compression.json` refits it."""


def nearest_axis(sweep, axis, value):
    if not sweep.ok() or value is None:
        return None
    vals = sorted({num(r[axis]) for r in sweep.rows})
    return min(vals, key=lambda v: abs(v - value))


def calibration_text(cal, model):
    if cal is None:
        return "`--calibration` was given but the file is missing."
    lines = []
    lines.append(f"`jumpsim optimize configs/calibrate_prototype.json`: objective {g(cal.get('objective'), 6)} "
                 f"(sum of weighted squared residuals), {cal.get('evaluations')} evaluations, "
                 f"{cal.get('failed_evaluations')} failed; the fitted model is `{cal.get('model_file') or 'results/calibrate_prototype.model.json'}`.")
    ident = cal.get("identifiability")
    if cal.get("solver") == "ceres" and ident:
        params = ident.get("parameters") or []
        verdicts = {v: [p.get("name") for p in params if p.get("verdict") == v] for v in ("determined", "partly", "not determined")}
        lines.append("")
        lines.append(f"Least squares on Ceres (`{cal.get('algorithm')}`): {cal.get('simulations')} simulations, "
                     f"{cal.get('ceres_termination')} ({cal.get('ceres_message')}). At the fit the targets determine "
                     f"{ident.get('rank')} of the {len(params)} parameter directions (the final Jacobian's singular values "
                     f"above {g(ident.get('rank_tol'), 2)} x the largest, per whole bound width: "
                     + ", ".join(g(v, 3) for v in ident.get("singular_values") or []) + "). "
                     f"Determined: {', '.join(verdicts['determined']) or 'none'}; not determined (carried along from the "
                     f"start): {', '.join(verdicts['not determined']) or 'none'}; the other {len(verdicts['partly'])} partly.")
    lines.append("")
    res = cal.get("residuals") or []
    if res:
        cases = {c.get("name"): c.get("set", {}) for c in (cal.get("optimize") or {}).get("cases", [])}
        lines.append("Its residuals (each target's output in its case: the fitted model with the case's `set`; "
                     "a target >= or <= is one-sided and costs nothing on its side of the bound):")
        lines.append("")
        lines.append(md_table(["case", "set", "output", "target", "value", "residual", "weight x residual^2", "status"],
                              [[r.get("case"), "`" + json.dumps(cases.get(r.get("case"), {})) + "`", r.get("output"),
                                {"min": ">= ", "max": "<= "}.get(r.get("side"), "") + g(r.get("target"), 6),
                                g(r.get("value"), 6), g(r.get("residual"), 3),
                                g(r.get("weighted_square"), 4), r.get("status")] for r in res]))
        lines.append("")
        worst = max(res, key=lambda r: r.get("weighted_square") or 0)
        if finite(cal.get("objective")) and cal["objective"] > 0:
            lines.append(f"The largest term is {worst.get('case')}.{worst.get('output')} "
                         f"({g(worst.get('weighted_square'), 4)}, {100 * worst['weighted_square'] / cal['objective']:.0f} % "
                         "of the objective): the fit trades it against the other targets.")
            lines.append("")
    params = (cal.get("optimize") or {}).get("parameters", [])
    fitted = cal.get("fitted") or {}
    rows, diffs = [], []
    for p in params:
        ptr = p.get("param")
        committed = None
        try:
            node = model
            for tok in ptr.strip("/").split("/"):
                node = node[int(tok)] if isinstance(node, list) else node[tok.replace("~1", "/").replace("~0", "~")]
            committed = node
        except (KeyError, IndexError, ValueError, TypeError):
            pass
        fv = fitted.get(p.get("name"))
        same = finite(fv) and finite(committed) and abs(fv - committed) <= 1e-9 * max(1e-12, abs(committed))
        if finite(fv) and finite(committed) and not same:
            b = p.get("bounds") or [0, 0]
            width = abs(b[1] - b[0]) if len(b) == 2 and b[1] != b[0] else max(abs(committed), 1e-300)
            diffs.append((p.get("name"), abs(fv - committed) / width))
        rows.append([p.get("name"), f"`{ptr}`", g(fv, 8), g(committed, 8), "yes" if same else "**no**"])
    if rows:
        same_n = sum(1 for r in rows if r[-1] == "yes")
        lines.append(f"**{same_n} of {len(rows)} fitted parameters are the committed prototype's.**")
        if same_n < len(rows) and diffs:
            name, rel = max(diffs, key=lambda d: d[1])
            lines.append("")
            lines.append(f"So this re-run of the calibration does **not** give `configs/prototype.json` back: "
                         f"{len(rows) - same_n} parameters differ, the most {name} (by {100 * rel:.2g} % of its bounds' width), at objective "
                         f"{g(cal.get('objective'), 6)}; the table and the trends above are those of the committed "
                         "prototype, not of this fit.")
        lines.append("")
        lines.append("Fitted parameters against `configs/prototype.json` (same: within 1e-9 relative; "
                     "all the same means the calibration reproduces the committed prototype):")
        lines.append("")
        lines.append(md_table(["parameter", "pointer", "fitted", "committed", "same"], rows))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(
        description="Write docs/reproduction.md and docs/reproduction.json from jumpsim's outputs "
                    "(run by scripts/reproduce.sh). Standard library only.",
        epilog="Inputs in RESULTS: run_epj.json, run_no_epj.json (jumpsim run --json), sweep_stiffness.csv, "
               "sweep_joint_x.csv, sweep_joint_y.csv, sweep_grid_xyk.csv, robustness.csv (each with its .csv.json "
               "manifest), zero_stiffness.json, zero_joint_x.json, zero_joint_y.json, trace_k_vs_x.json "
               "(jumpsim optimize --out). Missing inputs are reported, not fatal. Exit 0, or 2 for bad input.")
    p.add_argument("--results", default="results", help="folder with jumpsim's outputs (default: results)")
    p.add_argument("--model", default="configs/prototype.json", help="the model that was run (default: configs/prototype.json)")
    p.add_argument("--md", default="docs/reproduction.md", help="report to write (default: docs/reproduction.md)")
    p.add_argument("--json", default="docs/reproduction.json", help="machine-readable report (default: docs/reproduction.json)")
    p.add_argument("--figures", default="docs/figures", help="folder of the PNGs to embed (default: docs/figures)")
    p.add_argument("--calibration", help="result of jumpsim optimize configs/calibrate_prototype.json, to include")
    a = p.parse_args(argv)

    missing = []
    if not os.path.isfile(a.model):
        fail(f"{a.model}: no such file")
    model = read_json(a.model, missing)
    res = lambda f: os.path.join(a.results, f)
    runs = {c: read_json(res(f"run_{c}.json"), missing) for c in RUN_SET}
    sweeps = {n: Sweep(n, res(f"{n}.csv"), missing)
              for n in ("sweep_stiffness", "sweep_joint_x", "sweep_joint_y", "sweep_grid_xyk", "robustness")}
    zeros = {n: read_json(res(f"{n}.json"), missing) for n in ("zero_stiffness", "zero_joint_x", "zero_joint_y", "trace_k_vs_x")}
    studies = {}
    for n in ("zero_stiffness", "zero_joint_x", "zero_joint_y"):
        path = os.path.join(os.path.dirname(a.model), f"{n}.json")
        if os.path.isfile(path):
            with open(path, encoding="utf-8") as f:
                studies[n] = json.load(f).get("optimize", {})

    rows = finish_rows(run_rows(runs) + zero_rows(zeros, studies))
    trs = trends(sweeps)

    versions = {}
    for s in sweeps.values():
        j = (s.manifest or {}).get("jumpsim")
        if j:
            key = (j.get("version"), j.get("commit"))
            versions[key] = versions.get(key, 0) + 1
    for z in zeros.values():
        j = (z or {}).get("jumpsim")
        if j:
            key = (j.get("version"), j.get("commit"))
            versions[key] = versions.get(key, 0) + 1

    leg, leg_info = leg_text(model, runs.get("epj"))
    rob = sweeps["robustness"]
    robust_text = "not run"
    if rob.ok():
        nf = [num(r["no_flip"]) for r in rob.rows if "no_flip" in r]
        landed = [v for v in nf if v is not None and not (isinstance(v, float) and math.isnan(v))]
        good = sum(1 for v in landed if v is True or v == 1.0)
        robust_text = (f"{good} of {len(rob.rows)} samples ({100 * good / len(rob.rows):.1f} %) land without flipping "
                       f"(|landing pitch| < 90 deg), {len(landed) - good} flip, {len(rob.rows) - len(landed)} did not land")
    trace_text = None
    tr = zeros.get("trace_k_vs_x")
    if tr and tr.get("curve"):
        pts = [(c[tr["trace"]["name"]], r["value"]) for c in tr["curve"] for r in c.get("roots", [])
               if r.get("kind") == "crossing"]
        none = [c[tr["trace"]["name"]] for c in tr["curve"] if not c.get("roots")]
        if pts:
            trace_text = (f"k* runs from {pts[0][1]:.0f} N/m at {mm(pts[0][0])} to {pts[-1][1]:.0f} N/m at "
                          f"{mm(pts[-1][0])} ({len(pts)} crossings over {len(tr['curve'])} joint x values"
                          + (f"; no crossing in the stiffness range at {', '.join(mm(v) for v in none)}" if none else "")
                          + ").")
        elif none:
            trace_text = (f"The trace found no crossing in its stiffness range at any of its {len(none)} joint x values "
                          f"({mm(min(none))} .. {mm(max(none))}): the zero contour of the heat map runs along the "
                          "stiffness axis at one joint x, so no stiffness makes omega_final zero at the others.")
    ctx = dict(rows=rows, trends=trs, model=model, model_file=a.model, figures=a.figures, versions=versions,
               missing=missing, sweeps=sweeps, zeros=zeros, leg_text=leg, robust_text=robust_text,
               trace_text=trace_text, spring=spring_facts(model), inertias=inertia_rows(model),
               opening=opening_facts(model, runs.get("epj"), res("run_epj.csv")))
    epj_rows = _rows(res("run_epj.csv"))
    ctx["mechanism"] = mechanism_checks(model, runs.get("epj"), epj_rows)
    ctx["aerial"] = aerial_model(model, runs.get("epj"), epj_rows)
    ctx["crossings"] = crossing_checks(model, {c: read_json(res(f"run_{c}.json"), missing) for c in CROSSING_SET})
    ctx["relocks"] = relock_counts(sweeps)
    if a.calibration:
        ctx["calibration"] = calibration_text(read_json(a.calibration, missing), model)

    for path in (a.md, a.json):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    doc = {
        "format": FORMAT,
        "generated_by": "scripts/report.py",
        "model_file": a.model,
        "model": model,
        "jumpsim": [{"version": v, "commit": c, "files": n} for (v, c), n in versions.items()],
        "missing_inputs": missing,
        "rows": [{k: r.get(k) for k in ("quantity", "case", "output", "paper", "tolerance", "value", "deviation",
                                        "within", "unit", "kind", "status", "model", "set", "study", "param",
                                        "bounds", "roots", "source") if k in r} for r in rows],
        "trends": [{k: t[k] for k in ("name", "claim", "holds", "criterion", "numbers", "check")} for t in trs],
        "leg": leg_info,
        "inertias": ctx["inertias"],
        "epj_opening": ctx["opening"],
        "mechanism": ctx["mechanism"],
        "aerial_model": ctx["aerial"],
        "crossing_jumps": ctx["crossings"],
        "relocks": ctx["relocks"],
        "statuses": {n: s.statuses() for n, s in sweeps.items() if s.ok()},
    }
    with open(a.json, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, allow_nan=False)
        f.write("\n")
    write_md(a.md, ctx)
    n_in = sum(1 for r in rows if r["within"])
    print(f"report.py: wrote {a.md} and {a.json}: {n_in} of {len(rows)} rows within tolerance, "
          f"{sum(t['holds'] for t in trs)} of {len(trs)} trends hold", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
