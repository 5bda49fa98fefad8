"""Device placement (issue 8): the launcher's --devices (good and bad forms), the solvers' --device
(out of range, bad syntax, CUDA_VISIBLE_DEVICES hiding every card: exit 2 with the reason, never a
crash), the placement record in both summaries, and the placement benchmark's own logic (its
scene, its comparison of two runs, a CPU-only run). GPU parts run where a device is visible."""

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAUNCHER = ROOT / "launch" / "cosim.py"
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
SCENES = ROOT / "launch" / "scenes"
sys.path.insert(0, str(ROOT / "launch"))
sys.path.insert(0, str(ROOT / "bench" / "placement"))
import cosim  # noqa: E402  launch/cosim.py
import result_compare  # noqa: E402
import wide_two_body  # noqa: E402

# Scenes whose meshes travel with launch/meshes (the GPU machine has no gmsh to make fem_ibvp's).
SOLVER_SCENES = {"sph_solver": SCENES / "sph_heat_block.toml", "fem_solver": SCENES / "two_body.toml"}


def visible_devices(env=None) -> int:
    result = subprocess.run([str(BIN / "sph_solver"), "--list-devices"], capture_output=True, text=True,
                            env=env)
    match = re.search(r"cuda devices visible: (\d+)", result.stdout)
    assert result.returncode == 0 and match, result.stdout + result.stderr
    return int(match.group(1))


def launch(*args, env=None, timeout=120):
    environment = dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS="1", **(env or {}))
    return subprocess.run([sys.executable, str(LAUNCHER), *args], env=environment, capture_output=True,
                          text=True, timeout=timeout)


class DevicesOption(unittest.TestCase):
    """launch/cosim.py's --devices sph=N,fem=M."""

    def test_good_forms(self):
        self.assertEqual(cosim.parse_devices(None), {"sph": 0, "fem": 0})
        self.assertEqual(cosim.parse_devices("sph=0,fem=1"), {"sph": 0, "fem": 1})
        self.assertEqual(cosim.parse_devices("fem=3,sph=2"), {"sph": 2, "fem": 3})
        self.assertEqual(cosim.parse_devices("fem=1"), {"sph": 0, "fem": 1})
        self.assertEqual(cosim.parse_devices(" sph=1 "), {"sph": 1, "fem": 0})

    def test_bad_forms_exit_2_with_the_allowed_form(self):
        for text, reason in (("gpu=1", "unknown side 'gpu'"), ("sph=0,sph=1", "'sph' named twice"),
                             ("sph=a", "bad item"), ("sph=-1", "bad item"), ("sph", "bad item"),
                             ("", "bad item"), ("sph=0;fem=1", "bad item"), ("sph=0,", "bad item")):
            with self.assertRaises(cosim.LaunchError, msg=text) as caught:
                cosim.parse_devices(text)
            self.assertEqual(caught.exception.code, 2)
            self.assertIn(reason, str(caught.exception))
            self.assertIn("sph=N,fem=M", str(caught.exception))
        result = launch("two_body", "--devices", "tool=1", "--out", tempfile.gettempdir() + "/cosim-unused")
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("unknown side 'tool'", result.stderr)
        self.assertIn("e.g. sph=0,fem=1", result.stderr)


