"""The run's files (DESIGN.md's output contract, the same names and CSV headers as fem_solver in
partner mode): probes.csv and energy.csv one row per window, summary.json, tool.pvd with its
tool_NNNNN.vtu frames (VTK XML). Each is whole or absent: the CSVs hold whole lines only (a failed
write is cut back to the last one); summary.json, checkpoint.npz, every .vtu frame and tool.pvd
are written to a temporary name and renamed into place. A failed write (a full disk, a file-size
limit) is an InputError (exit 2) naming the file."""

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


def _xml_lines(values, form: str) -> str:
    return "".join(form % v + "\n" for v in values)


def triangle_mesh_vtu(points, triangles, temperature) -> bytes:
    """A VTK XML UnstructuredGrid of P1 triangles with "temperature [K]" at the points, ASCII
    (%.17g, exact), as fem_solver's io::write_triangle_mesh_vtu writes it."""
    import numpy as np

    xyz = np.zeros((len(points), 3))
    xyz[:, :2] = points
    cells = len(triangles)
    text = ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">\n  <UnstructuredGrid>\n'
            f'    <Piece NumberOfPoints="{len(points)}" NumberOfCells="{cells}">\n'
            '      <Points>\n        <DataArray type="Float64" Name="Points [m]" NumberOfComponents="3" '
            'format="ascii">\n' + _xml_lines(xyz.ravel(), "%.17g") + '        </DataArray>\n      </Points>\n'
            '      <PointData>\n        <DataArray type="Float64" Name="temperature [K]" NumberOfComponents="1" '
            'format="ascii">\n' + _xml_lines(temperature, "%.17g") + '        </DataArray>\n      </PointData>\n'
            '      <Cells>\n        <DataArray type="Int64" Name="connectivity" format="ascii">\n'
            + _xml_lines(np.asarray(triangles).ravel(), "%d")
            + '        </DataArray>\n        <DataArray type="Int64" Name="offsets" format="ascii">\n'
            + _xml_lines(range(3, 3 * cells + 1, 3), "%d")
            + '        </DataArray>\n        <DataArray type="UInt8" Name="types" format="ascii">\n'
            + "5\n" * cells + '        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n'
            '</VTKFile>\n')
    return text.encode("ascii")


def pvd_collection(frames) -> bytes:
    """tool.pvd: one DataSet per (time [s], .vtu name relative to the .pvd's folder)."""
    entries = "".join(f'    <DataSet timestep="{float(time):.17g}" part="0" file="{name}"/>\n' for time, name in frames)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0">\n  <Collection>\n' + entries
            + "  </Collection>\n</VTKFile>\n").encode("ascii")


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
        self.frames: list[tuple[float, str]] = []  # (time [s], .vtu name) of tool.pvd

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
        """The temperature field as the next frame of tool.pvd: tool_NNNNN.vtu (the MSH nodes and
        triangles, P1 values at the nodes, fem_solver's format), then tool.pvd listing it, each
        whole or absent; a frame that tool.pvd could not take is removed again."""
        name = f"tool_{len(self.frames):05d}.vtu"
        path = os.path.join(self.folder, name)
        text = triangle_mesh_vtu(model.msh.points, model.msh.triangles,
                                 model.T.x.array[model.dof_of_node])
        write_whole(path, lambda stream: stream.write(text))
        try:
            write_whole(os.path.join(self.folder, "tool.pvd"),
                        lambda stream: stream.write(pvd_collection(self.frames + [(time, name)])))
        except InputError:
            try:
                os.unlink(path)
            except OSError:
                pass
            raise
        self.frames.append((time, name))

    def checkpoint(self, **arrays) -> None:
        """checkpoint.npz (the state after the last window answered), whole or the previous one."""
        import numpy as np

        write_whole(os.path.join(self.folder, "checkpoint.npz"), lambda stream: np.savez(stream, **arrays))

    def summary(self, fields: dict) -> None:
        write_json(os.path.join(self.folder, "summary.json"), fields)

    def close(self) -> None:
        for stream in (self.probes, self.energy):
            stream.close()
