"""The FEniCSx partner against the C++ mock workpiece (mock_sph) through the protocol: a whole run
with checkpoints, a mock that dies, a wrong scene hash, malformed windows (NaN, wrong length, bad
identifier, cut short), a skipped window, a window that is not a whole number of FEM steps, a
partner that never connects; plus the partner's bad-input exits (2) with file:line."""

import os
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import fenicsx_support as support  # noqa: E402

SCENE = "launch/scenes/two_body.toml"
# On the uniform 40 x 40 patch (160 boundary segments) with fem.time_step 5e-7 s: mock windows of
# 1e-5 s are 20 steps (the scene itself uses the graded patch and 1e-7 s), and the scene's window
# is the mock's: 20 SPH steps of sph.time.max_dt = 5e-7 s (a window of another length is refused).
PATCH = ['tool.mesh="launch/meshes/two_body_patch.msh"', "fem.time_step=5e-7", "coupling.window_steps=20"]


def scene_window(length: str) -> list[str]:
    """The scene's window `length` [s]: 10 SPH steps of a tenth of it."""
    return PATCH + [f"sph.time.max_dt={float(length) / 10!r}", "coupling.window_steps=10"]


class WholeRun(unittest.TestCase):
    def test_all_windows_answered_and_finish_acknowledged(self):
        pair = support.Pair(SCENE, ["--windows", "12", "--checkpoint-every", "5"], sets=PATCH)
        partner, partner_err, mock, mock_err, _ = pair.wait()
        self.assertEqual(mock, 0, mock_err)
        self.assertEqual(partner, 0, partner_err)
        self.assertIn("12 windows of 160 boundary nodes exchanged", mock_err)
        with open(os.path.join(pair.folder, "mock", "windows.csv")) as f:
            self.assertEqual(len(f.readlines()), 1 + 12)
        with open(os.path.join(pair.out, "probes.csv")) as f:
            self.assertEqual(f.readline().strip(), "time [s],interface [K],interior [K],peak_tool_temperature [K]")
            self.assertEqual(len(f.readlines()), 1 + 12)  # t = 0 and one row per window
        import json

        with open(os.path.join(pair.out, "summary.json")) as f:
            summary = json.load(f)
        self.assertEqual((summary["windows"], summary["steps"], summary["status"]), (12, 240, "completed"))
        self.assertTrue(os.path.exists(os.path.join(pair.out, "checkpoint.npz")))
        # What the mock received (its windows.csv) is what we booked (energy.csv), and with the
        # two-body tool's other faces insulated all of it is stored: the change of int rho cp T.
        import csv

        with open(os.path.join(pair.folder, "mock", "windows.csv")) as f:
            received = [float(row["heat_into_tool [J/m]"]) for row in csv.DictReader(f)]
        with open(os.path.join(pair.out, "energy.csv")) as f:
            booked = list(csv.DictReader(f))[1:]
        total = 0.0
        for heat, row in zip(received, booked):
            total += heat
            self.assertAlmostEqual(float(row["heat_into_tool [J/m]"]) / total, 1.0, delta=1e-12)
            self.assertAlmostEqual(float(row["tool_internal_energy_change [J/m]"]) / total, 1.0, delta=1e-10)
        self.assertFalse(os.path.exists(pair.endpoint[len("ipc://"):]), "the ipc socket file was left behind")


class FailingPartner(unittest.TestCase):
    def run_misbehaving(self, kind: str, at: int = 3, extra=(), sets=PATCH):
        pair = support.Pair(SCENE, ["--windows", "8", "--misbehave", kind, "--at", str(at), *extra], sets=sets)
        try:
            return pair.wait(timeout=30)
        finally:
            pair.kill()

    def test_mock_dies_mid_run(self):
        partner, err, mock, _, after = self.run_misbehaving("die")
        self.assertEqual(mock, -9)
        self.assertEqual(partner, 3, err)
        self.assertIn("the connection to the partner was lost", err)
        self.assertLess(after, 3.0, "the partner took too long to see the mock die")  # heartbeat timeout 2 s

    def test_wrong_scene_hash(self):
        partner, err, mock, _, _ = self.run_misbehaving("wrong-scene-hash")
        self.assertEqual((partner, mock), (3, 3), err)
        self.assertIn("hello.scene_hash", err)

    def test_malformed_windows_name_the_field(self):
        for kind, field in (("nan", "window.weighted_temperature_a[3]: expected a finite number, received nan"),
                            ("wrong-length", "window.contact_matrix_bb.length: expected 160, received 159"),
                            ("bad-identifier", 'buffer.file_identifier: expected "CSM1", received "XXXX"'),
                            ("truncated", "buffer: expected a valid FlatBuffers Message"),
                            ("skip-window", "window.window_index: expected 3, received 4")):
            with self.subTest(kind=kind):
                partner, err, mock, mock_err, _ = self.run_misbehaving(kind)
                self.assertEqual(partner, 3, err)
                self.assertIn(field, err)
                self.assertIn("the partner refused, as it should", mock_err)  # it got our abort

    def test_window_not_a_whole_number_of_steps(self):
        partner, err, mock, _, _ = self.run_misbehaving("none", extra=("--window-length", "1.25e-6"),
                                                        sets=scene_window("1.25e-6"))
        self.assertEqual((partner, mock), (3, 3), err)
        self.assertIn("window.length: expected a whole number of fem.time_step", err)

    def test_window_of_more_steps_than_the_scene_allows(self):
        pair = support.Pair(SCENE, ["--windows", "8", "--window-length", "1.5e-6"],
                            sets=scene_window("1.5e-6") + ["fem.max_steps_per_window=2"])
        try:
            partner, err, mock, _, _ = pair.wait(timeout=30)
        finally:
            pair.kill()
        self.assertEqual((partner, mock), (3, 3), err)
        self.assertIn("window.length: expected at most fem.max_steps_per_window = 2 steps", err)

    def test_partner_never_connects(self):
        out = support.scratch_folder("fenicsx-alone-")
        began = time.monotonic()
        run = subprocess.run([str(support.PARTNER), "--scene", SCENE, "--endpoint", f"ipc://{out}/c.sock", "--out",
                              out, "--set", "coupling.channel.connect_deadline=1.0"], cwd=support.ROOT,
                             capture_output=True, text=True, timeout=30)
        self.assertEqual(run.returncode, 3, run.stderr)
        self.assertIn("the partner never connected", run.stderr)
        self.assertLess(time.monotonic() - began, 10)


