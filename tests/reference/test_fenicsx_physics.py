"""The FEniCSx partner's physics against independent answers, no SPH needed: a WC slab with one
Robin face (a workpiece written on pyzmq holds it at hc to 1000 K), other faces insulated, against
the analytic series of launch/analytic.py (lambda tan lambda = Bi) at two resolutions (the error
must fall as h^2 + dt^2), and the energy balance (heat into the tool summed = change of
int rho cp T, to 1e-10 relative)."""

import math
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import fenicsx_support as support  # noqa: E402

RobinSlab = support.load_launch_module("analytic").RobinSlab

THICKNESS = 3e-4  # [m]
DENSITY, SPECIFIC_HEAT, CONDUCTIVITY = 15250.0, 292.0, 88.0  # WC
INITIAL, AMBIENT, HC = 20.0, 1000.0, 1e6  # [K], [K], [W/(m2 K)]: Bi = 3.4
END = 1.5e-3  # [s]: Fo = 0.33
WINDOW = 5e-5  # [s]

SCENE = """name = "robin_slab"
[tool]
mesh = "{mesh}"
initial_temperature = {initial}
[tool.material]
density = {density}
specific_heat = {specific_heat}
conductivity = {conductivity}
[fem]
scheme = "{scheme}"
mass = "{mass}"
time_step = {time_step}
[fem.boundary]
contact = "contact"
dirichlet = "{dirichlet}"
{boundary_extra}
[[fem.probe]]
name = "interface"
position = [{middle}, 0.0]
[[fem.probe]]
name = "interior"
position = [{middle}, {half}]
[coupling.channel]
endpoint = "{endpoint}"
"""


def run_slab(cells: int, time_step: float, scheme: str = "crank_nicolson", mass: str = "consistent",
             dirichlet: str = "", boundary_extra: str = "", contact_conductance: float = HC, window: float = WINDOW,
             end: float = END):
    """(windows' results, probes.csv rows) of one run of the slab."""
    folder = support.scratch_folder("fenicsx-robin-")
    mesh, scene = os.path.join(folder, "slab.msh"), os.path.join(folder, "slab.toml")
    width = 2 * THICKNESS / cells
    support.write_strip_msh(mesh, THICKNESS, width, cells)
    endpoint = f"ipc://{folder}/channel.sock"
    with open(scene, "w") as f:
        f.write(SCENE.format(mesh=mesh, initial=INITIAL, density=DENSITY, specific_heat=SPECIFIC_HEAT,
                             conductivity=CONDUCTIVITY, scheme=scheme, mass=mass, time_step=time_step,
                             middle=width / 2, half=THICKNESS / 2, endpoint=endpoint, dirichlet=dirichlet,
                             boundary_extra=boundary_extra))
    out = os.path.join(folder, "out")
    partner = subprocess.Popen([str(support.PARTNER), "--scene", scene, "--out", out], stderr=subprocess.PIPE,
                               text=True)
    try:
        workpiece = support.RobinWorkpiece(endpoint, support.scene_hash(scene), contact_conductance, AMBIENT)
        results = workpiece.run(round(end / window), window)
    finally:
        _, errors = partner.communicate(timeout=60)
    if partner.returncode != 0:
        raise AssertionError(f"fenicsx_partner exit {partner.returncode}: {errors}")
    with open(os.path.join(out, "probes.csv")) as f:
        header = f.readline().strip().split(",")
        rows = [dict(zip(header, map(float, line.split(",")))) for line in f]
    return results, rows


