"""The hard cases of the thermal coupling that the matrix (coupling_matrix.py) does not hold, each
against an independent answer (ctest label stability): forward Euler at and just above its
bound; a 3000-step window (a long first window must not run out of its receive deadline); the
energy books of an insulated tool under CG (the defect is not booked as heat through insulated
faces)."""

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "launch"))
from analytic import RobinSlab  # noqa: E402

BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
SCENES = ROOT / "launch" / "scenes"
WC_CONDUCTIVITY, WC_DIFFUSIVITY = 88.0, 88.0 / (15250.0 * 292.0)
PATCH = 0.3e-3  # [m] the two-body tool patch


class HardCases(unittest.TestCase):
    def setUp(self):
        self.scratch = Path(tempfile.mkdtemp(prefix="cosim-hard-cases-"))

    def tearDown(self):
        shutil.rmtree(self.scratch, ignore_errors=True)

    def cosim(self, scene, name, *settings, check=False):
        command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(SCENES / scene), "--fem", "cpu",
                   "--backend", "cpu", "--out", str(self.scratch / name)] + (["--check"] if check else [])
        for item in settings:
            command += ["--set", item]
        env = dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS="1")
        return subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)

    @staticmethod
    def rows(path):
        with open(path) as stream:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]

    def test_forward_euler_at_and_just_above_its_bound(self):
        explicit = ["fem.scheme=forward_euler", "fem.mass=lumped", "contact.conductance=1e7", "sph.time.end=5e-5"]
        above = self.cosim("two_body.toml", "above", *explicit, "fem.time_step=5e-7", check=True)
        self.assertEqual(above.returncode, 2, above.stderr[-2000:])
        match = re.search(r"fem\.time_step = .* is above the forward-Euler stability bound ([0-9.]+) ns", above.stderr)
        self.assertIsNotNone(match, above.stderr[-2000:])
        bound = float(match.group(1)) * 1e-9
        # The largest step dividing the SPH step (5e-7 s) at or below the bound runs, bounded, and
        # follows the series; the next larger one is refused naming the same bound.
        steps = 1
        while 5e-7 / steps > bound:
            steps += 1
        at = self.cosim("two_body.toml", "at", *explicit, f"fem.time_step={5e-7 / steps:.17g}")
        self.assertEqual(at.returncode, 0, at.stderr[-2000:])
        just_above = self.cosim("two_body.toml", "just_above", *explicit, f"fem.time_step={5e-7 / (steps - 1):.17g}",
                                check=True)
        self.assertEqual(just_above.returncode, 2, just_above.stderr[-2000:])
        self.assertIn(f"stability bound {match.group(1)} ns", just_above.stderr)
        slab = RobinSlab(PATCH, WC_CONDUCTIVITY, WC_DIFFUSIVITY, 1e7, 20.0, 1000.0)
        probes = self.rows(self.scratch / "at" / "fem" / "probes.csv")
        worst = max(abs(p["interface [K]"] - slab.temperature(0.0, p["time [s]"])) for p in probes[1:])
        print(f"forward Euler at {5e-7 / steps:.4g} s (bound {bound:.4g} s): largest interface error {worst:.4f} K")
        self.assertLess(worst, 1.0)
        self.assertLessEqual(max(p["peak_tool_temperature [K]"] for p in probes), 1000.0 + 1e-6)

    def test_a_window_of_3000_steps_does_not_run_out_of_its_deadline(self):
        # One window for the whole run: the tool's 15,000 FEM steps take seconds before the first
        # answer; the deadline without a scene value follows the window's steps.
        result = self.cosim("two_body.toml", "long", "coupling.window_steps=3000", "fem.solver=direct")
        self.assertEqual(result.returncode, 0, result.stderr[-2000:])
        slab = RobinSlab(PATCH, WC_CONDUCTIVITY, WC_DIFFUSIVITY, 1e6, 20.0, 1000.0)
        last = self.rows(self.scratch / "long" / "fem" / "probes.csv")[-1]
        # One window: the tool sees the particles' start temperatures all along; hc = 1e6 keeps
        # the held particles at 1000 K, so the series still holds.
        self.assertAlmostEqual(last["interface [K]"], slab.temperature(0.0, last["time [s]"]), delta=0.1)

    def test_the_books_of_an_insulated_tool_under_cg_keep_no_heat_through_other_faces(self):
        result = self.cosim("perfect_contact.toml", "books")
        self.assertEqual(result.returncode, 0, result.stderr[-2000:])
        energy = self.rows(self.scratch / "books" / "fem" / "energy.csv")
        summary = json.loads((self.scratch / "books" / "fem" / "summary.json").read_text())
        heat = energy[-1]["heat_into_tool [J/m]"]
        self.assertGreater(heat, 0.5)
        for row in energy:
            self.assertEqual(row["heat_through_other_faces [J/m]"], 0.0)  # every other face insulated
            self.assertAlmostEqual(row["energy_balance_defect [J/m]"],
                                   row["tool_internal_energy_change [J/m]"] - row["heat_into_tool [J/m]"], delta=1e-15)
        # The defect is the CG tolerance's (1e-12 relative residual a step): far below the heat.
        self.assertLess(abs(energy[-1]["energy_balance_defect [J/m]"]) / heat, 1e-8)
        self.assertEqual(summary["energy_balance_defect_J_per_m"], energy[-1]["energy_balance_defect [J/m]"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