class BadInput(unittest.TestCase):
    def run_partner(self, *args):
        return subprocess.run([str(support.PARTNER), *args], cwd=support.ROOT, capture_output=True, text=True,
                              timeout=60)

    def assert_input_error(self, run, words):
        self.assertEqual(run.returncode, 2, run.stderr)
        self.assertNotIn("Traceback", run.stderr)
        self.assertEqual(len(run.stderr.strip().splitlines()), 1, run.stderr)
        self.assertIn(words, run.stderr)

    def test_command_line(self):
        self.assert_input_error(self.run_partner("--scene"), "command line")
        self.assert_input_error(self.run_partner("--scene", SCENE, "--bogus"), "command line")

    def test_scene_errors_name_file_line_and_key(self):
        folder = support.scratch_folder("fenicsx-bad-")
        with open(support.ROOT / SCENE) as f:
            text = f.read()
        bad = os.path.join(folder, "bad.toml")
        with open(bad, "w") as f:
            f.write(text.replace('mass = "consistent"', 'mas = "consistent"'))
        line = 1 + text.split("\n").index('mass = "consistent"')
        self.assert_input_error(self.run_partner("--scene", bad, "--check"), f"{bad}:{line}: unknown key 'fem.mas'")
        self.assert_input_error(self.run_partner("--scene", SCENE, "--check", "--set", "fem.time_step=-1.0"),
                                "--set: fem.time_step: -1 [s] is outside the allowed range (0, 1000]")
        self.assert_input_error(self.run_partner("--scene", SCENE, "--check", "--set", 'fem.boundary.contact="rake"'),
                                "fem.boundary.contact: group 'rake' is not in the mesh (its line groups: contact, sides, top)")
        self.assert_input_error(self.run_partner("--scene", SCENE, "--check", "--set", "fem.scheme=leapfrog"),
                                "'leapfrog' is not one of: backward_euler, crank_nicolson, forward_euler")
        self.assert_input_error(self.run_partner("--scene", SCENE, "--check", "--set", "tool.mesh=/nonexistent.msh"),
                                "/nonexistent.msh: cannot open the mesh file")
        self.assert_input_error(self.run_partner("--scene", SCENE, "--endpoint", "tcp://10.1.2.3:5555", "--out", folder),
                                "leaves the machine")

    def test_a_tool_given_by_geometry_needs_a_mesh_file(self):
        scene = "launch/scenes/fem_partner.toml"  # rake_angle, edge_radius, ...: fem_solver meshes it
        self.assert_input_error(self.run_partner("--scene", scene, "--check"), "tool.mesh: the FEniCSx partner reads")
        mesh = os.path.join(support.scratch_folder("fenicsx-mesh-"), "strip.msh")
        support.write_strip_msh(mesh, 1e-4, 2e-5, 4)
        self.assert_input_error(self.run_partner("--scene", scene, "--check", "--mesh", mesh),
                                "fem.boundary.contact: group 'rake' is not in the mesh")

    def test_mesh_defects_are_named(self):
        folder = support.scratch_folder("fenicsx-mesh-")
        mesh = os.path.join(folder, "m.msh")
        support.write_strip_msh(mesh, 1e-4, 2e-5, 4)
        with open(mesh) as f:
            text = f.read()
        flipped = os.path.join(folder, "flipped.msh")
        with open(flipped, "w") as f:  # the last triangle clockwise
            lines = text.split("\n")
            last = lines.index("$EndElements") - 1
            tag, a, b, c = lines[last].split()
            lines[last] = f"{tag} {a} {c} {b}"
            f.write("\n".join(lines))
        self.assert_input_error(self.run_partner("--scene", SCENE, "--check", "--set", f'tool.mesh="{flipped}"'),
                                f"triangle {tag} is clockwise")
        old = os.path.join(folder, "old.msh")
        with open(old, "w") as f:
            f.write(text.replace("4.1 0 8", "2.2 0 8"))
        self.assert_input_error(self.run_partner("--scene", SCENE, "--check", "--set", f'tool.mesh="{old}"'),
                                "MSH version 2.2: only 4.1 is read")


if __name__ == "__main__":
    support.main_skipping_without_fenicsx()
