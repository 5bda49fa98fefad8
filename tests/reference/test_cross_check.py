"""Cross-check of the FEM sides (ctest label reference): the two-body scene run with the FEM side
as `cpu` (fem_solver, CG), `gpu` (where there is one), `reference` (fem_solver as the reference
solver: CPU, consistent capacity, direct Cholesky) and `fenicsx` (the FEniCSx partner), each
against the real sph_solver over the real channel, started by launch/cosim.py.

Tolerances, and why:
- the same time scheme on the same mesh (Crank-Nicolson or backward Euler, consistent capacity):
  the sides solve the same linear systems, by CG to a relative residual of 1e-12 or by a direct
  factorisation, so they agree to the solver's tolerance times the condition of the system, far
  below 1e-6 K; the issue's 1e-6 K is asserted at every window and both probes;
- backward Euler against Crank-Nicolson: they differ by the time discretisation error, mostly
  backward Euler's (first order; Crank-Nicolson's is second order and, at this step, far
  smaller). Its size is estimated independently by Richardson from backward Euler at dt and
  dt/2: e(dt) ~= 2 |T(dt) - T(dt/2)|. Asserted: |T_BE - T_CN| <= 1.25 e(dt) + 1e-6 K (the 25%
  allows for the higher-order terms of the estimate), and the difference is not negligible
  (> e(dt) / 10: right after the step change at t = 0 backward Euler is not yet in its asymptotic
  range, where the estimate runs about 3x high; a scheme that was not applied gives ~1e-8 K).
The table of largest differences is printed (docs/validation.md holds a copy); with
COSIM_CROSS_CHECK_TABLE=FILE it is also written to FILE."""

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
import fenicsx_support as support  # noqa: E402  (standard library only)

ROOT, BIN = support.ROOT, support.BIN
SCENE = ROOT / "launch" / "scenes" / "two_body.toml"
PROBES = ("interface", "interior")
SAME_SCHEME_K = 1e-6
CONDUCTANCES = (1e6, 1e8)
BACKWARD_EULER = ("fem.scheme=backward_euler",)  # the reference follows the scene's implicit scheme
TABLE: list[str] = []


def have_gpu() -> bool:
    return shutil.which("nvidia-smi") is not None and subprocess.run(
        ["nvidia-smi", "-L"], capture_output=True).returncode == 0


def have_fenicsx() -> bool:
    return support.PARTNER.exists() and support.have_fenicsx() is None


