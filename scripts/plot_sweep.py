#!/usr/bin/python3
"""Plot a jumpsim sweep CSV (the output of `jumpsim sweep`).

Run it with Debian's own interpreter, /usr/bin/python3, which sees Debian's
python3-matplotlib (another python3 first on PATH may not): scripts/deps.sh installs it.
Standard library + matplotlib (Agg backend, no display) + numpy.

The CSV has the columns index, one per sweep axis, the requested outputs, status, message.
Which columns are axes and which are outputs is read from the manifest FILE.csv.json next
to the CSV (or --manifest); without one, the columns between index and status that are
jumpsim output names are outputs and the others are axes.

Modes:
  lines (default)  chosen outputs (--y, one subplot each) against one axis (--x, default the
                   first numeric non-boolean axis with more than one value), one line per
                   value of a group axis (--group, default the remaining axis with the fewest
                   values, e.g. the boolean `epj`); any other axis is held at one value
                   (--where NAME=VALUE, default the model's own value, else the middle one).
  --heatmap X Y    one heat map per output over two axes, other axes held as above; the
                   zero contour of a signed angular velocity is drawn (the non-flip curve).
  --hist           histogram of each output (per group), e.g. landing_pitch of a random
                   robustness study, with the share of rows that land without flipping.

Rows whose status is not `ok` are never dropped silently: lines have gaps there and each
such row is a marker (at its value if it has one within the ok rows' range, on the upper
or lower edge of the plot if it lies above or below it, on the lower edge if it has none),
one marker shape per status, counted in the legend. Units follow the paper: stiffness in N/m,
joint position in mm, angular velocity in rad/s, height in cm, distance in m, landing pitch
in degrees; unknown columns are plotted raw.

Examples:
  /usr/bin/python3 scripts/plot_sweep.py results/sweep_stiffness.csv --roots --out fig5.png
  /usr/bin/python3 scripts/plot_sweep.py results/sweep_joint_x.csv --y omega_final --vline 0.03035
  /usr/bin/python3 scripts/plot_sweep.py results/sweep_grid_xyk.csv --heatmap joint_x joint_y \\
      --where stiffness=1566 --out heat.png
  /usr/bin/python3 scripts/plot_sweep.py results/robustness.csv --hist --y landing_pitch

Exit 0 on success, 2 for bad input (one line on stderr).
"""

import argparse
import copy
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plotting_common import InputError, Script  # noqa: E402  (beside this script)

PROG = "plot_sweep.py"
SCRIPT = Script(PROG)
fail, warn = SCRIPT.fail, SCRIPT.warn
SCRIPT.need_matplotlib()
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.patches as mpatches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.transforms as mtransforms  # noqa: E402
import numpy as np  # noqa: E402

# The outputs jumpsim sweep knows (sweep/outputs.cpp); used when there is no manifest.
KNOWN_OUTPUTS = [
    "omega_final", "omega_takeoff_body", "omega_takeoff_leg", "jump_height", "apex_height",
    "jump_distance", "landing_pitch", "t_release", "t_takeoff", "t_relock", "t_apex", "t_land",
    "angular_momentum_takeoff", "energy_stored", "energy_kinetic_takeoff", "energy_dissipated",
    "energy_drift", "max_constraint_residual", "steps", "rhs_evaluations", "no_flip",
    "epj_end", "relocked", "omega_landing_body", "angular_momentum_landing",
]

# A categorical output's values in display order, each with its colour (the same in every
# figure); a value not listed here follows, in a colour of its own.
CATEGORIES = {
    "epj_end": [("shut", "#7f7f7f"), ("relocked", "#1f77b4"), ("on_stop", "#ff7f0e"), ("open", "#d62728"),
                ("none", "#c7c7c7")],
}
EXTRA_CATEGORY_COLORS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf"]
# Two discrete colours for a boolean output: false, true.
BOOLEAN_COLORS = ["#d6604d", "#4393c3"]

STATUS_MARKERS = {
    "no_takeoff": "v", "slip": "s", "timeout": "P",
    "solver_failure": "X", "invalid_model": "x", "internal_error": "*",
}

# ----------------------------------------------------------------------------- units


class Unit:
    """How a column is shown: label, scale (display = scale * csv value), unit text."""

    def __init__(self, label, scale=1.0, unit="", signed=False, boolean=False, guides=()):
        self.label, self.scale, self.unit = label, scale, unit
        self.signed = signed      # a sign that matters: zero line, diverging colours
        self.boolean = boolean
        self.guides = guides      # horizontal guide lines (display units)
        self.categories = None    # a categorical column: [(name, colour)], the value is the index

    @property
    def discrete(self):
        """The names of a boolean's or a category's values (index = value), else None."""
        if self.categories:
            return [c[0] for c in self.categories]
        return ["false", "true"] if self.boolean else None

    def colors(self):
        return [c[1] for c in self.categories] if self.categories else BOOLEAN_COLORS

    def text(self):
        return f"{self.label} ({self.unit})" if self.unit else self.label

    def fmt(self, v):
        """A value in display units, for legends and annotations."""
        if self.categories:
            return self.categories[int(v)][0]
        if self.boolean:
            return "true" if v else "false"
        d = v * self.scale
        s = f"{d:.4g}"
        return f"{s} {self.unit}" if self.unit else s


