"""The scene hash of the FEniCSx partner (Python) against its definition worked by hand (canonical
text of a small scene, FNV-1a test vectors) and against the C++ one (fem_solver
--print-scene-hash) for every shipped scene, with and without --set overrides."""

import glob
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import fenicsx_support as support  # noqa: E402

sys.path.insert(0, str(support.ROOT / "fem_fenicsx"))
from cosim_fenicsx.errors import InputError  # noqa: E402
from cosim_fenicsx.scene import Scene, fnv1a64  # noqa: E402

OVERRIDES = [[], ["fem.time_step=2.5e-7"], ["coupling.channel.receive_deadline=7.5", "extra.new_table.word=plain"]]


def write(text: str) -> str:
    path = os.path.join(support.scratch_folder("fenicsx-hash-"), "scene.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


RULES_SCENE = ('name = "s"\nb = true\n[z]\nint = 3\nfloat = 0.1\nwhole = 2.0\n'
               'text = "a\\"b\\\\c\\nd"\nlist = [1, [2.5, "x"], []]\n[empty]\n'
               '[[sph.body]]\nshape = "r"\n[[sph.body]]\n[sph.body.inner]\nk = -1\n')


class CanonicalText(unittest.TestCase):
    def test_fnv1a_test_vectors(self):  # from the FNV reference (isthe.com/chongo/tech/comp/fnv)
        self.assertEqual(fnv1a64(b""), 0xCBF29CE484222325)
        self.assertEqual(fnv1a64(b"a"), 0xAF63DC4C8601EC8C)
        self.assertEqual(fnv1a64(b"foobar"), 0x85944171F73967E8)

    def test_rules_worked_by_hand(self):
        scene = write(RULES_SCENE)
        expected = ('b=true\nempty={}\nname="s"\nsph.body[0].shape="r"\nsph.body[1].inner.k=-1\n'
                    'z.float=0.10000000000000001\nz.int=3\nz.list=[1,[2.5,"x"],[]]\n'
                    'z.text="a\\"b\\\\c\\nd"\nz.whole=2\n')
        text = Scene(scene).canonical_text()
        self.assertEqual(text, expected)
        self.assertEqual(Scene(scene).canonical_hash(), fnv1a64(expected.encode()))

    def test_overrides(self):
        scene = write('[fem]\ntime_step = 1e-7\n[[fem.probe]]\nname = "p"\n')
        text = Scene(scene, ["fem.time_step=2e-7", "fem.scheme=backward_euler", "a.b.c=[1, 2]",
                             'fem.label="two words"', "x=1 2"]).canonical_text()
        self.assertEqual(text, 'a.b.c=[1,2]\nfem.label="two words"\nfem.probe[0].name="p"\n'
                               'fem.scheme="backward_euler"\nfem.time_step=1.9999999999999999e-07\nx="1 2"\n')
        for bad, words in (("fem.time_step.x=1", "'time_step' is not a table"), ("=3", "expected key=value"),
                           ("fem..x=1", "empty key component"), ("fem.probe.x=1", "'probe' is not a table")):
            with self.subTest(bad=bad), self.assertRaises(InputError) as caught:
                Scene(scene, [bad])
            self.assertIn(words, str(caught.exception))

    def test_dates_and_mixed_arrays_are_errors(self):
        for text in ("when = 1979-05-27T07:32:00Z\n", "mixed = [1, {a = 2}]\n"):
            with self.subTest(text=text), self.assertRaises(InputError):
                Scene(write(text)).canonical_text()


def cpp_hash_missing() -> str | None:
    """None when fem_solver prints its scene hash, else why not."""
    probe = subprocess.run([str(support.FEM_SOLVER), "--scene", str(support.ROOT / "launch/scenes/two_body.toml"),
                            "--print-scene-hash"], capture_output=True, text=True)
    if probe.returncode == 0:
        return None
    return f"fem_solver has no --print-scene-hash yet (the C++ canonical form is not merged): {probe.stderr.strip()[:200]}"


class SameAsCpp(unittest.TestCase):
    def test_every_shipped_scene(self):
        missing = cpp_hash_missing()
        if missing:
            self.skipTest(missing)
        scenes = sorted(glob.glob(str(support.ROOT / "launch/scenes/*.toml")))
        self.assertGreater(len(scenes), 3)
        scenes.append(write(RULES_SCENE))  # escapes, nested and empty arrays, empty tables
        for scene in scenes:
            cutting = "[cutting]" in open(scene).read()
            for sets in OVERRIDES:
                if cutting and any(s.startswith("extra.") for s in sets):
                    continue  # sph_solver writes the scene as run only for a valid one
                with self.subTest(scene=os.path.basename(scene), sets=sets):
                    args = [a for s in sets for a in ("--set", s)]
                    cpp = subprocess.run([str(support.FEM_SOLVER), "--scene", scene, "--print-scene-hash", *args],
                                         capture_output=True, text=True)
                    if cutting and any(s.startswith("fem.time_step=") for s in sets):
                        # A derived key set otherwise: refused (exit 2), naming it.
                        self.assertEqual(cpp.returncode, 2, cpp.stderr)
                        self.assertIn("fem.time_step", cpp.stderr)
                        continue
                    self.assertEqual(cpp.returncode, 0, cpp.stderr)
                    if cutting:
                        # The C++ solvers hash a cutting scene with its derived keys; the FEniCSx
                        # partner reads the scene as run (sph_solver --write-scene): the same hash.
                        with tempfile.TemporaryDirectory() as folder:
                            written = os.path.join(folder, "scene.toml")
                            subprocess.run([str(support.BIN / "sph_solver"), "--scene", scene, "--check",
                                            "--write-scene", written, "--rigid-tool", *args],
                                           capture_output=True, text=True, check=True)
                            self.assertEqual(Scene(written).canonical_hash(), int(cpp.stdout.split()[-1], 16))
                    else:
                        self.assertEqual(Scene(scene, sets).canonical_hash(), int(cpp.stdout.split()[-1], 16))


if __name__ == "__main__":
    if sys.argv[1:] == ["SameAsCpp"] and cpp_hash_missing():  # a ctest skip, not a silent pass
        print(f"SKIPPED: {cpp_hash_missing()}")
        sys.exit(support.SKIP_EXIT_CODE)
    unittest.main(verbosity=2)