class CrossCheck(unittest.TestCase):
    runs: dict = {}
    scratch: Path

    @classmethod
    def setUpClass(cls):
        cls.scratch = Path(tempfile.mkdtemp(prefix="cosim-cross-check-"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.scratch, ignore_errors=True)

    def probes(self, fem: str, conductance: float, *settings: str) -> list[dict]:
        """Probe rows of one coupled run (cached: several checks share a run)."""
        key = (fem, conductance) + settings
        if key not in self.runs:
            out = self.scratch / "_".join([fem, f"{conductance:g}"] + [s.replace("=", "-") for s in settings])
            command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(SCENE), "--fem", fem,
                       "--backend", "cpu", "--out", str(out), "--set", f"contact.conductance={conductance:g}"]
            for item in settings:
                command += ["--set", item]
            result = subprocess.run(command, capture_output=True, text=True, timeout=600,
                                    env=dict(os.environ, COSIM_BIN=str(BIN)))
            self.assertEqual(result.returncode, 0, f"{' '.join(command)}\n{result.stderr[-3000:]}")
            with open(out / "fem" / "probes.csv") as stream:
                self.runs[key] = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]
        return self.runs[key]

    def largest_difference(self, a: list[dict], b: list[dict]) -> dict:
        self.assertEqual(len(a), len(b), "the two runs wrote different numbers of probe rows")
        worst = {}
        for row_a, row_b in zip(a, b):
            self.assertAlmostEqual(row_a["time [s]"], row_b["time [s]"], delta=1e-12)
            for probe in PROBES:
                difference = abs(row_a[f"{probe} [K]"] - row_b[f"{probe} [K]"])
                worst[probe] = max(worst.get(probe, 0.0), difference)
        return worst

    def record(self, what: str, conductance: float, worst: dict, bound: dict) -> None:
        line = (f"| {what} | {conductance:g} | {worst['interface']:.3g} (<= {bound['interface']:.3g}) | "
                f"{worst['interior']:.3g} (<= {bound['interior']:.3g}) |")
        TABLE.append(line)
        print(line, flush=True)

    def same_scheme(self, fem: str, scheme: str):
        settings = () if scheme == "crank_nicolson" else BACKWARD_EULER
        for conductance in CONDUCTANCES:
            with self.subTest(fem=fem, scheme=scheme, conductance=conductance):
                worst = self.largest_difference(self.probes(fem, conductance, *settings),
                                                self.probes("reference", conductance, *settings))
                self.record(f"{fem} - reference, {scheme}", conductance, worst,
                            dict.fromkeys(PROBES, SAME_SCHEME_K))
                for probe in PROBES:
                    self.assertLessEqual(worst[probe], SAME_SCHEME_K, f"{fem} vs reference at the {probe} probe")

    def test_cpu_against_reference(self):
        self.same_scheme("cpu", "crank_nicolson")

    def test_gpu_against_reference(self):
        if not have_gpu():
            self.skipTest("no GPU on this machine")
        self.same_scheme("gpu", "crank_nicolson")

    def test_fenicsx_against_reference(self):
        if not have_fenicsx():
            self.skipTest("the FEniCSx partner or /usr/bin/python3's dolfinx is missing "
                          "(tools/install-deps tools/debian-packages-fenicsx.txt)")
        self.same_scheme("fenicsx", "crank_nicolson")
        self.same_scheme("fenicsx", "backward_euler")

    def test_backward_euler_against_crank_nicolson_within_the_time_error(self):
        be = BACKWARD_EULER
        half = ("fem.time_step=2.5e-7",)  # the window stays 10 SPH steps: 20 FEM steps
        for conductance in CONDUCTANCES:
            with self.subTest(conductance=conductance):
                coarse = self.probes("reference", conductance, *be)
                fine = self.probes("reference", conductance, *(be + half))
                # fine has the same rows (one per window): the window's end is the same time.
                estimate = {p: 2 * v for p, v in self.largest_difference(coarse, fine).items()}
                worst = self.largest_difference(coarse, self.probes("reference", conductance))
                bound = {p: 1.25 * estimate[p] + SAME_SCHEME_K for p in PROBES}
                self.record("reference: backward Euler - Crank-Nicolson", conductance, worst, bound)
                for probe in PROBES:
                    self.assertLessEqual(worst[probe], bound[probe], probe)
                    self.assertGreater(worst[probe], 0.1 * estimate[probe], probe)


class ChoosingTheReference(unittest.TestCase):
    """The reference side is chosen by the launcher (--fem reference) or by the scene (fem.side)."""

    def launch(self, *arguments: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, str(ROOT / "launch" / "cosim.py"), str(SCENE), "--backend", "cpu",
                               *arguments], capture_output=True, text=True, timeout=300,
                              env=dict(os.environ, COSIM_BIN=str(BIN)))

    def test_the_scene_chooses_the_reference(self):
        with tempfile.TemporaryDirectory() as out:
            result = self.launch("--out", out, "--set", "fem.side=reference", "--set", "sph.time.end=5e-5")
            self.assertEqual(result.returncode, 0, result.stderr[-2000:])
            summary = json.loads((Path(out) / "fem" / "summary.json").read_text())
            self.assertEqual((summary["side"], summary["backend"], summary["mass"], summary["solver"]),
                             ("reference", "cpu", "consistent", "direct"))
            self.assertEqual(summary["scheme"], "crank_nicolson")

    def test_a_bad_side_is_refused_at_the_door(self):
        result = self.launch("--check", "--set", "fem.side=abaqus")
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("fem.side", result.stderr)
        result = self.launch("--check", "--set", "fem.reference.scheme=forward_euler")
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("scheme", result.stderr)

    def test_the_reference_runs_on_the_cpu_only(self):
        result = subprocess.run([str(BIN / "fem_solver"), "--scene", str(SCENE), "--reference", "--backend", "cuda",
                                 "--check"], capture_output=True, text=True, timeout=60)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("runs on the CPU", result.stdout + result.stderr)
        result = subprocess.run([str(BIN / "fem_solver"), "--scene", str(SCENE), "--set", "fem.side=reference",
                                 "--backend", "cuda", "--check"], capture_output=True, text=True, timeout=60)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("runs on the CPU", result.stdout + result.stderr)


def main() -> int:
    TABLE.extend(["| FEM sides compared | hc [W/(m2 K)] | largest difference at the interface node "
                  "(allowed) [K] | at the interior node (allowed) [K] |", "|---|---|---|---|"])
    result = unittest.main(exit=False, verbosity=2).result
    print("\n".join(TABLE))
    if os.environ.get("COSIM_CROSS_CHECK_TABLE"):
        Path(os.environ["COSIM_CROSS_CHECK_TABLE"]).write_text("\n".join(TABLE) + "\n")
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