class SolverDevice(unittest.TestCase):
    """--device of the built solvers: bad numbers exit 2 naming the device and what is visible."""

    def run_solver(self, solver, *args, env=None):
        environment = dict(os.environ, OMP_NUM_THREADS="1", **(env or {}))
        # From the repository root: the scenes name their meshes relative to it.
        return subprocess.run([str(BIN / solver), "--scene", str(SOLVER_SCENES[solver]), *args],
                              capture_output=True, text=True, env=environment, timeout=60, cwd=ROOT)

    def test_device_out_of_range_exits_2_naming_it(self):
        count = visible_devices()
        wanted = max(3, count)
        for solver in SOLVER_SCENES:
            result = self.run_solver(solver, "--backend", "cuda", "--device", str(wanted), "--out",
                                     tempfile.gettempdir() + "/cosim-unused")
            self.assertEqual(result.returncode, 2, f"{solver}: {result.stderr}")
            self.assertIn(f"device {wanted}", result.stderr)
            if count > 0:
                self.assertIn(f"{count} device(s) are visible, numbered 0..{count - 1}", result.stderr)
            else:
                self.assertRegex(result.stderr, r"no CUDA device is visible|this build has no CUDA backend")
            self.assertNotIn("terminate", result.stderr)

    def test_cuda_visible_devices_hiding_every_card(self):
        self.assertEqual(visible_devices(dict(os.environ, CUDA_VISIBLE_DEVICES="")), 0)
        for solver in SOLVER_SCENES:
            result = self.run_solver(solver, "--backend", "cuda", "--out", tempfile.gettempdir() + "/cosim-unused",
                                     env={"CUDA_VISIBLE_DEVICES": ""})
            self.assertEqual(result.returncode, 2, f"{solver}: {result.stderr}")
            self.assertRegex(result.stderr, r"device 0\), but (no CUDA device is visible \(CUDA_VISIBLE_DEVICES=\)"
                                            r"|this build has no CUDA backend)")

    def test_bad_device_syntax_exits_2(self):
        for solver in SOLVER_SCENES:
            for text in ("-1", "one", "1.5", ""):
                result = self.run_solver(solver, "--device", text)
                self.assertEqual(result.returncode, 2, f"{solver} --device '{text}': {result.stderr}")
                self.assertIn("--device", result.stderr)

    @unittest.skipIf(visible_devices() == 0, "no CUDA device visible")
    def test_summary_names_the_card_on_the_gpu(self):
        listing = subprocess.run([str(BIN / "fem_solver"), "--list-devices"], capture_output=True,
                                 text=True).stdout
        count = visible_devices()
        last = count - 1
        line = re.search(rf"device {last}: (.+), PCI (\S+), ", listing)
        self.assertIsNotNone(line, listing)
        with tempfile.TemporaryDirectory(prefix="cosim-devices-gpu-") as out:
            result = self.run_solver("fem_solver", "--backend", "cuda", "--device", str(last), "--out", out,
                                     "--set", "fem.end_time=2e-6")
            self.assertEqual(result.returncode, 0, result.stderr)
            placement = json.loads((Path(out) / "summary.json").read_text())["placement"]
        self.assertEqual(placement["backend"], "cuda")
        self.assertEqual(placement["device_index"], last)
        self.assertEqual(placement["device_requested"], last)
        self.assertEqual(placement["device_name"], line.group(1))
        self.assertEqual(placement["pci_bus_id"], line.group(2))
        self.assertRegex(placement["pci_bus_id"], r"^[0-9A-Fa-f]{4,8}:[0-9A-Fa-f]{2}:[0-9A-Fa-f]{2}\.\d$")


class WithScratchFolder(unittest.TestCase):
    """A fresh folder per test (self.dir), removed afterwards."""

    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="cosim-devices-"))

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)


