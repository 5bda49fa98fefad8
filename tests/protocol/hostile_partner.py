"""A hostile coupling partner written from docs/protocol.md alone (pyzmq, the flatbuffers package
and `flatc --python` of schemas/coupling.fbs): plays the tool or the workpiece and misbehaves as
--case says (tests/protocol/test_hostile_partner.py runs every case against the real solvers)."""

import argparse
import math
import os
import random
import signal
import struct
import subprocess
import sys
import tempfile
import time
import shutil

import flatbuffers
import zmq

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# The cases (docs/protocol.md: what a side must refuse). "nan:FIELD" puts NaN in one numeric
# field: FIELD is interface.X, result.X (as the tool) or window.X (as the workpiece).
COMMON = ["random-bytes", "truncated-hello", "bitflip-root", "bitflip-vtable", "wrong-version",
          "hostile-strings", "oversized", "die", "silent", "stopped"]
TOOL_ONLY = ["hot-reply", "hot-reply-finite", "heat-huge", "energy-negative", "hot-interface"]
WORKPIECE_ONLY = ["length-huge", "length-long", "length-double", "start-time", "index-beyond"]
# Not a misbehaviour: an honest workpiece that sends --windows windows, prints "answered N" when
# the tool has answered them, then waits (30 s) for what the tool sends when it is stopped by a
# signal and prints "aborted: REASON" for an Abort (the stop test of test_hostile_partner.py).
HOLD = "hold"
INTERFACE_DOUBLES = ["node_x", "node_y", "initial_position_x", "initial_position_y", "velocity_x",
                     "velocity_y", "initial_temperature"]
RESULT_DOUBLES = ["boundary_temperature", "heat_into_tool", "tool_internal_energy"]
WINDOW_DOUBLES = ["start_time", "length", "tool_position_x", "tool_position_y", "contact_matrix_aa",
                  "contact_matrix_ab", "contact_matrix_bb", "weighted_temperature_a",
                  "weighted_temperature_b", "friction_heat_a", "friction_heat_b",
                  "heat_out_of_workpiece", "friction_heat_to_tool"]


def load_schema():
    """The schema's Python module, generated into a temporary folder (removed at exit)."""
    folder = tempfile.mkdtemp(prefix="cosim-hostile-fbs-")
    subprocess.run(["flatc", "--python", "-o", folder, os.path.join(ROOT, "schemas", "coupling.fbs")],
                   check=True)
    sys.path.insert(0, folder)
    import cosim.wire as wire  # noqa: E402
    from cosim.wire import (Control, Hello, InterfaceDefinition, Message, Payload, Role,  # noqa: E402
                            ToolToWorkpiece, WorkpieceToTool)
    for module in (Control, Hello, InterfaceDefinition, Message, Payload, Role, ToolToWorkpiece,
                   WorkpieceToTool):
        setattr(wire, module.__name__.split(".")[-1], module)
    shutil.rmtree(folder)  # imported: the modules stay in memory
    return wire


W = load_schema()


# ---------------------------------------------------------------------------- encoding
def _doubles(b, values):
    b.StartVector(8, len(values), 8)
    for v in reversed(values):
        b.PrependFloat64(v)
    return b.EndVector()


def _uints(b, values, size=4):
    b.StartVector(size, len(values), size)
    for v in reversed(values):
        (b.PrependUint32 if size == 4 else b.PrependUint8)(v)
    return b.EndVector()


def _finish(b, kind, table):
    W.Message.Start(b)
    W.Message.AddPayloadType(b, kind)
    W.Message.AddPayload(b, table)
    b.Finish(W.Message.End(b), file_identifier=b"CSM1")
    return bytes(b.Output())


def hello(role, scene_hash, major=1, name="hostile_partner", version="0.1"):
    b = flatbuffers.Builder(256)
    name_ = b.CreateString(name)
    version_ = b.CreateString(version)
    units = b.CreateString("SI")
    W.Hello.Start(b)
    W.Hello.AddProtocolMajor(b, major)
    W.Hello.AddProtocolMinor(b, 0)
    W.Hello.AddSolverName(b, name_)
    W.Hello.AddSolverVersion(b, version_)
    W.Hello.AddRole(b, role)
    W.Hello.AddSceneHash(b, scene_hash)
    W.Hello.AddUnits(b, units)
    return _finish(b, W.Payload.Payload.Hello, W.Hello.End(b))


