"""The SPH-FEM thermal link between the two real processes over the real channel (ctest label
contact): sph_solver and fem_solver started by launch/cosim.py on a private ipc endpoint.

Independent answers: the Robin-slab series (two-body test), conservation of the two bodies'
total energy, the initial temperature bounds (maximum principle) for hard windows or their stop
as a numerical failure naming the particle (the error of longer windows against the one-step
window is printed for the log), the load M g a pressed block
puts on a tool placed over the channel, Coulomb's mu N under a tool dragged over it, and the
hold-back load a sticking block's friction carries."""

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "launch"))
from analytic import RobinSlab, contact_temperature, effusivity  # noqa: E402

BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
PAIR = ROOT / "tests" / "contact" / "scenes" / "insulated_pair.toml"
PRESSED_BLOCK = ROOT / "tests" / "contact" / "scenes" / "pressed_block.toml"
BLOCK_DX, BLOCK_BODY_FORCE = 2.5e-6, 4.5e8  # [m], [m/s2] of pressed_block.toml
WC = dict(density=15250.0, specific_heat=292.0, conductivity=88.0)
PATCH = 0.3e-3  # [m] launch/meshes/two_body_graded.geo (and two_body_patch.geo)
TOLERANCE_K = 0.1


def have_gpu() -> bool:
    return shutil.which("nvidia-smi") is not None and subprocess.run(
        ["nvidia-smi", "-L"], capture_output=True).returncode == 0


