"""The run's files (DESIGN.md's output contract, the same names and CSV headers as fem_solver in
partner mode): probes.csv and energy.csv one row per window, summary.json, tool.pvd (VTK)."""

from __future__ import annotations

import datetime
import json
import os


class RunOutputs:
    def __init__(self, folder: str, probe_names: list[str], other_faces_carry_heat: bool):
        self.folder = folder
        self.other_faces_carry_heat = other_faces_carry_heat
        try:
            os.makedirs(folder, exist_ok=True)
            self.probes = open(os.path.join(folder, "probes.csv"), "w", encoding="utf-8")
            self.energy = open(os.path.join(folder, "energy.csv"), "w", encoding="utf-8")
        except OSError as error:
            from .errors import InputError

            raise InputError(f"--out {folder}: cannot write there ({error.strerror})") from None
        columns = ["time [s]"] + [f"{name} [K]" for name in probe_names] + ["peak_tool_temperature [K]"]
        self.probes.write(",".join(columns) + "\n")
        self.energy.write("time [s],heat_into_tool [J/m],friction_heat_to_tool [J/m],tool_internal_energy [J/m],"
                          "tool_internal_energy_change [J/m],heat_through_other_faces [J/m],"
                          "energy_balance_defect [J/m]\n")
        self.vtk = None

    @staticmethod
    def _numbers(values) -> str:
        return ",".join("%.17g" % v for v in values)

    def row(self, time: float, probes: list[float], peak: float, heat_into_tool: float, friction: float,
            energy: float, initial_energy: float) -> None:
        """Cumulative heat since t = 0; the rest of the stored change came through Dirichlet and
        convection faces, or, with every other face insulated, is the books' defect."""
        change = energy - initial_energy
        rest = change - heat_into_tool
        other, defect = (rest, 0.0) if self.other_faces_carry_heat else (0.0, rest)
        self.probes.write(self._numbers([time] + probes + [peak]) + "\n")
        self.energy.write(self._numbers([time, heat_into_tool, friction, energy, change, other, defect]) + "\n")
        self.probes.flush()
        self.energy.flush()

    def frame(self, model, time: float) -> None:
        """The temperature field as a VTK frame of tool.pvd (dolfinx.io.VTKFile)."""
        import dolfinx.io

        if self.vtk is None:
            self.vtk = dolfinx.io.VTKFile(model.mesh.comm, os.path.join(self.folder, "tool.pvd"), "w")
        self.vtk.write_function(model.T, time)

    def summary(self, fields: dict) -> None:
        fields = dict(fields, written_utc=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
        with open(os.path.join(self.folder, "summary.json"), "w", encoding="utf-8") as stream:
            json.dump(dict(sorted(fields.items())), stream, indent=2)
            stream.write("\n")

    def close(self) -> None:
        for stream in (self.probes, self.energy):
            stream.close()
        if self.vtk is not None:
            self.vtk.close()
