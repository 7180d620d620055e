#!/usr/bin/python3
"""Draw a jumpsim model's assembled crouch: outlines, joints, named points, the EPJ and its spring, the ground.

Run it with Debian's own interpreter, /usr/bin/python3 (python3-matplotlib; scripts/deps.sh).
The pose is jumpsim's own: this script runs `jumpsim validate --pose --json MODEL [--set ...]`
and draws what it returns (world frame, x forward, y up, ground at y = 0), so the picture is
the robot that `jumpsim run` simulates from t = 0, never a second implementation of its
kinematics. jumpsim is found with --jumpsim, else $JUMPSIM, else beside this script (an
installed copy), else build/cli/jumpsim of this source tree, else on PATH.

Drawn: each body's outline (filled polygon, or a thick line for a two-vertex link), its CoM
(a small circle), the joints (white circles, named), the other named points (dots, named),
the EPJ's axis O, the spring from C to D as a zigzag with its length against its natural
length, the foot and the points resting on the ground at t = 0 (triangles), the robot's CoM
and the ground.

Examples:
  /usr/bin/python3 scripts/plot_model.py configs/examples/epj_robot.json --out epj_robot.png
  /usr/bin/python3 scripts/plot_model.py configs/prototype.json --set /epj/joint_x=0.035

Exit 0 on success, 2 for bad input (jumpsim's one-line error, or this script's).
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys

PROG = "plot_model.py"
HERE = os.path.dirname(os.path.abspath(__file__))

sys.path.insert(0, HERE)
from plotting_common import InputError, Script  # noqa: E402  (beside this script)

SCRIPT = Script(PROG)
fail = SCRIPT.fail
SCRIPT.need_matplotlib()
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

BODY_COLORS = ["#7f7f7f", "#ff7f0e", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf"]


def find_jumpsim(given):
    if given:
        return given
    if os.environ.get("JUMPSIM"):
        return os.environ["JUMPSIM"]
    for candidate in (os.path.join(HERE, "jumpsim"), os.path.join(os.path.dirname(HERE), "build", "cli", "jumpsim")):
        if os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    found = shutil.which("jumpsim")
    if not found:
        raise InputError("jumpsim not found: build it (cmake --build build), install it, or give --jumpsim PATH")
    return found


def pose_of(jumpsim, model, sets):
    cmd = [jumpsim, "validate", "--pose", "--json", model]
    for s in sets or []:
        cmd += ["--set", s]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except OSError as e:
        raise InputError(f"{jumpsim}: cannot run: {e.strerror or e}")
    if r.returncode != 0:
        raise InputError(r.stderr.strip() or f"{jumpsim} exited {r.returncode}")
    try:
        return json.loads(r.stdout)
    except ValueError as e:
        raise InputError(f"{jumpsim} validate --pose --json printed no JSON ({e}): an older jumpsim?")


def zigzag(c, d, turns=8, width=None):
    """A spring's zigzag from c to d (straight ends, `turns` teeth in the middle 70 %)."""
    c, d = np.asarray(c, float), np.asarray(d, float)
    v = d - c
    length = float(np.hypot(*v))
    if length == 0:
        return np.array([c, d])
    u, n = v / length, np.array([-v[1], v[0]]) / length
    width = width if width is not None else 0.06 * length
    pts = [c, c + 0.15 * v]
    for k in range(2 * turns):
        s = 0.15 + 0.7 * (k + 0.5) / (2 * turns)
        pts.append(c + s * v + (width if k % 2 == 0 else -width) * n)
    pts += [c + 0.85 * v, d]
    return np.array(pts)


def near(a, b, tol):
    return math.hypot(a[0] - b[0], a[1] - b[1]) < tol


