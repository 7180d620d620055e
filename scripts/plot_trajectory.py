#!/usr/bin/python3
"""Plot jumpsim trajectories (`jumpsim run MODEL.json --trajectory FILE.csv`), like the paper's Fig. 3.

Run it with Debian's own interpreter, /usr/bin/python3, which sees Debian's
python3-matplotlib (another python3 first on PATH may not): scripts/deps.sh installs it.
Standard library + matplotlib (Agg backend, no display) + numpy.

Panels, one row per trajectory (give two, e.g. with and without the EPJ, to compare):
  sequence  the whole jump drawn along x: the robot at N evenly spaced times (and/or at the
            events), the CoM path, the ground (Fig. 3(a)/(d))
  stance    the take-off stage, zoomed (mm): the robot at N times from t = 0 to take-off and
            the path of every named point (hip, knee, foot, O, ...) (Fig. 3(b)/(e))
  omega     every body's angular velocity against time, events marked, the stance phase
            shaded, a zero line (Fig. 3(c)/(f))
  epj       the EPJ at work: its angle phi(t) against phi0 (where the switch shuts it) and
            the spring's length against its natural length (above it, the spring pulls the
            joint shut; below it, it pushes it open), over the time the EPJ is open
--kind all (the default) draws them together (epj only for a trajectory with an EPJ).

--animate OUT.gif (or .mp4) writes an animation of the first trajectory instead: the robot
drawn from its outlines at every frame, its CoM path so far and the time. GIF needs Debian's
python3-pil (scripts/deps.sh), MP4 needs ffmpeg. --slowdown 10 (the default) plays one
second of the jump in ten; --follow 0.3 follows the robot with a window 0.3 m wide.

Bodies are drawn from the model's outline polygons (--model MODEL.json, the file given to
`jumpsim run`): outlines are in each body's frame, and a body's world pose in the CSV is its
CoM (x, y) and theta, so a vertex v sits at (x, y) + R(theta) (v - com). Without --model the
named points of each body (their world positions are CSV columns) are drawn instead. If the
model does not match the trajectory (a --set that moved a point, say) a note says so.

Events are the instants that have two rows (before and after the reset), named from the
phase change (take-off, touchdown, relock...) or, with --events RUN.json (the output of
`jumpsim run MODEL.json --json`), by jumpsim's own event names.

Examples:
  /usr/bin/python3 scripts/plot_trajectory.py with.csv without.csv --model configs/prototype.json \\
      --label "with EPJ" --label "without EPJ" --out fig3.png
  /usr/bin/python3 scripts/plot_trajectory.py t.csv --model configs/prototype.json --kind omega --bodies body,rear_frame
  /usr/bin/python3 scripts/plot_trajectory.py t.csv --model configs/prototype.json --kind epj --out epj.png
  /usr/bin/python3 scripts/plot_trajectory.py t.csv --model configs/prototype.json --animate jump.gif

Exit 0 on success, 2 for bad input (one line on stderr).
"""

import argparse
import csv
import json
import math
import os
import shutil
import sys
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import jsonc  # noqa: E402  (beside this script: JSON with comments, as jumpsim reads it)

from plotting_common import InputError, Script  # noqa: E402

PROG = "plot_trajectory.py"
SCRIPT = Script(PROG)
fail, warn = SCRIPT.fail, SCRIPT.warn
SCRIPT.need_matplotlib()
import matplotlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

