#!/usr/bin/python3
"""Smoke test of scripts/plot_sweep.py, plot_trajectory.py and plot_model.py (ctest: plots).

Run with Debian's /usr/bin/python3 (python3-matplotlib). Writes tiny synthetic sweep CSVs
(with and without a manifest, with failed rows and nan values), a 2D grid, a trajectory
CSV with event rows and its model into a temporary folder, runs both scripts on them and
checks that the PNGs exist and are not blank, that --help works, and that bad input exits 2
with one line on stderr. The animation (--animate) is opened and its frames compared, and
plot_model.py draws the example models from the pose of the jumpsim in $JUMPSIM.
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(os.path.dirname(HERE), "scripts")
PLOT_SWEEP = os.path.join(SCRIPTS, "plot_sweep.py")
PLOT_TRAJ = os.path.join(SCRIPTS, "plot_trajectory.py")
PLOT_MODEL = os.path.join(SCRIPTS, "plot_model.py")
EXAMPLES = os.path.join(os.path.dirname(HERE), "configs", "examples")


def run(script, *args):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, script, *args], capture_output=True, text=True, env=env, timeout=120)


def write(path, text):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    return path


def num(x):
    return "nan" if isinstance(x, float) and math.isnan(x) else repr(float(x))


def sweep_1d(folder, manifest=True):
    """epj (true/false) x stiffness, as configs/sweep_stiffness.json, two failed rows."""
    rows = ["index,epj,stiffness,omega_final,jump_height,jump_distance,landing_pitch,status,message"]
    i = 0
    for epj in (True, False):
        for k in range(11):
            stiff = 500 + 250 * k
            w = (stiff - 1500) / 500 if epj else -3.4
            h, d, p = 0.49 - 0.001 * epj, 1.46 + 0.02 * epj * k / 10, 0.3 * w
            status, msg = "ok", ""
            if epj and k == 9:
                status, msg, w, h, d, p = "slip", '"the foot slipped, mu = 0.8"', math.nan, math.nan, math.nan, math.nan
            if epj and k == 10:
                status, msg = "timeout", "no landing before t_max = 2 s"
                p = math.nan
            rows.append(f"{i},{'true' if epj else 'false'},{stiff},{num(w)},{num(h)},{num(d)},{num(p)},{status},{msg}")
            i += 1
    path = write(os.path.join(folder, "k.csv" if manifest else "k_bare.csv"), "\n".join(rows) + "\n")
    if manifest:
        man = {"study": {"format": "jumpsim-sweep-csv-1", "mode": "grid",
                         "model": {"epj": {"enabled": True, "stiffness": 1566}},
                         "axes": [{"name": "epj", "param": "/epj/enabled", "values": [True, False]},
                                  {"name": "stiffness", "param": "/epj/stiffness", "linspace": [500, 3000, 11]}],
                         "outputs": ["omega_final", "jump_height", "jump_distance", "landing_pitch"],
                         "points": 22},
               "completed": True}
        write(path + ".json", json.dumps(man))
    return path


def sweep_2d(folder):
    """joint_x x joint_y x stiffness (2 values), one invalid_model corner."""
    rows = ["index,joint_x,joint_y,stiffness,omega_final,no_flip,status,message"]
    i = 0
    xs = [0.02 + 0.005 * a for a in range(9)]
    ys = [-0.002 + 0.002 * b for b in range(7)]
    for x in xs:
        for y in ys:
            for k in (1000, 1566):
                w = 300 * (x - 0.03) - 500 * (y - 0.004) + (k - 1566) / 1000
                status = "ok"
                if y > 0.009 and x > 0.055:
                    status, w = "invalid_model", math.nan
                nf = "nan" if math.isnan(w) else ("true" if abs(w) < 1 else "false")
                rows.append(f"{i},{x!r},{y!r},{k},{num(w)},{nf},{status},")
                i += 1
    path = write(os.path.join(folder, "xy.csv"), "\n".join(rows) + "\n")
    man = {"study": {"mode": "grid", "model": {"epj": {"joint_x": 0.03, "joint_y": 0.004, "stiffness": 1566}},
                     "axes": [{"name": "joint_x", "param": "/epj/joint_x"}, {"name": "joint_y", "param": "/epj/joint_y"},
                              {"name": "stiffness", "param": "/epj/stiffness"}],
                     "outputs": ["omega_final", "no_flip"]}}
    write(path + ".json", json.dumps(man))
    return path


def trajectory(folder, name, epj=True):
    """Two bodies: a box `body` (CoM at its centre) and a link `leg` hinged at its rear end."""
    model = {"bodies": [
        {"name": "body", "mass": 0.12, "inertia": 1e-4, "com": [0.05, 0.015],
         "points": {"nose": [0.1, 0.0], "hinge": [0.0, 0.0]},
         "outline": [[0, 0], [0.1, 0], [0.1, 0.03], [0, 0.03]]},
        {"name": "leg", "mass": 0.03, "inertia": 1e-6, "com": [0.02, 0.0],
         "points": {"hinge": [0.0, 0.0], "foot": [0.04, 0.0]},
         "outline": ["hinge", "foot"]}],  # vertices by point name, as the prototype's links
        "epj": {"natural_length": 0.05},
        "outputs": {"body": "body", "leg": "leg"}}
    # a model file may explain itself in comments, as jumpsim allows
    mpath = write(os.path.join(folder, "model.json"), "// synthetic\n" + json.dumps(model) + " /* end */\n")
    head = ["t", "phase"]
    for b in ("body", "leg"):
        head += [f"{b}.{c}" for c in ("x", "y", "theta", "vx", "vy", "omega")]
    head += ["com_x", "com_y", "com_vx", "com_vy", "phi", "ground_fx", "ground_fy", "spring_force", "spring_length", "energy",
             "angular_momentum", "body.nose.x", "body.nose.y", "body.hinge.x", "body.hinge.y",
             "leg.hinge.x", "leg.hinge.y", "leg.foot.x", "leg.foot.y"]
    lines = [",".join(head)]
    times = [0.0, 0.0] + [0.002 * j for j in range(1, 11)] + [0.02] + [0.02 + 0.01 * j for j in range(1, 41)]
    prev = None
    for t in times:
        stance = t < 0.02 or (t == 0.02 and prev != 0.02)
        prev = t
        vx, vy = 3.0, 3.0
        if stance:
            s = t / 0.02
            bx, by, th = 0.05 * s, 0.04 + 0.05 * s, -0.2 * s
            w = -10 * s if epj else -3 * s
        else:
            tf = t - 0.02
            bx, by, th = 0.05 + vx * tf, 0.09 + vy * tf - 4.9 * tf * tf, -0.2 + (-0.4 if epj else -3.4) * tf
            w = -0.4 if epj else -3.4
        if by < 0.02:
            by = 0.02
        c, sn = math.cos(th), math.sin(th)

        def world(px, py, cx=0.05, cy=0.015):
            rx, ry = px - cx, py - cy
            return bx + c * rx - sn * ry, by + sn * rx + c * ry

        hx, hy = world(0.0, 0.0)
        lth = th - 1.0 if stance else th
        lx, ly = hx + 0.02 * math.cos(lth), hy + 0.02 * math.sin(lth)
        fx, fy = hx + 0.04 * math.cos(lth), hy + 0.04 * math.sin(lth)
        nx, ny = world(0.1, 0.0)
        phase = "stance" if stance else ("flight" if t < 0.05 else "rigid_flight")
        vals = [t, phase, bx, by, th, vx, vy, w, lx, ly, lth, vx, vy, w + (25 if stance else 0),
                bx, by, vx, vy, 1.0 if epj else math.nan, 0.5 if stance else 0, 1.5 if stance else 0, 3.0, 0.045 if epj else math.nan, 0.7, 1e-4,
                nx, ny, hx, hy, hx, hy, fx, fy]
        lines.append(",".join(v if isinstance(v, str) else num(v) for v in vals))
    path = write(os.path.join(folder, name), "\n".join(lines) + "\n")
    return path, mpath


class Plots(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="jumpsim-plots-")
        cls.dir = cls.tmp.name

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def assert_png(self, path):
        self.assertTrue(os.path.isfile(path), f"{path} was not written")
        self.assertGreater(os.path.getsize(path), 8000, f"{path} is too small to hold a plot")
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.image as mpimg
        img = mpimg.imread(path)
        self.assertGreater(float(img[..., :3].std()), 0.02, f"{path} looks blank")

    def assert_ok(self, r):
        self.assertEqual(r.returncode, 0, f"exit {r.returncode}: {r.stderr}")

    def assert_user_error(self, r, needle):
        self.assertEqual(r.returncode, 2, f"exit {r.returncode}, stderr: {r.stderr}")
        lines = r.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, f"expected one line on stderr: {r.stderr!r}")
        self.assertIn(needle, lines[0])

    def test_help(self):
        for script in (PLOT_SWEEP, PLOT_TRAJ, PLOT_MODEL):
            r = run(script, "--help")
            self.assert_ok(r)
            self.assertIn("/usr/bin/python3", r.stdout)
            self.assertIn("--out", r.stdout)

    def test_sweep_lines_with_manifest(self):
        csv = sweep_1d(self.dir)
        out = os.path.join(self.dir, "k.png")
        r = run(PLOT_SWEEP, csv, "--out", out, "--roots", "--vline", "1566:paper")
        self.assert_ok(r)
        self.assert_png(out)
        self.assertIn("root omega_final [with EPJ]: stiffness = 1500", r.stdout)

    def test_sweep_lines_without_manifest(self):
        csv = sweep_1d(self.dir, manifest=False)
        out = os.path.join(self.dir, "k_bare.png")
        r = run(PLOT_SWEEP, csv, "--out", out, "--y", "omega_final", "landing_pitch", "--group", "epj")
        self.assert_ok(r)
        self.assert_png(out)

    def test_sweep_heatmap_and_slice(self):
        csv = sweep_2d(self.dir)
        out = os.path.join(self.dir, "heat.png")
        r = run(PLOT_SWEEP, csv, "--heatmap", "joint_x", "joint_y", "--y", "omega_final", "--where",
                "stiffness=1566", "--out", out)
        self.assert_ok(r)
        self.assert_png(out)
        out2 = os.path.join(self.dir, "xy_lines.png")
        r = run(PLOT_SWEEP, csv, "--x", "joint_y", "--y", "omega_final", "no_flip", "--out", out2)
        self.assert_ok(r)
        self.assert_png(out2)
        out3 = os.path.join(self.dir, "xy_hist.png")
        r = run(PLOT_SWEEP, csv, "--hist", "--y", "omega_final", "--group", "stiffness", "--out", out3)
        self.assert_ok(r)
        self.assert_png(out3)

    def test_sweep_bad_input(self):
        csv = sweep_1d(self.dir)
        self.assert_user_error(run(PLOT_SWEEP, os.path.join(self.dir, "nope.csv")), "no such file")
        self.assert_user_error(run(PLOT_SWEEP, csv, "--y", "bogus"), "no output 'bogus'")
        self.assert_user_error(run(PLOT_SWEEP, csv, "--x", "bogus"), "no axis 'bogus'")
        self.assert_user_error(run(PLOT_SWEEP, csv, "--where", "bogus=1"), "no column 'bogus'")
        self.assert_user_error(run(PLOT_SWEEP, csv, "--heatmap", "epj"), "")
        traj, _ = trajectory(self.dir, "not_a_sweep.csv")
        self.assert_user_error(run(PLOT_SWEEP, traj), "no column 'status'")
        empty = write(os.path.join(self.dir, "empty.csv"), "")
        self.assert_user_error(run(PLOT_SWEEP, empty), "empty")

    def test_trajectory_pair(self):
        t1, model = trajectory(self.dir, "with.csv", epj=True)
        t0, _ = trajectory(self.dir, "without.csv", epj=False)
        out = os.path.join(self.dir, "traj.png")
        r = run(PLOT_TRAJ, t1, t0, "--model", model, "--label", "with EPJ", "--label", "without EPJ", "--out", out)
        self.assert_ok(r)
        self.assert_png(out)
        events = write(os.path.join(self.dir, "run.json"), json.dumps(
            {"status": "ok", "events": [{"name": "start", "t": 0}, {"name": "takeoff", "t": 0.02}]}))
        for kind in ("sequence", "stance", "omega"):
            out = os.path.join(self.dir, f"traj_{kind}.png")
            r = run(PLOT_TRAJ, t1, "--kind", kind, "--events", events, "--out", out)
            self.assert_ok(r)
            self.assert_png(out)

    def test_trajectory_epj_panel(self):
        t1, model = trajectory(self.dir, "with.csv", epj=True)
        out = os.path.join(self.dir, "traj_epj.png")
        r = run(PLOT_TRAJ, t1, "--kind", "epj", "--model", model, "--out", out)
        self.assert_ok(r)
        self.assert_png(out)
        t0, _ = trajectory(self.dir, "without.csv", epj=False)
        self.assert_user_error(run(PLOT_TRAJ, t0, "--kind", "epj", "--out", out), "no EPJ")

    def test_trajectory_animation(self):
        t1, model = trajectory(self.dir, "with.csv", epj=True)
        out = os.path.join(self.dir, "jump.gif")
        r = run(PLOT_TRAJ, t1, "--model", model, "--animate", out, "--fps", "10", "--slowdown", "1")
        self.assert_ok(r)
        from PIL import Image, ImageChops
        with Image.open(out) as gif:
            self.assertEqual(gif.format, "GIF")
            self.assertGreaterEqual(gif.n_frames, 5, "one frame per 0.1 s of a 0.42 s jump")
            gif.seek(0)
            first = gif.convert("RGB")
            gif.seek(gif.n_frames - 1)
            last = gif.convert("RGB")
        self.assertIsNotNone(ImageChops.difference(first, last).getbbox(), "the robot does not move")
        self.assertGreater(float(__import__("numpy").asarray(first).std()), 5, "blank frame")
        follow = os.path.join(self.dir, "follow.gif")
        r = run(PLOT_TRAJ, t1, "--model", model, "--animate", follow, "--fps", "10", "--slowdown", "1", "--follow", "0.1")
        self.assert_ok(r)
        with Image.open(follow) as gif:
            self.assertGreaterEqual(gif.n_frames, 5)
        self.assert_user_error(run(PLOT_TRAJ, t1, "--animate", follow, "--follow", "-1"), "--follow")
        self.assert_user_error(run(PLOT_TRAJ, t1, "--animate", os.path.join(self.dir, "jump.avi")), ".gif or .mp4")
        if not shutil.which("ffmpeg"):
            self.assert_user_error(run(PLOT_TRAJ, t1, "--animate", os.path.join(self.dir, "jump.mp4")), "ffmpeg")

    def test_trajectory_bad_input(self):
        t1, model = trajectory(self.dir, "with.csv")
        csv = sweep_1d(self.dir)
        self.assert_user_error(run(PLOT_TRAJ, os.path.join(self.dir, "nope.csv")), "no such file")
        self.assert_user_error(run(PLOT_TRAJ, t1, "--model", os.path.join(self.dir, "nope.json")), "no such file")
        self.assert_user_error(run(PLOT_TRAJ, csv), "no column 't'")
        self.assert_user_error(run(PLOT_TRAJ, t1, "--kind", "omega", "--bodies", "wing"), "no body 'wing'")
        other = write(os.path.join(self.dir, "other.json"), json.dumps({"bodies": [{"name": "x", "com": [0, 0]}]}))
        self.assert_user_error(run(PLOT_TRAJ, t1, "--model", other), "no body")


@unittest.skipUnless(os.environ.get("JUMPSIM"), "needs $JUMPSIM, the jumpsim executable (set by ctest)")
class ModelPictures(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="jumpsim-model-")

    def tearDown(self):
        self.tmp.cleanup()

    def test_examples(self):
        for name in ("hopper", "epj_robot"):
            out = os.path.join(self.tmp.name, f"{name}.png")
            r = run(PLOT_MODEL, os.path.join(EXAMPLES, f"{name}.json"), "--out", out)
            Plots.assert_ok(self, r)
            Plots.assert_png(self, out)

    def test_set_and_default_name(self):
        r = subprocess.run([sys.executable, PLOT_MODEL, os.path.join(EXAMPLES, "epj_robot.json"), "--set",
                            "/epj/joint_x=0.035"], capture_output=True, text=True, cwd=self.tmp.name, timeout=120,
                           env=dict(os.environ, MPLBACKEND="Agg"))
        Plots.assert_ok(self, r)
        Plots.assert_png(self, os.path.join(self.tmp.name, "epj_robot_crouch.png"))

    def test_jumpsims_error_is_passed_on(self):
        bad = write(os.path.join(self.tmp.name, "bad.json"), '{"bodies": []}')
        r = run(PLOT_MODEL, bad, "--out", os.path.join(self.tmp.name, "bad.png"))
        Plots.assert_user_error(self, r, "/bodies: at least one body")
        self.assertFalse(os.path.exists(os.path.join(self.tmp.name, "bad.png")))
        r = run(PLOT_MODEL, os.path.join(EXAMPLES, "hopper.json"), "--set", "/nope=1",
                "--out", os.path.join(self.tmp.name, "x.png"))
        Plots.assert_user_error(self, r, "/nope")
        Plots.assert_user_error(self, run(PLOT_MODEL, os.path.join(self.tmp.name, "none.json")), "no such file")


class StatusMarkers(unittest.TestCase):
    """plot_sweep's markers for rows that are not ok: at their value inside the ok rows' y range,
    on the upper edge above it, on the lower edge below it or without a value."""

    def test_edges(self):
        sys.path.insert(0, SCRIPTS)
        try:
            import plot_sweep
        finally:
            sys.path.pop(0)
        fig, ax = plot_sweep.plt.subplots()
        ax.set_ylim(0.0, 1.0)
        xs, ys = [1.0, 2.0, 3.0, 4.0], [0.5, 5.0, -5.0, math.nan]
        counts = {}
        plot_sweep.draw_status_markers(ax, xs, ys, ["slip"] * 4, "r", counts)
        self.assertEqual(counts, {"slip": 4})
        self.assertEqual(ax.get_ylim(), (0.0, 1.0))
        placed = {}
        for line in ax.lines:
            in_axes_units = line.get_transform() != ax.transData
            for x, y in zip(line.get_xdata(), line.get_ydata()):
                placed[x] = ("edge" if in_axes_units else "data", y)
        self.assertEqual(placed, {1.0: ("data", 0.5), 2.0: ("edge", 1.0), 3.0: ("edge", 0.0), 4.0: ("edge", 0.0)})
        plot_sweep.plt.close(fig)


def import_script(name):
    sys.path.insert(0, SCRIPTS)
    try:
        return __import__(name)
    finally:
        sys.path.pop(0)


def drawn(module, *args):
    """The figure the script's main would save for these arguments (nothing is written)."""
    saved = {}
    original = module.SCRIPT.save
    module.SCRIPT.save = lambda fig, out, **kw: saved.setdefault("fig", fig)
    try:
        module.main(list(args) + ["--out", os.devnull])
    finally:
        module.SCRIPT.save = original
    return saved["fig"]