def draw(pose, args):
    mm = 1000.0
    fig, ax = plt.subplots(figsize=(args.width, args.width * 0.62))
    every = [p for b in pose["bodies"] for p in b["outline"] + list(b["points"].values()) + [b["com"]]]
    if pose.get("epj"):
        every += [pose["epj"][k] for k in ("O", "C", "D")]
    xs = np.array([p[0] for p in every]) * mm
    ys = np.array([p[1] for p in every]) * mm
    span = max(xs.ptp(), ys.ptp(), 1e-3)
    pad = 0.12 * span + 3
    x0, x1 = xs.min() - pad, xs.max() + pad
    y1 = ys.max() + pad
    y0 = min(-0.08 * span - 2, ys.min() - 2)
    ax.axhline(0, color="black", linewidth=1.0, zorder=1)
    ax.fill_between([x0, x1], [0, 0], [y0 - 50, y0 - 50], color="0.93", hatch="///", edgecolor="0.75",
                    linewidth=0, zorder=0)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    fig.canvas.draw()  # fixes the data-to-pixel transform the labels are placed with
    tol = 1e-3 * span  # points closer than this are one point for the labels (mm)
    labelled = []  # (xy, text) already written
    boxes = []  # pixel boxes of the labels so far, and of the markers they must not cover
    pixels = fig.dpi / 72.0

    def free(box):
        return all(box[2] < b[0] or box[0] > b[2] or box[3] < b[1] or box[1] > b[3] for b in boxes)

    def mark(xy, r=4):
        x, y = ax.transData.transform(xy)
        boxes.append((x - r * pixels, y - r * pixels, x + r * pixels, y + r * pixels))

    def label(xy, text, color="0.15", weight="normal", size=7.5):
        for done, names in labelled:
            if near(done, xy, tol) and text in names:
                return
        labelled.append((xy, text))
        x, y = ax.transData.transform(xy)
        w, h = (0.62 * size * len(text) + 4) * pixels, (size + 4) * pixels
        choice = None
        for dx, dy, ha in ((7, 5, "left"), (7, -14, "left"), (-7, 5, "right"), (-7, -14, "right"), (-w / pixels / 2, 10, "left"),
                           (-w / pixels / 2, -22, "left"), (14, -3, "left"), (-14, -3, "right")):
            left = x + dx * pixels - (w if ha == "right" else 0)
            box = (left, y + dy * pixels, left + w, y + dy * pixels + h)
            if free(box):
                choice = (dx, dy, ha, box)
                break
        if choice is None:  # crowded: the first place, overlapping
            dx, dy, ha = 7, 5, "left"
            left = x + dx * pixels
            choice = (dx, dy, ha, (left, y + dy * pixels, left + w, y + dy * pixels + h))
        dx, dy, ha, box = choice
        boxes.append(box)
        ax.annotate(text, xy, textcoords="offset points", xytext=(dx, dy), ha=ha, va="bottom", fontsize=size,
                    color=color, weight=weight, zorder=40,
                    bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.8))

    for k, b in enumerate(pose["bodies"]):
        color = BODY_COLORS[k % len(BODY_COLORS)]
        outline = np.array(b["outline"], float).reshape(-1, 2) * mm
        if len(outline) >= 3:
            ax.add_patch(Polygon(outline, closed=True, facecolor=color, edgecolor="black", alpha=0.45,
                                 linewidth=0.9, zorder=3 + k, label=b["name"]))
        elif len(outline) == 2:
            ax.plot(outline[:, 0], outline[:, 1], color=color, linewidth=4.0, solid_capstyle="round",
                    zorder=10 + k, label=b["name"])
        com = np.array(b["com"]) * mm
        ax.plot(*com, marker="o", markersize=4, markerfacecolor="white", markeredgecolor=color, zorder=30,
                linestyle="none", label="body CoM" if k == 0 else None)
        mark(com, 3)
    joints = [(np.array(j["at"]) * mm, j["name"]) for j in pose["joints"]]
    for at, name in joints:
        ax.plot(*at, marker="o", markersize=7, markerfacecolor="white", markeredgecolor="black", zorder=35)
        mark(at, 5)
    foot = np.array(pose["foot"]["at"]) * mm
    initial = [np.array(c["at"]) * mm for c in pose["contacts"] if c["initial"]]
    for at in [foot] + initial:
        mark(at, 6)
    epj = pose.get("epj")
    if epj:
        for key in ("C", "D"):
            mark(np.array(epj[key]) * mm, 4)
    if not args.no_labels:
        for at, name in joints:
            label(at, "EPJ axis O" if name == "epj" else name, weight="bold")
    if not args.no_labels:
        for b in pose["bodies"]:
            for name, p in b["points"].items():
                at = np.array(p) * mm
                if any(near(at, j, tol) for j, _ in joints):
                    continue  # the joint's label names it
                ax.plot(*at, marker="o", markersize=3, color="black", zorder=34)
                label(at, name)
    if epj:
        c, d = np.array(epj["C"]) * mm, np.array(epj["D"]) * mm
        spring = zigzag(c, d, width=0.035 * span)
        ax.plot(spring[:, 0], spring[:, 1], color="#d62728", linewidth=1.3, zorder=36,
                label=f"EPJ spring: L = {epj['spring_length'] * mm:.1f} mm, L0 = {epj['natural_length'] * mm:.1f} mm")
        for at, name in ((c, "C"), (d, "D")):
            ax.plot(*at, marker="s", markersize=4, color="#d62728", zorder=37)
            if not args.no_labels:
                label(at, name, color="#d62728")
        o = np.array(epj["O"]) * mm
        for end in (c, d):
            ax.plot([o[0], end[0]], [o[1], end[1]], color="#d62728", linewidth=0.6, linestyle=":", zorder=35)
        state = "enabled" if epj["enabled"] else "disabled (held shut)"
        ax.text(0.01, 0.02, f"EPJ {state}: φ0 = {math.degrees(epj['phi0']):.1f}°, spring force "
                            f"{epj['spring_force']:+.2f} N ({'tension' if epj['spring_force'] > 0 else 'compression'})",
                transform=ax.transAxes, fontsize=7.5, color="#d62728", va="bottom")
    ax.plot(*foot, marker="^", markersize=9, color="black", zorder=38, linestyle="none", label="foot (pinned)")
    if initial:
        pts = np.array(initial)
        ax.plot(pts[:, 0], pts[:, 1], marker="^", markersize=7, markerfacecolor="white", markeredgecolor="black",
                linestyle="none", zorder=38, label="on the ground at t = 0")
    com = np.array(pose["com"]) * mm
    ax.plot(*com, marker="P", markersize=10, color="black", linestyle="none", zorder=39,
            label=f"robot CoM ({pose['mass'] * 1000:.1f} g)")
    ax.set_xlabel("x (mm), forward")
    ax.set_ylabel("y (mm), up")
    ax.grid(True, alpha=0.25)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, framealpha=0.9)
    title = args.title if args.title is not None else f"{os.path.basename(args.model)}: the assembled crouch at t = 0"
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