GROUND = ("stance", "contact")
BODY_COLORS = ["#7f7f7f", "#ff7f0e", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
PANEL = "abcdefghijklmnopqrstuvwxyz"


def parse_num(s):
    t = s.strip().lower()
    if t in ("", "nan", "-nan", "null"):
        return math.nan
    try:
        return float(t)
    except ValueError:
        return None


class Trajectory:
    def __init__(self, path):
        self.path = path
        if not os.path.isfile(path):
            raise InputError(f"{path}: no such file")
        with open(path, newline="", encoding="utf-8") as f:
            rows = [r for r in csv.reader(f) if r]
        if not rows:
            raise InputError(f"{path}: empty file (no header)")
        head = [h.strip() for h in rows[0]]
        for need in ("t", "phase"):
            if need not in head:
                raise InputError(f"{path}: no column '{need}': not a jumpsim trajectory CSV")
        body = [r for r in rows[1:] if len(r) == len(head)]
        if not body:
            raise InputError(f"{path}: no rows")
        self.head = head
        self.phase = [r[head.index("phase")].strip() for r in body]
        self.c = {}
        for i, h in enumerate(head):
            if h == "phase":
                continue
            vals = [parse_num(r[i]) for r in body]
            self.c[h] = np.array([math.nan if v is None else v for v in vals], dtype=float)
        self.t = self.c["t"]
        cols = set(head)
        self.bodies = [h[:-6] for h in head if h.endswith(".theta")
                       and {h[:-6] + ".x", h[:-6] + ".y"} <= cols]
        if not self.bodies:
            raise InputError(f"{path}: no body columns (NAME.x, NAME.y, NAME.theta)")
        self.points = {}
        for b in self.bodies:
            pts = []
            for h in head:
                if h.startswith(b + ".") and h.endswith(".x") and h.count(".") >= 2:
                    p = h[len(b) + 1:-2]
                    if f"{b}.{p}.y" in cols:
                        pts.append(p)
            self.points[b] = pts
        self.events = self.find_events()
        air = [i for i, p in enumerate(self.phase) if p not in GROUND]
        self.i_takeoff = air[0] if air else None
        self.t_takeoff = float(self.t[air[0]]) if air else None

    def find_events(self):
        names = {("stance", "flight"): "take-off", ("stance", "rigid_flight"): "take-off",
                 ("contact", "flight"): "take-off", ("contact", "rigid_flight"): "take-off",
                 ("flight", "rigid_flight"): "relock", ("stance", "contact"): "foot lift",
                 ("contact", "stance"): "foot touch"}
        ev = []
        for i in range(len(self.t) - 1):
            if self.t[i + 1] == self.t[i]:
                a, b = self.phase[i], self.phase[i + 1]
                if a not in GROUND and b in GROUND:
                    name = "touchdown"
                else:
                    name = names.get((a, b), "event")
                ev.append([float(self.t[i]), name, i + 1])
        if "com_y" in self.c:
            air = [i for i, p in enumerate(self.phase) if p not in GROUND]
            if air:
                j = max(air, key=lambda i: self.c["com_y"][i] if math.isfinite(self.c["com_y"][i]) else -1e300)
                if 0 < j < len(self.t) - 1:
                    ev.append([float(self.t[j]), "apex", j])
        ev.sort()
        return ev

    def name_events(self, run_json):
        """Use jumpsim's event names (from `jumpsim run --json`) for the rows' event instants."""
        evs = run_json.get("events") if isinstance(run_json, dict) else None
        if not isinstance(evs, list):
            raise InputError("--events: no 'events' list: expected the output of jumpsim run --json")
        named = []
        for e in evs:
            try:
                te = float(e["t"])
            except (KeyError, TypeError, ValueError):
                continue
            j = int(np.argmin(np.abs(self.t - te))) if len(self.t) else 0
            named.append([te, str(e.get("name", "event")), j])
        if named:
            self.events = sorted(named)

    def index_at(self, t):
        """Row nearest time t (after the reset at an event instant)."""
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        i = max(0, min(i, len(self.t) - 1))
        if i + 1 < len(self.t) and abs(self.t[i + 1] - t) < abs(self.t[i] - t):
            i += 1
        return i


class Geometry:
    """Body outlines and points in body frames, from the model file; or the CSV's points."""

    def __init__(self, model_path, traj):
        self.shapes = {}
        self.names = {}
        self.natural_length = None  # m, the EPJ spring's, when the model has an EPJ
        if model_path:
            if not os.path.isfile(model_path):
                raise InputError(f"{model_path}: no such file")
            try:
                model = jsonc.load(model_path)
            except ValueError as e:
                raise InputError(f"{model_path}: not JSON: {e}")
            bodies = model.get("bodies") if isinstance(model, dict) else None
            if not isinstance(bodies, list):
                raise InputError(f"{model_path}: no 'bodies' list: not a jumpsim model")
            outs = model.get("outputs") or {}
            epj = model.get("epj")
            if isinstance(epj, dict) and isinstance(epj.get("natural_length"), (int, float)):
                self.natural_length = float(epj["natural_length"])
            for role in ("body", "leg"):
                if isinstance(outs.get(role), str):
                    self.names[outs[role]] = role
            for b in bodies:
                try:
                    name = b["name"]
                    com = np.array(b.get("com", [0, 0]), dtype=float)
                    pts = {k: np.array(v, dtype=float) for k, v in (b.get("points") or {}).items()}
                    # an outline vertex is [x, y] or the name of one of the body's points
                    outline = np.array([pts[v] if isinstance(v, str) else v for v in b.get("outline", [])],
                                       dtype=float).reshape(-1, 2)
                except (KeyError, TypeError, ValueError) as e:
                    raise InputError(f"{model_path}: a body without a readable name, com, outline or points ({e})")
                self.shapes[name] = (com, outline - com, {k: v - com for k, v in pts.items()})
            missing = [b for b in traj.bodies if b not in self.shapes]
            if missing:
                raise InputError(f"{model_path}: no body {', '.join(missing)} of {traj.path}: not its model")
            self.check(traj, model_path)

    def check(self, traj, model_path):
        worst = 0.0
        for b in traj.bodies:
            _, _, pts = self.shapes[b]
            for p, rel in pts.items():
                if f"{b}.{p}.x" not in traj.c:
                    continue
                w = world(traj, 0, b, rel[None, :])[0]
                d = math.hypot(w[0] - traj.c[f"{b}.{p}.x"][0], w[1] - traj.c[f"{b}.{p}.y"][0])
                if math.isfinite(d):
                    worst = max(worst, d)
        if worst > 1e-6:
            warn(f"{model_path} does not match {traj.path}: named points differ by up to {worst * 1000:.3g} mm "
                 f"(a --set on the geometry?); outlines may be off")

    def polygons(self, traj, i):
        """[(body, Nx2 world vertices)] at row i."""
        out = []
        for b in traj.bodies:
            if b in self.shapes and len(self.shapes[b][1]):
                out.append((b, world(traj, i, b, self.shapes[b][1])))
            else:
                pts = np.array([(traj.c[f"{b}.{p}.x"][i], traj.c[f"{b}.{p}.y"][i]) for p in traj.points[b]])
                if len(pts) >= 3:  # no outline: the named points, ordered around their centroid
                    c = pts.mean(axis=0)
                    pts = pts[np.argsort(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))]
                if len(pts):
                    out.append((b, pts))
        return out


