"""The launcher's supervision of the two sides: process groups that die with the launcher (a
parent-death signal in each side, and a watchdog process that outlives a killed launcher to stop
the sides and remove the private folder), stop signals forwarded, progress read from each side's
own pipe, and the failing side named by who failed first.

`python3 launch/supervision.py --watchdog FD FOLDER` is the watchdog (started by Watchdog)."""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

EXIT_PARTNER = 3
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
PLAIN_PROGRESS_EVERY_S = 10.0  # when not on a terminal: one progress line this often
CAUSE_WAIT_S = 5.0  # after a side fails, how long the other may take to end by itself (and say why)
# After a stop signal: how long a side may take to send Abort to its partner and write its
# outputs and summary.json before it is killed.
STOP_GRACE_S = 10.0
PR_SET_PDEATHSIG = 1  # <sys/prctl.h>


def say(text: str, end: str = "\n") -> None:
    """A line to the launcher's stderr; nothing when that is gone (the terminal closed: SIGHUP)."""
    try:
        sys.stderr.write(text + end)
        sys.stderr.flush()
    except OSError:
        pass


def signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _die_with(parent: int) -> None:
    """In the child before exec: SIGTERM when the launcher dies (SIGKILL included), and a new
    session (its own process group). A launcher already gone by now: the signal at once."""
    os.setsid()
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGTERM)


