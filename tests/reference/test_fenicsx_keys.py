"""The FEniCSx partner reads the scene's keys as fem_solver does: its defaults, ranges and
choices (cosim_fenicsx/config.py) against the key declarations (`fem_solver --print-keys json`),
and a scene that leaves them out read with fem_solver's defaults. Needs only the standard library."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "fem_fenicsx"))

from cosim_fenicsx import config  # noqa: E402
from cosim_fenicsx.scene import Scene  # noqa: E402


def declared_keys(program: str = "fem_solver") -> dict[str, dict]:
    binary = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin")) / program
    text = subprocess.run([str(binary), "--print-keys", "json"], check=True, capture_output=True,
                          text=True).stdout
    return {key["path"]: key for table in json.loads(text) for key in table["keys"]}


def integer_bounds(text: str) -> tuple[float, float]:
    low, high = text.strip("[]").split(",")
    return float(low), float(high)


class FenicsxKeys(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.keys = declared_keys()

    def test_defaults_are_fem_solvers(self):
        for path, value in config.DEFAULTS.items():
            with self.subTest(path=path):
                self.assertIn(path, self.keys, f"{path}: the partner reads a key fem_solver does not declare")
                declared = self.keys[path]["default"]
                if isinstance(value, float):
                    self.assertTrue(math.isclose(value, declared, rel_tol=1e-15), f"{path}: {value} vs {declared}")
                else:
                    self.assertEqual(value, declared, path)

    def test_ranges_are_fem_solvers(self):
        for path, allowed in config.RANGES.items():
            with self.subTest(path=path):
                key = self.keys[path]
                if key["kind"] == "integer":
                    self.assertEqual((allowed.low, allowed.high), integer_bounds(key["range"]), path)
                else:
                    self.assertEqual(allowed.describe(), key["range"], path)

    def test_the_window_keys_are_read_as_sph_solver_declares_them(self):
        keys = declared_keys("sph_solver")  # the workpiece's keys that fix the scene's windows
        for path, value in config.WINDOW_DEFAULTS.items():
            self.assertEqual(value, keys[path]["default"], path)
        for path, allowed in config.WINDOW_RANGES.items():
            with self.subTest(path=path):
                if keys[path]["kind"] == "integer":
                    self.assertEqual((allowed.low, allowed.high), integer_bounds(keys[path]["range"]), path)
                else:
                    self.assertEqual(allowed.describe(), keys[path]["range"], path)

    def test_choices_are_fem_solvers(self):
        self.assertEqual(sorted(config.THETA), sorted(self.keys["fem.scheme"]["range"].split(", ")))
        self.assertEqual(sorted(config.MASS_CHOICES), sorted(self.keys["fem.mass"]["range"].split(", ")))

    def test_keys_passed_to_fem_solver_are_declared(self):
        for key in config.FEM_SOLVER_ONLY:
            self.assertIn("fem." + key, self.keys)
        for key in config.TOOL_GEOMETRY:
            self.assertIn("tool." + key, self.keys)

    def test_a_scene_without_them_reads_with_the_defaults(self):
        # An empty [tool.material] (required, as in fem_solver) takes the material's defaults.
        scene_text = ('[tool]\nmesh = "tool.msh"\n[tool.material]\n[fem]\ntime_step = 1e-6\n'
                      '[coupling.channel]\nendpoint = "ipc:///tmp/cosim-keys-test"\n')
        with tempfile.TemporaryDirectory() as folder:
            file = Path(folder) / "scene.toml"
            file.write_text(scene_text)
            settings = config.read_settings(Scene(str(file)))
        self.assertEqual(settings.scheme, self.keys["fem.scheme"]["default"])
        self.assertEqual(settings.lumped_mass, self.keys["fem.mass"]["default"] == "lumped")
        self.assertEqual(settings.dirichlet_groups, ["top", "back"])
        self.assertEqual(settings.contact_groups, ["rake", "edge", "flank"])
        self.assertEqual(settings.conductivity, self.keys["tool.material.conductivity"]["default"])
        self.assertEqual(settings.channel.receive_deadline,
                         self.keys["coupling.channel.receive_deadline"]["default"])


if __name__ == "__main__":
    unittest.main()