OUTPUT_UNITS = {
    "omega_final": Unit("Final angular velocity ω", 1, "rad/s", signed=True),
    "omega_takeoff_body": Unit("Body angular velocity at take-off", 1, "rad/s", signed=True),
    "omega_takeoff_leg": Unit("Leg angular velocity at take-off", 1, "rad/s", signed=True),
    "jump_height": Unit("Jump height", 100, "cm"),
    "apex_height": Unit("Apex height", 100, "cm"),
    "jump_distance": Unit("Jump distance", 1, "m"),
    "landing_pitch": Unit("Landing pitch", 180 / math.pi, "°", signed=True, guides=(-90, 90)),
    "t_release": Unit("EPJ release time", 1000, "ms"),
    "t_takeoff": Unit("Take-off time", 1000, "ms"),
    "t_relock": Unit("EPJ relock time", 1000, "ms"),
    "t_apex": Unit("Apex time", 1, "s"),
    "t_land": Unit("Landing time", 1, "s"),
    "angular_momentum_takeoff": Unit("Angular momentum at take-off", 1, "kg m²/s", signed=True),
    "energy_stored": Unit("Energy stored in the EPJ", 1000, "mJ"),
    "energy_kinetic_takeoff": Unit("Kinetic energy at take-off", 1000, "mJ"),
    "energy_dissipated": Unit("Energy dissipated", 1000, "mJ"),
    "energy_drift": Unit("Energy drift", 1, "J", signed=True),
    "max_constraint_residual": Unit("Max constraint residual", 1, "m"),
    "steps": Unit("Solver steps"),
    "rhs_evaluations": Unit("Right-hand side evaluations"),
    "no_flip": Unit("Lands without flipping", 1, "", boolean=True),
    "relocked": Unit("EPJ relocked in flight", 1, "", boolean=True),
    "epj_end": Unit("How the EPJ ended"),
    "omega_landing_body": Unit("Body angular velocity at landing", 1, "rad/s", signed=True),
    "angular_momentum_landing": Unit("Angular momentum at landing", 1, "kg m²/s", signed=True),
}

LENGTH_KEYS = {"joint_x", "joint_y", "natural_length", "l_oc", "l_od", "foot_x"}


def axis_unit(name, param, model):
    """Unit of a sweep axis, from its JSON pointer (manifest) or, failing that, its name."""
    key = (param or "").rstrip("/").split("/")[-1] if param else name
    low = name.lower()
    if param == "/epj/enabled" or (not param and low == "epj"):
        return Unit("EPJ", boolean=True)
    if param == "/epj/stiffness" or (not param and low in ("k", "stiffness")):
        return Unit("EPJ stiffness k", 1, "N/m")
    if key == "joint_x" or (not param and low in ("x", "joint_x")):
        return Unit("Joint x", 1000, "mm")
    if key == "joint_y" or (not param and low in ("y", "joint_y")):
        return Unit("Joint y", 1000, "mm")
    if key in LENGTH_KEYS:
        return Unit(name.replace("_", " "), 1000, "mm")
    if key == "mass":
        owner = body_of(param, model)
        return Unit(f"{owner} mass" if owner else name.replace("_", " "), 1000, "g")
    if key == "inertia":
        owner = body_of(param, model)
        return Unit(f"{owner} inertia" if owner else name, 1, "kg m²")
    if key == "damping":
        return Unit(name.replace("_", " "), 1, "N s/m")
    if key == "gravity":
        return Unit("Gravity", 1, "m/s²")
    if key == "mu":
        return Unit("Friction coefficient μ")
    if key in ("stiffness",):
        return Unit(name.replace("_", " "), 1, "N/m" if "/springs/" in (param or "") else "")
    if key in ("angle", "phi0", "d_angle", "rest_angle", "offset", "min", "max"):
        return Unit(name.replace("_", " "), 180 / math.pi, "°")
    return Unit(name)


def body_of(param, model):
    parts = (param or "").split("/")
    if len(parts) >= 3 and parts[1] == "bodies" and isinstance(model, dict):
        try:
            return model["bodies"][int(parts[2])]["name"]
        except (KeyError, IndexError, ValueError, TypeError):
            return None
    return None


def model_value(model, pointer):
    """The value at a JSON pointer in the resolved model, or None."""
    if not pointer or not isinstance(model, dict):
        return None
    node = model
    for tok in pointer.split("/")[1:]:
        tok = tok.replace("~1", "/").replace("~0", "~")
        try:
            node = node[int(tok)] if isinstance(node, list) else node[tok]
        except (KeyError, IndexError, ValueError, TypeError):
            return None
    if isinstance(node, bool):
        return 1.0 if node else 0.0
    return float(node) if isinstance(node, (int, float)) else None


# ----------------------------------------------------------------------------- data


def parse_value(s):
    """CSV text -> float (true/false -> 1/0, empty/nan -> nan); None if not a number."""
    t = s.strip().lower()
    if t in ("", "nan", "null", "-nan"):
        return math.nan
    if t == "true":
        return 1.0
    if t == "false":
        return 0.0
    try:
        return float(t)
    except ValueError:
        return None


