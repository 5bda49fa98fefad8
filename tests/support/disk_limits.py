"""A disk that fills up, for the tests of outputs on a full disk: a small tmpfs (root only) and a
file-size limit for a child process (RLIMIT_FSIZE, writes past it fail with EFBIG)."""

import csv
import os
import resource
import shutil
import signal
import subprocess
from pathlib import Path


def mount_tmpfs(folder: Path, size: str) -> bool:
    """Mounts a tmpfs of `size` (e.g. "160k") on `folder`; False where none can be (not root)."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=0700", "tmpfs", str(folder)],
                          capture_output=True).returncode == 0


def assert_outputs_whole(test, out: Path, label: str = "") -> list:
    """Every file under `out` whole: no temporary name left, none empty, each CSV ending in a
    newline with every row as wide as the header. Returns the files (sorted)."""
    prefix = f"{label}: " if label else ""
    files = sorted(p for p in out.rglob("*") if p.is_file())
    for path in files:
        test.assertFalse(path.name.endswith(".tmp"), f"{prefix}{path} left behind")
        test.assertGreater(path.stat().st_size, 0, f"{prefix}{path} is empty")
        if path.suffix == ".csv":
            text = path.read_text()
            test.assertTrue(text.endswith("\n"), f"{prefix}{path} ends in half a line")
            rows = list(csv.reader(text.splitlines()))
            test.assertEqual({len(row) for row in rows}, {len(rows[0])}, f"{prefix}{path} has a cut row")
    return files


def limit_file_size(size: int):
    """A preexec_fn for subprocess: files of the child may not grow past `size` bytes."""
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
    return apply