def world(traj, i, body, rel):
    x, y, th = traj.c[body + ".x"][i], traj.c[body + ".y"][i], traj.c[body + ".theta"][i]
    c, s = math.cos(th), math.sin(th)
    return np.column_stack([x + c * rel[:, 0] - s * rel[:, 1], y + s * rel[:, 0] + c * rel[:, 1]])


def body_color(traj, b):
    return BODY_COLORS[traj.bodies.index(b) % len(BODY_COLORS)]


def draw_robot(ax, geo, traj, i, scale, alpha, zorder, label_bodies=False):
    for b, poly in geo.polygons(traj, i):
        if not np.all(np.isfinite(poly)):
            continue
        c = body_color(traj, b)
        poly = poly * scale
        if len(poly) >= 3:
            ax.add_patch(Polygon(poly, closed=True, facecolor=c, edgecolor="black", alpha=alpha,
                                 linewidth=0.6, zorder=zorder, label=b if label_bodies else None))
        else:
            ax.plot(poly[:, 0], poly[:, 1], color=c, linewidth=2.2, alpha=min(1, alpha + 0.3),
                    solid_capstyle="round", zorder=zorder + 0.5, label=b if label_bodies else None)


def snapshot_rows(traj, n, at, t0, t1):
    rows = []
    if at in ("even", "both") and n > 0:
        for k in range(n):
            t = t0 + (t1 - t0) * (k / (n - 1) if n > 1 else 0)
            rows.append(traj.index_at(t))
    if at in ("events", "both"):
        rows.append(traj.index_at(t0))
        rows += [e[2] for e in traj.events if t0 <= e[0] <= t1]
        rows.append(traj.index_at(t1))
    return sorted(set(rows))


def ground(ax, x0, x1):
    ax.axhline(0, color="black", linewidth=1.0, zorder=1)
    ax.fill_between([x0, x1], [0, 0], [-1e3, -1e3], color="0.92", zorder=0, hatch="///", edgecolor="0.75",
                    linewidth=0)


def panel_sequence(ax, traj, geo, args, tmax):
    t0, t1 = float(traj.t[0]), float(min(traj.t[-1], tmax))
    rows = snapshot_rows(traj, args.snapshots, args.at, t0, t1)
    sel = traj.t <= t1
    for k, i in enumerate(rows):
        alpha = 0.25 + 0.6 * (k / max(1, len(rows) - 1))
        draw_robot(ax, geo, traj, i, 1.0, alpha, 3 + k, label_bodies=(k == len(rows) - 1))
    if "com_x" in traj.c:
        ax.plot(traj.c["com_x"][sel], traj.c["com_y"][sel], color="black", linestyle="--", linewidth=0.9,
                label="CoM path", zorder=2)
        for i in rows:
            ax.annotate(f"{traj.t[i] * 1000:.0f} ms", (traj.c["com_x"][i], traj.c["com_y"][i]),
                        textcoords="offset points", xytext=(0, 14), fontsize=6.5, ha="center", color="0.3")
    xs = [p[:, 0] for i in rows for _, p in geo.polygons(traj, i)]
    ys = [p[:, 1] for i in rows for _, p in geo.polygons(traj, i)]
    allx = np.concatenate(xs + [traj.c.get("com_x", np.array([0.0]))[sel]])
    ally = np.concatenate(ys + [traj.c.get("com_y", np.array([0.0]))[sel]])
    allx, ally = allx[np.isfinite(allx)], ally[np.isfinite(ally)]
    lo, hi = (allx.min(), allx.max()) if allx.size else (0, 1)
    pad = 0.05 * (hi - lo) + 0.01
    ground(ax, lo - pad, hi + pad)
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(min(-0.02, ally.min() if ally.size else 0) - 0.01, (ally.max() if ally.size else 0.1) + 0.06)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=7, ncol=2, framealpha=0.85)


def traced_points(traj, geo, sel):
    """Named points to trace in the take-off stage: the leg's (every body but the main one),
    coincident ones (a joint named on both its bodies) once, the ones that do not move left out."""
    main = next((b for b, r in geo.names.items() if r == "body"), traj.bodies[0])
    out = []
    for b in traj.bodies:
        if b == main and len(traj.bodies) > 1:
            continue
        for p in traj.points[b]:
            x, y = traj.c[f"{b}.{p}.x"][sel], traj.c[f"{b}.{p}.y"][sel]
            fin = np.isfinite(x) & np.isfinite(y)
            if not fin.any() or max(np.ptp(x[fin]), np.ptp(y[fin])) < 1e-6:
                continue
            dup = next((o for o in out if np.allclose(o[1], x, atol=1e-7, equal_nan=True)
                        and np.allclose(o[2], y, atol=1e-7, equal_nan=True)), None)
            if dup is not None:
                if p not in dup[0].split(" / "):
                    dup[0] += f" / {p}"
                continue
            out.append([p, x, y])
    return out


