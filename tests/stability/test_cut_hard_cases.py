"""The cut's hard cases (label stability, docs/stability.md "The workpiece and the cut"), short
runs on the CPU through launch/cosim and sph_solver: each either runs to a bounded, finite and
physically plausible answer, or is refused at the door (exit 2 naming the key), or stops as a
numerical failure (exit 4 naming the particle); never exit 0 with NaN or non-physical values."""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAUNCHER = ROOT / "launch" / "cosim.py"
SCENE = ROOT / "launch" / "scenes" / "cutting_ti6al4v.toml"
ADIABATIC = ROOT / "launch" / "scenes" / "cutting_ti6al4v_adiabatic.toml"
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "release" / "bin"))
EXPERIMENT_FC = 193.48  # [N/mm] Sima et al., 241 m/min
MELTING = 1836.0  # [K] Ti6Al4V (the scene's Johnson-Cook melting temperature)
INITIAL = 300.0  # [K]


def environment():
    return dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))


def launch(*arguments, timeout=300):
    return subprocess.run([sys.executable, str(LAUNCHER), *map(str, arguments)], env=environment(),
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def sph_solver(*arguments, timeout=300):
    return subprocess.run([str(BIN / "sph_solver"), *map(str, arguments)], env=environment(),
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def settings(*pairs):
    return [item for pair in pairs for item in ("--set", pair)]


def table(path):
    with open(path) as stream:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]


class CutCase(unittest.TestCase):
    """One cut through the launcher in a temporary folder, checked for a bounded, finite and
    plausible answer: every force and temperature finite, the workpiece between the initial
    temperature (no sink cools it) and the melting point, the heat made not above the work."""

    scene = ADIABATIC
    extra = ["--fem", "none"]
    overrides = []

    @classmethod
    def cut(cls, *overrides):
        folder = tempfile.TemporaryDirectory(prefix="cosim_stability_")
        cls.addClassCleanup(folder.cleanup)
        result = launch(cls.scene, "--backend", "cpu", "--out", folder.name, *cls.extra,
                        *settings("cutting.gap=0.0", *overrides))
        return result, Path(folder.name) / "sph"

    def assert_bounded(self, result, sph):
        self.assertEqual(result.returncode, 0, result.stderr[-3000:])
        forces = table(sph / "forces.csv")
        self.assertTrue(forces)
        for row in forces:
            for key, value in row.items():
                self.assertTrue(math.isfinite(value), f"forces.csv {key} = {value}")
        for row in table(sph / "windows.csv"):
            low = row["workpiece_temperature_min [K]"]
            high = row["workpiece_temperature_max [K]"]
            self.assertGreaterEqual(low, INITIAL - 1e-3)
            self.assertLess(high, MELTING)
        summary = json.loads((sph / "summary.json").read_text())
        self.assertEqual(summary["status"], "completed")
        balance = summary["results"]["energy_balance"]
        self.assertGreater(balance["tool_work_J_per_m"], 0)
        self.assertLessEqual(balance["heat_made_J_per_m"], balance["tool_work_J_per_m"])
        return summary

    def cutting_force(self, sph):
        # The mean cutting force over the second half of the cut [N/mm].
        rows = table(sph / "forces.csv")
        end = rows[-1]["cut_length [m]"]
        steady = [r["cutting_force [N/m]"] for r in rows if r["cut_length [m]"] >= 0.5 * end]
        return 1e-3 * sum(steady) / len(steady)


class CutAt1000MetresPerMinute(CutCase):
    """Four times the paper's speed: the derived step follows the particle speed limit (10 vc);
    the cut runs, the forces near the experiment's at 241 m/min (the Johnson-Cook rate term
    C ln(rate) adds little)."""

    @classmethod
    def setUpClass(cls):
        cls.result, cls.sph = cls.cut("cutting.cutting_speed=1000", "cutting.cut_length=2e-5")

    def test_bounded_finite_and_plausible(self):
        self.assert_bounded(self.result, self.sph)
        force = self.cutting_force(self.sph)
        self.assertGreater(force, 0.7 * EXPERIMENT_FC)
        self.assertLess(force, 1.5 * EXPERIMENT_FC)


class ParticlesTenTimesCoarserThanTheToolMesh(CutCase):
    """35 um particles (10 rows) against the FEM tool's 3.5 um edge mesh, 0.1 mm of cut."""

    scene = SCENE
    extra = []

    @classmethod
    def setUpClass(cls):
        cls.result, cls.sph = cls.cut("cutting.rows=10", "cutting.workpiece_height=3.15e-4",
                                      "cutting.cut_length=1e-4")

    def test_bounded_finite_and_plausible(self):
        summary = self.assert_bounded(self.result, self.sph)
        self.assertIn("35.00 um", self.result.stderr)
        force = self.cutting_force(self.sph)
        self.assertGreater(force, 0.5 * EXPERIMENT_FC)
        self.assertLess(force, 1.5 * EXPERIMENT_FC)
        # The tool heats (friction and conduction) but stays below the workpiece's melting point.
        self.assertGreater(summary["results"]["tool_peak_temperature_K"], INITIAL)
        self.assertLess(summary["results"]["tool_peak_temperature_K"], MELTING)


class ParticlesTenTimesFinerThanTheToolMesh(CutCase):
    """0.35 um particles against the FEM tool's 3.5 um edge mesh. The paper's workpiece at that
    spacing is 3.06 million particles and 8.4 million steps (launch/cosim --check), beyond CI; so
    a workpiece scaled down twentyfold (h = 5 um, 59.5 x 15 um, 7,524 particles) and its first
    0.25 um of travel (2,100 steps), a tenth of the 5 um edge: the tool's rounded edge starts
    ploughing, every contact segment meets about ten particles."""

    scene = SCENE
    extra = []

    @classmethod
    def setUpClass(cls):
        cls.result, cls.sph = cls.cut("cutting.rows=44", "cutting.workpiece_height=1.505e-5",
                                      "cutting.uncut_chip_thickness=5e-6",
                                      "cutting.workpiece_length=6e-5", "cutting.cut_length=2.5e-7")

    def test_bounded_and_finite(self):
        self.assert_bounded(self.result, self.sph)
        self.assertIn("350.0 nm", self.result.stderr)
        forces = table(self.sph / "forces.csv")
        # The tool pushes (its force on the workpiece is +x), more as the edge goes in.
        self.assertGreater(forces[-1]["cutting_force [N/m]"], 0)
        self.assertGreater(forces[-1]["cutting_force [N/m]"], forces[len(forces) // 2]["cutting_force [N/m]"])


class EdgeRadiusBelowTheSpacing(CutCase):
    """A 1 um edge radius, a tenth of the 10.34 um spacing: the particles do not resolve it, so
    the forces are those of the paper's 5 um edge (within 3%)."""

    @classmethod
    def setUpClass(cls):
        cls.result, cls.sph = cls.cut("tool.edge_radius=1e-6", "cutting.cut_length=1e-5")
        cls.reference, cls.reference_sph = cls.cut("cutting.cut_length=1e-5")

    def test_bounded_and_as_the_resolved_edge(self):
        self.assert_bounded(self.result, self.sph)
        self.assert_bounded(self.reference, self.reference_sph)
        force, reference = self.cutting_force(self.sph), self.cutting_force(self.reference_sph)
        self.assertLess(abs(force - reference), 0.03 * reference, (force, reference))


class ToolStartingInsideTheWorkpiece(unittest.TestCase):
    """Refused at the door (exit 2): in a cut by the range of cutting.gap (>= 0); in a scene
    that places the tool itself, by the contact's check of the initial particles, naming
    tool.initial_position, the deepest particle and how deep it lies."""

    def test_a_negative_gap_is_refused(self):
        result = sph_solver("--scene", ADIABATIC, "--check", *settings("cutting.gap=-2e-5"))
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("cutting.gap", result.stderr)
        self.assertIn("outside the allowed range [0, 0.01]", result.stderr)

    def test_a_tool_placed_inside_is_refused(self):
        with tempfile.TemporaryDirectory(prefix="cosim_stability_") as folder:
            derived = Path(folder) / "derived.toml"
            result = sph_solver("--scene", ADIABATIC, "--check", "--write-scene", derived,
                                *settings("cutting.cut_length=2e-5"))
            self.assertEqual(result.returncode, 0, result.stderr)
            # The derived low-level scene without its [cutting] table, the tool 50 um into the
            # workpiece's left face.
            lines, skip = [], False
            for line in derived.read_text().splitlines():
                if line.startswith("["):
                    skip = line.strip() == "[cutting]"
                if skip:
                    continue
                if line.startswith("initial_position"):
                    y = line.split(",")[1].strip(" ]")
                    line = f"initial_position = [ 5e-5, {y} ]"
                lines.append(line)
            inside = Path(folder) / "inside.toml"
            inside.write_text("\n".join(lines) + "\n")
            result = sph_solver("--scene", inside, "--out", Path(folder) / "out", "--backend",
                                "cpu")
        self.assertEqual(result.returncode, 2, result.stderr[-2000:])
        self.assertIn("tool.initial_position: the tool starts inside the workpiece", result.stderr)
        self.assertIn("particle id", result.stderr)


class ShippedScenesUntripped(unittest.TestCase):
    """The guards (the maximum principle on both sides, the heat budget) stay quiet on the shipped
    coupled scenes without heat sources, shortened: two_body (held particles at 1000 K, tool at
    20 K) and perfect_contact (1000 K against 300 K), each within its own analytic check."""

    def run_scene(self, scene, *overrides):
        with tempfile.TemporaryDirectory(prefix="cosim_stability_") as folder:
            result = launch(scene, "--backend", "cpu", "--out", folder, *settings(*overrides))
            summary = json.loads((Path(folder) / "sph" / "summary.json").read_text())
            windows = table(Path(folder) / "sph" / "windows.csv")
        self.assertEqual(result.returncode, 0, result.stderr[-3000:])
        self.assertEqual(summary["status"], "completed")
        return windows

    def test_two_body(self):
        windows = self.run_scene("two_body", "sph.time.end=3e-4")
        for row in windows:  # between the tool's 20 K and the particles' 1000 K
            self.assertGreaterEqual(row["workpiece_temperature_min [K]"], 20.0)
            self.assertLessEqual(row["workpiece_temperature_max [K]"], 1000.0 + 1e-9)

    def test_perfect_contact(self):
        windows = self.run_scene("perfect_contact", "sph.time.end=2e-5")
        for row in windows:
            self.assertGreaterEqual(row["workpiece_temperature_min [K]"], 300.0)
            self.assertLessEqual(row["workpiece_temperature_max [K]"], 1000.0 + 1e-9)
            # The contact temperature of two semi-infinite bodies (the scene's 417.2 K) lies
            # between the two: the workpiece has cooled towards it.
        self.assertLess(windows[-1]["workpiece_temperature_min [K]"], 1000.0)


# A 5 x 5 block of 1 mm particles (elastic, no stress deviator) moving rigidly at 10 m/s in +x
# towards the domain's face at x = 6.5 mm: columns at 0 .. 4 mm, 1 ms moves them 10 mm.
LEAVING = """name = "leaving block"
[sph]
dx = 1e-3
[sph.time]
end = 1e-3
[sph.domain]
min = [-0.01, -0.01]
max = [6.5e-3, 0.01]
{on_leaving}
[sph.material]
density = 1000.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[sph.mechanics]
[[sph.body]]
shape = "rectangle"
min = [0.0, 0.0]
max = [4e-3, 4e-3]
velocity = [10.0, 0.0]
"""


class ParticleLeavingTheDomain(unittest.TestCase):
    """By default a particle that leaves [sph.domain] is a numerical failure (exit 4 naming its
    id and position, the last good state written); with on_leaving = "remove" it is removed and
    counted (summary's removed_particles, here every particle: the whole block leaves)."""

    def run_block(self, on_leaving):
        folder = tempfile.TemporaryDirectory(prefix="cosim_stability_")
        self.addCleanup(folder.cleanup)
        scene = Path(folder.name) / "leaving.toml"
        scene.write_text(LEAVING.format(on_leaving=on_leaving))
        out = Path(folder.name) / "out"
        return sph_solver("--scene", scene, "--out", out, "--backend", "cpu"), out

    def test_leaving_is_a_numerical_failure_naming_the_particle(self):
        result, out = self.run_block("")
        self.assertEqual(result.returncode, 4, result.stderr[-2000:])
        self.assertIn("left the domain [sph.domain]", result.stderr)
        self.assertIn("particle id 4 ", result.stderr)  # the first of the leading column
        self.assertTrue((out / "particles_last_good.vtu").exists())
        summary = json.loads((out / "summary.json").read_text())
        self.assertEqual(summary["status"], "numerical_failure")

    def test_removed_particles_are_counted(self):
        result, out = self.run_block('on_leaving = "remove"')
        self.assertEqual(result.returncode, 0, result.stderr[-2000:])
        summary = json.loads((out / "summary.json").read_text())
        # Rigid translation: every column passes x = 6.5 mm (the last, from 0, at 0.65 ms).
        self.assertEqual(summary["removed_particles"], 25)
        self.assertEqual(summary["particles"], 0)


if __name__ == "__main__":
    unittest.main()