def interface(d):
    b = flatbuffers.Builder(1024)
    ids = _uints(b, d["node_ids"])
    xs, ys = _doubles(b, d["node_x"]), _doubles(b, d["node_y"])
    segments = _uints(b, d["segment_nodes"])
    contact = _uints(b, d["segment_may_contact"], 1)
    I = W.InterfaceDefinition
    I.Start(b)
    I.AddNodeIds(b, ids)
    I.AddNodeX(b, xs)
    I.AddNodeY(b, ys)
    I.AddSegmentNodes(b, segments)
    I.AddSegmentMayContact(b, contact)
    I.AddInitialPositionX(b, d["initial_position_x"])
    I.AddInitialPositionY(b, d["initial_position_y"])
    I.AddVelocityX(b, d["velocity_x"])
    I.AddVelocityY(b, d["velocity_y"])
    I.AddInitialTemperature(b, d["initial_temperature"])
    return _finish(b, W.Payload.Payload.InterfaceDefinition, I.End(b))


def result(r):
    b = flatbuffers.Builder(1024)
    temperatures = _doubles(b, r["boundary_temperature"])
    R = W.ToolToWorkpiece
    R.Start(b)
    R.AddWindowIndex(b, r["window_index"])
    R.AddBoundaryTemperature(b, temperatures)
    R.AddHeatIntoTool(b, r["heat_into_tool"])
    R.AddToolInternalEnergy(b, r["tool_internal_energy"])
    return _finish(b, W.Payload.Payload.ToolToWorkpiece, R.End(b))


WINDOW_ARRAYS = ["contact_matrix_aa", "contact_matrix_ab", "contact_matrix_bb",
                 "weighted_temperature_a", "weighted_temperature_b", "friction_heat_a", "friction_heat_b"]


def window(w):
    b = flatbuffers.Builder(4096)
    arrays = {k: _doubles(b, w[k]) for k in WINDOW_ARRAYS}
    T = W.WorkpieceToTool
    T.Start(b)
    T.AddWindowIndex(b, w["window_index"])
    T.AddStartTime(b, w["start_time"])
    T.AddLength(b, w["length"])
    T.AddToolPositionX(b, w["tool_position_x"])
    T.AddToolPositionY(b, w["tool_position_y"])
    for k in WINDOW_ARRAYS:
        getattr(T, "Add" + "".join(p.capitalize() for p in k.split("_")))(b, arrays[k])
    T.AddHeatOutOfWorkpiece(b, w["heat_out_of_workpiece"])
    T.AddFrictionHeatToTool(b, w["friction_heat_to_tool"])
    return _finish(b, W.Payload.Payload.WorkpieceToTool, T.End(b))


def control(kind, index, reason=""):
    b = flatbuffers.Builder(len(reason) + 256)
    text = b.CreateString(reason)
    W.Control.Start(b)
    W.Control.AddKind(b, kind)
    W.Control.AddWindowIndex(b, index)
    W.Control.AddReason(b, text)
    return _finish(b, W.Payload.Payload.Control, W.Control.End(b))


def with_nan(values, field):
    """A copy of the message's values with NaN in `field` (its first element for an array)."""
    out = dict(values)
    if isinstance(out[field], list):
        out[field] = [math.nan] + list(out[field][1:])
    else:
        out[field] = math.nan
    return out


# ---------------------------------------------------------------------------- decoding
def decode(buffer):
    """(payload type, table) of a buffer from a real solver (trusted: no verifier here)."""
    message = W.Message.Message.GetRootAs(buffer, 0)
    kind, table = message.PayloadType(), message.Payload()
    classes = {W.Payload.Payload.Hello: W.Hello.Hello,
               W.Payload.Payload.InterfaceDefinition: W.InterfaceDefinition.InterfaceDefinition,
               W.Payload.Payload.WorkpieceToTool: W.WorkpieceToTool.WorkpieceToTool,
               W.Payload.Payload.ToolToWorkpiece: W.ToolToWorkpiece.ToolToWorkpiece,
               W.Payload.Payload.Control: W.Control.Control}
    obj = classes[kind]()
    obj.Init(table.Bytes, table.Pos)
    return kind, obj