def panel_stance(ax, traj, geo, args):
    t0 = float(traj.t[0])
    t1 = traj.t_takeoff if traj.t_takeoff is not None else float(traj.t[-1])
    rows = snapshot_rows(traj, args.stance_snapshots, "even", t0, t1)
    rows = sorted(set(rows + [traj.index_at(t1)]))
    for k, i in enumerate(rows):
        first_last = k in (0, len(rows) - 1)
        for b, poly in geo.polygons(traj, i):
            if not np.all(np.isfinite(poly)):
                continue
            poly = poly * 1000
            c = body_color(traj, b)
            if len(poly) >= 3:
                ax.add_patch(Polygon(poly, closed=True, facecolor=c if first_last else "none",
                                     edgecolor=c if not first_last else "black",
                                     alpha=(0.45 if k == 0 else 0.75) if first_last else 0.5,
                                     linewidth=0.6 if first_last else 0.8, zorder=3 + k))
            else:
                ax.plot(poly[:, 0], poly[:, 1], color=c, linewidth=2.4 if first_last else 1.2,
                        alpha=0.9 if first_last else 0.45, solid_capstyle="round", zorder=20 + k)
    sel = traj.t <= t1 + 1e-12
    cmap = plt.get_cmap("tab10")
    tr = traced_points(traj, geo, sel)
    for k, (name, x, y) in enumerate(tr):
        c = cmap((k + 3) % 10)
        ax.plot(x * 1000, y * 1000, color=c, linewidth=1.3, label=f"{name} path", zorder=50)
        ax.plot(x[-1:] * 1000, y[-1:] * 1000, marker="o", markersize=3.5, color=c, zorder=51)
    if "com_x" in traj.c:
        ax.plot(traj.c["com_x"][sel] * 1000, traj.c["com_y"][sel] * 1000, color="black", linestyle="--",
                linewidth=1.0, label="CoM path", zorder=49)
    ground(ax, -1e4, 1e4)
    allp = [p * 1000 for i in rows for _, p in geo.polygons(traj, i)]
    if allp:
        pts = np.concatenate(allp)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if pts.size:
            pad = 0.06 * max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1])) + 2
            ax.set_xlim(pts[:, 0].min() - pad, pts[:, 0].max() + pad)
            lo, hi = min(-3, pts[:, 1].min() - pad), pts[:, 1].max() + pad
            # Headroom above the robot for the caption and the legend, so that neither covers it.
            ax.set_ylim(lo, hi + 0.3 * (hi - lo))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    what = (f"t = 0 to take-off at {t1 * 1000:.1f} ms, {len(rows)} poses" if traj.t_takeoff is not None
            else "no take-off")
    ax.text(0.98, 0.02, what, transform=ax.transAxes, fontsize=7, ha="right", va="bottom",
            bbox=dict(boxstyle="round,pad=0.2", facecolor="white", edgecolor="none", alpha=0.85))
    if tr:
        ax.legend(loc="upper right", fontsize=6.5, framealpha=0.85, ncol=3, columnspacing=1.0, handlelength=1.5)


def omega_bodies(traj, geo, args):
    if args.bodies and args.bodies != "all":
        want = [b.strip() for b in args.bodies.split(",") if b.strip()]
        for b in want:
            if b not in traj.bodies:
                raise InputError(f"{traj.path}: no body '{b}' (bodies: {', '.join(traj.bodies)})")
        return want
    if args.bodies != "all":
        roles = [b for b in traj.bodies if b in geo.names]
        if roles:  # the model's outputs.body and outputs.leg, as the paper's Fig. 3
            return roles
    return traj.bodies


LINESTYLES = ["-", "--", "-.", ":"]


def merged_events(traj, t0, t1):
    """[(t, 'name, name')] of the named events in [t0, t1], those at one instant merged."""
    out = []
    for te, name, _ in traj.events:
        if te < t0 or te > t1 or name in ("start", "event"):
            continue
        if out and abs(te - out[-1][0]) <= 1e-9 * max(1.0, abs(te)):
            if name not in out[-1][1]:
                out[-1][1].append(name)
        else:
            out.append((te, [name]))
    return [(t, ", ".join(n)) for t, n in out]


# Event names waiting for the final layout: (axes, [(x, name)], fontsize, top); label_events places them.
EVENT_LABELS = []


def label_events(ax, events, fontsize, top=True):
    """Event names in a strip along the top (or bottom) of the axes: each horizontal at its
    event's x, inside the axes, in the first row where it overlaps no other name; the y range
    then grows so that no curve reaches the strip. Call once the layout is final."""
    if not events:
        return
    renderer = ax.figure.canvas.get_renderer()
    box = ax.get_window_extent(renderer)
    placed, rows, height = [], 0, 0.0
    for x, name in sorted(events):
        t = ax.text(x, 1.0, f" {name} ", transform=ax.get_xaxis_transform(), fontsize=fontsize, color="0.25",
                    ha="left", va="top" if top else "bottom", clip_on=False, zorder=30)
        bb = t.get_window_extent(renderer)
        if bb.x1 > box.x1:
            t.set_ha("right")
        height = max(height, bb.height)
        for row in range(len(events)):
            offset = (row * bb.height + 2) / box.height
            t.set_y(1.0 - offset if top else offset)
            bb = t.get_window_extent(renderer)
            if not any(bb.overlaps(o) for o in placed):
                break
        placed.append(bb)
        rows = max(rows, row + 1)
    strip = (rows * height + 6) / box.height
    lo, hi = ax.get_ylim()
    if top:
        ax.set_ylim(lo, lo + (hi - lo) / (1 - strip))
    else:
        ax.set_ylim(hi - (hi - lo) / (1 - strip), hi)


def place_event_labels():
    for ax, events, fontsize, top in EVENT_LABELS:
        label_events(ax, events, fontsize, top)
    EVENT_LABELS.clear()


