#!/usr/bin/python3
"""The README and docs/ as a newcomer meets them (ctest: docs).

- Every ```json block is a complete model or study: written to a file in a scratch folder
  (where configs/ is this tree's configs/, so a study's "model": "configs/..." resolves as it
  would at the top of the tree) and checked with `jumpsim validate` (exit 0).
- Every relative link points at a file or folder that exists.
- No page is a logbook: no "session N" history, and the README stays a short guide.

Usage: test_docs.py JUMPSIM (the jumpsim executable).
"""

import os
import re
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
JUMPSIM = None


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def pages():
    out = [os.path.join(ROOT, "README.md")]
    docs = os.path.join(ROOT, "docs")
    out += sorted(os.path.join(docs, f) for f in os.listdir(docs) if f.endswith(".md"))
    return out


def json_blocks(path):
    """[(line, text)] of the ```json blocks of a Markdown file."""
    blocks, lines = [], read(path).split("\n")
    i = 0
    while i < len(lines):
        if lines[i].strip() == "```json":
            start, body = i + 1, []
            i += 1
            while i < len(lines) and lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            blocks.append((start, "\n".join(body) + "\n"))
        i += 1
    return blocks


class Docs(unittest.TestCase):
    def test_every_json_example_validates(self):
        count = 0
        with tempfile.TemporaryDirectory(prefix="jumpsim-docs-") as tmp:
            os.symlink(os.path.join(ROOT, "configs"), os.path.join(tmp, "configs"))
            for page in pages():
                for line, text in json_blocks(page):
                    count += 1
                    name = os.path.join(tmp, f"example_{count}.json")
                    with open(name, "w", encoding="utf-8") as f:
                        f.write(text)
                    r = subprocess.run([JUMPSIM, "validate", name], cwd=tmp, capture_output=True, text=True, timeout=120)
                    where = f"{os.path.relpath(page, ROOT)}:{line}"
                    self.assertEqual(r.returncode, 0, f"{where}: the example does not validate: {r.stderr.strip()}")
        self.assertGreaterEqual(count, 8, "the README and docs/ should hold the examples of each page")

    def test_an_invalid_example_would_fail(self):
        """The check can fail: jumpsim validate refuses a fragment."""
        with tempfile.TemporaryDirectory(prefix="jumpsim-docs-") as tmp:
            name = os.path.join(tmp, "fragment.json")
            with open(name, "w", encoding="utf-8") as f:
                f.write('{ "mode": "zero_crossing", "param": "/epj/stiffness" }\n')
            r = subprocess.run([JUMPSIM, "validate", name], cwd=tmp, capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 2, r.stderr)

    def test_relative_links_exist(self):
        link = re.compile(r"\]\(([^)#\s]+)(#[^)]*)?\)")
        for page in pages():
            text = read(page)
            for m in link.finditer(text):
                target = m.group(1)
                if re.match(r"^[a-z]+:", target):
                    continue  # http:, https:, mailto:
                path = os.path.normpath(os.path.join(os.path.dirname(page), target))
                self.assertTrue(os.path.exists(path), f"{os.path.relpath(page, ROOT)}: broken link {target}")

    def test_no_history_log(self):
        for page in pages():
            text = read(page)
            m = re.search(r"\bsessions? \d+", text, re.IGNORECASE)
            self.assertIsNone(m, f"{os.path.relpath(page, ROOT)}: history text '{m and m.group(0)}': git keeps the history")

    def test_readme_is_a_short_guide(self):
        lines = read(os.path.join(ROOT, "README.md")).split("\n")
        self.assertLessEqual(len(lines), 210, "the README is a guide of about 200 lines; reference goes to docs/")
        self.assertTrue(any(re.search(r"!\[[^\]]*\]\(docs/figures/[^)]+\.png\)", l) for l in lines), "no embedded figure")
        self.assertTrue(any("scripts/test.sh" in l for l in lines), "CI's command scripts/test.sh")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: test_docs.py JUMPSIM")
    JUMPSIM = os.path.abspath(sys.argv.pop(1))
    unittest.main(verbosity=2)
