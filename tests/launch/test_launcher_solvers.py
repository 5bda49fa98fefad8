"""launch/cosim.py with the real, built solvers and mocks (COSIM_BIN): every shipped scene
validates with both solvers' --check and names no endpoint (fem_partner, started by hand, runs
on one given on its command line); a bad scene exits 2 naming the file, the line and the
allowed range; a failing partner (mock_fem misbehaving) makes the launcher exit with the failing
side's code and leaves no process behind; a solver whose set-up fails still writes summary.json."""

import json
import os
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


def processes_mentioning(text: str) -> list[str]:
    result = subprocess.run(["pgrep", "-af", text], capture_output=True, text=True)
    return [line for line in result.stdout.splitlines() if "pgrep" not in line]


class LauncherWithSolvers(unittest.TestCase):
    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="cosim-launch-solvers-"))

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def launch(self, *args, timeout=120):
        env = dict(os.environ, COSIM_BIN=str(BIN))
        return subprocess.run([sys.executable, str(LAUNCHER), *args], env=env, capture_output=True,
                              text=True, timeout=timeout)

    def test_every_shipped_scene_validates(self):
        scenes = sorted((ROOT / "launch" / "scenes").glob("*.toml"))
        self.assertGreaterEqual(len(scenes), 6)
        for scene in scenes:
            result = self.launch(str(scene), "--check", "--out", str(self.dir / scene.stem))
            self.assertEqual(result.returncode, 0, f"{scene.name}: {result.stderr}")
        listing = self.launch("--list")
        self.assertEqual(listing.returncode, 0)
        for scene in scenes:
            self.assertIn(scene.stem, listing.stdout)

    def test_no_shipped_scene_names_an_endpoint(self):
        # The launcher gives each run a private endpoint (a mkdtemp folder, mode 0700); a scene
        # started by hand takes --endpoint in a folder of the user's own.
        for scene in sorted((ROOT / "launch" / "scenes").glob("*.toml")):
            channel = tomllib.loads(scene.read_text()).get("coupling", {}).get("channel", {})
            self.assertNotIn("endpoint", channel, f"{scene.name} names an endpoint")

    def test_the_fem_partner_scene_runs_by_hand_on_a_private_endpoint(self):
        # As the scene's comment says: fem_solver binds, mock_sph connects, the same scene file.
        scene = str(ROOT / "launch" / "scenes" / "fem_partner.toml")
        endpoint = f"ipc://{self.dir}/fem-partner.sock"
        with open(self.dir / "fem.log", "w") as log:
            tool = subprocess.Popen([str(BIN / "fem_solver"), "--scene", scene, "--endpoint", endpoint,
                                     "--backend", "cpu", "--out", str(self.dir / "fem")],
                                    stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
            try:
                workpiece = subprocess.run([str(BIN / "mock_sph"), "--scene", scene, "--endpoint", endpoint,
                                            "--windows", "5", "--connect-deadline", "60"],
                                           capture_output=True, text=True, timeout=90, cwd=ROOT)
                code = tool.wait(timeout=30)
            finally:
                if tool.poll() is None:
                    tool.kill()
                    tool.wait()
        self.assertEqual(workpiece.returncode, 0, workpiece.stderr)
        self.assertEqual(code, 0, (self.dir / "fem.log").read_text())
        self.assertFalse(os.path.lexists(endpoint[len("ipc://"):]), "the socket file was left behind")

    def test_standalone_runs_report_numbers_in_engineering_notation(self):
        # Numbers with their units (cosim/core/units.hpp): "200.0 us", "5.253e3 m/s", never
        # "2.677e-05 s" or "0.000000 s".
        eng = r"-?[0-9]{1,3}\.[0-9]+"
        runs = (("sph_solver", "sph_heat_block", "sph.time.end=2e-4",
                 [rf"sph: 2,209 particles, dx = 25\.00 um, h = 37\.50 um, c0 = {eng}e3 m/s, dt = {eng} us, ",
                  rf"sph: 8 steps to t = 200\.0 us in {eng} [mun]?s \({eng} [mun]?s a step\)"]),
                ("fem_solver", "fem_ibvp", "fem.end_time=2e-5",
                 [rf": dt = 200\.0 ns, 100 steps, forward-Euler bound {eng} ns",
                  rf"done: 100 steps, {eng} [mun]?s per step, peak {eng}(e[0-9]+)? K, heat in {eng}(e-?[0-9]+)? J/m"]))
        for program, scene, setting, lines in runs:
            result = subprocess.run([str(BIN / program), "--scene", str(ROOT / "launch" / "scenes" / f"{scene}.toml"),
                                     "--backend", "cpu", "--set", setting, "--out", str(self.dir / program)],
                                    capture_output=True, text=True, timeout=120, cwd=ROOT)
            self.assertEqual(result.returncode, 0, f"{program}: {result.stderr}")
            for line in lines:
                self.assertRegex(result.stdout + result.stderr, line, program)

    def test_an_output_folder_that_cannot_be_made_exits_2_naming_it(self):
        blocker = self.dir / "a_file"
        blocker.write_text("")
        out = blocker / "out"
        for program, scene in (("sph_solver", "sph_heat_block"), ("fem_solver", "fem_ibvp")):
            result = subprocess.run([str(BIN / program), "--scene", str(ROOT / "launch" / "scenes" / f"{scene}.toml"),
                                     "--out", str(out)], capture_output=True, text=True, timeout=120, cwd=ROOT)
            self.assertEqual(result.returncode, 2, f"{program}: {result.stderr}")
            self.assertIn(f"--out {out}: cannot make the output folder", result.stderr, program)

    def test_a_failure_in_set_up_leaves_a_summary(self):
        # The FEM side cannot bind its endpoint, the SPH side refuses a float run with a tool:
        # both before their run's own records begin, both leave summary.json saying why.
        scene = str(ROOT / "launch" / "scenes" / "two_body.toml")
        for program, extra, words in (
                ("fem_solver", ["--endpoint", f"ipc://{self.dir}/nowhere/channel"], "cannot bind the coupling endpoint"),
                ("sph_solver", ["--endpoint", f"ipc://{self.dir}/channel", "--set", "sph.precision=float"],
                 'sph.precision = "float"')):
            out = self.dir / program
            result = subprocess.run([str(BIN / program), "--scene", scene, "--out", str(out), "--backend", "cpu",
                                     *extra], capture_output=True, text=True, timeout=120, cwd=ROOT)
            self.assertEqual(result.returncode, 2, f"{program}: {result.stderr}")
            summary = json.loads((out / "summary.json").read_text())
            self.assertEqual((summary["status"], summary["exit_code"], summary["stage"]), ("failed", 2, "setup"))
            self.assertIn(words, summary["reason"])
            self.assertEqual(summary["program"], program)

    def test_bad_scene_exits_2_naming_the_line_and_range(self):
        text = (ROOT / "launch" / "scenes" / "two_body.toml").read_text()
        bad = self.dir / "bad.toml"
        lines = text.splitlines()
        line = next(i for i, l in enumerate(lines) if l.startswith("window_steps")) + 1
        lines[line - 1] = "window_steps = 0"
        bad.write_text("\n".join(lines) + "\n")
        result = self.launch(str(bad), "--out", str(self.dir / "out"))
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn(f"bad.toml:{line}", result.stderr)
        self.assertIn("[1, 1000000]", result.stderr)  # the allowed range is named
        unknown = self.dir / "unknown.toml"
        unknown.write_text(text.replace("[contact]\n", "[contact]\nconductence = 1e6\n"))
        result = self.launch(str(unknown), "--out", str(self.dir / "out2"))
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("conductence", result.stderr)

    def test_failing_partner_passes_its_code_and_leaves_no_process(self):
        for misbehaviour, expected in (("die", 137), ("nan", 3), ("wrong-scene-hash", 3),
                                       ("clockwise-interface", 3)):
            out = self.dir / f"out-{misbehaviour}"
            result = self.launch("two_body", "--fem", "mock", "--backend", "cpu", "--out", str(out),
                                 f"--fem-arg=--misbehave={misbehaviour}", "--fem-arg=--at=3")
            self.assertEqual(result.returncode, expected, f"{misbehaviour}: {result.stderr}")
            self.assertIn("failed with exit code", result.stderr)
            self.assertEqual(processes_mentioning(str(out)), [], f"{misbehaviour}: processes left")
            self.assertTrue((out / "fem.log").exists() and (out / "sph.log").exists())


if __name__ == "__main__":
    unittest.main(verbosity=2)