def draw_omega(ax, traj, geo, bodies, t0, t1, labels=True, skip_before=None, fontsize=6.5, top=True):
    sel = (traj.t >= t0) & (traj.t <= t1)
    t = traj.t[sel]
    for k, b in enumerate(bodies):
        col = b + ".omega"
        if col not in traj.c:
            raise InputError(f"{traj.path}: no column '{col}'")
        role = geo.names.get(b)
        ax.plot(t, traj.c[col][sel], color=body_color(traj, b), linestyle=LINESTYLES[k % 4],
                linewidth=2.0 if k == 0 else 1.4, label=f"{b} ({role})" if role else b)
    if traj.t_takeoff is not None:
        ax.axvspan(float(traj.t[0]), traj.t_takeoff, color="0.9", zorder=0, label="stance" if labels else None)
    ax.axhline(0, color="black", linewidth=0.8, linestyle="--")
    for te, name, _ in traj.events:
        if name == "event" and t0 <= te <= t1 and te > traj.t[0]:
            ax.axvline(te, color="0.6", linewidth=0.6, linestyle=":")
    named = []
    for te, text in merged_events(traj, t0, t1):
        ax.axvline(te, color="0.4", linewidth=0.7, linestyle=":")
        if skip_before is None or te > skip_before:
            named.append((te, text))
    EVENT_LABELS.append((ax, named, fontsize, top))


def post_zoom_level(traj, bodies, tz, lo, hi):
    """Where the curves sit after the zoom window, as a fraction of the y range."""
    sel = traj.t > tz
    vals = np.concatenate([traj.c[b + ".omega"][sel] for b in bodies]) if sel.any() else np.array([])
    vals = vals[np.isfinite(vals)]
    if not vals.size or hi <= lo:
        return 0.5
    return float((np.median(vals) - lo) / (hi - lo))


def keep_clear_of_inset(ax, traj, bodies, t0, t1, box):
    """Widens the y range so that the curves under the inset (box in axes fractions) pass above
    or below it rather than behind it."""
    x0, y0, w, h = box
    under = (traj.t >= t0 + (x0 - 0.02) * (t1 - t0)) & (traj.t <= t0 + (x0 + w + 0.02) * (t1 - t0))
    vals = np.concatenate([traj.c[b + ".omega"][under] for b in bodies])
    vals = vals[np.isfinite(vals)]
    if not vals.size:
        return
    lo, hi = ax.get_ylim()
    margin = 0.04
    if y0 >= 0.5:  # inset on top: the curves below it
        f = y0 - margin
        ax.set_ylim(lo, max(hi, lo + (float(vals.max()) - lo) / f))
    else:
        f = y0 + h + margin
        ax.set_ylim(min(lo, (float(vals.min()) - f * hi) / (1 - f)), hi)


def panel_omega(ax, traj, geo, args, tmax):
    bodies = omega_bodies(traj, geo, args)
    t0, t1 = float(traj.t[0]), float(min(traj.t[-1], tmax))
    # The take-off stage and the EPJ's flight are a few percent of the run: zoom into them.
    busy = [e[0] for e in traj.events if e[1] != "apex" and not e[1].startswith("land")
            and e[0] < t1 - 0.02 * (t1 - t0)]
    tz = max(busy) if busy else None
    if traj.t_takeoff is not None:
        tz = max(tz or 0, traj.t_takeoff)
    zoom = bool(tz and args.zoom and tz > t0 and (t1 - t0) > 8 * (tz - t0))
    if zoom:
        tz = t0 + 1.6 * (tz - t0)
    upper = True
    if zoom:
        lo = min(np.nanmin(traj.c[b + ".omega"]) for b in bodies)
        hi = max(np.nanmax(traj.c[b + ".omega"]) for b in bodies)
        upper = post_zoom_level(traj, bodies, tz, lo, hi) < 0.5
    draw_omega(ax, traj, geo, bodies, t0, t1, skip_before=tz if zoom else None, top=not upper)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("Angular velocity ω (rad/s)")
    ax.set_xlim(t0, t1)
    legend_loc = "lower right"
    if zoom:
        box = [0.25, 0.5, 0.55, 0.43] if upper else [0.25, 0.1, 0.55, 0.43]
        keep_clear_of_inset(ax, traj, bodies, t0, t1, box)
        ins = ax.inset_axes(box)
        legend_loc = "center right"
        draw_omega(ins, traj, geo, bodies, t0, tz, labels=False, fontsize=6)
        ins.set_xlim(t0, tz)
        ins.tick_params(labelsize=6.5)
        ins.set_facecolor("white")
        ins.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v * 1000:g}"))
        ins.set_xlabel(f"t (ms): the first {1000 * (tz - t0):.0f} ms", fontsize=6.5, labelpad=1)
        ind = ax.indicate_inset_zoom(ins, edgecolor="0.5")
        for line in (ind[1] if isinstance(ind, tuple) else getattr(ind, "connectors", [])) or []:
            line.set_visible(False)
    ax.legend(loc=legend_loc, fontsize=7, framealpha=0.85)


def has_epj(traj):
    return "spring_length" in traj.c and bool(np.isfinite(traj.c["spring_length"]).any())


def epj_window(traj, tmax):
    """[t0, t1] around the EPJ's opening (from a little before it first leaves phi0 to a little
    after it last moves), so that a millisecond's swing is not lost in the flight; the stance
    and a little after take-off if it never opens."""
    t0, t_end = float(traj.t[0]), float(min(traj.t[-1], tmax))
    phi = traj.c.get("phi")
    if phi is not None and np.isfinite(phi).any():
        moved = np.isfinite(phi) & (np.abs(phi - phi[np.isfinite(phi)][0]) > 1e-9)
        if moved.any():
            idx = np.nonzero(moved)[0]
            first, last = float(traj.t[max(0, idx[0] - 1)]), float(traj.t[idx[-1]])
            if traj.t_takeoff is not None:
                last = max(last, traj.t_takeoff)
            margin = max(0.3 * (last - first), 5e-4)
            return max(t0, first - margin), min(t_end, last + margin)
    last = traj.t_takeoff if traj.t_takeoff is not None else t_end
    return t0, min(t_end, t0 + 1.25 * (last - t0) + 1e-3)