class Sweep:
    def __init__(self, path, manifest_path=None):
        self.path = path
        if not os.path.isfile(path):
            raise InputError(f"{path}: no such file")
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        rows = [r for r in rows if r]  # a torn or blank last line
        if not rows:
            raise InputError(f"{path}: empty file (no header)")
        self.header = [h.strip() for h in rows[0]]
        for need in ("status",):
            if need not in self.header:
                raise InputError(f"{path}: no column '{need}': not a jumpsim sweep CSV "
                                 f"(columns: {column_list(self.header)})")
        width = len(self.header)
        body = [r for r in rows[1:] if len(r) == width]
        self.torn = len(rows) - 1 - len(body)
        self.n = len(body)
        self.raw = {h: [r[i] for r in body] for i, h in enumerate(self.header)}
        self.status = [s.strip() for s in self.raw["status"]]
        self.message = self.raw.get("message", [""] * self.n)
        self.cols = {}
        self.boolean = set()
        self.categories = {}
        for h in self.header:
            if h in ("status", "message"):
                continue
            vals = [parse_value(s) for s in self.raw[h]]
            if any(v is None for v in vals):
                if h != "index":
                    self.read_categories(h)
                continue
            self.cols[h] = np.array(vals, dtype=float)
            texts = {s.strip().lower() for s in self.raw[h]} - {""}
            if texts and texts <= {"true", "false"}:
                self.boolean.add(h)
        self.ok = np.array([s == "ok" for s in self.status], dtype=bool)

        self.manifest = None
        mpath = manifest_path or path + ".json"
        if manifest_path and not os.path.isfile(manifest_path):
            raise InputError(f"{manifest_path}: no such file")
        if os.path.isfile(mpath):
            try:
                with open(mpath, encoding="utf-8") as f:
                    self.manifest = json.load(f)
            except (OSError, ValueError) as e:
                if manifest_path:
                    raise InputError(f"{mpath}: not a JSON manifest: {e}")
                warn(f"{mpath}: unreadable manifest ({e}); inferring the columns")
        study = (self.manifest or {}).get("study") or {}
        self.model = study.get("model") if isinstance(study.get("model"), dict) else None
        self.mode = study.get("mode")
        self.params = {}
        axes = study.get("axes")
        outputs = study.get("outputs")
        if isinstance(axes, list) and isinstance(outputs, list):
            names = [a.get("name") for a in axes if isinstance(a, dict)]
            if all(n in self.header for n in names) and all(o in self.header for o in outputs):
                self.axes = names
                self.outputs = list(outputs)
                self.params = {a.get("name"): a.get("param") for a in axes if isinstance(a, dict)}
            else:
                warn(f"{mpath}: the manifest's columns do not match {path}; inferring the columns")
                self.manifest, self.model, self.mode = None, None, None
                self.axes, self.outputs = self.infer()
        else:
            self.axes, self.outputs = self.infer()

    def read_categories(self, h):
        """A column of names (epj_end): each name's index in its categories, nan for none."""
        texts = [s.strip() for s in self.raw[h]]
        known = CATEGORIES.get(h, [])
        seen = {t for t in texts if parse_value(t) is None}
        extra = sorted(seen - {name for name, _ in known})
        cats = list(known) + [(name, EXTRA_CATEGORY_COLORS[i % len(EXTRA_CATEGORY_COLORS)]) for i, name in enumerate(extra)]
        code = {name: float(i) for i, (name, _) in enumerate(cats)}
        self.categories[h] = cats
        self.cols[h] = np.array([code.get(t, math.nan) for t in texts], dtype=float)

    def infer(self):
        try:
            lo = self.header.index("index") + 1
        except ValueError:
            lo = 0
        hi = self.header.index("status")
        middle = self.header[lo:hi]
        outputs = [c for c in middle if c in KNOWN_OUTPUTS]
        axes = [c for c in middle if c not in KNOWN_OUTPUTS]
        return axes, outputs

    def need(self, name, what="column"):
        if name not in self.header:
            raise InputError(f"{self.path}: no {what} '{name}' (columns: {column_list(self.header)})")
        if name not in self.cols:
            raise InputError(f"{self.path}: column '{name}' is not numeric")
        return self.cols[name]

    def distinct(self, name):
        v = self.cols[name]
        return sorted(set(float(x) for x in v[np.isfinite(v)]))

    def unit(self, name):
        if name in self.categories:
            u = copy.copy(OUTPUT_UNITS.get(name) or Unit(name.replace("_", " ")))
            u.categories = self.categories[name]
            return u
        if name in OUTPUT_UNITS and name not in self.axes:
            return OUTPUT_UNITS[name]
        if name in self.axes:
            u = axis_unit(name, self.params.get(name), self.model)
            if name in self.boolean:
                u.boolean = True
            return u
        return Unit(name)

    def group_label(self, name, value):
        u = self.unit(name)
        if u.boolean and (self.params.get(name) == "/epj/enabled" or name.lower() == "epj"):
            return "with EPJ" if value else "without EPJ"
        if u.boolean:
            return f"{name} = {'true' if value else 'false'}"
        return f"{u.label} = {u.fmt(value)}"


def column_list(cols, most=14):
    cols = list(cols)
    return ", ".join(cols[:most]) + (f", ... ({len(cols)} columns)" if len(cols) > most else "")


# ----------------------------------------------------------------------------- selection


def parse_where(items, sw):
    out = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"--where {item}: expected NAME=VALUE")
        name, text = item.split("=", 1)
        name = name.strip()
        sw.need(name, "column")
        v = parse_value(text)
        if v is None or math.isnan(v):
            raise InputError(f"--where {item}: '{text}' is not a number or true/false")
        out[name] = v
    return out


def nearest(values, v):
    return min(values, key=lambda a: abs(a - v)) if values else v


