"""The run's files (DESIGN.md's output contract, the same names and CSV headers as fem_solver in
partner mode): probes.csv and energy.csv one row per window, summary.json, tool.pvd (VTK). Each
is whole or absent: the CSVs hold whole lines only (a failed write is cut back to the last one),
summary.json and checkpoint.npz are written to a temporary name and renamed into place."""

from __future__ import annotations

import datetime
import json
import os

from .errors import InputError


def _cannot_write(path: str, error: OSError) -> InputError:
    """A full disk or a file-size limit is bad input (exit 2) naming the file, as in fem_solver."""
    return InputError(f"cannot write {path}: {error.strerror or error}")


class LineFile:
    """A text file written a whole line at a time, straight to the descriptor: a write that fails
    is cut back to the last whole line and the file takes no more; a header that cannot be
    written removes the file."""

    def __init__(self, path: str, header: str):
        self.path, self.written, self.broken = path, 0, False
        try:
            self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as error:
            raise _cannot_write(path, error) from None
        try:
            self.write(header)
        except InputError:
            os.close(self.fd)
            self.fd = None
            os.unlink(path)
            raise

    def write(self, line: str) -> None:
        if self.broken or self.fd is None:
            return
        data = (line + "\n").encode("utf-8")
        try:
            done = 0
            while done < len(data):
                done += os.write(self.fd, data[done:])
        except OSError as error:
            self.broken = True
            try:
                os.ftruncate(self.fd, self.written)
            except OSError:
                pass
            raise _cannot_write(self.path, error) from None
        self.written += len(data)

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


def write_whole(path: str, write) -> None:
    """`write(stream)` into PATH.tmp, flushed and renamed onto PATH; the temporary removed on failure."""
    temporary = path + ".tmp"
    try:
        with open(temporary, "wb") as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except OSError as error:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise _cannot_write(path, error) from None


def write_json(path: str, fields: dict) -> None:
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    text = json.dumps(dict(sorted(dict(fields, written_utc=stamp).items())), indent=2) + "\n"
    write_whole(path, lambda stream: stream.write(text.encode("utf-8")))


def summary_written_at(path: str):
    try:
        return os.stat(path).st_mtime_ns
    except OSError:
        return None


class RunOutputs:
    def __init__(self, folder: str, probe_names: list[str], other_faces_carry_heat: bool):
        self.folder = folder
        self.other_faces_carry_heat = other_faces_carry_heat
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as error:
            raise InputError(f"--out {folder}: cannot write there ({error.strerror})") from None
        columns = ["time [s]"] + [f"{name} [K]" for name in probe_names] + ["peak_tool_temperature [K]"]
        self.probes = LineFile(os.path.join(folder, "probes.csv"), ",".join(columns))
        self.energy = LineFile(os.path.join(folder, "energy.csv"),
                               "time [s],heat_into_tool [J/m],friction_heat_to_tool [J/m],tool_internal_energy [J/m],"
                               "tool_internal_energy_change [J/m],heat_through_other_faces [J/m],"
                               "energy_balance_defect [J/m]")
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
        self.probes.write(self._numbers([time] + probes + [peak]))
        self.energy.write(self._numbers([time, heat_into_tool, friction, energy, change, other, defect]))

    def frame(self, model, time: float) -> None:
        """The temperature field as a VTK frame of tool.pvd (dolfinx.io.VTKFile)."""
        import dolfinx.io

        if self.vtk is None:
            self.vtk = dolfinx.io.VTKFile(model.mesh.comm, os.path.join(self.folder, "tool.pvd"), "w")
        self.vtk.write_function(model.T, time)

    def checkpoint(self, **arrays) -> None:
        """checkpoint.npz (the state after the last window answered), whole or the previous one."""
        import numpy as np

        write_whole(os.path.join(self.folder, "checkpoint.npz"), lambda stream: np.savez(stream, **arrays))

    def summary(self, fields: dict) -> None:
        write_json(os.path.join(self.folder, "summary.json"), fields)

    def close(self) -> None:
        for stream in (self.probes, self.energy):
            stream.close()
        if self.vtk is not None:
            self.vtk.close()
            self.vtk = None