def panel_epj(ax_phi, ax_len, traj, geo, tmax):
    """phi(t) against phi0, and the spring's length against its natural length."""
    t0, t1 = epj_window(traj, tmax)
    sel = (traj.t >= t0) & (traj.t <= t1)
    t_ms = traj.t[sel] * 1000
    phi = traj.c.get("phi", np.full(len(traj.t), math.nan))[sel]
    length = traj.c["spring_length"][sel] * 1000
    for ax in (ax_phi, ax_len):
        if traj.t_takeoff is not None and traj.t_takeoff > t0:
            ax.axvspan(t0 * 1000, min(traj.t_takeoff, t1) * 1000, color="0.9", zorder=0,
                       label="stance" if ax is ax_phi else None)
        for te, text in merged_events(traj, t0, t1):
            ax.axvline(te * 1000, color="0.4", linewidth=0.7, linestyle=":")
    EVENT_LABELS.append((ax_phi, [(te * 1000, text) for te, text in merged_events(traj, t0, t1)], 6, False))
    fin = np.isfinite(phi)
    phi0 = math.degrees(phi[fin][0]) if fin.any() else None
    ax_phi.plot(t_ms, np.degrees(phi), color="#9467bd", linewidth=1.6, label="φ, EPJ angle")
    if phi0 is not None:
        ax_phi.axhline(phi0, color="black", linestyle="--", linewidth=0.9, label=f"φ0 = {phi0:.2f}° (shut)")
    ax_phi.set_ylabel("φ (deg)")
    lo, hi = ax_phi.get_ylim()
    ax_phi.set_ylim(lo, hi + 0.45 * (hi - lo))  # headroom: the legend above the curve
    ax_phi.legend(loc="upper right", fontsize=6.5, framealpha=0.85, ncol=3, columnspacing=1.0, handlelength=1.5)
    ax_phi.tick_params(labelbottom=True, labelsize=7)
    ax_len.plot(t_ms, length, color="#2ca02c", linewidth=1.6, label="spring length L")
    if geo.natural_length is not None:
        l0 = geo.natural_length * 1000
        ax_len.axhline(l0, color="black", linestyle="--", linewidth=0.9, label=f"natural length L0 = {l0:.2f} mm")
        lf = np.isfinite(length)
        ax_len.fill_between(t_ms, length, l0, where=lf & (length > l0), color="#2ca02c", alpha=0.2,
                            label="L > L0: pulls shut")
        ax_len.fill_between(t_ms, length, l0, where=lf & (length < l0), color="#d62728", alpha=0.15,
                            label="L < L0: pushes open")
    xlabel = "t (ms)"
    if phi0 is not None and not (np.abs(np.degrees(phi[fin]) - phi0) > 1e-7).any():
        ax_phi.text(0.5, 0.5, "the EPJ stays shut (φ = φ0 throughout)", transform=ax_phi.transAxes, fontsize=7,
                    color="0.25", ha="center", va="center", zorder=20,
                    bbox=dict(boxstyle="round,pad=0.3", facecolor="white", edgecolor="0.7", alpha=0.9))
    elif sel.sum() < 12:
        xlabel += f"; {int(sel.sum())} rows here: for a finer curve, run with --set /outputs/trajectory_step=1e-5"
    ax_len.set_ylabel("L (mm)")
    ax_len.set_xlabel(xlabel, fontsize=8 if xlabel != "t (ms)" else None)
    ax_len.set_xlim(t0 * 1000, t1 * 1000)
    ax_len.legend(loc="best", fontsize=6.5, framealpha=0.85)