def slice_rows(sw, free, where, sampled):
    """Row mask holding every axis that is not in `free` at one value; the description."""
    mask = np.ones(sw.n, dtype=bool)
    held = []
    for name, v in where.items():
        vals = sw.distinct(name)
        pick = nearest(vals, v)
        if vals and abs(pick - v) > 1e-9 * max(1.0, abs(v)):
            warn(f"--where {name}={v:g}: no such value, using the nearest, {pick:g}")
        mask &= np.isclose(sw.cols[name], pick, rtol=1e-12, atol=0)
        held.append(sw.group_label(name, pick))
    if sampled:
        return mask, held
    for name in sw.axes:
        if name in free or name in where or name not in sw.cols:
            continue
        vals = sw.distinct(name)
        if len(vals) <= 1:
            continue
        base = model_value(sw.model, sw.params.get(name))
        pick = nearest(vals, base) if base is not None else vals[len(vals) // 2]
        warn(f"axis {name} has {len(vals)} values: holding it at {pick:g} (choose with --where {name}=VALUE)")
        mask &= np.isclose(sw.cols[name], pick, rtol=1e-12, atol=0)
        held.append(sw.group_label(name, pick))
    return mask, held


def is_sampled(sw):
    if sw.mode:
        return sw.mode in ("random", "lhs", "zip")
    many = [a for a in sw.axes if a in sw.cols and a not in sw.boolean and len(sw.distinct(a)) > sw.n / 2]
    return len(many) >= 2


def default_x(sw):
    numeric = [a for a in sw.axes if a in sw.cols]
    for a in numeric:
        if a not in sw.boolean and len(sw.distinct(a)) > 1:
            return a
    for a in numeric:
        if len(sw.distinct(a)) > 1:
            return a
    if numeric:
        return numeric[0]
    raise InputError(f"{sw.path}: no numeric sweep axis to plot against (axes: {', '.join(sw.axes) or 'none'})")


def default_group(sw, x, sampled):
    cands = [a for a in sw.axes if a != x and a in sw.cols and 1 < len(sw.distinct(a))]
    if sampled:
        cands = [a for a in cands if len(sw.distinct(a)) <= 12]
    if not cands:
        return None
    return min(cands, key=lambda a: (a not in sw.boolean, len(sw.distinct(a))))


def default_outputs(sw):
    outs = [o for o in sw.outputs if o in sw.cols]
    if not outs:
        raise InputError(f"{sw.path}: no numeric output column (outputs: {', '.join(sw.outputs) or 'none'})")
    return outs


# ----------------------------------------------------------------------------- drawing

PANEL = "abcdefghijklmnopqrstuvwxyz"


def style():
    plt.rcParams.update({
        "font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "legend.fontsize": 8.5,
        "axes.grid": True, "grid.alpha": 0.3, "grid.linestyle": "-", "lines.linewidth": 1.6,
        "axes.spines.top": False, "axes.spines.right": False, "savefig.bbox": "tight",
    })


def group_colors(n):
    if n <= 10:
        base = ["#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
                "#7f7f7f", "#bcbd22", "#17becf"]
        return base[:n]
    cmap = plt.get_cmap("viridis")
    return [cmap(i / max(1, n - 1)) for i in range(n)]


def ordered_groups(sw, group, mask):
    if not group:
        return [None]
    vals = sorted(set(float(v) for v in sw.cols[group][mask]))
    if group in sw.boolean:
        vals.sort(reverse=True)  # "with EPJ" first, as in the paper
    return vals


def draw_status_markers(ax, xs, ys, statuses, color, counts):
    """Rows that are not ok: at their value if it is finite and inside the y range of the ok
    rows; a finite value above that range on the upper edge of the plot, one below it or no
    value on the lower edge (on the x axis). Call after the ok lines."""
    lo, hi = ax.get_ylim()
    edge = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    for st in sorted(set(statuses)):
        sel = [i for i, s in enumerate(statuses) if s == st]
        m = STATUS_MARKERS.get(st, "o")
        inside = [i for i in sel if math.isfinite(ys[i]) and lo <= ys[i] <= hi]
        onedge = [i for i in sel if i not in inside and math.isfinite(xs[i])]
        if inside:
            ax.plot([xs[i] for i in inside], [ys[i] for i in inside], linestyle="none", marker=m,
                    markersize=6, markerfacecolor="none", markeredgecolor=color, markeredgewidth=1.3, zorder=4)
        if onedge:
            ax.plot([xs[i] for i in onedge], [1.0 if math.isfinite(ys[i]) and ys[i] > hi else 0.0 for i in onedge],
                    linestyle="none", marker=m, markersize=6,
                    color=color, markerfacecolor="none" if m not in ("x", "X", "P", "*") else color,
                    markeredgewidth=1.2, transform=edge, clip_on=False, zorder=6)
        counts[st] = counts.get(st, 0) + len(sel)
    ax.set_ylim(lo, hi)


def find_roots(x, y):
    """Zero crossings of y(x) by linear interpolation between finite neighbours."""
    roots = []
    for i in range(len(x) - 1):
        a, b = y[i], y[i + 1]
        if not (math.isfinite(a) and math.isfinite(b)):
            continue
        if a == 0:
            roots.append(x[i])
        elif a * b < 0:
            roots.append(x[i] + (x[i + 1] - x[i]) * a / (a - b))
    if len(y) and math.isfinite(y[-1]) and y[-1] == 0:
        roots.append(x[-1])
    return roots


def read_overlay(path, xname, yname):
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file (--overlay)")
    with open(path, newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f) if r]
    if len(rows) < 2:
        raise InputError(f"{path}: no rows (--overlay)")
    head = [h.strip() for h in rows[0]]
    cols = {}
    for i, h in enumerate(head):
        vals = [parse_value(r[i]) if i < len(r) else math.nan for r in rows[1:]]
        if all(v is not None for v in vals):
            cols[h] = vals
    if xname in cols and yname in cols:
        return cols[xname], cols[yname]
    numeric = [h for h in head if h in cols and h != "index"]
    if len(numeric) < 2:
        raise InputError(f"{path}: needs columns '{xname}' and '{yname}' or two numeric columns (--overlay)")
    warn(f"--overlay {path}: no columns '{xname}', '{yname}': using '{numeric[0]}', '{numeric[1]}'")
    return cols[numeric[0]], cols[numeric[1]]


def overlay_label(args, path, ox, oy):
    """The overlay's legend text; a curve without one finite point says so (a trace that found no root)."""
    label = args.overlay_label or os.path.basename(path)
    if not any(math.isfinite(a) and math.isfinite(b) for a, b in zip(ox, oy)):
        warn(f"--overlay {path}: no finite point to draw")
        label += ": no point (nothing found in its range)"
    return label


def parse_line_arg(text, flag):
    val, _, label = text.partition(":")
    v = parse_value(val)
    if v is None or math.isnan(v):
        raise InputError(f"{flag} {text}: expected VALUE[:LABEL]")
    return v, label