class RobinSlabTest(unittest.TestCase):
    slab = RobinSlab(THICKNESS, CONDUCTIVITY, CONDUCTIVITY / (DENSITY * SPECIFIC_HEAT), HC, INITIAL, AMBIENT)

    def errors(self, rows):
        """Largest |T - T_exact| [K] at the two probes after the first tenth of the run."""
        worst = 0.0
        for row in rows:
            if row["time [s]"] < 0.1 * END:
                continue
            for name, depth in (("interface [K]", 0.0), ("interior [K]", THICKNESS / 2)):
                worst = max(worst, abs(row[name] - self.slab.temperature(depth, row["time [s]"])))
        return worst

    def test_crank_nicolson_converges_to_the_series(self):
        # h and dt halved together: CN and P1 are both second order, the error must fall ~4x.
        _, coarse = run_slab(10, 1e-5)
        _, fine = run_slab(20, 5e-6)
        e_coarse, e_fine = self.errors(coarse), self.errors(fine)
        print(f"Robin slab, CN: max error {e_coarse:.4g} K (10 cells, dt 10 us), {e_fine:.4g} K (20 cells, 5 us), "
              f"order {math.log2(e_coarse / e_fine):.3f}")
        self.assertGreater(math.log2(e_coarse / e_fine), 1.8)  # second order, with margin for pre-asymptotics
        self.assertLess(e_fine, 0.01 * (AMBIENT - INITIAL))

    def test_convection_face_is_the_same_robin_face(self):
        # The face held by [[fem.boundary.convection]] (a dolfinx ds form on facet tags) instead
        # of the workpiece's contact terms: the same P1 boundary matrix, so the same temperatures.
        convection = ('[[fem.boundary.convection]]\ngroups = "contact"\n'
                      f"coefficient = {HC}\nambient_temperature = {AMBIENT}\n")
        _, by_contact = run_slab(10, 1e-5)
        _, by_convection = run_slab(10, 1e-5, boundary_extra=convection, contact_conductance=0.0)
        for a, b in zip(by_contact, by_convection):
            for name in ("interface [K]", "interior [K]"):
                self.assertAlmostEqual(a[name], b[name], delta=1e-8)
        self.assertLess(self.errors(by_convection), 2.1)  # the 10-cell error of the contact run

    def test_dirichlet_top_steady_profile(self):
        # Top face held at 300 K, Robin face to 1000 K: the steady profile is linear, which P1
        # holds exactly: T(0) = T_inf - q / hc, q = (T_inf - T_top) / (1 / hc + L / k). Backward
        # Euler, 60 steps of 1 ms: the slowest mode (rate >= (pi/2)^2 alpha / L^2 = 0.54 /ms)
        # is damped by 1.54^-60 < 1e-11 of its start, far below the 1e-6 K asserted.
        top = 300.0
        extra = "dirichlet_temperature = 300.0\n"
        _, rows = run_slab(10, 1e-3, "backward_euler", dirichlet="top", boundary_extra=extra, window=1e-3, end=6e-2)
        flux = (AMBIENT - top) / (1 / HC + THICKNESS / CONDUCTIVITY)
        face = AMBIENT - flux / HC
        self.assertAlmostEqual(rows[-1]["interface [K]"], face, delta=1e-6)
        self.assertAlmostEqual(rows[-1]["interior [K]"], 0.5 * (face + top), delta=1e-6)

    def test_energy_balance_insulated(self):
        # Every face but the Robin one is insulated: the heat booked into the tool window by
        # window must be the change of int rho cp T, whose start is rho cp T0 times the area.
        for scheme, mass in (("crank_nicolson", "consistent"), ("backward_euler", "lumped")):
            results, _ = run_slab(10, 1e-5, scheme, mass)
            initial = DENSITY * SPECIFIC_HEAT * INITIAL * THICKNESS * (2 * THICKNESS / 10)
            heat = 0.0
            for result in results:
                heat += result["heat_into_tool"]
                change = result["tool_internal_energy"] - initial
                self.assertAlmostEqual(heat / change, 1.0, delta=1e-10, msg=f"{scheme}, window {result['window_index']}")
            self.assertGreater(heat, 0.5 * initial)  # the slab did heat up a lot


if __name__ == "__main__":
    support.main_skipping_without_fenicsx()