# ---------------------------------------------------------------------------- the partner
class Partner:
    def __init__(self, args):
        self.args = args
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.PAIR)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.HEARTBEAT_IVL, 500)
        self.socket.setsockopt(zmq.HEARTBEAT_TIMEOUT, 2000)
        self.socket.setsockopt(zmq.HEARTBEAT_TTL, 2000)
        mask = os.umask(0o177)  # an ipc socket owner-only (0600), as a binding side makes it
        try:
            (self.socket.bind if args.role == "tool" else self.socket.connect)(args.endpoint)
        finally:
            os.umask(mask)

    def send(self, data):
        if not self.socket.poll(20000, zmq.POLLOUT):
            sys.exit("hostile_partner: the solver never connected")
        self.socket.send(data)

    def receive(self, expected):
        if not self.socket.poll(20000, zmq.POLLIN):
            sys.exit("hostile_partner: the solver sent nothing")
        kind, obj = decode(self.socket.recv())
        if kind == W.Payload.Payload.Control and obj.Kind() == 3:
            sys.exit(0)  # the solver aborted (it refused us): done
        if kind != expected:
            sys.exit(f"hostile_partner: expected payload {expected}, received {kind}")
        return obj

    def linger(self):
        """Reads until the solver leaves (its abort comes first), at most 20 s."""
        end = time.time() + 20
        while time.time() < end:
            if self.socket.poll(200, zmq.POLLIN):
                self.socket.recv()
        self.socket.close()