def grid_with_outcomes(folder):
    """An 8 x 6 grid over joint_x, joint_y: omega_final crosses zero at x = 0.0325 inside the
    columns whose status is timeout (with a value), two corner cells slip (no value), two cells
    are extreme backward flips (~40 rad/s); epj_end and no_flip as jumpsim writes them."""
    rows = ["index,joint_x,joint_y,omega_final,no_flip,epj_end,status,message"]
    i = 0
    for x in [0.02 + 0.005 * a for a in range(8)]:
        for y in [0.002 * b for b in range(6)]:
            w = 100 * (x - 0.0325) + 20 * y
            status, end = ("timeout" if 0.028 < x < 0.037 else "ok"), ("relocked" if w < 0 else "on_stop")
            if x > 0.05 and y > 0.007:
                status, w, end = "slip", math.nan, "nan"
            if i in (36, 37):  # backward flips among the positive cells
                w = 40.0 if i == 36 else 38.0
            nf = "nan" if math.isnan(w) else ("true" if abs(w) < 0.5 else "false")
            rows.append(f"{i},{x!r},{y!r},{num(w)},{nf},{end},{status},")
            i += 1
    path = write(os.path.join(folder, "outcomes.csv"), "\n".join(rows) + "\n")
    man = {"study": {"mode": "grid", "model": {"epj": {"joint_x": 0.03, "joint_y": 0.004}},
                     "axes": [{"name": "joint_x", "param": "/epj/joint_x"}, {"name": "joint_y", "param": "/epj/joint_y"}],
                     "outputs": ["omega_final", "no_flip", "epj_end"]}}
    write(path + ".json", json.dumps(man))
    return path


