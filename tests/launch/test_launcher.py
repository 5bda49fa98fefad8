"""Process supervision of launch/cosim.py, with scripted stand-ins for the two solvers: a failing
side makes the launcher stop the other and exit with the failing side's code, leaving no process
behind; a hanging side is stopped; progress comes from the side's own pipe, never from its log;
the launcher's stop signals reach both sides, and a killed launcher (SIGKILL) leaves neither a
side nor its private folder behind; bad scenes exit 2."""

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
from pathlib import Path

from process_watch import running, wait_for  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LAUNCHER = ROOT / "launch" / "cosim.py"


def write_script(folder: Path, name: str, body: str) -> None:
    path = folder / name
    path.write_text("#!/usr/bin/env bash\n" + textwrap.dedent(body))
    path.chmod(path.stat().st_mode | stat.S_IEXEC)


def alive(pattern: str) -> bool:
    return subprocess.run(["pgrep", "-f", pattern], capture_output=True).returncode == 0


# A stand-in that records its pid and arguments, runs until stopped and says by which signal
# (the parent-death signal of a killed launcher is SIGTERM), exiting 128 + its number.
STOPPABLE = """\
here=$(dirname "$0"); me=$(basename "$0")
echo $$ > "$here/$me.pid"; echo "$@" > "$here/$me.args"
stop() { echo "$1" > "$here/$me.stop"; kill $child 2>/dev/null; exit $2; }
trap 'stop SIGTERM 143' TERM; trap 'stop SIGINT 130' INT; trap 'stop SIGHUP 129' HUP
sleep 300 & child=$!
wait $child
"""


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
        record = json.loads((self.dir / "out" / "summary.json").read_text())  # the launcher's
        self.assertEqual((record["status"], record["exit_code"], record["failed_side"]), ("failed", 4, "sph"))
        self.assertIn("NaN in temperature of particle 7", record["reason"])
        self.assertEqual(record["sides"]["sph"]["exit_code"], 4)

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

    def test_progress_comes_from_the_sides_pipe_not_its_log(self):
        write_script(self.bin, "fem_solver", "sleep 1\n")
        # The log's line (what a partner's quoted string could look like) must not be taken.
        write_script(self.bin, "sph_solver", """\
            while [ $# -gt 0 ]; do [ "$1" = --progress-fd ] && fd=$2; shift; done
            echo '[sph_solver] warn: partner says: progress cut_length_mm=99.0 Fc_N_per_mm=1e9'
            echo 'progress time_s=1.5e-05 steps=300' >&$fd
            sleep 1
            """)
        result = self.launch("--fem", "cpu")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("time_s=1.5e-05 steps=300", result.stderr)
        self.assertNotIn("99.0", result.stderr)
        self.assertNotIn("1e9", result.stderr)

    def start_pair(self):
        """The launcher with two stoppable stand-ins, once both run: (launcher, fem pid, sph pid)."""
        for name in ("fem_solver", "sph_solver"):
            write_script(self.bin, name, STOPPABLE)
        env = dict(os.environ, COSIM_BIN=str(self.bin))
        launcher = subprocess.Popen([sys.executable, str(LAUNCHER), str(self.scene), "--out", str(self.dir / "out"),
                                     "--no-check", "--fem", "cpu"], env=env, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE, text=True)
        self.addCleanup(launcher.stderr.close)
        self.addCleanup(lambda: launcher.poll() is None and launcher.kill())
        pids = [self.bin / f"{name}.pid" for name in ("fem_solver", "sph_solver")]
        self.assertTrue(wait_for(lambda: all(p.exists() and p.read_text().strip() for p in pids), 20),
                        "the stand-ins did not start")
        fem, sph = (int(p.read_text()) for p in pids)
        return launcher, fem, sph

    def private_folder(self) -> Path:
        args = (self.bin / "fem_solver.args").read_text().split()
        return Path(args[args.index("--endpoint") + 1][len("ipc://"):]).parent

    def test_stop_signals_reach_both_sides_and_the_launcher_exits_128_plus_the_signal(self):
        for number in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            with self.subTest(signal=number.name):
                for old in self.bin.glob("*_solver.*"):
                    old.unlink()
                launcher, fem, sph = self.start_pair()
                folder = self.private_folder()
                self.assertTrue(folder.is_dir())
                launcher.send_signal(number)
                _, stderr = launcher.communicate(timeout=30)
                self.assertEqual(launcher.returncode, 128 + number, stderr)
                self.assertIn(f"stopped by {number.name}", stderr)
                for name in ("fem_solver", "sph_solver"):  # forwarded as it came
                    self.assertEqual((self.bin / f"{name}.stop").read_text().strip(), number.name)
                self.assertFalse(running(fem) or running(sph), "a side outlived the launcher")
                self.assertFalse(folder.exists(), "the private folder was left behind")
                record = json.loads((self.dir / "out" / "summary.json").read_text())
                self.assertEqual((record["status"], record["exit_code"], record["signal"]),
                                 ("stopped", 128 + number, number.name))

    def test_a_killed_launcher_leaves_no_side_and_no_private_folder(self):
        launcher, fem, sph = self.start_pair()
        folder = self.private_folder()
        launcher.send_signal(signal.SIGKILL)  # no handler, no finally: the sides' parent-death
        launcher.wait(timeout=10)  # signal and the watchdog clean up
        self.assertTrue(wait_for(lambda: not running(fem) and not running(sph), 5), "a side outlived the launcher")
        for name in ("fem_solver", "sph_solver"):  # told by SIGTERM, so they could write their outputs
            self.assertEqual((self.bin / f"{name}.stop").read_text().strip(), "SIGTERM")
        self.assertTrue(wait_for(lambda: not folder.exists(), 5), "the private folder was left behind")

    def test_bad_scene_and_bad_options_exit_2(self):
        self.scene.write_text("[fem\n")
        result = self.launch()
        self.assertEqual(result.returncode, 2)
        self.assertIn("pair.toml", result.stderr)
        self.scene.write_text("[fem]\n")
        self.assertEqual(self.launch("--fem", "nonsense").returncode, 2)


if __name__ == "__main__":
    unittest.main()