def first_message(case, good):
    """The case's first message instead of a Hello, or None for a proper Hello."""
    if case == "random-bytes":
        return random.Random(19).randbytes(256)
    if case == "truncated-hello":
        return good[: len(good) // 2]
    if case == "bitflip-root":  # the root offset past the end of the buffer
        return bytes([good[0], good[1], good[2] ^ 0x80]) + good[3:]
    if case == "bitflip-vtable":  # the root table's vtable offset out of the buffer
        root = struct.unpack_from("<I", good, 0)[0]
        flipped = bytearray(good)
        flipped[root + 3] ^= 0x40
        return bytes(flipped)
    return None


def greet(p, role, args):
    case = args.case
    name, version = "hostile_partner", "0.1"
    if case == "hostile-strings":
        name = "evil\x1b[31m\nsph: progress forged log line\r" + "N" * 300
        version = "\x07\x00bell" * 2000
    good = hello(role, args.scene_hash, 99 if case == "wrong-version" else 1, name, version)
    p.send(first_message(case, good) or good)
    p.receive(W.Payload.Payload.Hello)


def misbehave_after_handshake(p, case, index):
    """The cases that act once the solver waits for something; True when one did."""
    if case == "hostile-strings":  # a 4 MB abort reason full of control characters
        reason = ("\x1b[2J\nforged line\r\t" * 8) + "R" * (4 << 20)
        p.send(control(3, index, reason))
    elif case == "oversized":
        p.send(b"\0" * (p.args.max_message_bytes + 1))
    elif case == "die":
        os._exit(1)
    elif case == "silent":
        time.sleep(30)
    elif case == "stopped":
        os.kill(os.getpid(), signal.SIGSTOP)
    else:
        return False
    p.linger()
    return True


def square_tool(args):
    """A square tool patch above the workpiece (two_body's), counter-clockwise."""
    s = args.tool_size
    return dict(node_ids=[0, 1, 2, 3], node_x=[0.0, s, s, 0.0], node_y=[0.0, 0.0, s, s],
                segment_nodes=[0, 1, 1, 2, 2, 3, 3, 0], segment_may_contact=[1, 0, 0, 0],
                initial_position_x=0.0, initial_position_y=0.0, velocity_x=0.0, velocity_y=0.0,
                initial_temperature=args.tool_temperature)


def honest_result(w, d, temperature, capacity):
    """The answer of a tool held at `temperature`: the heat the window's terms give it."""
    n = len(d["node_ids"])
    heat = 0.0
    for s in range(w.ContactMatrixAaLength()):
        heat += (w.WeightedTemperatureA(s) + w.WeightedTemperatureB(s) + w.FrictionHeatA(s)
                 + w.FrictionHeatB(s) - temperature * (w.ContactMatrixAa(s) + 2 * w.ContactMatrixAb(s)
                                                       + w.ContactMatrixBb(s)))
    area = d["node_x"][1] * d["node_y"][2]
    return dict(window_index=w.WindowIndex(), boundary_temperature=[temperature] * n,
                heat_into_tool=w.Length() * heat, tool_internal_energy=capacity * temperature * area)


def play_tool(p, args):
    greet(p, W.Role.Role.Tool, args)
    if misbehave_after_handshake(p, args.case, 0):
        return
    d = square_tool(args)
    if args.case == "hot-interface":
        d["initial_temperature"] = 1e6
    if args.case.startswith("nan:interface."):
        d = with_nan(d, args.case.split(".", 1)[1])
    p.send(interface(d))
    capacity = 15250.0 * 292.0  # WC/Co of two_body's [tool.material]
    for _ in range(args.windows):
        w = p.receive(W.Payload.Payload.WorkpieceToTool)
        r = honest_result(w, d, args.tool_temperature, capacity)
        if args.case == "hot-reply":
            r["boundary_temperature"] = [1e300] * len(r["boundary_temperature"])
        elif args.case == "hot-reply-finite":
            r["boundary_temperature"] = [args.tool_temperature] + [5000.0] * (len(d["node_ids"]) - 1)
        elif args.case == "heat-huge":
            r["heat_into_tool"] = 1e300
        elif args.case == "energy-negative":
            r["tool_internal_energy"] = -1.0
        elif args.case.startswith("nan:result."):
            r = with_nan(r, args.case.split(".", 1)[1])
        p.send(result(r))
    p.linger()


def honest_window(k, length, segments):
    """Window k of the scene's windows, with some contact: every array has a non-zero term."""
    w = dict(window_index=k, start_time=k * length, length=length, tool_position_x=0.0,
             tool_position_y=0.0, heat_out_of_workpiece=0.0, friction_heat_to_tool=0.0)
    for name in WINDOW_ARRAYS:
        w[name] = [0.0] * segments
    w["contact_matrix_aa"] = [1e-3] * segments
    w["weighted_temperature_a"] = [0.3] * segments
    return w


def play_workpiece(p, args):
    greet(p, W.Role.Role.Workpiece, args)
    d = p.receive(W.Payload.Payload.InterfaceDefinition)
    segments = d.SegmentMayContactLength()
    if misbehave_after_handshake(p, args.case, 0):
        return
    L = args.window_length
    windows = args.windows + 1 if args.case == "index-beyond" else args.windows
    if args.case == HOLD:
        for k in range(windows):
            p.send(window(honest_window(k, L, segments)))
            p.receive(W.Payload.Payload.ToolToWorkpiece)
        print(f"answered {windows}", flush=True)
        if not p.socket.poll(30000, zmq.POLLIN):
            sys.exit("hostile_partner: the tool sent nothing after it was stopped")
        kind, obj = decode(p.socket.recv())
        if kind != W.Payload.Payload.Control or obj.Kind() != 3:
            sys.exit(f"hostile_partner: expected an Abort, received payload {kind}")
        print(f"aborted: {obj.Reason().decode(errors='replace')}", flush=True)
        p.socket.close()
        return
    for k in range(windows):
        w = honest_window(k, L, segments)
        if k == 0:
            if args.case == "length-huge":
                w["length"] = 1e300
            elif args.case == "length-long":
                w["length"] = 0.1
            elif args.case == "length-double":
                w["length"] = 2 * L
            elif args.case == "start-time":
                w["start_time"] = 7 * L
            elif args.case.startswith("nan:window."):
                w = with_nan(w, args.case.split(".", 1)[1])
        p.send(window(w))
        p.receive(W.Payload.Payload.ToolToWorkpiece)
    p.send(control(2, windows))
    p.receive(W.Payload.Payload.Control)
    p.socket.close()


def all_cases(role):
    if role == "tool":
        return COMMON + TOOL_ONLY + [f"nan:interface.{f}" for f in INTERFACE_DOUBLES] + \
            [f"nan:result.{f}" for f in RESULT_DOUBLES]
    return COMMON + WORKPIECE_ONLY + [f"nan:window.{f}" for f in WINDOW_DOUBLES]


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--role", choices=["tool", "workpiece"], required=True)
    parser.add_argument("--endpoint", required=True)
    parser.add_argument("--scene-hash", type=lambda text: int(text, 16), required=True)
    parser.add_argument("--case", required=True)
    parser.add_argument("--windows", type=int, default=1, help="windows to answer or send")
    parser.add_argument("--window-length", type=float, default=5e-6, help="[s] the scene's window")
    parser.add_argument("--max-message-bytes", type=int, default=65536)
    parser.add_argument("--tool-size", type=float, default=3e-4, help="[m] the square tool's side")
    parser.add_argument("--tool-temperature", type=float, default=20.0, help="[K]")
    parser.add_argument("--list", action="store_true", help="print the role's cases and exit")
    args = parser.parse_args()
    if args.list:
        print("\n".join(all_cases(args.role)))
        return
    if args.case not in all_cases(args.role) and not (args.role == "workpiece" and args.case == HOLD):
        sys.exit(f"hostile_partner: unknown case {args.case!r} for the {args.role}")
    p = Partner(args)
    (play_tool if args.role == "tool" else play_workpiece)(p, args)


if __name__ == "__main__":
    main()
