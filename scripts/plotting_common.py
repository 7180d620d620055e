"""What the plotting scripts share: a user error is one line on stderr and exit 2, matplotlib
draws without a display, and a figure is saved only into a folder that exists. Installed
beside the scripts, which import it from their own folder."""

import os
import sys


class InputError(Exception):
    """Bad input: the script says what (one line) and exits 2."""


class Script:
    def __init__(self, prog):
        self.prog = prog

    def fail(self, msg):
        sys.stderr.write(f"{self.prog}: error: {msg}\n")
        sys.exit(2)

    def warn(self, msg):
        sys.stderr.write(f"{self.prog}: note: {msg}\n")

    def need_matplotlib(self):
        """Loads matplotlib (Agg backend) and numpy, or fails saying how to get them; the
        caller imports what it uses from them afterwards."""
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot  # noqa: F401
            import numpy  # noqa: F401
        except ImportError as e:  # pragma: no cover
            self.fail(f"{e}: run with /usr/bin/python3 and install python3-matplotlib (scripts/deps.sh)")

    @staticmethod
    def check_folder(out):
        if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
            raise InputError(f"{out}: no such folder")

    def save(self, fig, out, **savefig):
        import matplotlib.pyplot as plt

        self.check_folder(out)
        fig.savefig(out, **savefig)
        plt.close(fig)
        print(f"wrote {out}", file=sys.stderr)

    def run(self, body):
        """body(), where an InputError or an OSError is a one-line failure; 0 otherwise."""
        try:
            body()
        except InputError as e:
            self.fail(str(e))
        except OSError as e:
            self.fail(f"{e.filename or ''}: {e.strerror or e}")
        return 0
