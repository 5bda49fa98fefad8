"""The workpiece's runtime guards in coupled runs (ctest label stability, docs/stability.md): the
heat the conservative coupling gives back keeps every particle within the maximum principle's
range and the books closed, a flag raised after a step that gives heat back is replayed to its
step and particle (never "did not reproduce"), and the heat budget books the body force's work
(a block pressed onto a resting tool)."""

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
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
CONTACT_SCENES = ROOT / "tests" / "contact" / "scenes"


class WorkpieceGuards(unittest.TestCase):
    def setUp(self):
        self.scratch = Path(tempfile.mkdtemp(prefix="cosim-workpiece-guards-"))

    def tearDown(self):
        shutil.rmtree(self.scratch, ignore_errors=True)

    def cosim(self, scene, name, *settings):
        command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(CONTACT_SCENES / scene), "--fem",
                   "cpu", "--backend", "cpu", "--out", str(self.scratch / name), "--set", "fem.solver=direct"]
        for item in settings:
            command += ["--set", item]
        env = dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS="1")
        return subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)

    def summary(self, name):
        return json.loads((self.scratch / name / "sph" / "summary.json").read_text())

    def test_the_heat_given_back_stays_within_the_range(self):
        # The insulated pair (hc = 1e8, bodies at 1000 and 300 K) in 10-step windows: the first
        # step of window 1 gives back the 1.14 J/m the tool did not book to the particles in
        # contact, which had cooled to about 355 K. Spread by their contact heat alone it lifts
        # them to about 1090 K, above the 1000 K they started at; as the solver's bounded heat no
        # particle passes 1000 K, what the bound holds back goes in at later steps, and the
        # books close: the particles lose exactly what the tool gains.
        run = self.cosim("insulated_pair.toml", "given_back", "coupling.window_steps=10", "sph.time.end=2e-5")
        self.assertEqual(run.returncode, 0, run.stderr[-3000:])
        summary = self.summary("given_back")
        self.assertEqual(summary["status"], "completed")
        energy = summary["energy"]
        self.assertGreater(energy["heat_returned_to_workpiece_J_per_m"], 1.0)
        self.assertLess(abs(energy["total_change_J_per_m"]), 1e-10 * energy["heat_into_tool_J_per_m"])
        with open(self.scratch / "given_back" / "sph" / "windows.csv") as stream:
            windows = list(csv.DictReader(stream))
        hottest = max(float(w["workpiece_temperature_max [K]"]) for w in windows)
        coolest = min(float(w["workpiece_temperature_min [K]"]) for w in windows)
        self.assertLessEqual(hottest, 1000.0 * (1 + 1e-12))
        self.assertGreaterEqual(coolest, 300.0 * (1 - 1e-12))

    def test_a_flag_after_a_step_that_gives_heat_back_is_replayed(self):
        # In 100-step windows the return at step 101 (the first of window 1) fills the particles
        # in contact up to 1000 K; at step 102 the stiff contact (x = 6.4) and the conduction
        # together take the corner particle (id 600) to about 255 K, a true failure of these
        # 100-step windows at hc = 1e8. The replay gives back the same heat (the driver's state
        # is kept with the last good state), so the failure is named: sph_solver's numerical
        # failure (exit 4; the launcher reports whichever process ends first), step 102,
        # particle 600, with the temperature the loops made (the bounded heat is not added after
        # a flagged step).
        run = self.cosim("insulated_pair.toml", "replayed", "coupling.window_steps=100", "sph.time.end=1e-4")
        self.assertIn(run.returncode, (3, 4), run.stderr[-3000:])
        summary = self.summary("replayed")
        self.assertEqual(summary["status"], "numerical_failure", run.stderr[-3000:])
        failure = summary["reason"]
        self.assertNotIn("did not reproduce", (self.scratch / "replayed" / "sph.log").read_text())
        self.assertIn("step 102 (t = 5.1e-05 s): particle id 600", failure)
        match = re.search(r"temperature ([0-9.e+-]+) K is outside the range 300\.0 K", failure)
        self.assertIsNotNone(match, failure)
        self.assertLess(float(match.group(1)), 300.0 - 35.0)

    def test_the_body_force_work_is_booked(self):
        # The pressed block: a body force pushes it onto a resting tool (no tool work); the
        # friction of its impact makes 1.2e-6 J/m of heat in window 0 and 1.5e-6 J/m by the end
        # of window 1, which the body force's work (1.8e-5 J/m by then: the block rebounds) pays
        # for. Two windows of 100 steps.
        run = self.cosim("pressed_block.toml", "pressed", "sph.time.end=4e-8")
        self.assertEqual(run.returncode, 0, run.stderr[-3000:])
        balance = self.summary("pressed")["results"]["energy_balance"]
        self.assertEqual(balance["tool_work_J_per_m"], 0.0)
        self.assertGreater(balance["heat_made_J_per_m"], 1e-6)
        self.assertGreater(balance["body_force_work_J_per_m"], balance["heat_made_J_per_m"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