class CoupledRuns(unittest.TestCase):
    def setUp(self):
        self.scratch = Path(tempfile.mkdtemp(prefix="cosim-contact-"))

    def tearDown(self):
        shutil.rmtree(self.scratch, ignore_errors=True)

    def run_pair(self, scene, name, *settings, fem="cpu", solver="direct", fails=False):
        # The scenes use CG (it runs on both backends); on the CPU the direct solver is faster.
        settings = settings + (f"fem.solver={solver}",)
        out = self.scratch / name
        command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(scene), "--fem", fem,
                   "--backend", "cpu", "--out", str(out)]
        for item in settings:
            command += ["--set", item]
        env = dict(os.environ, COSIM_BIN=str(BIN))
        result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
        if fails:  # sph_solver's numerical failure (exit 4; fem_solver then exits 3 on its abort)
            self.assertIn(result.returncode, (3, 4), result.stderr[-3000:])
            return out
        self.assertEqual(result.returncode, 0, result.stderr[-3000:])
        return out

    @staticmethod
    def rows(path):
        with open(path) as stream:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]

    # --- the paper's two-body test (A2) against the Robin-slab series --------------------------
    def two_body(self, conductance, fem="cpu", solver="direct"):
        out = self.run_pair(ROOT / "launch" / "scenes" / "two_body.toml", f"two_body_{conductance:g}_{fem}",
                            f"contact.conductance={conductance:g}", fem=fem, solver=solver)
        return self.rows(out / "fem" / "probes.csv")

    def check_two_body(self, conductance):
        """Both probes within 0.1 K of the series at every window, from the first (5 us, Fo = 0.001,
        when the front is 10 um deep) on. The graded mesh (1.18 um at the face, 4.1 um at the
        centre) and the FEM step of 1e-7 s make that so: on the 40 x 40 uniform mesh the early
        front's P1 error reached 0.97 K (docs/validation.md)."""
        slab = RobinSlab(PATCH, WC["conductivity"], WC["conductivity"] / (WC["density"] * WC["specific_heat"]),
                         conductance, 20.0, 1000.0)
        fo_late = 0.1  # reported apart: the late error (the front has passed the interior node)
        t_late = fo_late * PATCH**2 / slab.alpha
        worst = {"interface": (0.0, 0.0), "interior": (0.0, 0.0)}
        worst_late = {"interface": 0.0, "interior": 0.0}
        rows = self.two_body(conductance)
        self.assertAlmostEqual(rows[1]["time [s]"], 5e-6, delta=1e-12)  # a row every window
        for row in rows[1:]:
            t = row["time [s]"]
            for probe, depth in (("interface", 0.0), ("interior", PATCH / 2)):
                error = abs(row[f"{probe} [K]"] - slab.temperature(depth, t))
                if error > worst[probe][0]:
                    worst[probe] = (error, t)
                if t >= t_late:
                    worst_late[probe] = max(worst_late[probe], error)
        print(f"two_body hc = {conductance:g} (Bi = {slab.biot:.4g}): largest |T - series| over every window "
              f"(Fo in [{rows[1]['time [s]'] * slab.alpha / PATCH**2:.4f}, "
              f"{rows[-1]['time [s]'] * slab.alpha / PATCH**2:.3f}]): interface {worst['interface'][0]:.4f} K "
              f"at {worst['interface'][1]:.2e} s, interior {worst['interior'][0]:.4f} K at "
              f"{worst['interior'][1]:.2e} s; from Fo = {fo_late}: interface {worst_late['interface']:.4f} K, "
              f"interior {worst_late['interior']:.4f} K")
        for probe in worst:
            self.assertLess(worst[probe][0], TOLERANCE_K, f"{probe} node at hc = {conductance:g}")
        return rows

    def test_two_body_hc_1e6(self):
        self.check_two_body(1e6)

    def test_two_body_hc_1e7(self):
        self.check_two_body(1e7)

    def test_two_body_hc_1e8(self):
        self.check_two_body(1e8)

    def test_two_body_gpu_fem_against_cpu_fem(self):
        if not have_gpu():
            self.skipTest("no GPU")
        cpu, gpu = self.two_body(1e7, "cpu", "cg"), self.two_body(1e7, "gpu", "cg")
        self.assertEqual(len(cpu), len(gpu))
        worst = max(abs(a[f"{p} [K]"] - b[f"{p} [K]"]) for a, b in zip(cpu, gpu) for p in ("interface", "interior"))
        print(f"two_body hc = 1e7: largest |T_gpu - T_cpu| = {worst:.3e} K")
        self.assertLess(worst, 1e-6)

    # --- perfect contact: the effusivity formula while both bodies are semi-infinite -------------
    def test_perfect_contact(self):
        out = self.run_pair(ROOT / "launch" / "scenes" / "perfect_contact.toml", "perfect_contact")
        e_ti, e_wc = effusivity(6.8, 4430.0, 526.0), effusivity(**{k: WC[k] for k in ("conductivity", "density", "specific_heat")})
        expected = contact_temperature(e_ti, 1000.0, e_wc, 300.0)
        probes = self.rows(out / "fem" / "probes.csv")
        windows = self.rows(out / "sph" / "windows.csv")
        # Far ends untouched: within 0.1 % of the initial difference (700 K) of their start.
        self.assertLess(max(abs(p["far_end [K]"] - 300.0) for p in probes), 0.7)
        self.assertGreater(min(w["workpiece_temperature_max [K]"] for w in windows), 1000.0 - 0.7)
        compared = [p for p in probes if p["time [s]"] >= 1e-5]  # from ten of the FEM's face cells' times
        worst = max(abs(p["interface [K]"] - expected) for p in compared)
        print(f"perfect contact: expected {expected:.4f} K; interface node {compared[0]['interface [K]']:.4f} K at "
              f"{compared[0]['time [s]']:.2e} s, {compared[-1]['interface [K]']:.4f} K at "
              f"{compared[-1]['time [s]']:.2e} s; largest difference {worst:.4f} K = {100 * worst / expected:.3f} %")
        self.assertLess(worst, 0.01 * expected)

    # --- energy: two insulated bodies keep their total ------------------------------------------
    def total_energy(self, out):
        """Total internal energy [J/m] (T_ref = 0 K) at the start, and its change."""
        summary = json.loads((out / "sph" / "summary.json").read_text())
        e = summary["energy"]
        particles = summary["particles"]
        dx = 2.5e-6
        workpiece = particles * 4430.0 * dx * dx * 526.0 * 1000.0
        tool = WC["density"] * WC["specific_heat"] * PATCH**2 * 300.0
        return workpiece + tool, e

    def test_energy_of_two_insulated_bodies(self):
        out = self.run_pair(PAIR, "energy")
        total, e = self.total_energy(out)
        relative = abs(e["total_change_J_per_m"]) / total
        print(f"energy: heat exchanged {e['heat_into_tool_J_per_m']:.6g} J/m, total change "
              f"{e['total_change_J_per_m']:.3e} J/m = {relative:.2e} of {total:.6g} J/m; the particles "
              f"lost {-e['workpiece_thermal_change_J_per_m']:.12g}, the tool gained "
              f"{e['tool_internal_change_J_per_m']:.12g} J/m")
        self.assertGreater(e["heat_into_tool_J_per_m"], 1.0)  # heat did flow
        self.assertLess(relative, 1e-10)
        self.assertLess(abs(e["book_difference_J_per_m"]), 1e-10 * total)
        self.assertLess(abs(e["tool_internal_change_J_per_m"] - e["heat_into_tool_J_per_m"]), 1e-10 * total)
        # Without the return of the tool's unbooked share, the staggered books differ by
        # sum H (T^{n+1} - T^n) dt (docs/coupling.md): shown for the log, and it must be there.
        out = self.run_pair(PAIR, "energy_unbalanced", "coupling.conservative=false")
        _, u = self.total_energy(out)
        print(f"energy without the return: particles lost {-u['workpiece_thermal_change_J_per_m']:.9g}, the "
              f"tool gained {u['tool_internal_change_J_per_m']:.9g} J/m: total change "
              f"{u['total_change_J_per_m']:.3e} J/m ({u['total_change_J_per_m'] / u['heat_into_tool_J_per_m']:.2%} "
              f"of the heat exchanged)")
        self.assertGreater(abs(u["total_change_J_per_m"]), 1e-6 * u["heat_into_tool_J_per_m"])
        self.assertAlmostEqual(u["book_difference_J_per_m"], -u["total_change_J_per_m"],
                               delta=1e-10 * total)

    # --- mechanics between the processes: the tool placed and moved over the channel -----------
    def block_forces(self, name, *settings):
        """The window-averaged forces on the tool (sph's forces.csv) over the load M g [N/m]."""
        out = self.run_pair(PRESSED_BLOCK, name, *settings)
        particles = json.loads((out / "sph" / "summary.json").read_text())["particles"]
        load = particles * 4430.0 * BLOCK_DX**2 * BLOCK_BODY_FORCE  # M g per unit depth
        return self.rows(out / "sph" / "forces.csv"), load

    def test_pressed_block_reaction_equals_the_load(self):
        # The tool's place reaches sph_solver in fem_solver's InterfaceDefinition; the block,
        # pushed into it by a body force, rings on the contact (artificial viscosity damps it):
        # the reaction averaged over the second half of the run, and each of the last ten
        # windows, equal the load M g (momentum balance: the block ends at rest on the tool).
        rows, load = self.block_forces("pressed_block")
        late = rows[len(rows) // 2:]
        mean = sum(r["passive_force [N/m]"] for r in late) / len(late)
        last = [r["passive_force [N/m]"] / load for r in rows[-10:]]
        sideways = max(abs(r["force_on_tool_x [N/m]"]) for r in rows)
        print(f"pressed block: load M g = {load:.6g} N/m; reaction on the tool over the second half "
              f"{mean:.6g} N/m ({mean / load - 1:+.3%}); last ten windows {min(last):.4f} .. "
              f"{max(last):.4f} of the load; largest sideways force {sideways:.3e} N/m")
        self.assertLess(abs(mean / load - 1), 0.02)
        for value in last:
            self.assertLess(abs(value - 1), 0.02)
        self.assertLess(sideways, 1e-6 * load)

    def test_block_under_a_dragged_tool_slides_with_mu_n(self):
        # The tool moves along +x at 200 m/s (its velocity over the channel) over the pressed
        # block, which starts at rest: the block slips under it the whole run (it would reach
        # the tool's speed only after v / (mu g) = 1.5 us), so the friction on the tool is mu N,
        # against its motion, in every window; the normal force averaged over the run is M g.
        mu = 0.3
        rows, load = self.block_forces("dragged_block", "tool.velocity=[200.0, 0.0]",
                                       "tool.initial_position=[-2.7e-4, 0.0]", "sph.time.end=1.2e-6")
        ratios = [r["cutting_force [N/m]"] / r["passive_force [N/m]"] for r in rows]
        normal = sum(r["passive_force [N/m]"] for r in rows) / len(rows)
        print(f"dragged block: friction / normal force in every window {min(ratios):.12f} .. "
              f"{max(ratios):.12f} (mu = {mu}); normal force over the run {normal:.6g} N/m = "
              f"{normal / load:.5f} of the load M g")
        for ratio in ratios:
            self.assertAlmostEqual(ratio, mu, delta=0.02 * mu)
        self.assertLess(abs(normal / load - 1), 0.02)

    def test_the_contact_place_is_the_solvers_choice(self):
        # Where the SPH step evaluates the contact is not a scene key: the solver takes the
        # position loop below 50,000 particles and the side stream beside its force loop from
        # there up (the same loads either way: SphContactPasses in contact_sph_tests), and its
        # log names the place. The key that once chose it is refused, naming it.
        settings = ("tool.velocity=[200.0, 0.0]", "tool.initial_position=[-2.7e-4, 0.0]",
                    "sph.time.end=4e-7")
        out = self.run_pair(PRESSED_BLOCK, "contact_place", *settings)
        logs = "".join(path.read_text() for path in out.rglob("*.log"))
        self.assertIn("contact pass: in the position loop (", logs)
        self.assertIn("< 50000)", logs)
        command = [str(BIN / "sph_solver"), "--scene", str(PRESSED_BLOCK), "--check",
                   "--endpoint", "tcp://127.0.0.1:5599",
                   "--set", 'coupling.contact_pass="in_position_loop"']
        result = subprocess.run(command, capture_output=True, text=True, timeout=60)
        self.assertEqual(result.returncode, 2, result.stdout + result.stderr)
        self.assertIn("contact_pass", result.stderr + result.stdout)

    def test_a_ringing_tool_is_stopped_as_a_numerical_failure(self):
        # Sub-cycling (one FEM step a window of 5 us) with the scene's Crank-Nicolson at hc = 1e8
        # rings: the tool went to 1766 K between bodies at 20 and 1000 K and the run exited 0.
        # The tool partner's maximum-principle guard now stops it at the first window: exit 4,
        # naming the node and the bounds, the tool's last good state written.
        out = self.scratch / "ringing"
        command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(ROOT / "launch" / "scenes" / "two_body.toml"),
                   "--fem", "cpu", "--backend", "cpu", "--out", str(out), "--set", 'coupling.scheme="subcycling"',
                   "--set", "contact.conductance=1e8", "--set", "fem.time_step=5e-6", "--set", 'fem.solver="direct"']
        result = subprocess.run(command, capture_output=True, text=True, timeout=120,
                                env=dict(os.environ, COSIM_BIN=str(BIN)))
        self.assertEqual(result.returncode, 4, result.stderr[-2000:])
        self.assertIn("after window 0", result.stderr)
        self.assertIn("maximum principle", result.stderr)
        self.assertTrue((out / "fem" / "tool_last_good.vtu").exists())
        # The same case with backward Euler stays within the range and completes.
        good = self.run_pair(ROOT / "launch" / "scenes" / "two_body.toml", "backward_euler",
                             'coupling.scheme="subcycling"', "contact.conductance=1e8",
                             "fem.time_step=5e-6", 'fem.scheme="backward_euler"', 'fem.mass="lumped"',
                             "sph.time.end=2e-4")
        self.assertTrue((good / "fem" / "summary.json").exists())

    @staticmethod
    def rows_of_text(text):
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(text.splitlines())]

    def test_block_under_a_moving_tool_sticks_below_mu_n(self):
        # The tool moves along +x at 1 m/s; a body force of 0.3 mu g along -x holds the block back.
        # Below the limit the block sticks and goes with the tool: once the start has rung down,
        # the friction carries the hold-back load M a (force balance), at 0.3 of mu N.
        mu, hold_back = 0.3, 0.3 * 0.3 * BLOCK_BODY_FORCE
        rows, load = self.block_forces("sticking_block", "tool.velocity=[1.0, 0.0]",
                                       f"sph.mechanics.body_force=[{-hold_back:.17g}, {BLOCK_BODY_FORCE:.17g}]")
        drag = load * hold_back / BLOCK_BODY_FORCE  # M a
        late = rows[len(rows) // 2:]
        friction = sum(r["cutting_force [N/m]"] for r in late) / len(late)
        ratios = [r["cutting_force [N/m]"] / r["passive_force [N/m]"] for r in rows]
        print(f"sticking block: hold-back M a = {drag:.6g} N/m; friction over the second half "
              f"{friction:.6g} N/m ({friction / drag - 1:+.3%}); friction / normal force "
              f"{min(ratios):.4f} .. {max(ratios):.4f} (mu = {mu}: never at the limit)")
        self.assertLess(abs(friction / drag - 1), 0.02)
        self.assertLess(max(ratios), 0.99 * mu)

    def test_heat_across_the_contact_needs_a_workpiece_temperature(self):
        # The pressed block without [sph.heat_conduction]: with a partner the run exchanges heat,
        # with a rigid tool its contact names a conductance: both refused at the door (exit 2).
        text = PRESSED_BLOCK.read_text()
        self.assertIn("[sph.heat_conduction]\n", text)
        scene = self.scratch / "no_temperature.toml"
        scene.write_text(text.replace("[sph.heat_conduction]\n", ""))
        for mode, extra, cause in (("partner", ["--endpoint", f"ipc://{self.scratch}/x.sock"],
                                    "a coupled run exchanges heat"),
                                   ("rigid tool", ["--rigid-tool"], "the contact conducts heat")):
            result = subprocess.run([str(BIN / "sph_solver"), "--scene", str(scene), "--check", *extra],
                                    capture_output=True, text=True, timeout=60, cwd=ROOT)
            self.assertEqual(result.returncode, 2, f"{mode}: {result.stderr[-2000:]}")
            self.assertIn(f"sph.heat_conduction: {cause}: the workpiece needs a temperature",
                          result.stderr, mode)

    # --- hard cases: hc = 1e8 with long windows, all three schemes -------------------------------
    def bounded(self, out, label):
        windows = self.rows(out / "sph" / "windows.csv")
        lo = min(min(w["tool_boundary_temperature_min [K]"], w["workpiece_temperature_min [K]"]) for w in windows)
        hi = max(max(w["tool_boundary_temperature_max [K]"], w["workpiece_temperature_max [K]"]) for w in windows)
        probes = self.rows(out / "fem" / "probes.csv")
        lo = min([lo] + [p["interior [K]"] for p in probes])
        hi = max([hi] + [p["peak_tool_temperature [K]"] for p in probes])
        self.assertGreaterEqual(lo, 300.0 - 1e-9, label)
        self.assertLessEqual(hi, 1000.0 + 1e-9, label)
        return probes[-1]["interface [K]"], probes[-1]["interior [K]"], lo, hi

    def test_hard_windows_and_schemes(self):
        # x = hc dt / (rho cp dx) = 6.4 per SPH step: the explicit bound is broken 6.4x per step,
        # and 6,400x over a window of 1000 steps. Each case runs within the initial temperatures
        # or is stopped as a numerical failure naming the step and the particle (docs/stability.md:
        # the heat the conservative scheme gives back stays within the range, but at windows of
        # 100 steps the corner particle's stiff contact with the conduction added to it, not a
        # convex combination, throws it past the tool's temperature in the window's second step).
        results = {}
        stopped = {("serial_explicit", 100): "step 102 (t = 5.1e-05 s): particle id 600",
                   ("parallel_explicit", 100): "step 202 (t = 0.000101 s): particle id 600"}
        cases = [("serial_explicit", 1), ("serial_explicit", 10), ("serial_explicit", 100),
                 ("serial_explicit", 1000), ("parallel_explicit", 10), ("parallel_explicit", 100),
                 ("subcycling", 10), ("subcycling", 1000)]
        for scheme, steps in cases:
            settings = [f"coupling.scheme={scheme}", f"coupling.window_steps={steps}"]
            if scheme == "subcycling":
                settings.append(f"fem.time_step={steps * 5e-7:.17g}")
            failure = stopped.get((scheme, steps))
            out = self.run_pair(PAIR, f"{scheme}_{steps}", *settings, fails=failure is not None)
            if failure is not None:
                summary = json.loads((out / "sph" / "summary.json").read_text())
                self.assertEqual(summary["status"], "numerical_failure", f"{scheme} {steps}")
                self.assertIn(failure, summary["reason"])
                self.assertIn("is outside the range", summary["reason"])
                self.assertTrue((out / "sph" / "particles_last_good.vtu").exists())
                print(f"hc = 1e8, {scheme:17s} window {steps:4d} steps: stopped: {summary['reason'][:160]}")
                continue
            results[(scheme, steps)] = self.bounded(out, f"{scheme} window {steps}")
            total, e = self.total_energy(out)
            self.assertLess(abs(e["total_change_J_per_m"]) / total, 1e-10, f"{scheme} {steps}")
        reference = results[("serial_explicit", 1)]
        for (scheme, steps), (interface, interior, lo, hi) in results.items():
            print(f"hc = 1e8, {scheme:17s} window {steps:4d} steps: interface {interface:.4f} K "
                  f"(vs one-step window {interface - reference[0]:+.4f} K), interior {interior:.4f} K "
                  f"({interior - reference[1]:+.4f} K), bounds [{lo:.3f}, {hi:.3f}] K")


if __name__ == "__main__":
    unittest.main(verbosity=2)
