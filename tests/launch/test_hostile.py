"""The launcher and the built solvers under stops and faults (labels launch, hostile): a launcher
killed (SIGKILL) or stopped (SIGHUP, SIGTERM, SIGINT) mid-run leaves no solver process and no
private folder, and each side's summary.json records the stop (a killed launcher's watchdog
records the run as a whole: status launcher_killed, each side's exit code); a side killed (SIGKILL) or
stopped (SIGTERM, then it sends Abort to its partner) mid-run is the one the launcher names, with
its exit code; a full disk (a small tmpfs where one can be mounted, and
a file-size limit) ends a solver with exit 2 naming the file, leaving no .tmp, empty or
half-written file, and a tool mesh that gmsh could not write whole is refused, not cached."""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from process_watch import running, wait_for  # noqa: E402
from disk_limits import assert_outputs_whole, limit_file_size, mount_tmpfs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LAUNCHER = ROOT / "launch" / "cosim.py"
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
SCENES = ROOT / "launch" / "scenes"


def processes_of(text: str) -> dict[str, int]:
    """{"fem_solver": pid, "sph_solver": pid} of the running solvers whose command line has `text`."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            words = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        name = Path(words[0].decode(errors="replace")).name
        if name in ("fem_solver", "sph_solver") and any(text.encode() in w for w in words) and running(int(entry.name)):
            found[name] = int(entry.name)
    return found


def lines(path: Path) -> int:
    try:
        return path.read_text().count("\n")
    except OSError:
        return 0


class Stops(unittest.TestCase):
    """The coupled two_body run (fem_solver and sph_solver on the CPU) stopped in its windows."""

    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="cosim-hostile-"))
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)

    def start(self, name: str):
        """The launcher on two_body, once both solvers are in their windows: (launcher, out, pids)."""
        out = self.dir / name
        env = dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS="1")
        launcher = subprocess.Popen([sys.executable, str(LAUNCHER), "two_body", "--backend", "cpu", "--no-check",
                                     "--out", str(out)], env=env, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE, text=True)
        self.addCleanup(launcher.stderr.close)
        self.addCleanup(lambda: launcher.poll() is None and launcher.kill())
        # Four windows answered (the header, the start, a row a window): both sides are past their
        # set-up, in the window loops, and each has completed two windows or more.
        self.assertTrue(wait_for(lambda: lines(out / "fem" / "probes.csv") >= 6, 60),
                        "the run did not get to its windows")
        pids = processes_of(str(out))
        self.assertEqual(sorted(pids), ["fem_solver", "sph_solver"])
        commands = (out / "commands.txt").read_text().split()
        folder = Path(commands[commands.index("--endpoint") + 1][len("ipc://"):]).parent
        self.assertTrue(folder.is_dir())
        return launcher, out, pids, folder

    def summary(self, out: Path, side: str) -> dict:
        return json.loads((out / side / "summary.json").read_text())

    def assert_nothing_left(self, pids: dict, folder: Path):
        self.assertTrue(wait_for(lambda: not any(running(p) for p in pids.values()), 5),
                        f"solvers outlived the launcher: {[n for n, p in pids.items() if running(p)]}")
        self.assertTrue(wait_for(lambda: not folder.exists(), 5), f"the private folder {folder} was left")

    def assert_stopped(self, out: Path, signal_name: str):
        for side in ("fem", "sph"):
            summary = self.summary(out, side)
            self.assertEqual(summary["status"], "stopped", f"{side}: {summary.get('reason')}")
            self.assertEqual(summary["signal"], signal_name, side)
            self.assertEqual(summary["exit_code"], 128 + signal.Signals[signal_name], side)
            self.assertGreaterEqual(summary["last_complete_window"], 1, side)
            self.assertIn(f"stopped by {signal_name}", summary["reason"], side)

    def test_a_stopped_launcher_stops_both_sides_which_record_the_stop(self):
        for number in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            with self.subTest(signal=number.name):
                launcher, out, pids, folder = self.start(number.name)
                launcher.send_signal(number)
                _, stderr = launcher.communicate(timeout=30)
                self.assertEqual(launcher.returncode, 128 + number, stderr)
                self.assertIn(f"stopped by {number.name}", stderr)
                self.assert_nothing_left(pids, folder)
                self.assert_stopped(out, number.name)

    def test_a_killed_launcher_leaves_no_solver_and_no_private_folder(self):
        launcher, out, pids, folder = self.start("SIGKILL")
        self.assertFalse((out / "summary.json").exists())
        launcher.kill()
        launcher.wait(timeout=10)
        self.assert_nothing_left(pids, folder)
        # The sides' parent-death signal is SIGTERM: each stopped by its failure path.
        self.assert_stopped(out, "SIGTERM")
        # The run as a whole, recorded by the launcher's watchdog (before it removes the folder).
        record = json.loads((out / "summary.json").read_text())
        self.assertEqual((record["program"], record["status"], record["exit_code"]),
                         ("launch/cosim", "launcher_killed", None))
        self.assertIn("the launcher ended without recording the run", record["reason"])
        for side in ("fem", "sph"):
            self.assertEqual(record["sides"][side], {"exit_code": 143, "status": "stopped", "log": f"{side}.log",
                                                     "summary": f"{side}/summary.json"}, side)
        self.assertEqual([p.name for p in out.iterdir() if p.name.endswith(".tmp")], [])

    def test_a_side_stopped_by_sigterm_tells_its_partner_why_and_is_named(self):
        for victim, survivor in (("fem", "sph"), ("sph", "fem")):
            with self.subTest(stopped=victim):
                launcher, out, pids, folder = self.start(f"term-{victim}")
                os.kill(pids[f"{victim}_solver"], signal.SIGTERM)
                _, stderr = launcher.communicate(timeout=30)
                self.assertEqual(launcher.returncode, 143, stderr)
                self.assertIn(f"{victim} failed with exit code 143", stderr)
                self.assert_nothing_left(pids, folder)
                stopped = self.summary(out, victim)
                self.assertEqual((stopped["status"], stopped["signal"]), ("stopped", "SIGTERM"))
                summary = self.summary(out, survivor)  # told by the Abort, not by a lost connection
                self.assertEqual((summary["status"], summary["exit_code"]), ("failed", 3), summary["reason"])
                self.assertIn(f"the partner aborted: {victim}_solver: stopped by SIGTERM", summary["reason"])

    def test_the_side_killed_is_the_side_named(self):
        for victim, survivor in (("fem", "sph"), ("sph", "fem")):
            with self.subTest(killed=victim):
                launcher, out, pids, folder = self.start(f"kill-{victim}")
                os.kill(pids[f"{victim}_solver"], signal.SIGKILL)
                _, stderr = launcher.communicate(timeout=30)
                self.assertEqual(launcher.returncode, 137, stderr)
                self.assertIn(f"{victim} failed with exit code 137", stderr)
                self.assert_nothing_left(pids, folder)
                record = json.loads((out / "summary.json").read_text())  # the launcher's
                self.assertEqual((record["failed_side"], record["exit_code"]), (victim, 137))
                summary = self.summary(out, survivor)  # the survivor: its partner gone, exit 3
                self.assertEqual((summary["status"], summary["exit_code"]), ("failed", 3), summary["reason"])
                self.assertIn("partner", summary["reason"])


class FullDisk(unittest.TestCase):
    """Each solver alone (fem_ibvp, sph_heat_block) writing onto a disk that fills up."""

    RUNS = (("fem_solver", "fem_ibvp", ["--backend", "cpu"]),
            ("sph_solver", "sph_heat_block", ["--backend", "cpu", "--set", "sph.output.frame_interval=1e-4"]))

    @classmethod
    def setUpClass(cls):
        # The tool's mesh into the cache first (fem_solver --check meshes it): these runs are about
        # the outputs, and gmsh under the same limits would fail first (refused, not cached).
        for program, scene, extra in cls.RUNS:
            if program == "fem_solver":
                subprocess.run([str(BIN / program), "--scene", str(SCENES / f"{scene}.toml"), "--check"],
                               capture_output=True, timeout=120, cwd=ROOT, check=True)

    def setUp(self):
        self.dir = Path(tempfile.mkdtemp(prefix="cosim-disk-"))
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)

    def run_solver(self, program, scene, extra, out, preexec=None):
        return subprocess.run([str(BIN / program), "--scene", str(SCENES / f"{scene}.toml"), "--out", str(out), *extra],
                              capture_output=True, text=True, timeout=120, cwd=ROOT, preexec_fn=preexec,
                              env=dict(os.environ, OMP_NUM_THREADS="1"))

    def assert_failed_cleanly(self, result, out: Path, cause: str, program: str):
        self.assertEqual(result.returncode, 2, f"{program}: {result.stderr[-2000:]}")
        self.assertRegex(result.stderr, rf"cannot write {out}/\S+: {cause}")
        self.assertTrue(assert_outputs_whole(self, out, program), program)
        summary = out / "summary.json"
        if summary.exists():  # written when the failed file's space was given back
            record = json.loads(summary.read_text())
            self.assertEqual((record["status"], record["exit_code"]), ("failed", 2), program)
            self.assertIn(cause, record["reason"])
        return summary.exists()

    def test_a_full_tmpfs_is_exit_2_naming_the_file(self):
        disk = self.dir / "disk"
        disk.mkdir()
        if not mount_tmpfs(disk, "160k"):
            self.skipTest("cannot mount a tmpfs here (needs root)")
        self.addCleanup(subprocess.run, ["umount", str(disk)], capture_output=True)
        for program, scene, extra in self.RUNS:
            with self.subTest(program=program):
                out = disk / program
                result = self.run_solver(program, scene, extra, out)
                self.assert_failed_cleanly(result, out, "No space left on device", program)
                shutil.rmtree(out)

    def test_a_file_size_limit_is_exit_2_naming_the_file(self):
        for program, scene, extra in self.RUNS:
            with self.subTest(program=program):
                out = self.dir / program
                result = self.run_solver(program, scene, extra, out, preexec=limit_file_size(20000))
                self.assertTrue(self.assert_failed_cleanly(result, out, "File too large", program),
                                f"{program}: no summary.json")

    def test_a_mesh_cut_short_by_a_file_size_limit_is_refused_and_not_cached(self):
        if not shutil.which("gmsh"):
            self.skipTest("gmsh not installed")
        cache = self.dir / "mesh-cache"
        result = subprocess.run([str(BIN / "fem_solver"), "--scene", str(SCENES / "fem_ibvp.toml"), "--check"],
                                capture_output=True, text=True, timeout=120, cwd=ROOT,
                                preexec_fn=limit_file_size(20000),
                                env=dict(os.environ, COSIM_MESH_CACHE=str(cache), OMP_NUM_THREADS="1"))
        self.assertEqual(result.returncode, 2, result.stderr[-2000:])
        self.assertIn("gmsh wrote an unreadable mesh", result.stderr)
        self.assertEqual(list(cache.glob("*.msh")), [], "a cut mesh was cached")


if __name__ == "__main__":
    unittest.main(verbosity=2)