class LauncherPlacement(WithScratchFolder):
    """The launcher hands --device to the real solvers (not to mocks); both summaries record it."""

    def test_real_pair_on_the_cpu_records_the_request(self):
        out = self.dir / "pair"
        result = launch("two_body", "--fem", "cpu", "--backend", "cpu", "--devices", "sph=1,fem=2", "--out", str(out),
                        "--set", "sph.time.end=2.5e-5", env={"CUDA_VISIBLE_DEVICES": "5,6"})
        self.assertEqual(result.returncode, 0, result.stderr)
        commands = (out / "commands.txt").read_text().splitlines()
        self.assertTrue(any("fem_solver" in c and c.endswith("--device 2") for c in commands), commands)
        self.assertTrue(any("sph_solver" in c and c.endswith("--device 1") for c in commands), commands)
        for side, requested in (("sph", 1), ("fem", 2)):
            placement = json.loads((out / side / "summary.json").read_text())["placement"]
            self.assertEqual(placement["backend"], "cpu", side)
            self.assertIsNone(placement["device_index"], side)
            self.assertIsNone(placement["pci_bus_id"], side)
            self.assertEqual(placement["device_requested"], requested, side)
            self.assertEqual(placement["cuda_visible_devices"], "5,6", side)
            self.assertTrue(placement["device_name"], side)
            self.assertIn(f"--device {requested} ignored: the backend is the CPU", (out / f"{side}.log").read_text())

    @unittest.skipIf(visible_devices() == 0, "no CUDA device visible")
    def test_real_pair_on_the_gpu_names_each_card(self):
        listing = subprocess.run([str(BIN / "sph_solver"), "--list-devices"], capture_output=True, text=True).stdout
        cards = {int(n): (name, bus) for n, name, bus in re.findall(r"device (\d+): (.+), PCI (\S+), ", listing)}
        fem_device = max(cards)  # the last card: the second one on a two-GPU host
        out = self.dir / "gpu-pair"
        result = launch("two_body", "--fem", "gpu", "--backend", "cuda", "--devices", f"sph=0,fem={fem_device}",
                        "--out", str(out), "--set", "sph.time.end=2.5e-5")
        self.assertEqual(result.returncode, 0, result.stderr)
        for side, device in (("sph", 0), ("fem", fem_device)):
            placement = json.loads((out / side / "summary.json").read_text())["placement"]
            self.assertEqual(placement["backend"], "cuda", side)
            self.assertEqual(placement["device_index"], device, side)
            self.assertEqual((placement["device_name"], placement["pci_bus_id"]), cards[device], side)

    def test_missing_device_ends_the_pair_with_exit_2(self):
        missing = max(7, visible_devices())
        out = self.dir / "missing"
        result = launch("two_body", "--fem", "cpu", "--backend", "cuda", "--devices", f"sph={missing}", "--out",
                        str(out))
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("sph failed with exit code 2", result.stderr)
        self.assertIn(f"device {missing}", result.stderr)

    def test_mock_gets_no_device_argument(self):
        out = self.dir / "mock"
        # (no --set: the mock takes no overrides, and its scene hash must match the workpiece's)
        result = launch("two_body", "--fem", "mock", "--backend", "cpu", "--devices", "sph=0,fem=1", "--out", str(out))
        self.assertEqual(result.returncode, 0, result.stderr)
        fem, sph = (out / "commands.txt").read_text().splitlines()
        self.assertIn("mock_fem", fem)
        self.assertNotIn("--device", fem)
        self.assertTrue(sph.endswith("--device 0"), sph)


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(rows)


