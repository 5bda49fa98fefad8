"""Short cuts of the paper's scene through launch/cosim (label cutting), on the CPU: with the
real FEM partner and with a rigid tool (the adiabatic variant, --fem none). Each checks what a
cut must show whatever its length: forces of the right sign on the tool, the energy balance of
the tool's work closing, the heat made not above the work, particles pushed above the surface (a
chip starting), every output file present and complete; and the launcher's refusals: a bad
scene (exit 2 naming the line), a key a run would not use, a failing partner (its code)."""

import csv
import json
import math
import os
import shutil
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
# No gap and 12 um of cut (about 3,400 SPH steps at 10.34 um): the chip's first particles rise
# above the uncut surface; frames every microsecond for the chip's start.
SHORT = ["cutting.gap=0.0", "cutting.cut_length=12e-6", "sph.output.frame_interval=1e-6"]
# The balance of the tool's work closes to this share of it (the rest: the artificial viscosity's
# and the penalty's dissipation, which is not heat; docs/cutting.md "Energy balance").
BALANCE_TOLERANCE = 0.10


def rows(path: Path) -> list[dict[str, float]]:
    with path.open() as stream:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def launch(*arguments, timeout=900):
    env = dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "2"))
    return subprocess.run([sys.executable, str(LAUNCHER), *map(str, arguments)], env=env,
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


class Cut:
    """One run of the launcher, kept for the tests of its class."""

    def __init__(self, scene, out, *extra, settings=SHORT):
        settings = [item for s in settings for item in ("--set", s)]
        self.result = launch(scene, "--backend", "cpu", "--out", out, *settings, *extra)
        self.out = Path(out)


def lattice_jitter(points, ids, columns, dx):
    """Each particle's displacement from its place on the initial lattice less the mean of its
    eight lattice neighbours' [m] (a smooth deformation gives none), and the initial places."""
    import numpy as np

    ids = ids.astype(int)
    displacement = np.full((ids.max() + 1, 2), np.nan)
    start = np.c_[(ids % columns) * dx, (ids // columns) * dx]
    displacement[ids] = points[:, :2] - start
    jitter = np.full(len(ids), np.nan)
    for k, i in enumerate(ids):
        row, column = divmod(i, columns)
        around = [(row + a) * columns + column + b for a in (-1, 0, 1) for b in (-1, 0, 1)
                  if (a or b) and 0 <= column + b < columns and 0 <= (row + a) * columns + column + b < len(displacement)]
        near = displacement[around]
        near = near[~np.isnan(near[:, 0])]
        if len(near) >= 3:
            jitter[k] = np.linalg.norm(displacement[i] - near.mean(axis=0))
    return jitter, start


class CheckedCut:
    tool_heats = True

    def test_the_run_completed_and_printed_the_headline(self):
        self.assertEqual(self.cut.result.returncode, 0, self.cut.result.stderr[-3000:])
        for label in ("Fc", "Fp", "chip thickness max", "peak tool temp.", "energy balance"):
            self.assertIn(label, self.cut.result.stderr)
        self.assertIn("experiment 193.48 N/mm", self.cut.result.stderr)

    def test_forces_on_the_tool_have_the_right_sign(self):
        forces = rows(self.cut.out / "sph" / "forces.csv")
        self.assertTrue(all(math.isfinite(v) for r in forces for v in r.values()))
        cutting = [r for r in forces if r["cut_length [m]"] > 2e-6]
        self.assertGreater(len(cutting), 10)
        # The workpiece resists the cut (Fc > 0, against +x) and pushes the tool up (Fp > 0).
        self.assertTrue(all(r["cutting_force [N/m]"] > 0 for r in cutting))
        self.assertTrue(all(r["passive_force [N/m]"] > 0 for r in cutting))
        self.assertTrue(all(r["force_on_tool_x [N/m]"] < 0 for r in cutting))

    def test_the_energy_balance_of_the_tools_work_closes(self):
        balance = json.loads((self.cut.out / "sph" / "summary.json").read_text())["results"]["energy_balance"]
        work = balance["tool_work_J_per_m"]
        self.assertGreater(work, 0)
        self.assertLessEqual(balance["heat_made_J_per_m"], work)
        accounted = (balance["workpiece_heat_J_per_m"] + balance["tool_heat_J_per_m"] + balance["kinetic_J_per_m"]
                     + balance["elastic_J_per_m"] + balance["stored_plastic_work_J_per_m"])
        self.assertAlmostEqual(work - accounted, balance["residual_J_per_m"], delta=1e-9 * work)
        self.assertLess(abs(balance["residual_J_per_m"]) / work, BALANCE_TOLERANCE, balance)
        # The heat books of the interface: what the particles gave, the tool took.
        energy = json.loads((self.cut.out / "sph" / "summary.json").read_text())["energy"]
        self.assertLess(abs(energy["book_difference_J_per_m"]), 1e-9 * max(1e-30, energy["heat_into_tool_J_per_m"]) + 1e-15)
        if self.tool_heats:
            self.assertGreater(energy["heat_into_tool_J_per_m"], 0)
        else:
            self.assertEqual(energy["heat_into_tool_J_per_m"], 0.0)

    def test_a_chip_starts_above_the_surface(self):
        sys.path.insert(0, str(ROOT / "launch"))
        from vtk_files import read_pvd, read_vtu  # noqa: E402

        surface, dx = 0.3e-3, 0.3e-3 / 29
        frames = read_pvd(self.cut.out / "sph" / "particles.pvd")
        first, _ = read_vtu(frames[0][1])
        last, fields = read_vtu(frames[-1][1])
        self.assertLessEqual(first[:, 1].max(), surface + 1e-9)
        risen = last[:, 1] > surface + 0.25 * dx
        self.assertGreater(risen.sum(), 3, "no particle pushed above the uncut surface")
        edge_x = rows(self.cut.out / "sph" / "forces.csv")[-1]["tool_position_x [m]"]
        self.assertTrue(all(last[risen, 0] > edge_x - dx), "risen particles behind the rake face")
        for name in ("temperature [K]", "plastic_strain [1]", "plastic_strain_rate [1/s]", "velocity [m/s]",
                     "stress_xx_yy_xy_zz [Pa]"):
            self.assertIn(name, fields)
        self.assertGreater(fields["plastic_strain_rate [1/s]"].max(), 0)

    def test_every_output_file_is_present_and_complete(self):
        sph = self.cut.out / "sph"
        summary = json.loads((sph / "summary.json").read_text())
        self.assertEqual(summary["status"], "completed")
        windows = summary["windows"]
        for name in ("forces.csv", "energy.csv", "windows.csv"):
            table = rows(sph / name)
            self.assertEqual(len(table), windows, name)
            self.assertTrue(all(len(r) == len(table[0]) for r in table), name)
        for name in ("probes.csv", "chip.csv", "rake_face.csv", "chip_profile.csv", "particles.pvd"):
            self.assertTrue((sph / name).exists(), name)
        self.assertTrue((self.cut.out / "scene.toml").exists())
        self.assertEqual(len(list(sph.glob("*.tmp"))), 0)
        self.assertGreaterEqual(len(list(sph.glob("particles_0*.vtu"))), 3)
        for png in ("forces.png", "chip_temperature.png", "chip_plastic_strain.png", "energy_balance.png"):
            self.assertTrue((self.cut.out / png).exists(), png)


class CoupledCut(CheckedCut, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.mkdtemp(prefix="cosim-cut-test-")
        cls.cut = Cut(SCENE, Path(cls.folder) / "coupled", "--fem", "cpu")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)

    def test_the_tool_heats_and_its_probes_are_written(self):
        fem = self.cut.out / "fem"
        probes = rows(fem / "probes.csv")
        self.assertGreater(probes[-1]["peak_tool_temperature [K]"], 300.0)
        self.assertIn("rake_50um [K]", probes[-1])
        self.assertLessEqual(max(p["rake_50um [K]"] for p in probes), probes[-1]["peak_tool_temperature [K]"] + 1e-9)
        rake = rows(self.cut.out / "sph" / "rake_face.csv")
        self.assertGreater(len(rake), 10)
        self.assertTrue(all(r["tool_temperature [K]"] >= 300.0 - 1e-9 for r in rake))


class RigidToolCut(CheckedCut, unittest.TestCase):
    """The adiabatic variant with a rigid tool, cut longer (50 um, about 14,000 steps): long
    enough that the artificial stress's scrambling of the bulk ahead would show (0.06 to 0.12 dx
    there after 15 us with it on; docs/cutting.md "The quiet bulk")."""

    tool_heats = False

    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.mkdtemp(prefix="cosim-cut-test-")
        cls.cut = Cut(ADIABATIC, Path(cls.folder) / "adiabatic", "--fem", "none",
                      settings=["cutting.gap=0.0", "cutting.cut_length=50e-6", "sph.output.frame_interval=4e-6"])

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)

    def test_no_fem_side_ran(self):
        self.assertFalse((self.cut.out / "fem").exists())
        self.assertEqual(json.loads((self.cut.out / "sph" / "summary.json").read_text())["mode"], "rigid_tool")

    def test_the_bulk_ahead_of_the_shear_zone_stays_on_its_lattice_and_elastic(self):
        sys.path.insert(0, str(ROOT / "launch"))
        from vtk_files import field, read_pvd, read_vtu  # noqa: E402

        dx = 0.3e-3 / 29
        _, last = read_pvd(self.cut.out / "sph" / "particles.pvd")[-1]
        points, fields = read_vtu(last)
        jitter, start = lattice_jitter(points, field(fields, "id"), 120, dx)
        edge_x = rows(self.cut.out / "sph" / "forces.csv")[-1]["tool_position_x [m]"]
        ahead = (start[:, 0] > edge_x + 0.5e-3) & (start[:, 0] < edge_x + 0.9e-3)
        self.assertGreater(ahead.sum(), 1000)
        rms = float((jitter[ahead] ** 2).mean() ** 0.5) / dx
        print(f"bulk 0.5 to 0.9 mm ahead: jitter rms {rms:.4f} dx, max {jitter[ahead].max() / dx:.4f} dx, "
              f"plastic strain max {field(fields, 'plastic_strain')[ahead].max():.2e}")
        self.assertLess(rms, 0.02)
        self.assertLess(field(fields, "plastic_strain")[ahead].max(), 1e-4)


class Refusals(unittest.TestCase):
    def setUp(self):
        self.folder = Path(tempfile.mkdtemp(prefix="cosim-cut-test-"))

    def tearDown(self):
        shutil.rmtree(self.folder, ignore_errors=True)

    def test_a_bad_scene_exits_2_naming_the_line(self):
        bad = self.folder / "bad.toml"
        text = SCENE.read_text().replace("initial_temperature = 300.0", "initial_temprature = 300.0")
        bad.write_text(text)
        line = 1 + text.splitlines().index(next(l for l in text.splitlines() if l.startswith("initial_temprature")))
        result = launch(bad, "--check", "--out", self.folder / "out")
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn(f"bad.toml:{line}: unknown key 'cutting.initial_temprature'", result.stderr)

    def test_a_value_out_of_range_names_the_key_and_its_set(self):
        result = launch(SCENE, "--check", "--set", "cutting.rows=2", "--out", self.folder / "out")
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("--set cutting.rows=2", result.stderr)

    def test_keys_a_run_would_not_use_are_refused(self):
        # The SPH side alone on the coupled scene would not use the FEM partner's tables.
        result = subprocess.run([str(BIN / "sph_solver"), "--scene", str(SCENE), "--check"],
                                capture_output=True, text=True, cwd=ROOT)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("would not use it", result.stderr)
        # A workpiece without a tool would not use a [coupling] table.
        plain = ROOT / "launch" / "scenes" / "sph_plastic_block.toml"
        result = subprocess.run([str(BIN / "sph_solver"), "--scene", str(plain), "--check", "--set",
                                 "coupling.window_steps=10"], capture_output=True, text=True, cwd=ROOT)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("would not use [coupling]", result.stderr)

    def test_check_prints_what_the_cut_derives(self):
        result = launch(SCENE, "--check", "--out", self.folder / "out")
        self.assertEqual(result.returncode, 0, result.stderr)
        for words in ("3,600 particles (30 rows x 120 columns)", "SPH step 878.7 ps", "windows of 100 steps",
                      "FEM step(s) of", "memory: about"):
            self.assertIn(words, result.stderr)

    def test_a_failing_partner_makes_the_launcher_exit_with_its_code(self):
        # The mocked tool dies (SIGKILL, 128 + 9) at window 2: the workpiece side then stops
        # (partner gone, 3), and the launcher names the tool and exits with its code.
        result = launch(SCENE, "--backend", "cpu", "--fem", "mock", "--fem-arg=--misbehave=die",
                        "--fem-arg=--at=2", "--out", self.folder / "out", "--set", "cutting.cut_length=5e-6",
                        timeout=300)
        self.assertEqual(result.returncode, 137, result.stderr[-2000:])
        self.assertIn("fem failed with exit code 137", result.stderr)
        summary = json.loads((self.folder / "out" / "sph" / "summary.json").read_text())
        self.assertEqual(summary["status"], "failed")


if __name__ == "__main__":
    unittest.main(verbosity=2)