def write_animation(traj, geo, args, out):
    """The jump as an animation: the robot at every frame, its CoM path so far, the time."""
    from matplotlib import animation
    ext = os.path.splitext(out)[1].lower()
    if ext == ".gif":
        try:
            import PIL  # noqa: F401  (matplotlib's PillowWriter)
        except ImportError:
            raise InputError("--animate .gif needs Debian's python3-pil (scripts/deps.sh)")
        writer = animation.PillowWriter(fps=args.fps)
    elif ext == ".mp4":
        if not shutil.which("ffmpeg"):
            raise InputError("--animate .mp4 needs ffmpeg, which is not installed: write a .gif instead")
        writer = animation.FFMpegWriter(fps=args.fps)
    else:
        raise InputError(f"--animate {out}: expected a .gif or .mp4 file")
    if args.fps < 1 or args.slowdown <= 0:
        raise InputError("--fps: at least 1; --slowdown: positive")
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    if args.tmax is not None:
        t1 = min(t1, args.tmax)
    frames = max(2, int(round((t1 - t0) * args.slowdown * args.fps)) + 1)
    if frames > 5000:
        raise InputError(f"--animate: {frames} frames; lower --slowdown or --fps, or give --tmax")
    rows = [traj.index_at(t0 + (t1 - t0) * k / (frames - 1)) for k in range(frames)]
    xs, ys = [], []
    for i in sorted(set(rows[::max(1, frames // 60)] + [rows[-1]])):
        for _, p in geo.polygons(traj, i):
            xs.append(p[:, 0])
            ys.append(p[:, 1])
    allx, ally = np.concatenate(xs), np.concatenate(ys)
    allx, ally = allx[np.isfinite(allx)], ally[np.isfinite(ally)]
    pad = 0.04 * (allx.max() - allx.min()) + 0.01
    follow = args.follow
    if follow is not None and follow <= 0:
        raise InputError("--follow: a positive window width (m)")
    if follow:  # a window of that width that moves with the CoM, as a viewer's tracking camera
        height = 0.6 * follow
        fig, ax = plt.subplots(figsize=(8, 8 * 0.6 + 0.8))
    else:
        fig, ax = plt.subplots(figsize=(9, max(3.0, min(6, 9 * (ally.max() + 0.03) / (allx.ptp() + 2 * pad)) + 0.8)))
    ground(ax, allx.min() - pad - (follow or 0), allx.max() + pad + (follow or 0))
    ax.set_xlim(allx.min() - pad, allx.max() + pad)
    ax.set_ylim(-0.01, ally.max() + 0.02)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if args.title:
        ax.set_title(args.title)
    fig.tight_layout()
    fig.subplots_adjust(left=max(fig.subplotpars.left, 0.1))  # room for tick labels that change as the window moves
    com, = ax.plot([], [], color="black", linestyle="--", linewidth=0.8, label="CoM path")
    clock = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=9, family="monospace")
    drawn = []

    def frame(k):
        for a in drawn:
            a.remove()
        drawn.clear()
        i = rows[k]
        before = set(ax.patches) | set(ax.lines)
        draw_robot(ax, geo, traj, i, 1.0, 0.85, 5)
        drawn.extend([a for a in list(ax.patches) + list(ax.lines) if a not in before])
        if "com_x" in traj.c:
            com.set_data(traj.c["com_x"][:i + 1], traj.c["com_y"][:i + 1])
            if follow:
                cx, cy = traj.c["com_x"][i], traj.c["com_y"][i]
                ax.set_xlim(cx - follow / 2, cx + follow / 2)
                bottom = max(-0.1 * height, cy - 0.5 * height)  # the ground in view while it is near
                ax.set_ylim(bottom, bottom + height)
        clock.set_text(f"t = {traj.t[i] * 1000:6.1f} ms  {traj.phase[i]}")
        return drawn + [com, clock]

    anim = animation.FuncAnimation(fig, frame, frames=frames, blit=False)
    anim.save(out, writer=writer, dpi=args.dpi)
    plt.close(fig)
    return frames


class Parser(argparse.ArgumentParser):
    def error(self, message):
        fail(message)


def main(argv=None):
    p = Parser(prog=PROG, description=__doc__.split("\n\n")[0] +
               " Run with /usr/bin/python3 (Debian's python3-matplotlib).",
               epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("trajectory", nargs="+", help="trajectory CSV(s) from jumpsim run --trajectory; two to compare")
    p.add_argument("--model", action="append",
                   help="model JSON for the outlines: once for all trajectories or once per trajectory")
    p.add_argument("--events", action="append", metavar="RUN.json",
                   help="output of jumpsim run --json, for event names: one per trajectory, in order")
    p.add_argument("--label", action="append", help="row title per trajectory (e.g. 'with EPJ')")
    p.add_argument("--kind", choices=["all", "sequence", "stance", "omega", "epj"], default="all")
    p.add_argument("--snapshots", type=int, default=8, help="snapshots along the jump (default 8)")
    p.add_argument("--stance-snapshots", type=int, default=5, help="snapshots of the take-off stage (default 6)")
    p.add_argument("--at", choices=["even", "events", "both"], default="even",
                   help="jump snapshots at evenly spaced times, at the events, or both")
    p.add_argument("--bodies", help="comma-separated bodies for the omega panel, or 'all' (default: the "
                                   "model's outputs.body and outputs.leg, else all)")
    p.add_argument("--no-zoom", dest="zoom", action="store_false",
                   help="no inset zooming into the take-off stage in the omega panel")
    p.add_argument("--tmax", type=float, help="end of the time shown (s; default: the whole run)")
    p.add_argument("--out", "-o", help="PNG to write (default: first CSV with .png)")
    p.add_argument("--title", help="figure title ('' for none)")
    p.add_argument("--dpi", type=int, default=None, help="resolution (default 150; 80 for --animate)")
    p.add_argument("--animate", metavar="OUT", help="write an animation of the first trajectory (.gif, or .mp4 with ffmpeg)")
    p.add_argument("--fps", type=int, default=25, help="--animate: frames per second (default 25)")
    p.add_argument("--follow", type=float, metavar="WIDTH",
                   help="--animate: a window WIDTH metres wide that follows the robot (default: the whole jump)")
    p.add_argument("--slowdown", type=float, default=10.0,
                   help="--animate: seconds of animation per second of the jump (default 10)")
    args = p.parse_args(argv)
    if args.dpi is None:
        args.dpi = 80 if args.animate else 150
    n = len(args.trajectory)
    for flag, vals in (("--model", args.model), ("--events", args.events)):
        if vals and len(vals) not in (1, n) or (flag == "--events" and vals and len(vals) != n):
            fail(f"{flag}: give it once per trajectory ({n})" + (" or once for all" if flag == "--model" else ""))
    if args.label and len(args.label) != n:
        fail(f"--label: give it once per trajectory ({n})")
    if args.snapshots < 1 or args.stance_snapshots < 1:
        fail("--snapshots, --stance-snapshots: at least 1")
    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9.5, "axes.labelsize": 9, "axes.grid": True,
                         "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False,
                         "savefig.bbox": "tight"})

    def body():
        trajs, geos = [], []
        for k, path in enumerate(args.trajectory):
            tr = Trajectory(path)
            if args.events:
                ep = args.events[k]
                if not os.path.isfile(ep):
                    raise InputError(f"{ep}: no such file")
                try:
                    with open(ep, encoding="utf-8") as f:
                        tr.name_events(json.load(f))
                except ValueError as e:
                    raise InputError(f"{ep}: not JSON: {e}")
            model = None
            if args.model:
                model = args.model[k] if len(args.model) == n else args.model[0]
            trajs.append(tr)
            geos.append(Geometry(model, tr))
        tmax = args.tmax if args.tmax is not None else math.inf
        if args.animate:
            out = args.animate
            SCRIPT.check_folder(out)
            if os.path.exists(out) and any(os.path.exists(x) and os.path.samefile(x, out)
                                           for x in args.trajectory + (args.model or [])):
                raise InputError(f"{out}: is an input; name another file")
            frames = write_animation(trajs[0], geos[0], args, out)
            print(f"wrote {out} ({frames} frames at {args.fps} fps)", file=sys.stderr)
            return
        epj = [has_epj(tr) for tr in trajs]
        if args.kind == "epj" and not all(epj):
            raise InputError(f"{trajs[epj.index(False)].path}: no EPJ (no finite spring_length column): "
                             "a trajectory of a model with an EPJ, written by this jumpsim")
        if args.kind == "all" and any(epj):
            # The EPJ panel beside the jump sequence, the angular velocities under both.
            fig = plt.figure(figsize=(14, 6.6 * n))
            gs = fig.add_gridspec(2 * n, 3, height_ratios=[1.0, 1.35] * n, width_ratios=[1, 0.9, 0.9])
            cells = []
            for r in range(n):
                cells.append([("sequence", fig.add_subplot(gs[2 * r, 0:2] if epj[r] else gs[2 * r, :]))])
                if epj[r]:
                    sub = gs[2 * r, 2].subgridspec(2, 1, hspace=0.08)
                    top = fig.add_subplot(sub[0])
                    cells[r].append(("epj", (top, fig.add_subplot(sub[1], sharex=top))))
                cells[r] += [("stance", fig.add_subplot(gs[2 * r + 1, 0])), ("omega", fig.add_subplot(gs[2 * r + 1, 1:3]))]
        elif args.kind == "all":
            fig = plt.figure(figsize=(12, 6.6 * n))
            gs = fig.add_gridspec(2 * n, 2, height_ratios=[1.0, 1.35] * n, width_ratios=[1, 1.15])
            cells = []
            for r in range(n):
                cells.append([("sequence", fig.add_subplot(gs[2 * r, :])), ("stance", fig.add_subplot(gs[2 * r + 1, 0])),
                              ("omega", fig.add_subplot(gs[2 * r + 1, 1]))])
        elif args.kind == "epj":
            fig = plt.figure(figsize=(6 * n, 5.2))
            gs = fig.add_gridspec(2, n, hspace=0.08)
            cells = []
            for r in range(n):
                top = fig.add_subplot(gs[0, r])
                cells.append([("epj", (top, fig.add_subplot(gs[1, r], sharex=top)))])
        elif args.kind == "sequence":
            fig, axs = plt.subplots(n, 1, figsize=(12, 3.4 * n), squeeze=False, sharex=True)
            cells = [[("sequence", axs[r][0])] for r in range(n)]
        else:
            fig, axs = plt.subplots(1, n, figsize=(6 * n, 4.6), squeeze=False,
                                    sharey=(args.kind == "omega"))
            cells = [[(args.kind, axs[0][r])] for r in range(n)]
        panel = 0
        names = {"sequence": "jump sequence", "stance": "take-off stage", "omega": "angular velocities",
                 "epj": "the EPJ: angle and spring"}
        for r, (tr, geo) in enumerate(zip(trajs, geos)):
            label = args.label[r] if args.label else (f"run {r + 1}" if n > 1 else "")
            for kind, ax in cells[r]:
                if kind == "sequence":
                    panel_sequence(ax, tr, geo, args, tmax)
                elif kind == "stance":
                    panel_stance(ax, tr, geo, args)
                elif kind == "epj":
                    panel_epj(ax[0], ax[1], tr, geo, tmax)
                    ax = ax[0]
                else:
                    panel_omega(ax, tr, geo, args, tmax)
                ax.set_title(f"({PANEL[panel % 26]}) " + (f"{label}: " if label else "") + names[kind], loc="left")
                panel += 1
        if args.kind == "omega" and n > 1:
            for _, ax in [c[0] for c in cells[1:]]:
                ax.yaxis.set_tick_params(labelleft=True)
        if args.title:
            fig.suptitle(args.title)
        with warnings.catch_warnings():  # the EPJ panel's paired axes: tight_layout still places them well
            warnings.simplefilter("ignore", UserWarning)
            fig.tight_layout()
        place_event_labels()
        out = args.out or os.path.splitext(args.trajectory[0])[0] + ".png"
        SCRIPT.save(fig, out, dpi=args.dpi)

    return SCRIPT.run(body)


if __name__ == "__main__":
    sys.exit(main())