class PlacementBenchmarkLogic(WithScratchFolder):
    """bench/placement: the widened scene, the comparison of two runs, a CPU-only run."""

    def test_toml_writer_round_trips_the_two_body_scene(self):
        with (SCENES / "two_body.toml").open("rb") as stream:
            scene = tomllib.load(stream)
        self.assertEqual(tomllib.loads(wide_two_body.toml_text(scene)), scene)

    def test_widened_scene_scales_only_the_width(self):
        with (SCENES / "two_body.toml").open("rb") as stream:
            base = tomllib.load(stream)
        wide = wide_two_body.widened_scene(4, Path("m.msh"))
        self.assertAlmostEqual(wide["sph"]["body"][0]["max"][0], 4 * 0.3e-3 - 1e-6, delta=1e-15)
        self.assertAlmostEqual(wide["sph"]["domain"]["max"][0], 4 * 0.3e-3 + 1e-4, delta=1e-15)
        self.assertAlmostEqual(wide["sph"]["boundary"][0]["region"]["max"][0], 4 * 0.3e-3 + 0.7e-3, delta=1e-15)
        self.assertEqual(wide["sph"]["body"][0]["min"], base["sph"]["body"][0]["min"])
        self.assertEqual(wide["sph"]["body"][0]["max"][1], base["sph"]["body"][0]["max"][1])
        for table in ("contact", "coupling", "fem"):
            self.assertEqual(wide[table], base[table], table)
        self.assertEqual(wide["tool"]["mesh"], "m.msh")
        with self.assertRaises(wide_two_body.PrepareError):
            wide_two_body.widened_scene(0, Path("m.msh"))

    def test_comparison_of_two_runs(self):
        header = ["time [s]", "interface [K]", "exchange_wait [s]"]
        first, second = self.dir / "a", self.dir / "b"
        for folder, interface, wait in ((first, 900.0, 0.1), (second, 900.0 + 2e-6, 0.7)):
            write_csv(folder / "fem" / "probes.csv", header, [[0, 20.0, wait], [1e-6, interface, wait]])
            for name in result_compare.RESULT_FILES[1:]:
                write_csv(folder / name, ["time [s]", "energy [J/m]"], [[0, 1.0], [1e-6, 3.0]])
        probes = result_compare.compare_file(first / "fem/probes.csv", second / "fem/probes.csv")
        self.assertFalse(probes["identical"])
        self.assertAlmostEqual(probes["max_abs_difference"], 2e-6, delta=1e-12)
        self.assertAlmostEqual(probes["max_relative_difference"], 2e-6 / (900 + 2e-6), delta=1e-15)
        self.assertEqual(probes["worst_column"], "interface [K]")  # the timing column is left out
        runs = result_compare.compare_runs(first, second)
        self.assertTrue(runs["comparable"])
        self.assertFalse(runs["identical"])
        self.assertTrue(runs["files"]["sph/energy.csv"]["identical"])
        write_csv(second / "sph/windows.csv", ["time [s]", "energy [J/m]"], [[0, 1.0]])
        runs = result_compare.compare_runs(first, second)
        self.assertFalse(runs["comparable"])
        self.assertIn("1 rows", runs["files"]["sph/windows.csv"]["reason"])

    @unittest.skipUnless(shutil.which("gmsh"), "gmsh is needed to mesh the placement scene")
    def test_cpu_run_of_the_benchmark(self):
        out = self.dir / "out"
        result = subprocess.run(
            [sys.executable, str(ROOT / "bench" / "placement" / "placement.py"), "--backend", "cpu", "--widen", "2",
             "--end", "2.5e-5", "--repeat-shared", "--bin", str(BIN), "--out", str(out), "--scene-dir",
             str(self.dir / "scenes")],
            capture_output=True, text=True, timeout=120, env=dict(os.environ, OMP_NUM_THREADS="1"))
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        report = json.loads((out / "placement.json").read_text())
        shared, again, split = report["placements"]
        self.assertEqual([shared["name"], again["name"], split["name"]], ["shared", "shared_again", "split"])
        self.assertEqual(split["not_run"], "backend cpu")
        self.assertEqual(shared["particles"], 2 * 120 * 6)
        self.assertEqual(shared["nodes"], (2 * 40 + 1) * 41)
        self.assertEqual(shared["windows"], 5)
        self.assertGreater(shared["sph_time_per_step_s"], 0)
        self.assertGreater(shared["fem_time_per_step_s"], 0)
        self.assertGreaterEqual(shared["exposed_exchange_per_window_s"], 0)
        # The same kernels on the same CPU, run twice: the run-to-run floor is round-off at most.
        self.assertLessEqual(again["comparison"]["max_relative_difference"], report["tolerance"])
        # The interface probe against the Robin-slab series (hc = 1e6: within a kelvin at 25 us).
        self.assertLess(abs(shared["interface_temperature_K"] - shared["analytic_interface_temperature_K"]), 1.0)
        with (out / "placement.csv").open(newline="") as stream:
            rows = list(csv.DictReader(stream))
        self.assertEqual([row["status"] for row in rows], ["ran", "ran", "not run: backend cpu"])
        self.assertIn("sph_time_per_step [s]", rows[0])
        self.assertIn("split", result.stdout)
        self.assertIn("not run: backend cpu", result.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
