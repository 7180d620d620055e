#!/usr/bin/python3
"""docs/schema/*.schema.json against jumpsim's own files (ctest: schema).

Every model and study in configs/ (the examples included) and every ```json example of the
README and docs/ must be valid under docs/schema/model.schema.json or study.schema.json, so
that an editor's completion and hover help describe the files jumpsim reads. Comments are
stripped first (jumpsim allows them; JSON Schema validators read plain JSON). Needs Debian's
python3-jsonschema (scripts/deps.sh).
"""

import glob
import json
import os
import re
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.path.insert(0, HERE)
import jsonc  # noqa: E402
import jsonschema  # noqa: E402
from test_docs import json_blocks, pages  # noqa: E402


def schema(name):
    return jsonc.load(os.path.join(ROOT, "docs", "schema", f"{name}.schema.json"))


JUMPSIM = None  # the jumpsim binary (argv[1]), for the outputs it knows


def known_outputs():
    """The outputs jumpsim knows, from its own message for an unknown one."""
    with tempfile.TemporaryDirectory() as tmp:
        study = {"model": os.path.join(ROOT, "configs", "examples", "hopper.json"),
                 "sweep": {"mode": "grid", "axes": [{"name": "k", "param": "/torsion_springs/0/stiffness", "values": [0.3]}],
                           "outputs": ["no_such_output"]}}
        path = os.path.join(tmp, "s.json")
        with open(path, "w", encoding="utf-8") as f:
            json.dump(study, f)
        r = subprocess.run([JUMPSIM, "validate", path], capture_output=True, text=True)
    m = re.search(r"\(known: ([^)]*)\)", r.stderr)
    if not m:
        raise AssertionError(f"jumpsim did not list its outputs: {r.stderr}")
    return [n.strip() for n in m.group(1).split(",")]


def output_enums(node, found):
    if isinstance(node, dict):
        if "omega_final" in node.get("enum", []):
            found.append(node["enum"])
        for v in node.values():
            output_enums(v, found)
    elif isinstance(node, list):
        for v in node:
            output_enums(v, found)
    return found


def kind(doc):
    return "model" if isinstance(doc, dict) and "bodies" in doc else "study"


class Schemas(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.validators = {}
        for name in ("model", "study"):
            s = schema(name)
            jsonschema.Draft7Validator.check_schema(s)
            cls.validators[name] = jsonschema.Draft7Validator(s)

    def check(self, doc, where):
        errors = sorted(self.validators[kind(doc)].iter_errors(doc), key=lambda e: list(e.absolute_path))
        if errors:
            e = errors[0]
            self.fail(f"{where}: /{'/'.join(map(str, e.absolute_path))}: {e.message} ({len(errors)} errors)")

    def test_every_config_is_valid(self):
        files = sorted(glob.glob(os.path.join(ROOT, "configs", "**", "*.json"), recursive=True))
        self.assertGreaterEqual(len(files), 15)
        kinds = set()
        for path in files:
            doc = jsonc.load(path)
            kinds.add(kind(doc))
            self.check(doc, os.path.relpath(path, ROOT))
        self.assertEqual(kinds, {"model", "study"})

    def test_every_documented_example_is_valid(self):
        for page in pages():
            for line, text in json_blocks(page):
                self.check(jsonc.loads(text), f"{os.path.relpath(page, ROOT)}:{line}")

    @unittest.skipIf(JUMPSIM is None and len(sys.argv) < 2, "give the jumpsim binary")
    def test_every_output_list_is_jumpsims(self):
        known = known_outputs()
        self.assertIn("omega_final", known)
        enums = output_enums(schema("study"), [])
        self.assertGreater(len(enums), 0)
        for e in enums:
            self.assertEqual(sorted(e), sorted(known), "the schema's outputs are not the ones jumpsim knows")

    def test_mistakes_are_caught(self):
        model = jsonc.load(os.path.join(ROOT, "configs", "examples", "hopper.json"))
        model["bodies"][0]["masss"] = 1.0
        self.assertFalse(self.validators["model"].is_valid(model), "an unknown key")
        model = jsonc.load(os.path.join(ROOT, "configs", "examples", "hopper.json"))
        model["bodies"][0]["mass"] = -1.0
        self.assertFalse(self.validators["model"].is_valid(model), "a negative mass")
        study = jsonc.load(os.path.join(ROOT, "configs", "examples", "hopper_sweep.json"))
        study["sweep"]["outputs"].append("omega_finale")
        self.assertFalse(self.validators["study"].is_valid(study), "an unknown output")
        study = jsonc.load(os.path.join(ROOT, "configs", "examples", "hopper_sweep.json"))
        del study["sweep"]
        self.assertFalse(self.validators["study"].is_valid(study), "neither sweep nor optimize")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        JUMPSIM = sys.argv.pop(1)
    unittest.main(verbosity=2)