class Parser(argparse.ArgumentParser):
    def error(self, message):
        fail(message)


def main(argv=None):
    p = Parser(prog=PROG, description=__doc__.split("\n\n")[0] + " Run with /usr/bin/python3.",
               epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", help="model file (JSON, comments allowed)")
    p.add_argument("--set", action="append", metavar="/POINTER=VALUE", help="as for jumpsim run (repeatable)")
    p.add_argument("--out", "-o", help="PNG to write (default: MODEL's name with _crouch.png, in the current folder)")
    p.add_argument("--jumpsim", help="the jumpsim executable to ask for the pose")
    p.add_argument("--no-labels", action="store_true", help="no point and joint names")
    p.add_argument("--title", help="figure title ('' for none)")
    p.add_argument("--width", type=float, default=9.0, help="figure width in inches (default 9)")
    p.add_argument("--dpi", type=int, default=150)
    args = p.parse_args(argv)
    out = args.out or os.path.splitext(os.path.basename(args.model))[0] + "_crouch.png"

    def body():
        if not os.path.isfile(args.model):
            raise InputError(f"{args.model}: no such file")
        if os.path.exists(out) and os.path.samefile(out, args.model):
            raise InputError(f"{out}: is the model; name another file")
        SCRIPT.check_folder(out)
        pose = pose_of(find_jumpsim(args.jumpsim), args.model, args.set)
        SCRIPT.save(draw(pose, args), out, dpi=args.dpi, bbox_inches="tight")

    return SCRIPT.run(body)


if __name__ == "__main__":
    sys.exit(main())
