"""Stop requests by signal (SIGINT, SIGTERM, SIGHUP), as the C++ solvers take them
(core/include/cosim/core/stop_signals.hpp): the handler only records the signal; the waits and the
window loop check it and raise StopRequested, so the run ends by its normal failure path (Abort to
the partner, outputs, summary.json, exit 128 + signal). A second signal ends the process at once
by that signal's default action, for a run stuck where nothing checks."""

from __future__ import annotations

import os
import signal

from .errors import CosimError

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_received = 0


def signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


class StopRequested(CosimError):
    """A run stopped by a signal: exit code 128 + its number, the shell's convention."""

    def __init__(self, number: int, where: str):
        super().__init__(f"stopped by {signal_name(number)} (exit code {128 + number}) {where}")
        self.signal = number
        self.exit_code = 128 + number


def _on_stop_signal(number: int, _frame) -> None:
    global _received
    if _received:  # a second request: the default action now
        signal.signal(number, signal.SIG_DFL)
        os.kill(os.getpid(), number)
        return
    _received = number


def install_stop_handlers() -> None:
    for number in STOP_SIGNALS:
        signal.signal(number, _on_stop_signal)


def stop_signal() -> int:
    """The signal that asked this process to stop, or 0."""
    return _received


def raise_if_stop_requested(where: str) -> None:
    if _received:
        raise StopRequested(_received, where)


def stop_behind(error: BaseException) -> StopRequested | None:
    """After a stop signal, the StopRequested a run ends with instead of `error` (a failure after a
    stop, the partner gone or a wait cut short, is its consequence), naming `error`; else None."""
    if not _received or isinstance(error, StopRequested):
        return None
    return StopRequested(_received, f"(then: {error})")
