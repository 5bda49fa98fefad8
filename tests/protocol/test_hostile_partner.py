"""Every case of the hostile partner (hostile_partner.py, written from docs/protocol.md alone)
against the real solvers (ctest labels protocol, hostile): sph_solver against a hostile tool,
fem_solver against a hostile workpiece, on the two_body scene. Each must end within seconds with
exit 3 (a partner fault, README's exit codes) and a message naming the field or the fault, with
no crash, no hang, and the partner's hostile strings escaped and capped in its log. The window
cases also run against the FEniCSx partner (fenicsx_partner, skipped without dolfinx), with the
same messages; and each tool side, stopped by SIGTERM, SIGINT and SIGHUP after two windows, sends
the workpiece an Abort, writes its summary.json and exits 128 + the signal."""

import concurrent.futures
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import shutil
import time
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
SCENE = ROOT / "launch" / "scenes" / "two_body.toml"
PYTHON = os.environ.get("COSIM_SYSTEM_PYTHON", "/usr/bin/python3")  # Debian's, with python3-zmq
HOSTILE = Path(__file__).resolve().parent / "hostile_partner.py"
MAX_MESSAGE_BYTES = 65536
# Short deadlines: a silent partner is found within a second, set-up within three.
SETTINGS = ["coupling.channel.receive_deadline=1", "coupling.channel.connect_deadline=3",
            f"coupling.channel.max_message_bytes={MAX_MESSAGE_BYTES}", "fem.solver=direct"]
SECONDS = 10  # [s] the most a refusal may take (start-up, deadlines and heartbeats included)

sys.path.insert(0, str(HOSTILE.parent))
import hostile_partner  # noqa: E402  (the case lists)
sys.path.insert(0, str(ROOT / "tests" / "reference"))
from fenicsx_support import have_fenicsx  # noqa: E402  (whether /usr/bin/python3 has dolfinx)

# The message each case must produce (a regular expression on the solver's log), per side.
# Protocol errors read "protocol error in FIELD: expected ..., received ...".
COMMON = {
    "random-bytes": r"protocol error in buffer\.file_identifier",
    "truncated-hello": r"protocol error in buffer",
    "bitflip-root": r"protocol error in buffer",
    "bitflip-vtable": r"protocol error in buffer",
    "wrong-version": r"protocol error in hello\.protocol_major: expected 1 .*received 99",
    "hostile-strings": r"the partner aborted: \?\[2J\?forged line\?\?",
    "oversized": r"connection to the partner was lost.*or sent a message over max_message_bytes = 65536 B",
    "die": r"connection to the partner was lost",
    "silent": r"partner timeout: .*stopped answering",
    "stopped": r"connection to the partner was lost",
}
TOOL = dict(COMMON, **{
    "hot-reply": r"protocol error in result\.boundary_temperature\[0\]: expected a temperature in "
                 r"\(0 K, 2\.000e3 K\] \(twice the scene's highest temperature, sph\.body\[0\]\.temperature = "
                 r"1\.000e3 K; coupling\.max_tool_temperature overrides\), received 1\.000e300 K "
                 r"\(window 0, boundary node 0 \(FEM node id 0\)\)",
    "hot-reply-finite": r"protocol error in result\.boundary_temperature\[1\]: .*received 5\.000e3 K"
                        r" \(window 0, boundary node 1 \(FEM node id 1\)\)",
    "heat-huge": r"protocol error in result\.heat_into_tool: expected within \[.*received 1\.000e300 J/m",
    "energy-negative": r"protocol error in result\.tool_internal_energy: expected in \(0, .*received -1\.000 J/m",
    "hot-interface": r"protocol error in interface\.initial_temperature: expected at most 2\.000e3 K .*received 1\.000e6 K",
})
for field in hostile_partner.INTERFACE_DOUBLES:
    TOOL[f"nan:interface.{field}"] = rf"protocol error in interface\.{field}(\[0\])?: expected a finite"
for field in hostile_partner.RESULT_DOUBLES:
    TOOL[f"nan:result.{field}"] = rf"protocol error in result\.{field}(\[0\])?: expected a finite"
WORKPIECE = dict(COMMON, **{
    "length-huge": r"protocol error in window\.length: expected the scene's window 5\.000 us "
                   r"\(coupling\.window_steps x sph\.time\.max_dt = 10 x 500\.0 ns\), received 1\.000e300 s "
                   r"\(window 0\)",
    "length-long": r"protocol error in window\.length: expected the scene's window 5\.000 us.*received 100\.0 ms",
    "length-double": r"protocol error in window\.length: expected the scene's window 5\.000 us.*received 10\.00 us",
    "start-time": r"protocol error in window\.start_time: expected window_index x the scene's window "
                  r"length = 0(\.000)? s, received 35\.00 us",
    "index-beyond": r"protocol error in window\.window_index: expected below the scene's window count 2 "
                    r".*received 2",
})
for field in hostile_partner.WINDOW_DOUBLES:
    WORKPIECE[f"nan:window.{field}"] = rf"protocol error in window\.{field}(\[0\])?: expected a finite"


