"""The FEniCSx partner writing onto a full disk, against mock_sph (labels reference, hostile): a
small tmpfs (where root can mount one) that cannot take the first VTK frame, or the last, and a
file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored) on the frames and on the CSVs. Each ends with exit
2 and "cannot write <out>/FILE: No space left on device" / "File too large", leaves no .tmp file,
no empty file, CSVs of whole lines, a tool.pvd and .vtu frames that parse whole and list only
frames that exist, and a summary.json of the failure (status failed, exit code 2)."""

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import unittest
import xml.etree.ElementTree as ElementTree
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "support"))
import fenicsx_support as support  # noqa: E402
from disk_limits import assert_outputs_whole, limit_file_size, mount_tmpfs  # noqa: E402

SCENE = "launch/scenes/two_body.toml"
# The uniform 40 x 40 patch (1,681 nodes): a frame is about 150 to 175 kB of ASCII, the CSVs a
# few hundred bytes; windows of 20 FEM steps (as test_fenicsx_protocol.py runs it).
PATCH = ['tool.mesh="launch/meshes/two_body_patch.msh"', "fem.time_step=5e-7", "coupling.window_steps=20"]
FRAME = r"(tool_\d{5}\.vtu|tool\.pvd)"
NO_SPACE, TOO_LARGE = "No space left on device", "File too large"
# Open MPI's PMIx store under RLIMIT_FSIZE: the partner sets PMIX_MCA_gds=hash itself
# (cosim_fenicsx/__main__.py), so the test leaves the environment as a user's would be.
os.environ.pop("PMIX_MCA_gds", None)


class FullDisk(unittest.TestCase):
    def setUp(self):
        self.dir = Path(support.scratch_folder("fenicsx-disk-"))
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)

    def tmpfs(self, size: str) -> Path:
        """A fresh tmpfs of `size` under the test's folder, unmounted at the end; skips the test
        where none can be mounted (not root, or no mount)."""
        disk = self.dir / f"disk-{size}"
        disk.mkdir()
        if not mount_tmpfs(disk, size):
            self.skipTest("cannot mount a tmpfs here (needs root)")
        self.addCleanup(subprocess.run, ["umount", str(disk)], capture_output=True)
        return disk

    def run_pair(self, out: Path, windows: int, sets=PATCH, preexec=None):
        pair = support.Pair(SCENE, ["--windows", str(windows)], sets=sets, out=str(out), partner_preexec=preexec)
        try:
            return pair.wait(timeout=120)
        finally:
            pair.kill()

    def assert_failed_cleanly(self, code: int, err: str, out: Path, file: str, cause: str) -> dict:
        """Exit 2 naming the file; every file left whole; the summary of the failure."""
        self.assertEqual(code, 2, err[-3000:])
        self.assertNotIn("Traceback", err)
        self.assertRegex(err, rf"fenicsx_partner: error: cannot write {re.escape(str(out))}/{file}: {cause}")
        for path in assert_outputs_whole(self, out):
            if path.suffix == ".csv":
                rows = list(csv.reader(path.read_text().splitlines()))
                self.assertGreater(len(rows), 1, f"{path} has no row after its header")
            if path.suffix in (".vtu", ".pvd"):
                ElementTree.parse(path)  # whole XML, or this raises
        pvd = out / "tool.pvd"
        if pvd.exists():
            listed = [d.get("file") for d in ElementTree.parse(pvd).iter("DataSet")]
            self.assertTrue(listed, "tool.pvd lists no frame")
            for name in listed:
                self.assertTrue((out / name).is_file(), f"tool.pvd lists {name}, which is not there")
        summary = json.loads((out / "summary.json").read_text())
        self.assertEqual((summary["status"], summary["exit_code"]), ("failed", 2), summary)
        self.assertIn(f"cannot write {out}/", summary["reason"])
        self.assertIn(cause, summary["reason"])
        return summary

    def test_a_tmpfs_too_small_for_the_first_frame(self):
        out = self.tmpfs("96k") / "fem"
        code, err, _, _, _ = self.run_pair(out, 3)
        summary = self.assert_failed_cleanly(code, err, out, FRAME, NO_SPACE)
        self.assertEqual(summary["windows_completed"], 0)
        self.assertFalse(list(out.glob("*.vtu")), "a frame that did not fit is there")

    def test_a_tmpfs_that_takes_the_first_frame_and_not_the_last(self):
        out = self.tmpfs("256k") / "fem"
        code, err, mock, mock_err, _ = self.run_pair(out, 3)
        self.assertEqual(mock, 0, mock_err)  # every window answered, the finish acknowledged
        summary = self.assert_failed_cleanly(code, err, out, FRAME, NO_SPACE)
        self.assertEqual(summary["windows_completed"], 3)
        self.assertEqual([d.get("file") for d in ElementTree.parse(out / "tool.pvd").iter("DataSet")],
                         ["tool_00000.vtu"])
        self.assertEqual(len((out / "probes.csv").read_text().splitlines()), 1 + 1 + 3)

    def test_a_file_size_limit_on_the_frames(self):
        out = self.dir / "fem"  # frames of 150 kB and more, CSVs of a few hundred bytes
        code, err, _, _, _ = self.run_pair(out, 3, preexec=limit_file_size(100_000))
        summary = self.assert_failed_cleanly(code, err, out, FRAME, TOO_LARGE)
        self.assertEqual(summary["windows_completed"], 0)

    def test_a_file_size_limit_on_the_csvs(self):
        # A 5 x 5 node tool over the patch's square (frames of about 2 kB): energy.csv reaches
        # 6,000 bytes after some 35 windows and is cut back to its last whole row.
        mesh = self.dir / "coarse.msh"
        support.write_strip_msh(str(mesh), 3e-4, 3e-4, 4, 4)
        out = self.dir / "fem"
        sets = [f'tool.mesh="{mesh}"', "fem.time_step=5e-7", "coupling.window_steps=20"]
        code, err, _, _, _ = self.run_pair(out, 200, sets=sets, preexec=limit_file_size(6000))
        summary = self.assert_failed_cleanly(code, err, out, r"(energy|probes)\.csv", TOO_LARGE)
        self.assertGreater(summary["windows_completed"], 10)
        self.assertLess(summary["windows_completed"], 200)
        self.assertEqual(len(list(ElementTree.parse(out / "tool.pvd").iter("DataSet"))), 2)  # first and last


if __name__ == "__main__":
    support.main_skipping_without_fenicsx()
