"""Shared pieces of the FEniCSx partner's tests: where the programs are, the skip when
/usr/bin/python3 has no dolfinx, a pair runner (fenicsx_partner + mock_sph), a structured-strip MSH
writer, and a minimal workpiece written on the partner's own wire module (for physics tests)."""

from __future__ import annotations

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path


def scratch_folder(prefix: str) -> str:
    """A fresh folder in the system's temporary folder, removed when the test process ends."""
    folder = tempfile.mkdtemp(prefix=prefix)
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return folder

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
PARTNER = BIN / "fenicsx_partner"
MOCK_SPH = BIN / "mock_sph"
FEM_SOLVER = BIN / "fem_solver"
SKIP_EXIT_CODE = 77  # ctest SKIP_RETURN_CODE


def load_launch_module(name: str):
    """launch/<name>.py, loaded by path: launch/ on sys.path would shadow the generated `cosim`
    package of the wire code with launch/cosim.py."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "launch" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def have_fenicsx() -> str | None:
    """None when /usr/bin/python3 has dolfinx, zmq and flatbuffers, else why not."""
    probe = subprocess.run(["/usr/bin/python3", "-c", "import dolfinx, zmq, flatbuffers"],
                           capture_output=True, text=True)
    return None if probe.returncode == 0 else probe.stderr.strip().splitlines()[-1]


def skip_unless_fenicsx() -> None:
    """Exit 77 (a ctest skip) with the reason when FEniCSx or the partner is missing."""
    missing = have_fenicsx()
    if missing:
        print(f"SKIPPED: /usr/bin/python3 lacks FEniCSx ({missing}); install tools/debian-packages-fenicsx.txt")
        sys.exit(SKIP_EXIT_CODE)
    if not PARTNER.exists():
        print(f"SKIPPED: {PARTNER} is not built (cmake --build ... --target fenicsx_partner)")
        sys.exit(SKIP_EXIT_CODE)


def main_skipping_without_fenicsx() -> None:
    skip_unless_fenicsx()
    unittest.main(verbosity=2)


def scene_hash(scene: str, *sets: str) -> int:
    args = [str(PARTNER), "--scene", scene, "--print-scene-hash"]
    for s in sets:
        args += ["--set", s]
    out = subprocess.run(args, capture_output=True, text=True, check=True, cwd=ROOT)
    return int(out.stdout.strip(), 16)


class Pair:
    """fenicsx_partner (binds) and mock_sph (connects) on a fresh ipc endpoint."""

    def __init__(self, scene: str, mock_args: list[str], partner_args: list[str] = (), sets: list[str] = (),
                 out: str | None = None, partner_preexec=None):
        """`out`: the partner's --out (default a folder of the pair's own); `partner_preexec`: run in
        the partner's process before it starts (a resource limit)."""
        self.folder = scratch_folder("fenicsx-test-")
        self.endpoint = f"ipc://{self.folder}/channel.sock"
        self.out = out or os.path.join(self.folder, "fem")
        set_args = [a for s in sets for a in ("--set", s)]
        self.partner = subprocess.Popen([str(PARTNER), "--scene", scene, "--endpoint", self.endpoint, "--out", self.out,
                                         *set_args, *partner_args], cwd=ROOT, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, preexec_fn=partner_preexec)
        self.mock = subprocess.Popen([str(MOCK_SPH), "--endpoint", self.endpoint, "--scene-hash",
                                      str(scene_hash(scene, *sets)), "--out", os.path.join(self.folder, "mock"),
                                      *mock_args], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def wait(self, timeout: float = 60):
        """(partner code, partner stderr, mock code, mock stderr, seconds the partner outlived the mock)."""
        mock_out = self.mock.communicate(timeout=timeout)
        mock_end = time.monotonic()
        partner_out = self.partner.communicate(timeout=timeout)
        return (self.partner.returncode, partner_out[1], self.mock.returncode, mock_out[1],
                time.monotonic() - mock_end)

    def kill(self):
        for process in (self.partner, self.mock):
            if process.poll() is None:
                process.kill()
                process.wait()


def write_strip_msh(path: str, thickness: float, width: float, cells_y: int, cells_x: int = 2) -> None:
    """A structured rectangle [0, width] x [0, thickness], two counter-clockwise triangles per
    square, line groups contact (y = 0), sides (x = 0 and x = width), top (y = thickness)."""
    nx, ny = cells_x, cells_y
    tag = lambda i, j: 1 + i + (nx + 1) * j  # node (i, j)
    nodes = [(tag(i, j), width * i / nx, thickness * j / ny) for j in range(ny + 1) for i in range(nx + 1)]
    triangles = []
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = tag(i, j), tag(i + 1, j), tag(i + 1, j + 1), tag(i, j + 1)
            triangles += [(a, b, c), (a, c, d)]
    bottom = [(tag(i, 0), tag(i + 1, 0)) for i in range(nx)]
    right = [(tag(nx, j), tag(nx, j + 1)) for j in range(ny)]
    top = [(tag(i + 1, ny), tag(i, ny)) for i in range(nx)]
    left = [(tag(0, j + 1), tag(0, j)) for j in range(ny)]
    with open(path, "w") as f:
        f.write("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n")
        f.write('$PhysicalNames\n4\n1 1 "contact"\n1 2 "sides"\n1 3 "top"\n2 4 "tool"\n$EndPhysicalNames\n')
        f.write("$Entities\n0 4 1 0\n")
        boxes = {1: (0, 0, width, 0), 2: (width, 0, width, thickness), 3: (0, thickness, width, thickness),
                 4: (0, 0, 0, thickness)}
        groups = {1: 1, 2: 2, 3: 3, 4: 2}
        for curve in range(1, 5):
            x0, y0, x1, y1 = boxes[curve]
            f.write(f"{curve} {x0} {y0} 0 {x1} {y1} 0 1 {groups[curve]} 0\n")
        f.write(f"1 0 0 0 {width} {thickness} 0 1 4 0\n$EndEntities\n")
        f.write(f"$Nodes\n1 {len(nodes)} 1 {len(nodes)}\n2 1 0 {len(nodes)}\n")
        f.writelines(f"{n[0]}\n" for n in nodes)
        f.writelines(f"{x!r} {y!r} 0\n" for _, x, y in nodes)
        f.write("$EndNodes\n")
        blocks = [(1, 1, bottom), (1, 2, right), (1, 3, top), (1, 4, left)]
        count = sum(len(b[2]) for b in blocks) + len(triangles)
        f.write(f"$Elements\n5 {count} 1 {count}\n")
        element = 1
        for dim, entity, items in blocks:
            f.write(f"{dim} {entity} 1 {len(items)}\n")
            for a, b in items:
                f.write(f"{element} {a} {b}\n")
                element += 1
        f.write(f"2 1 2 {len(triangles)}\n")
        for a, b, c in triangles:
            f.write(f"{element} {a} {b} {c}\n")
            element += 1
        f.write("$EndElements\n")


class RobinWorkpiece:
    """A workpiece that holds every may-contact segment at conductance hc [W/(m2 K)] to a
    temperature T_inf [K] (the exact P1 edge integrals hc L/3, hc L/6, hc T_inf L/2), written on
    the partner's wire module and pyzmq; it collects every ToolToWorkpiece."""

    def __init__(self, endpoint: str, scene_hash_value: int, conductance: float, ambient: float):
        import zmq

        self.zmq = zmq
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.PAIR)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(endpoint)
        self.hash, self.hc, self.ambient = scene_hash_value, conductance, ambient

    def receive(self, timeout_s: float = 60.0):
        from cosim_fenicsx import wire

        if not self.socket.poll(int(timeout_s * 1000)):
            raise TimeoutError("the tool did not answer")
        return wire.decode(self.socket.recv())

    def run(self, windows: int, window_length: float) -> list[dict]:
        import numpy as np
        from cosim_fenicsx import wire

        self.socket.send(wire.encode_hello("robin_workpiece", "1", wire.ROLE_WORKPIECE, self.hash, []))
        assert self.receive().kind_name == "Hello"
        interface = self.receive().fields
        a, b = interface["segment_nodes"][0::2], interface["segment_nodes"][1::2]
        dx = interface["node_x"][b] - interface["node_x"][a]
        dy = interface["node_y"][b] - interface["node_y"][a]
        length = np.hypot(dx, dy) * (interface["segment_may_contact"] == 1)
        results = []
        for k in range(windows):
            fields = dict(window_index=k, start_time=k * window_length, length=window_length, tool_position_x=0.0,
                          tool_position_y=0.0, contact_matrix_aa=self.hc * length / 3,
                          contact_matrix_ab=self.hc * length / 6, contact_matrix_bb=self.hc * length / 3,
                          weighted_temperature_a=self.hc * self.ambient * length / 2,
                          weighted_temperature_b=self.hc * self.ambient * length / 2,
                          friction_heat_a=0 * length, friction_heat_b=0 * length, heat_out_of_workpiece=0.0,
                          friction_heat_to_tool=0.0)
            self.socket.send(wire.encode(wire.Payload.WorkpieceToTool, fields))
            reply = self.receive()
            assert reply.kind_name == "ToolToWorkpiece", reply.kind_name
            results.append(reply.fields)
        self.socket.send(wire.encode_control(wire.CONTROL_FINISH, windows))
        assert self.receive().fields["kind"] == wire.CONTROL_FINISH
        self.socket.close(0)
        self.context.term()
        return results