def plot_lines(sw, args):
    sampled = is_sampled(sw)
    x = args.x or default_x(sw)
    xcol = sw.need(x, "axis")
    outs = args.y or default_outputs(sw)
    for o in outs:
        sw.need(o, "output")
    group = args.group
    if group == "none":
        group = None
    elif group:
        sw.need(group, "axis")
        if group == x:
            raise InputError(f"--group {group}: the same column as --x")
    else:
        group = default_group(sw, x, sampled)
    where = parse_where(args.where, sw)
    mask, held = slice_rows(sw, {x, group}, where, sampled)
    if not mask.any():
        raise InputError(f"{sw.path}: no rows left after --where {' '.join(args.where or [])}")
    xu = sw.unit(x)
    groups = ordered_groups(sw, group, mask)
    colors = group_colors(len(groups))
    use_cbar = group is not None and len(groups) > 10

    n = len(outs)
    ncol = 1 if n <= 3 else 2
    nrow = math.ceil(n / ncol)
    w, h = args.size or (6.4 if ncol == 1 else 11, 2.9 * nrow + 0.4)
    fig, axs = plt.subplots(nrow, ncol, figsize=(w, h), squeeze=False, sharex=True, layout="constrained")
    axs = axs.ravel()
    for extra in axs[n:]:
        extra.set_visible(False)
    counts = {}
    roots_out = []
    for k, (ax, o) in enumerate(zip(axs, outs)):
        yu = sw.unit(o)
        pending = []
        for gi, g in enumerate(groups):
            sel = mask.copy()
            if group is not None:
                sel &= sw.cols[group] == g
            idx = np.nonzero(sel)[0]
            idx = idx[np.argsort(xcol[idx], kind="stable")]
            xs = xcol[idx] * xu.scale
            ys = sw.cols[o][idx] * yu.scale
            okm = sw.ok[idx]
            yline = np.where(okm, ys, np.nan)
            label = sw.group_label(group, g) if group is not None else None
            c = colors[gi]
            if sampled and not (sw.mode == "zip"):
                ax.plot(xs[okm], ys[okm], linestyle="none", marker="o", markersize=3, alpha=0.6,
                        color=c, label=label if not use_cbar else None)
            elif yu.categories:  # names have no order to draw a line through: a marker per row
                ax.plot(xs, yline + 0.08 * (gi - (len(groups) - 1) / 2), color=c, linestyle="none", marker="o",
                        markersize=4, zorder=3.5, label=label if not use_cbar else None)
            else:
                marker = "o" if len(idx) <= 60 else None
                # the first group on top, the others wider beneath: coinciding lines stay visible
                under = gi > 0 and len(groups) <= 10
                ax.plot(xs, yline, color=c, marker=marker, markersize=5 if under else 3.5,
                        linewidth=2.8 if under else 1.5, alpha=0.75 if under else 1.0,
                        zorder=3 if under else 3.5, label=label if not use_cbar else None)
            bad = [i for i in range(len(idx)) if not okm[i]]
            if bad:
                pending.append(([xs[i] for i in bad], [ys[i] for i in bad],
                                [sw.status[idx[i]] for i in bad], c))
            if args.roots and yu.signed:
                for r in find_roots(list(xs), list(yline)):
                    ax.plot([r], [0], marker="o", markersize=7, markerfacecolor="white",
                            markeredgecolor=c, markeredgewidth=1.6, zorder=5)
                    ax.annotate(f"{r:.4g} {xu.unit}".strip(), (r, 0), textcoords="offset points",
                                xytext=(4, 6 + 11 * gi), fontsize=8, color=c)
                    roots_out.append((o, label or "", r / xu.scale))
        if yu.signed:
            ax.axhline(0, color="black", linewidth=0.8, linestyle="--", zorder=1)
        for gv in yu.guides:
            ax.axhline(gv, color="gray", linewidth=0.8, linestyle=":", zorder=1)
        for bx, by, bs, bc in pending:
            draw_status_markers(ax, bx, by, bs, bc, counts if k == 0 else {})
        for i, text in enumerate(args.vline or []):
            v, lab = parse_line_arg(text, "--vline")
            ax.axvline(v * xu.scale, color="black", linewidth=0.9, linestyle="-.", zorder=1)
            if k == 0:  # labels one under the other, so that lines close together stay readable
                ax.annotate(lab or f"{v * xu.scale:.4g} {xu.unit}".strip(), (v * xu.scale, 1),
                            xycoords=("data", "axes fraction"), xytext=(3, -10 - 10 * i),
                            textcoords="offset points", fontsize=8)
        for text in args.hline or []:
            v, lab = parse_line_arg(text, "--hline")
            if o == outs[0]:
                ax.axhline(v * yu.scale, color="black", linewidth=0.9, linestyle="-.")
                if lab:
                    ax.annotate(lab, (0, v * yu.scale), xycoords=("axes fraction", "data"),
                                xytext=(3, 3), textcoords="offset points", fontsize=8)
        for path in args.overlay or []:
            ox, oy = read_overlay(path, x, o)
            if o == outs[0]:
                ax.plot(np.array(ox) * xu.scale, np.array(oy) * yu.scale, color="black", linewidth=1.2,
                        linestyle="--", label=overlay_label(args, path, ox, oy))
        ax.set_ylabel(yu.text())
        if n > 1:
            ax.set_title(f"({PANEL[k]})", loc="left", fontweight="bold")
        if yu.discrete:
            ax.set_yticks(range(len(yu.discrete)))
            ax.set_yticklabels(yu.discrete)
            ax.set_ylim(-0.5, len(yu.discrete) - 0.5)
    for ax in axs[:n]:
        if ax.get_subplotspec().is_last_row() or ax is axs[n - 1]:
            ax.set_xlabel(xu.text())
            ax.xaxis.set_tick_params(labelbottom=True)
    if xu.boolean:
        axs[0].set_xticks([0, 1])
        axs[0].set_xticklabels(["false", "true"])
    add_legend(axs[0], counts)
    if use_cbar:
        gu = sw.unit(group)
        sm = plt.cm.ScalarMappable(cmap="viridis", norm=plt.Normalize(groups[0] * gu.scale, groups[-1] * gu.scale))
        fig.colorbar(sm, ax=list(axs[:n]), label=gu.text())
    title(fig, sw, args, held)
    for o, label, r in roots_out:
        print(f"root {o}" + (f" [{label}]" if label else "") + f": {x} = {r:.10g}")
    return fig