def group_alive(pgid: int) -> bool:
    """Whether a process of group `pgid` still runs (zombies, waiting for their reaper, do not)."""
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            stat = Path(entry.path, "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "
        if fields[0] != "Z" and int(fields[2]) == pgid:
            return True
    return False


def kill_group(pgid: int, number: int) -> None:
    try:
        os.killpg(pgid, number)
    except (ProcessLookupError, PermissionError):
        pass


@dataclass
class Side:
    """One process of the pair: its command, log file, progress pipe and state."""

    name: str
    command: list[str]
    log_path: Path
    process: subprocess.Popen | None = None
    log: object = None
    progress: dict = field(default_factory=dict)
    progress_fd: int | None = None  # the read end of the side's progress pipe
    progress_text: bytes = b""
    signalled: bool = False

    def start(self, progress_pipe: bool) -> None:
        """Starts the side in a session of its own (stopping it stops whatever it started too)
        that gets SIGTERM when the launcher dies. With `progress_pipe`, the side writes its
        progress lines to a pipe of its own (--progress-fd), not read from its log."""
        self.log = self.log_path.open("w")
        # Two OpenMP processes spin-waiting on shared cores slow each other down 25x (docs/sph.md).
        env = dict(os.environ)
        env.setdefault("OMP_WAIT_POLICY", "passive")
        command, keep = list(self.command), ()
        if progress_pipe:
            self.progress_fd, write_end = os.pipe()
            os.set_blocking(self.progress_fd, False)
            command += ["--progress-fd", str(write_end)]
            keep = (write_end,)
        parent = os.getpid()
        try:
            self.process = subprocess.Popen(command, env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, pass_fds=keep,
                                            preexec_fn=lambda: _die_with(parent), cwd=Path(__file__).parent.parent)
        finally:
            for fd in keep:
                os.close(fd)  # the side's alone now

    def returncode(self) -> int | None:
        code = self.process.poll() if self.process else None
        # Killed by a signal: the shell's convention, 128 + the signal number.
        return 128 - code if code is not None and code < 0 else code

    def signal(self, number: int) -> None:
        if self.process and self.process.poll() is None:
            kill_group(self.process.pid, number)
            self.signalled = True

    def stop(self, grace_s: float = 3.0) -> None:
        if not self.process or self.process.poll() is not None:
            return
        try:
            os.killpg(self.process.pid, signal.SIGTERM)
            self.process.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            kill_group(self.process.pid, signal.SIGKILL)
            self.process.wait()
        except ProcessLookupError:
            pass

    def read_progress(self) -> None:
        """Picks up the latest `progress key=value ...` line of the side's progress pipe."""
        if self.progress_fd is None:
            return
        while True:
            try:
                chunk = os.read(self.progress_fd, 65536)
            except BlockingIOError:
                break
            if not chunk:
                break
            self.progress_text += chunk
        *lines, self.progress_text = self.progress_text.split(b"\n")
        for line in lines:
            words = line.decode("ascii", errors="replace").split()
            if words[:1] == ["progress"]:
                self.progress = dict(word.split("=", 1) for word in words[1:] if "=" in word)

    def close(self) -> None:
        if self.log:
            self.log.close()
        if self.progress_fd is not None:
            os.close(self.progress_fd)
            self.progress_fd = None

    def last_error(self) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return "(no log)"
        for line in reversed(lines):
            if "error" in line.lower():
                return line.strip()
        return lines[-1].strip() if lines else "(empty log)"


def side_record(name: str, exit_code: int | None, log_path: Path, since: float) -> dict:
    """One side in the run's record: its exit code (None: not known), and its own summary.json
    (status, and its exit code where the launcher could not see it) when written since `since`
    [s, time.time()] (an older one is another run's)."""
    summary = log_path.parent / name / "summary.json"
    own: dict = {}
    try:
        if summary.stat().st_mtime >= since:
            own = json.loads(summary.read_text())
    except (OSError, ValueError):
        pass
    return {"exit_code": exit_code if exit_code is not None else own.get("exit_code"),
            "status": own.get("status"), "log": log_path.name,
            "summary": f"{name}/summary.json" if own else None}


def write_run_record(path: Path, status: str, code: int | None, sides: dict, **fields) -> None:
    """The run folder's summary.json (launch/cosim's record of the run as a whole, beside each
    side's own), whole or not at all: written to a temporary name, then renamed."""
    record = {"program": "launch/cosim", "status": status, "exit_code": code, **fields, "sides": sides}
    temporary = path.with_name(path.name + ".tmp")
    try:
        temporary.write_text(json.dumps(record, indent=2) + "\n")
        os.replace(temporary, path)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        say(f"cosim: cannot write {path}: {error.strerror}")


class Watchdog:
    """A process of its own session that outlives the launcher: told the run's record file and
    each side (process group, name, log) through a pipe, it waits for the pipe's end; the
    launcher's `release()` lets it go, the launcher's death (the pipe closed without it) makes it
    wait STOP_GRACE_S for the sides to end (their parent-death SIGTERM has them abort and write
    their outputs), kill what is left, write the run's summary.json (status "launcher_killed",
    unless the launcher had written its own: `recorded()`) and remove the private folder."""

    def __init__(self, folder: Path, record: Path):
        read_end, self.pipe = os.pipe()
        try:
            self.process = subprocess.Popen(
                [sys.executable, str(Path(__file__).resolve()), "--watchdog", str(read_end), str(folder)],
                pass_fds=(read_end,), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, start_new_session=True)  # holds none of the launcher's pipes
        finally:
            os.close(read_end)
        self.since = time.time()  # [s] the side summaries written from now on are this run's
        self._tell({"record": str(record), "since": self.since})

    def _tell(self, message: dict) -> None:
        os.write(self.pipe, (json.dumps(message) + "\n").encode())

    def watch(self, side: Side) -> None:
        self._tell({"pid": side.process.pid, "name": side.name, "log": str(side.log_path)})

    def recorded(self) -> None:
        """The launcher wrote the run's summary.json itself: the watchdog must not replace it."""
        self._tell({"recorded": True})

    def release(self) -> None:
        if self.pipe is None:
            return
        try:
            os.write(self.pipe, b"done\n")
        finally:
            os.close(self.pipe)
            self.pipe = None
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def watchdog_main(fd: int, folder: Path) -> int:
    for number in (signal.SIGINT, signal.SIGHUP):
        signal.signal(number, signal.SIG_IGN)  # the terminal's signals are the launcher's to take
    run: dict = {}
    sides: list[dict] = []
    text = b""
    while chunk := os.read(fd, 4096):
        text += chunk
    for line in text.decode().splitlines():
        if line == "done":
            return 0
        message = json.loads(line)
        if "pid" in message:
            sides.append(message)
        else:
            run.update(message)
    # The launcher is gone without releasing us: its sides got their parent-death SIGTERM.
    deadline = time.monotonic() + STOP_GRACE_S
    while time.monotonic() < deadline and any(group_alive(s["pid"]) for s in sides):
        time.sleep(0.05)
    killed = [s["name"] for s in sides if group_alive(s["pid"])]
    for side in sides:
        kill_group(side["pid"], signal.SIGKILL)
    if "record" in run and not run.get("recorded"):
        reason = ("the launcher ended without recording the run (killed by SIGKILL, or it crashed); its "
                  "watchdog found the sides stopped by their parent-death SIGTERM")
        if killed:
            reason += f", and killed {' and '.join(killed)} (SIGKILL) still running after {STOP_GRACE_S:.0f} s"
        write_run_record(Path(run["record"]), "launcher_killed", None,
                         {s["name"]: side_record(s["name"], 128 + signal.SIGKILL if s["name"] in killed else None,
                                                 Path(s["log"]), run["since"]) for s in sides},
                         reason=reason, recorded_by="launch/supervision.py watchdog")
    shutil.rmtree(folder, ignore_errors=True)
    return 0


def format_progress(sides: list[Side], started: float) -> str:
    parts = [f"wall {time.monotonic() - started:7.1f} s"]
    for side in sides:
        p = side.progress
        if not p:
            continue
        if "cut_length_mm" in p:  # a cut: what a machining engineer watches
            parts.append(f"cut {p['cut_length_mm']} mm | Fc {p.get('Fc_N_per_mm', '?')} N/mm | "
                         f"Fp {p.get('Fp_N_per_mm', '?')} N/mm | tool peak {p.get('tool_peak_K', '?')} K | "
                         f"ETA {p.get('eta_s', '?')} s")
        else:
            parts.append(side.name + ": " + " ".join(f"{k}={v}" for k, v in p.items()))
    return " | ".join(parts)


class Stopped(Exception):
    """The launcher was asked to stop (SIGINT, SIGTERM, SIGHUP) before the sides ran."""

    def __init__(self, number: int):
        super().__init__(f"stopped by {signal_name(number)}")
        self.number = number


class Supervisor:
    """The sides of one run and the launcher's stop signals: the first one is forwarded to the
    sides started (each sends Abort to its partner and writes its outputs and summary.json, exit
    128 + signal), once; the launcher then ends with 128 + the signal, killing a side still there
    after STOP_GRACE_S."""

    def __init__(self):
        self.sides: list[Side] = []
        self.stop_signal: int | None = None
        self.running = False
        self.outcome: dict = {}  # how the run ended, for the launcher's summary.json

    def record(self, path: Path, code: int, since: float) -> None:
        """The launcher's summary.json of the run (beside each side's own): status, exit code,
        the side that failed and why, each side's exit code; written whole or not at all."""
        extra = dict(self.outcome)
        if self.stop_signal is not None:
            extra["signal"] = signal_name(self.stop_signal)
        write_run_record(path, "completed" if code == 0 else "stopped" if self.stop_signal is not None
                         else "failed", code, {s.name: side_record(s.name, s.returncode(), s.log_path, since)
                                               for s in self.sides}, **extra)

    def install_handlers(self) -> None:
        for number in STOP_SIGNALS:
            signal.signal(number, self._on_signal)

    def _on_signal(self, number: int, _frame) -> None:
        if self.stop_signal is not None:
            return  # forwarded once (a second signal would end a side before its outputs)
        self.stop_signal = number
        for side in self.sides:
            side.signal(number)
        if not self.running:
            raise Stopped(number)

    def _stopped(self) -> int:
        number = self.stop_signal
        for side in self.sides:
            if not side.signalled:
                side.signal(number)
        deadline = time.monotonic() + STOP_GRACE_S
        while time.monotonic() < deadline and any(s.returncode() is None for s in self.sides):
            time.sleep(0.05)
        for side in self.sides:
            side.stop(grace_s=1.0)
        ended = ", ".join(f"{s.name} ended with exit code {s.returncode()}" for s in self.sides)
        self.outcome = {"reason": f"stopped by {signal_name(number)}"}
        say(f"cosim: stopped by {signal_name(number)}: {ended} (their summary.json files say how far "
            f"they came; logs: {self.sides[0].log_path.parent})")
        return 128 + number

    def supervise(self, interactive: bool, partner_grace_s: float) -> int:
        """Waits for both sides; if one fails, stops the other and returns the failing side's code;
        on a stop signal, returns 128 + its number once the sides have ended."""
        sides = self.sides
        self.running = True
        started = time.monotonic()
        last_plain_line = started
        finished_at: float | None = None
        ended_at: dict[str, float] = {}
        while True:
            if self.stop_signal is not None:
                if interactive:
                    say("")
                return self._stopped()
            codes = {side.name: side.returncode() for side in sides}
            now = time.monotonic()  # one time for the sides seen ended together: then the order
            for side in sides:  # is by exit code (a partner failure is the echo), not by list
                side.read_progress()
                if codes[side.name] is not None:
                    ended_at.setdefault(side.name, now)
            failed = sorted((s for s in sides if codes[s.name] not in (None, 0)),
                            key=lambda s: (ended_at[s.name], codes[s.name] == EXIT_PARTNER))
            if failed and len(failed) < len(sides):
                # The other side sees its partner gone within seconds, writes its outputs (its
                # summary.json says why) and exits by itself: give it that time before stopping it.
                # And "partner failed" is often the echo of the other side's own failure (it
                # aborts, then writes its outputs and exits): then that side is the cause.
                deadline = time.monotonic() + CAUSE_WAIT_S
                others = [s for s in sides if s is not failed[0]]
                while time.monotonic() < deadline and any(s.returncode() is None for s in others):
                    time.sleep(0.05)
                for other in others:
                    code = other.returncode()
                    if codes[failed[0].name] == EXIT_PARTNER and code not in (None, 0, EXIT_PARTNER):
                        failed = [other] + failed
                        codes[other.name] = code
            if failed:
                # The side that failed first (a partner failure after a failure of the other
                # side's own) is the cause.
                first = failed[0]
                for side in sides:
                    side.stop()
                if interactive:
                    say("")
                reason = first.last_error()
                self.outcome = {"failed_side": first.name, "reason": reason}
                say(f"cosim: {first.name} failed with exit code {codes[first.name]}: {reason}"
                    f" (logs: {first.log_path.parent})")
                return codes[first.name]
            if all(code == 0 for code in codes.values()):
                if interactive:
                    say("")
                say(format_progress(sides, started))
                return 0
            if any(code == 0 for code in codes.values()):
                # One side finished; the other must follow within the protocol's deadline.
                finished_at = finished_at or time.monotonic()
                if time.monotonic() - finished_at > partner_grace_s:
                    waiting = [s for s in sides if s.returncode() is None]
                    for side in waiting:
                        side.stop()
                    reason = f"did not finish within {partner_grace_s:.0f} s of its partner; stopped it"
                    self.outcome = {"failed_side": waiting[0].name, "reason": reason}
                    say(f"cosim: {waiting[0].name} {reason}")
                    return EXIT_PARTNER
            now = time.monotonic()
            line = format_progress(sides, started)
            if interactive:
                say("\r\033[K" + line[: shutil.get_terminal_size().columns - 1], end="")
            elif now - last_plain_line >= PLAIN_PROGRESS_EVERY_S:
                say(line)
                last_plain_line = now
            time.sleep(0.1)


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--watchdog":
        sys.exit(watchdog_main(int(sys.argv[2]), Path(sys.argv[3])))
    print("usage: supervision.py --watchdog FD FOLDER (started by launch/cosim.py)", file=sys.stderr)
    sys.exit(2)