class SweepFigures(unittest.TestCase):
    """What plot_sweep draws, read back from the figure: every value whatever its row's status,
    discrete colours for booleans and categories, zero contours through every valued cell, a
    colour scale that a few extreme cells do not wash out."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="jumpsim-figures-")
        cls.csv = grid_with_outcomes(cls.tmp.name)
        cls.ps = import_script("plot_sweep")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def heatmap(self, output, *more):
        fig = drawn(self.ps, self.csv, "--heatmap", "joint_x", "joint_y", "--y", output, *more)
        ax = fig.axes[0]
        mesh = next(c for c in ax.collections if hasattr(c, "get_array") and c.get_array() is not None
                    and c.get_array().ndim >= 1 and c.get_array().size == 48)
        return fig, ax, mesh

    def test_values_are_drawn_whatever_the_status(self):
        fig, ax, mesh = self.heatmap("omega_final")
        drawn_cells = int((~self.ps.np.ma.getmaskarray(mesh.get_array())).sum())
        self.assertEqual(drawn_cells, 48 - 2, "every cell but the two slips (no value) is coloured")
        hatched = [p for p in ax.patches if p.get_hatch()]
        self.assertEqual(len(hatched), 2 * 6, "each timeout cell (with a value) is hatched, not masked")
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        self.assertTrue(any(t.startswith("timeout, value drawn (12)") for t in labels), labels)
        self.assertTrue(any(t.startswith("slip (2)") for t in labels), labels)
        self.ps.plt.close(fig)

    def test_the_zero_contour_runs_through_cells_that_are_not_ok(self):
        fig, ax, mesh = self.heatmap("omega_final")
        xs = [v[0] for c in ax.collections if c is not mesh for p in c.get_paths() for v in p.vertices]
        self.assertTrue(xs, "no zero contour")
        self.assertTrue(all(28 < x < 37 for x in xs), f"the zero contour lies in the timeout columns: {sorted(xs)[:3]}")
        self.ps.plt.close(fig)

    def test_a_few_extreme_cells_do_not_set_the_colour_scale(self):
        fig, ax, mesh = self.heatmap("omega_final")
        lo, hi = mesh.norm.vmin, mesh.norm.vmax
        self.assertEqual(lo, -hi)
        self.assertLess(hi, 10, "the 40 rad/s cells are clipped, so the cells near zero stay readable")
        bar = fig.axes[1]
        self.assertIn("colours stop at ±", bar.get_ylabel())
        self.assertIn("2 of 46 beyond", bar.get_ylabel())
        self.assertEqual(mesh.colorbar.extend, "max", "clipped on the side of the flips only")
        self.ps.plt.close(fig)

    def test_booleans_and_categories_take_one_colour_each(self):
        for output, names in (("no_flip", ["false", "true"]), ("epj_end", ["relocked", "on_stop"])):
            fig, ax, mesh = self.heatmap(output)
            self.assertEqual(mesh.cmap.N, len(names), output)
            ticks = [t.get_text().split(" (")[0] for t in mesh.colorbar.ax.get_yticklabels()]
            self.assertEqual(ticks, names, output)
            self.ps.plt.close(fig)

    def test_epj_end_in_lines_and_histograms(self):
        fig = drawn(self.ps, self.csv, "--x", "joint_x", "--y", "epj_end", "--where", "joint_y=0.004")
        self.assertEqual([t.get_text() for t in fig.axes[0].get_yticklabels()], ["shut", "relocked", "on_stop", "open", "none"])
        self.ps.plt.close(fig)
        fig = drawn(self.ps, self.csv, "--hist", "--y", "epj_end")
        heights = [p.get_height() for p in fig.axes[0].patches]
        self.assertEqual(sum(heights), 48 - 12 - 2, "the ok rows, by category")
        self.ps.plt.close(fig)

    def test_an_overlay_stands_apart_from_the_zero_contour(self):
        curve = write(os.path.join(self.tmp.name, "curve.csv"), "joint_x,joint_y\n0.0325,0\n0.0325,0.01\n")
        fig, ax, _ = self.heatmap("omega_final", "--overlay", curve, "--overlay-label", "trace")
        line = next(l for l in ax.lines if l.get_label() == "trace")
        self.assertNotEqual(self.ps.mcolors.to_hex(line.get_color()), "#000000", "drawn in the contour's black")
        self.assertEqual(line.get_linestyle(), "--")
        self.ps.plt.close(fig)


class TrajectoryFigure(unittest.TestCase):
    """plot_trajectory's figure as a reader sees it: no event name overlaps another or leaves its
    panel, every panel has tick labels, titles name what is shown, a sensible size."""

    def test_layout(self):
        pt = import_script("plot_trajectory")
        with tempfile.TemporaryDirectory(prefix="jumpsim-traj-") as d:
            t1, model = trajectory(d, "with.csv", epj=True)
            t0, _ = trajectory(d, "without.csv", epj=False)
            events = write(os.path.join(d, "run.json"), json.dumps({"status": "ok", "events": [
                {"name": "start", "t": 0}, {"name": "epj_release", "t": 0.004}, {"name": "lift:body.outline[1]", "t": 0.005},
                {"name": "takeoff", "t": 0.02}, {"name": "epj_relock", "t": 0.021}, {"name": "apex", "t": 0.3},
                {"name": "land:leg.foot", "t": 0.42}]}))
            fig = drawn(pt, t1, t0, "--model", model, "--events", events, "--events", events)
        width, height = fig.get_size_inches() * 150
        self.assertLessEqual(max(width, height), 2400, "pixels at the default 150 dpi")
        renderer = fig.canvas.get_renderer()
        fig.canvas.draw()
        for ax in fig.axes:
            title = ax.get_title(loc="left")
            if title:
                self.assertNotIn(".csv", title)
            if ax.get_visible() and ax.get_xlabel():
                self.assertTrue(any(t.get_text() for t in ax.get_xticklabels()), f"no x tick labels: {title}")
            names = [t for t in ax.texts if t.get_text().strip() and t.get_transform() != ax.transAxes]
            box = ax.get_window_extent(renderer)
            boxes = [t.get_window_extent(renderer) for t in names]
            for i, b in enumerate(boxes):
                self.assertTrue(box.x0 - 1 <= b.x0 and b.x1 <= box.x1 + 1, f"'{names[i].get_text()}' leaves its panel")
                for o in boxes[:i]:
                    self.assertFalse(b.overlaps(o), f"'{names[i].get_text()}' overlaps another name")
        pt.plt.close(fig)


class SharedBoilerplate(unittest.TestCase):
    def test_the_scripts_share_one_error_and_save_path(self):
        for name in ("plot_model.py", "plot_sweep.py", "plot_trajectory.py"):
            with open(os.path.join(SCRIPTS, name), encoding="utf-8") as f:
                text = f.read()
            self.assertIn("from plotting_common import", text, name)
            for own in ("class InputError", "def fail(", "matplotlib.use(", "fig.savefig("):
                self.assertNotIn(own, text, f"{name} has its own {own}")


if __name__ == "__main__":
    unittest.main(verbosity=2)