def add_legend(ax, counts, below=False, hatched=None, no_value=0, columns=4):
    """The axes' own entries, then a marker per status without a value (counts), a hatch per
    status drawn at its value (hatched), and the grey of ok cells without a value (no_value)."""
    handles, labels = ax.get_legend_handles_labels()
    if no_value:
        handles.append(mpatches.Patch(facecolor="0.85", edgecolor="none"))
        labels.append(f"ok, no value (nan) ({no_value})")
    for st, c in sorted(counts.items()):
        m = STATUS_MARKERS.get(st, "o")
        h, = ax.plot([], [], linestyle="none", marker=m, color="0.3",
                     markerfacecolor="none" if m not in ("x", "X", "P", "*") else "0.3")
        handles.append(h)
        labels.append(f"{st} ({c})")
    for st, c in sorted((hatched or {}).items()):
        handles.append(mpatches.Patch(facecolor="white", edgecolor="0.35", hatch=HATCH, linewidth=0.5))
        labels.append(f"{st}, value drawn ({c})")
    if handles and below:
        # As many columns as fit under the axes (about 70 characters a row): a wider legend would
        # widen the saved figure and squeeze the axes.
        fit = max(1, 70 // max(len(text) + 6 for text in labels))
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(0, -0.13), ncol=min(columns, len(handles), fit),
                  framealpha=0.85)
    elif handles:
        ax.legend(handles, labels, loc="best", framealpha=0.85)


def title(fig, sw, args, held):
    parts = []
    if args.title is not None:
        parts.append(args.title)
    else:
        parts.append(os.path.basename(sw.path))
    if held:
        parts.append(", ".join(held))
    n_bad = int((~sw.ok).sum())
    parts.append(f"{sw.n} rows, {sw.n - n_bad} ok" + (f", {sw.torn} torn" if sw.torn else ""))
    if args.title == "":
        return
    fig.suptitle(" · ".join(p for p in parts if p), fontsize=9, color="0.25")


def cell_edges(vals):
    v = np.asarray(vals, dtype=float)
    if len(v) == 1:
        d = abs(v[0]) * 0.05 or 0.5
        return np.array([v[0] - d, v[0] + d])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def present_values(ou, values):
    """A boolean's or a category's values that occur: [(index, name, colour, count)]."""
    fin = values[np.isfinite(values)].astype(int)
    return [(i, name, color, int((fin == i).sum())) for i, (name, color) in enumerate(zip(ou.discrete, ou.colors()))
            if (fin == i).any()]


def color_scale(ou, values):
    """How an output's values map to colours: (cmap, norm, extend, note). A boolean or a category
    takes one colour per value that occurs (discrete_colorbar labels them). A signed output sits on a diverging scale centred on zero whose
    limit is not set by a few values far beyond the rest (beyond Tukey's far-out fence on
    |value|, Q3 + 3 IQR): those are clipped, the colour bar is extended on their side, and the
    note says where the colours stop."""
    fin = values[np.isfinite(values)]
    if ou.discrete:
        present = present_values(ou, values) or [(0, "", "white", 0)]
        bounds = [present[0][0] - 0.5] + [(a[0] + b[0]) / 2 for a, b in zip(present, present[1:])] + [present[-1][0] + 0.5]
        return mcolors.ListedColormap([p[2] for p in present]), mcolors.BoundaryNorm(bounds, len(present)), "neither", ""
    if not fin.size:
        return plt.get_cmap("viridis"), mcolors.Normalize(0, 1), "neither", ""
    if ou.signed:
        a = np.abs(fin)
        full = float(a.max()) or 1.0
        q1, q3 = np.percentile(a, [25, 75])
        lim = float(q3 + 3 * (q3 - q1))
        if ou.guides:
            lim = max(lim, 2 * max(abs(g) for g in ou.guides))
        if not lim > 0 or lim > full:
            lim = full
        low, high = bool(fin.min() < -lim), bool(fin.max() > lim)
        extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get((low, high), "neither")
        note = ""
        if extend != "neither":
            beyond = int((a > lim).sum())
            note = f"colours stop at ±{lim:.3g} {ou.unit}".rstrip() + f" ({beyond} of {fin.size} beyond)"
        return plt.get_cmap("RdBu_r"), mcolors.Normalize(-lim, lim), extend, note
    lo, hi = float(fin.min()), float(fin.max())
    if lo == hi:
        lo, hi = lo - 0.5, hi + 0.5
    return plt.get_cmap("viridis"), mcolors.Normalize(lo, hi), "neither", ""


def discrete_colorbar(fig, ax, pm, ou, values):
    """A colour bar with one block per value that occurs, named, with its count of cells."""
    present = present_values(ou, values)
    cb = fig.colorbar(pm, ax=ax, label=ou.text())
    cb.set_ticks([p[0] for p in present])
    cb.set_ticklabels([f"{p[1]} ({p[3]})" for p in present])
    cb.ax.tick_params(length=0)
    cb.minorticks_off()


HATCH = "////"


