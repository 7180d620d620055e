#!/usr/bin/python3
"""`cmake --install` (ctest: install): jumpsim and the plotting scripts land in PREFIX/bin,
the examples and schemas in PREFIX/share/jumpsim, and the installed tools work by their
names from PATH: init writes a model, plot_model.py finds the jumpsim beside it, and
plot_trajectory.py finds its JSON helper beside it.

Usage: test_install.py CMAKE BUILD_DIR
"""

import os
import subprocess
import sys
import tempfile
import unittest

CMAKE = BUILD = None


class Install(unittest.TestCase):
    def test_installed_tools_work_from_path(self):
        with tempfile.TemporaryDirectory(prefix="jumpsim-install-") as tmp:
            prefix = os.path.join(tmp, "prefix")
            r = subprocess.run([CMAKE, "--install", BUILD, "--prefix", prefix], capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            bin_dir = os.path.join(prefix, "bin")
            for name in ("jumpsim", "plot_model.py", "plot_trajectory.py", "plot_sweep.py"):
                self.assertTrue(os.access(os.path.join(bin_dir, name), os.X_OK), f"{name} is not installed as a program")
            share = os.path.join(prefix, "share", "jumpsim")
            for rel in ("examples/hopper.json", "examples/epj_robot.json", "schema/model.schema.json", "schema/study.schema.json"):
                self.assertTrue(os.path.isfile(os.path.join(share, rel)), rel)
            env = dict(os.environ, PATH=bin_dir + os.pathsep + "/usr/bin:/bin", MPLBACKEND="Agg")
            env.pop("JUMPSIM", None)
            work = os.path.join(tmp, "work")
            os.mkdir(work)

            def run(*args):
                r = subprocess.run(list(args), cwd=work, env=env, capture_output=True, text=True, timeout=300)
                self.assertEqual(r.returncode, 0, f"{' '.join(args)}: {r.stderr}")
                return r

            run("jumpsim", "init", "--template", "epj", "robot.json")
            run("jumpsim", "run", "robot.json", "--trajectory", "jump.csv")
            r = run("plot_model.py", "robot.json", "--out", "robot.png")
            self.assertGreater(os.path.getsize(os.path.join(work, "robot.png")), 8000)
            run("plot_trajectory.py", "jump.csv", "--model", "robot.json", "--kind", "epj", "--out", "epj.png")
            self.assertGreater(os.path.getsize(os.path.join(work, "epj.png")), 8000)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: test_install.py CMAKE BUILD_DIR")
    BUILD = os.path.abspath(sys.argv.pop(2))
    CMAKE = sys.argv.pop(1)
    unittest.main(verbosity=2)