def scene_hash(settings):
    command = [str(BIN / "fem_solver"), "--scene", str(SCENE), "--print-scene-hash"]
    for item in settings:
        command += ["--set", item]
    return subprocess.run(command, capture_output=True, text=True, check=True,
                          timeout=30).stdout.strip()


def solver_command(solver, endpoint, out):
    command = [str(BIN / solver), "--scene", str(SCENE), "--endpoint", endpoint, "--out", str(out)]
    return command + ([] if solver == "fenicsx_partner" else ["--backend", "cpu"])


def run_case(role, case, solver=None):
    """(exit code, seconds, solver log) of the real solver against the hostile `role`."""
    solver = solver or ("sph_solver" if role == "tool" else "fem_solver")
    settings = list(SETTINGS)
    hostile_args = []
    if case == "stopped":  # the heartbeat, not the deadline, must find it
        settings += ["coupling.channel.connect_deadline=20", "coupling.channel.receive_deadline=20"]
    if case == "hostile-strings":  # the 4 MB abort must arrive (below the size limit)
        settings += [f"coupling.channel.max_message_bytes={8 << 20}"]
    if case == "index-beyond":
        settings += ["sph.time.end=1e-5"]  # two windows
        hostile_args += ["--windows", "2"]
    folder = Path(tempfile.mkdtemp(prefix="cosim-hostile-"))
    endpoint = f"ipc://{folder}/c.sock"
    try:
        command = solver_command(solver, endpoint, folder / "out")
        for item in settings:
            command += ["--set", item]
        hostile = subprocess.Popen(
            [PYTHON, str(HOSTILE), "--role", role, "--endpoint", endpoint, "--scene-hash",
             scene_hash(settings), "--case", case, "--max-message-bytes", str(MAX_MESSAGE_BYTES)]
            + hostile_args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=folder)
        start = time.monotonic()
        with open(folder / "log", "w+") as log:
            process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
            try:
                code = process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
                code = "hang"
            seconds = time.monotonic() - start
            log.seek(0)
            text = log.read()
        hostile.send_signal(signal.SIGKILL)  # SIGKILL ends a stopped process too
        hostile.wait()
        if hostile.returncode not in (0, -signal.SIGKILL, 1):
            text += "\n[hostile partner] " + hostile.stderr.read().decode(errors="replace")
        hostile.stderr.close()
        return code, seconds, text
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def run_stop(solver, number, windows=2):
    """A tool side (`solver`) against an honest workpiece that, once `windows` windows are
    answered, waits for what the tool sends; the tool then gets signal `number`. Returns (exit
    code, seconds from the signal to the exit, the tool's log, the workpiece's output, the tool's
    summary.json or None, the tool's output files)."""
    folder = Path(tempfile.mkdtemp(prefix="cosim-hostile-stop-"))
    endpoint = f"ipc://{folder}/c.sock"
    try:
        settings = SETTINGS + ["coupling.channel.receive_deadline=20"]  # the signal, not a deadline
        command = solver_command(solver, endpoint, folder / "out")
        for item in settings:
            command += ["--set", item]
        hostile = subprocess.Popen(
            [PYTHON, str(HOSTILE), "--role", "workpiece", "--endpoint", endpoint, "--scene-hash",
             scene_hash(settings), "--case", hostile_partner.HOLD, "--windows", str(windows)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=folder)
        with open(folder / "log", "w+") as log:
            process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
            try:
                answered = hostile.stdout.readline().strip()  # "answered N": the tool waits now
                if answered != f"answered {windows}":
                    raise AssertionError(f"the workpiece said {answered!r}")
                process.send_signal(number)
                signalled = time.monotonic()
                code = process.wait(timeout=30)
                seconds = time.monotonic() - signalled
            finally:
                if process.poll() is None:
                    process.kill()
                    process.wait()
            log.seek(0)
            text = log.read()
        try:
            said = hostile.communicate(timeout=30)[0]
        finally:
            if hostile.poll() is None:
                hostile.kill()
                hostile.wait()
        out = folder / "out"
        summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
        files = {p.name: p.read_bytes() for p in out.iterdir()} if out.is_dir() else {}
        return code, seconds, text, said, summary, files
    finally:
        shutil.rmtree(folder, ignore_errors=True)


class HostilePartner(unittest.TestCase):
    def check_side(self, role, expected, solver=None):
        if solver is None:
            self.assertEqual(sorted(expected), sorted(hostile_partner.all_cases(role)))
        with concurrent.futures.ThreadPoolExecutor(max_workers=3) as pool:
            runs = dict(zip(expected, pool.map(lambda case: run_case(role, case, solver), expected)))
        for case, (code, seconds, text) in runs.items():
            with self.subTest(role=role, case=case):
                tail = text[-2500:]
                self.assertEqual(code, 3, f"{case}: exit {code}\n{tail}")
                self.assertRegex(text, expected[case], f"{case}: message\n{tail}")
                self.assertLess(seconds, SECONDS, f"{case}: took {seconds:.1f} s\n{tail}")
                print(f"{solver or role} {case}: exit 3 after {seconds:.2f} s", flush=True)
                if case == "hostile-strings":
                    self.check_escaped(text)

    def check_escaped(self, text):
        """The partner's name, version and 4 MB abort reason reach the log escaped and capped."""
        self.assertNotIn("\x1b", text)
        self.assertNotIn("\x07", text)
        self.assertNotIn("\nsph: progress forged", text)
        self.assertNotIn("\nforged line", text)
        self.assertIn("evil?[31m?sph: progress forged log line?", text)  # the Hello's name
        self.assertRegex(text, r"\(4,194,\d+ bytes in all\)|\(\d{7} bytes in all\)")
        self.assertLess(len(text), 64 * 1024, "the log holds the partner's text uncapped")

    def test_sph_solver_against_a_hostile_tool(self):
        self.check_side("tool", TOOL)

    def test_fem_solver_against_a_hostile_workpiece(self):
        self.check_side("workpiece", WORKPIECE)

    def require_fenicsx(self):
        missing = have_fenicsx()
        if missing:
            self.skipTest(f"/usr/bin/python3 lacks FEniCSx ({missing}); install tools/debian-packages-fenicsx.txt")
        if not (BIN / "fenicsx_partner").exists():
            self.skipTest(f"{BIN / 'fenicsx_partner'} is not built")
        # The forms compiled into the cache first (as the launcher's --check does): a cold
        # compile must not eat the connect deadline of these short runs.
        subprocess.run([str(BIN / "fenicsx_partner"), "--scene", str(SCENE), "--check"], cwd=ROOT,
                       capture_output=True, timeout=120, check=True)

    def test_fenicsx_partner_refuses_windows_that_do_not_fit_the_scene_and_escapes_strings(self):
        self.require_fenicsx()
        cases = hostile_partner.WORKPIECE_ONLY + ["hostile-strings"]  # and its strings escaped, capped
        self.check_side("workpiece", {case: WORKPIECE[case] for case in cases}, "fenicsx_partner")

    def test_a_stopped_tool_side_aborts_and_records_the_stop(self):
        solvers = ["fem_solver"]
        if have_fenicsx() is None and (BIN / "fenicsx_partner").exists():
            self.require_fenicsx()
            solvers.append("fenicsx_partner")
        else:
            print("fenicsx_partner: skipped (no FEniCSx for /usr/bin/python3, or not built)", flush=True)
        for solver in solvers:
            for number in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
                with self.subTest(solver=solver, signal=number.name):
                    code, seconds, text, said, summary, files = run_stop(solver, number)
                    tail = text[-2500:] + "\n[workpiece] " + said[-1000:]
                    self.assertEqual(code, 128 + number, tail)
                    self.assertLess(seconds, SECONDS, f"took {seconds:.1f} s\n{tail}")
                    # The workpiece got an Abort that says why.
                    self.assertRegex(said, rf"aborted: {solver}: stopped by {number.name} \(exit code "
                                           rf"{128 + number}\)", tail)
                    self.assertIsNotNone(summary, f"no summary.json\n{tail}")
                    self.assertEqual((summary["status"], summary["exit_code"], summary["signal"]),
                                     ("stopped", 128 + number, number.name), tail)
                    self.assertIn(f"stopped by {number.name}", summary["reason"])
                    self.assertEqual((summary["windows_completed"], summary["last_complete_window"]), (2, 1))
                    self.check_whole_outputs(files, tail)
                    print(f"{solver} {number.name}: exit {code} after {seconds:.2f} s", flush=True)

    def check_whole_outputs(self, files, tail):
        """No temporary left, no empty file, CSVs of whole rows: the header, t = 0, a row a window."""
        for name, data in files.items():
            self.assertFalse(name.endswith(".tmp"), f"{name} left behind\n{tail}")
            self.assertGreater(len(data), 0, f"{name} is empty")
            if name.endswith(".csv"):
                text = data.decode()
                self.assertTrue(text.endswith("\n"), f"{name} ends in half a line")
                rows = [line.split(",") for line in text.splitlines()]
                self.assertEqual({len(r) for r in rows}, {len(rows[0])}, f"{name} has a cut row")
        for name in ("probes.csv", "energy.csv"):
            if name in files:
                self.assertEqual(files[name].decode().count("\n"), 1 + 1 + 2, f"{name}: header, t = 0, 2 windows")


if __name__ == "__main__":
    unittest.main(verbosity=2)