def plot_heatmap(sw, args):
    """Every cell with a value is drawn in its colour, whatever its status; a cell whose status is
    not ok is hatched over its colour, and one without a value is grey with its status's marker."""
    xa, ya = args.heatmap
    for a in (xa, ya):
        sw.need(a, "axis")
    if xa == ya:
        raise InputError("--heatmap X Y: two different axes")
    outs = args.y or [default_outputs(sw)[0]]
    for o in outs:
        sw.need(o, "output")
    sampled = is_sampled(sw)
    where = parse_where(args.where, sw)
    mask, held = slice_rows(sw, {xa, ya}, where, sampled)
    if not mask.any():
        raise InputError(f"{sw.path}: no rows left after --where {' '.join(args.where or [])}")
    xu, yu = sw.unit(xa), sw.unit(ya)
    idx = np.nonzero(mask)[0]
    xv = sorted(set(float(v) for v in sw.cols[xa][idx] if math.isfinite(v)))
    yv = sorted(set(float(v) for v in sw.cols[ya][idx] if math.isfinite(v)))
    grid = not sampled and len(xv) * len(yv) <= 4 * len(idx) + 4
    n = len(outs)
    w, h = args.size or (5.6 * min(n, 2) + 0.6, 4.6 * math.ceil(n / 2) + 0.4)
    fig, axs = plt.subplots(math.ceil(n / 2), min(n, 2), figsize=(w, h), squeeze=False, layout="constrained")
    axs = axs.ravel()
    for extra in axs[n:]:
        extra.set_visible(False)
    counts, hatched, no_value = {}, {}, 0
    for k, (ax, o) in enumerate(zip(axs, outs)):
        ou = sw.unit(o)
        vals = sw.cols[o][idx] * ou.scale
        okm = sw.ok[idx]
        cmap, norm, extend, note = color_scale(ou, vals)
        cmap = cmap.copy()
        cmap.set_bad("0.85")
        if grid:
            Z = np.full((len(yv), len(xv)), np.nan)
            S = np.full((len(yv), len(xv)), "", dtype=object)
            xi = {v: i for i, v in enumerate(xv)}
            yi = {v: i for i, v in enumerate(yv)}
            dup = 0
            for j, r in enumerate(idx):
                a, b = float(sw.cols[xa][r]), float(sw.cols[ya][r])
                if not (math.isfinite(a) and math.isfinite(b)):
                    continue
                if S[yi[b], xi[a]] != "":
                    dup += 1
                    continue
                Z[yi[b], xi[a]] = vals[j]
                S[yi[b], xi[a]] = sw.status[r]
            if dup and k == 0:
                warn(f"{dup} rows share a cell of the {xa} x {ya} grid: showing the first of each "
                     f"(hold the other axes with --where)")
            X = np.array(xv) * xu.scale
            Y = np.array(yv) * yu.scale
            XE, YE = cell_edges(X), cell_edges(Y)
            ax.grid(False)
            pm = ax.pcolormesh(XE, YE, np.ma.masked_invalid(Z), cmap=cmap, norm=norm, shading="flat")
            cells = [(i, j, S[j, i], math.isfinite(Z[j, i])) for j in range(len(yv)) for i in range(len(xv))
                     if S[j, i] not in ("", "ok")]
            for i, j, st, valued in cells:
                if valued:
                    ax.add_patch(mpatches.Rectangle((XE[i], YE[j]), XE[i + 1] - XE[i], YE[j + 1] - YE[j], fill=False,
                                                    hatch=HATCH, edgecolor="0.25", linewidth=0, alpha=0.45))
            hat = [st for _, _, st, valued in cells if valued]
            bad = [(X[i], Y[j], st) for i, j, st, valued in cells if not valued]
            if ou.signed and not ou.discrete and np.isfinite(Z).sum() >= 4 and len(xv) > 1 and len(yv) > 1:
                zz = np.ma.masked_invalid(Z)
                levels = sorted(set([0.0] + list(ou.guides)))
                levels = [v for v in levels if zz.min() < v < zz.max()]
                if levels:
                    cs = ax.contour(X, Y, zz, levels=levels, colors="black",
                                    linewidths=[1.6 if v == 0 else 1.1 for v in levels],
                                    linestyles=["solid" if v == 0 else "dashed" for v in levels])
                    ax.clabel(cs, fmt={v: f"{v:g}" for v in levels}, fontsize=8)
                    if k == 0:  # every contour drawn is in the legend: the zero, and the guides in one entry
                        if 0.0 in levels:
                            ax.plot([], [], color="black", linewidth=1.6, label=f"{ou.label} = 0")
                        guides = [v for v in levels if v != 0]
                        if guides:
                            ax.plot([], [], color="black", linewidth=1.1, linestyle="dashed",
                                    label=f"{', '.join(f'{v:g}' for v in guides)} {ou.unit}".strip())
            ax.set_xlim(XE[0], XE[-1])
            ax.set_ylim(YE[0], YE[-1])
        else:
            X = sw.cols[xa][idx] * xu.scale
            Y = sw.cols[ya][idx] * yu.scale
            fin = np.isfinite(vals)
            pm = ax.scatter(X[fin], Y[fin], c=vals[fin], cmap=cmap, norm=norm, s=14)
            hatch_rows = fin & ~okm
            ax.scatter(X[hatch_rows], Y[hatch_rows], s=30, facecolors="none", edgecolors="0.25", linewidths=0.8,
                       hatch=HATCH)
            hat = [sw.status[r] for j, r in enumerate(idx) if hatch_rows[j]]
            bad = [(X[j], Y[j], sw.status[r]) for j, r in enumerate(idx) if not fin[j] and not okm[j]]
        for st in sorted(set(b[2] for b in bad)):
            pts = [(a, b) for a, b, s in bad if s == st]
            m = STATUS_MARKERS.get(st, "o")
            ax.plot([p[0] for p in pts], [p[1] for p in pts], linestyle="none", marker=m, markersize=4,
                    color="0.15", markerfacecolor="none" if m not in ("x", "X", "P", "*") else "0.15")
            counts[st] = max(counts.get(st, 0), len(pts))
        for st in set(hat):
            hatched[st] = max(hatched.get(st, 0), hat.count(st))
        no_value = max(no_value, int((okm & ~np.isfinite(vals)).sum()))
        if ou.discrete:
            discrete_colorbar(fig, ax, pm, ou, vals)
        else:
            fig.colorbar(pm, ax=ax, label=ou.text() + (f"\n{note}" if note else ""), extend=extend)
        for path in args.overlay or []:
            ox, oy = read_overlay(path, xa, ya)
            # a colour of its own, so that it shows over the zero contour it may follow
            ax.plot(np.array(ox) * xu.scale, np.array(oy) * yu.scale, color="#2ca02c", linewidth=2.0,
                    linestyle=(0, (4, 2.5)), label=overlay_label(args, path, ox, oy), zorder=5)
        for text in args.vline or []:
            v, lab = parse_line_arg(text, "--vline")
            ax.axvline(v * xu.scale, color="black", linewidth=0.9, linestyle="-.")
        for text in args.hline or []:
            v, lab = parse_line_arg(text, "--hline")
            ax.axhline(v * yu.scale, color="black", linewidth=0.9, linestyle="-.")
        ax.set_xlabel(xu.text())
        ax.set_ylabel(yu.text())
        ax.grid(False)
        if n > 1:
            ax.set_title(f"({PANEL[k]})", loc="left", fontweight="bold")
    add_legend(axs[0], counts, below=True, hatched=hatched, no_value=no_value, columns=4 if n == 1 else 2)
    title(fig, sw, args, held)
    return fig


