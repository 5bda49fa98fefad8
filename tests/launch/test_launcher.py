"""Process supervision of launch/cosim.py, with scripted stand-ins for the two solvers: a failing
side makes the launcher stop the other and exit with the failing side's code, leaving no process
behind; a hanging side is stopped; progress lines are picked up; bad scenes exit 2."""

import os
import shutil
import stat
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAUNCHER = ROOT / "launch" / "cosim.py"


def write_script(folder: Path, name: str, body: str) -> None:
    path = folder / name
    path.write_text("#!/usr/bin/env bash\n" + textwrap.dedent(body))
    path.chmod(path.stat().st_mode | stat.S_IEXEC)


def alive(pattern: str) -> bool:
    return subprocess.run(["pgrep", "-f", pattern], capture_output=True).returncode == 0


class Launcher(unittest.TestCase):
    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="cosim-launch-test-"))
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)
        self.bin = self.dir / "bin"
        self.bin.mkdir()
        self.scene = self.dir / "pair.toml"
        self.scene.write_text('[scene]\ndescription = "test pair"\n[fem]\n[sph]\n[coupling]\n')
        self.tag = f"cosim-test-{os.getpid()}-{time.monotonic_ns()}"

    def launch(self, *extra, timeout=60):
        env = dict(os.environ, COSIM_BIN=str(self.bin))
        return subprocess.run([sys.executable, str(LAUNCHER), str(self.scene), "--out",
                               str(self.dir / "out"), "--no-check", *extra], env=env, capture_output=True,
                              text=True, timeout=timeout)

    def test_failing_side_stops_the_other_and_passes_its_code(self):
        write_script(self.bin, "fem_solver", f"exec -a {self.tag}-fem sleep 300\n")
        write_script(self.bin, "sph_solver", "echo 'sph_solver: error: NaN in temperature of particle 7'\nsleep 0.5\nexit 4\n")
        started = time.monotonic()
        result = self.launch("--fem", "cpu")
        self.assertEqual(result.returncode, 4, result.stderr)
        self.assertIn("sph failed with exit code 4", result.stderr)
        self.assertIn("NaN in temperature of particle 7", result.stderr)
        self.assertLess(time.monotonic() - started, 20)
        time.sleep(0.2)
        self.assertFalse(alive(f"{self.tag}-fem"), "the FEM stand-in was left running")
        self.assertTrue((self.dir / "out" / "fem.log").exists())
        self.assertTrue((self.dir / "out" / "sph.log").exists())

    def test_endpoint_is_private_and_the_same_for_both(self):
        write_script(self.bin, "fem_solver", 'echo "$@" > "$(dirname "$0")/fem.args"\n')
        write_script(self.bin, "sph_solver", 'echo "$@" > "$(dirname "$0")/sph.args"\n')
        result = self.launch("--fem", "cpu", "--set", "coupling.window_steps=10")
        self.assertEqual(result.returncode, 0, result.stderr)
        fem_args = (self.bin / "fem.args").read_text().split()
        sph_args = (self.bin / "sph.args").read_text().split()
        endpoint = fem_args[fem_args.index("--endpoint") + 1]
        self.assertEqual(endpoint, sph_args[sph_args.index("--endpoint") + 1])
        self.assertTrue(endpoint.startswith("ipc://"))
        self.assertIn("coupling.window_steps=10", fem_args)
        self.assertFalse(Path(endpoint[len("ipc://"):]).parent.exists(), "the private folder was left behind")

    def test_side_that_outlives_its_partner_is_stopped_with_code_3(self):
        write_script(self.bin, "fem_solver", f"exec -a {self.tag}-hang sleep 300\n")
        write_script(self.bin, "sph_solver", "exit 0\n")
        result = self.launch("--fem", "cpu", "--partner-grace", "1")
        self.assertEqual(result.returncode, 3, result.stderr)
        self.assertIn("did not finish", result.stderr)
        time.sleep(0.2)
        self.assertFalse(alive(f"{self.tag}-hang"))

    def test_progress_lines_are_shown(self):
        write_script(self.bin, "fem_solver", "sleep 1\n")
        write_script(self.bin, "sph_solver", "echo '[sph_solver] info: progress time_s=1.5e-05 steps=300'\nsleep 1\n")
        result = self.launch("--fem", "cpu")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("time_s=1.5e-05 steps=300", result.stderr)

    def test_bad_scene_and_bad_options_exit_2(self):
        self.scene.write_text("[fem\n")
        result = self.launch()
        self.assertEqual(result.returncode, 2)
        self.assertIn("pair.toml", result.stderr)
        self.scene.write_text("[fem]\n")
        self.assertEqual(self.launch("--fem", "nonsense").returncode, 2)


if __name__ == "__main__":
    unittest.main()
