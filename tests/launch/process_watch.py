"""Process helpers shared by the launcher's tests: whether a pid still runs, waiting for a
condition with a deadline."""

import time
from pathlib import Path


def running(pid: int) -> bool:
    """Whether process `pid` runs (a zombie waiting for its reaper does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def wait_for(condition, seconds: float) -> bool:
    """Polls `condition` every 50 ms until it holds or `seconds` have passed; its last value."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return condition()