def plot_hist(sw, args):
    outs = args.y or default_outputs(sw)
    for o in outs:
        sw.need(o, "output")
    group = args.group if args.group and args.group != "none" else None
    if group:
        sw.need(group, "axis")
    where = parse_where(args.where, sw)
    mask = np.ones(sw.n, dtype=bool)
    held = []
    for name, v in where.items():
        pick = nearest(sw.distinct(name), v)
        mask &= np.isclose(sw.cols[name], pick, rtol=1e-12, atol=0)
        held.append(sw.group_label(name, pick))
    groups = ordered_groups(sw, group, mask)
    colors = group_colors(len(groups))
    n = len(outs)
    ncol = 1 if n <= 2 else 2
    w, h = args.size or (6.4 if ncol == 1 else 11, 3.0 * math.ceil(n / ncol) + 0.4)
    fig, axs = plt.subplots(math.ceil(n / ncol), ncol, figsize=(w, h), squeeze=False, layout="constrained")
    axs = axs.ravel()
    for extra in axs[n:]:
        extra.set_visible(False)
    for k, (ax, o) in enumerate(zip(axs, outs)):
        ou = sw.unit(o)
        for gi, g in enumerate(groups):
            sel = mask.copy()
            if group is not None:
                sel &= sw.cols[group] == g
            v = sw.cols[o][sel & sw.ok] * ou.scale
            fin = v[np.isfinite(v)]
            n_bad = int((sel & ~sw.ok).sum())
            n_nan = int(v.size - fin.size)
            label = sw.group_label(group, g) if group is not None else "ok rows"
            label += f" ({fin.size}"
            if n_nan:
                label += f", {n_nan} nan"
            if n_bad:
                label += f", {n_bad} not ok"
            label += ")"
            if o == "landing_pitch" and fin.size:
                share = float(np.mean(np.abs(fin) < 90)) * 100
                label += f": {share:.1f} % land without flipping"
            if fin.size:
                bins = np.arange(len(ou.discrete) + 1) - 0.5 if ou.discrete else "auto"
                ax.hist(fin, bins=bins, rwidth=0.8 if ou.discrete else None, color=colors[gi], alpha=0.55 if len(groups) > 1 else 0.8,
                        label=label, edgecolor="white", linewidth=0.4)
            else:
                ax.plot([], [], color=colors[gi], label=label)
        if ou.signed:
            ax.axvline(0, color="black", linewidth=0.8, linestyle="--")
        for gv in ou.guides:
            ax.axvline(gv, color="gray", linewidth=0.9, linestyle=":")
        if ou.discrete:
            ax.set_xticks(range(len(ou.discrete)))
            ax.set_xticklabels(ou.discrete)
        ax.set_xlabel(ou.text())
        ax.set_ylabel("rows")
        ax.legend(loc="best", framealpha=0.85)
        if n > 1:
            ax.set_title(f"({PANEL[k]})", loc="left", fontweight="bold")
    title(fig, sw, args, held)
    return fig


class Parser(argparse.ArgumentParser):
    def error(self, message):
        fail(message)


def main(argv=None):
    p = Parser(prog=PROG, description=__doc__.split("\n\n")[0] +
               " Run with /usr/bin/python3 (Debian's python3-matplotlib).",
               epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("csv", help="sweep CSV written by jumpsim sweep")
    p.add_argument("--manifest", help="manifest JSON (default: CSV.json next to the CSV)")
    p.add_argument("--out", "-o", help="PNG to write (default: next to the CSV, .csv -> .png)")
    p.add_argument("--x", help="axis to plot against (default: first numeric axis with >1 value)")
    p.add_argument("--y", nargs="+", metavar="OUTPUT", help="outputs, one subplot each (default: all)")
    p.add_argument("--group", help="axis giving one line per value (default: the remaining axis with "
                                   "the fewest values; 'none' for no grouping)")
    p.add_argument("--heatmap", nargs=2, metavar=("X", "Y"), help="heat map of the first --y output over two axes")
    p.add_argument("--hist", action="store_true", help="histograms of the outputs (per --group)")
    p.add_argument("--where", action="append", metavar="NAME=VALUE",
                   help="hold an axis at a value (the nearest one in the CSV); repeatable")
    p.add_argument("--vline", action="append", metavar="VALUE[:LABEL]",
                   help="vertical line at an x value, in the CSV's units (e.g. 0.03035 for 30.35 mm)")
    p.add_argument("--hline", action="append", metavar="VALUE[:LABEL]",
                   help="horizontal line on the first output (heat map: at a Y value), CSV units")
    p.add_argument("--roots", action="store_true",
                   help="mark and print the zero crossings of signed outputs (omega, pitch) per line")
    p.add_argument("--overlay", action="append", metavar="CURVE.csv",
                   help="overlay a curve from a CSV (columns named like the x axis and the output, "
                        "or the heat map's X and Y; else its first two numeric columns)")
    p.add_argument("--overlay-label", help="legend text for --overlay")
    p.add_argument("--title", help="figure title ('' for none; default: file name and slice)")
    p.add_argument("--size", nargs=2, type=float, metavar=("W", "H"), help="figure size in inches")
    p.add_argument("--dpi", type=int, default=150)
    args = p.parse_args(argv)
    if args.heatmap and args.hist:
        fail("--heatmap and --hist: choose one")
    style()

    def body():
        sw = Sweep(args.csv, args.manifest)
        if sw.n == 0:
            raise InputError(f"{args.csv}: no rows")
        if args.heatmap:
            fig = plot_heatmap(sw, args)
        elif args.hist:
            fig = plot_hist(sw, args)
        else:
            fig = plot_lines(sw, args)
        out = args.out or os.path.splitext(args.csv)[0] + (".heatmap" if args.heatmap else ".hist" if args.hist else "") + ".png"
        SCRIPT.save(fig, out, dpi=args.dpi)

    return SCRIPT.run(body)


if __name__ == "__main__":
    sys.exit(main())
