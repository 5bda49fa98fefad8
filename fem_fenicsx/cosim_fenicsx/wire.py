"""The wire format in Python: encodes messages with the flatc --python code of schemas/coupling.fbs,
and checks every received buffer as docs/protocol.md lists (identifier, a bounds verifier that
Python's FlatBuffers lacks, union, required arrays and lengths, aligned doubles, finite values)
before the generated accessors read it."""

from __future__ import annotations

import struct
from dataclasses import dataclass

import flatbuffers
import numpy as np

from cosim.wire import Control, Hello, InterfaceDefinition, Message, ToolToWorkpiece, WorkpieceToTool
from cosim.wire.Payload import Payload

from .errors import ProtocolError

IDENTIFIER = b"CSM1"
PROTOCOL_MAJOR, PROTOCOL_MINOR = 1, 0
ROLE_WORKPIECE, ROLE_TOOL = 1, 2
CONTROL_CHECKPOINT, CONTROL_FINISH, CONTROL_ABORT = 1, 2, 3
ROLE_NAMES = {0: "Unknown", 1: "Workpiece", 2: "Tool"}
PAYLOAD_NAMES = {Payload.Hello: "Hello", Payload.InterfaceDefinition: "InterfaceDefinition",
                 Payload.WorkpieceToTool: "WorkpieceToTool", Payload.ToolToWorkpiece: "ToolToWorkpiece",
                 Payload.Control: "Control"}

# Field kinds: scalar (struct format), "string", "strings" (vector of strings), or a vector
# ("vector", element struct format). Slot = position in the schema's table.
SCALAR_SIZE = {"B": 1, "H": 2, "I": 4, "Q": 8, "d": 8}
TABLES = {
    Payload.Hello: ("hello", [("protocol_major", "H"), ("protocol_minor", "H"), ("solver_name", "string"),
                              ("solver_version", "string"), ("role", "B"), ("scene_hash", "Q"),
                              ("units", "string"), ("capabilities", "strings")]),
    Payload.InterfaceDefinition: ("interface", [
        ("node_ids", ("vector", "I")), ("node_x", ("vector", "d")), ("node_y", ("vector", "d")),
        ("segment_nodes", ("vector", "I")), ("segment_may_contact", ("vector", "B")),
        ("initial_position_x", "d"), ("initial_position_y", "d"), ("velocity_x", "d"), ("velocity_y", "d"),
        ("initial_temperature", "d")]),
    Payload.WorkpieceToTool: ("window", [
        ("window_index", "Q"), ("start_time", "d"), ("length", "d"), ("tool_position_x", "d"),
        ("tool_position_y", "d"), ("contact_matrix_aa", ("vector", "d")),
        ("contact_matrix_ab", ("vector", "d")), ("contact_matrix_bb", ("vector", "d")),
        ("weighted_temperature_a", ("vector", "d")),
        ("weighted_temperature_b", ("vector", "d")), ("friction_heat_a", ("vector", "d")),
        ("friction_heat_b", ("vector", "d")), ("heat_out_of_workpiece", "d"), ("friction_heat_to_tool", "d")]),
    Payload.ToolToWorkpiece: ("result", [("window_index", "Q"), ("boundary_temperature", ("vector", "d")),
                                         ("heat_into_tool", "d"), ("tool_internal_energy", "d")]),
    Payload.Control: ("control", [("kind", "B"), ("window_index", "Q"), ("reason", "string")]),
}
WINDOW_SEGMENT_ARRAYS = ["contact_matrix_aa", "contact_matrix_ab", "contact_matrix_bb",
                         "weighted_temperature_a", "weighted_temperature_b", "friction_heat_a", "friction_heat_b"]


def _camel(name: str) -> str:
    return "".join(word.capitalize() for word in name.split("_"))


# ------------------------------------------------------------------------------------ checking


class _Verifier:
    """Bounds of every offset, table, vector and string that the reader will touch."""

    def __init__(self, buf: bytes):
        self.buf, self.size = buf, len(buf)

    def bad(self, what: str):
        raise ProtocolError("buffer", "a valid FlatBuffers Message", what)

    def u(self, fmt: str, at: int) -> int:
        width = SCALAR_SIZE[fmt] if fmt in SCALAR_SIZE else struct.calcsize("<" + fmt)
        if at < 0 or at + width > self.size:
            self.bad(f"a read of {width} bytes at {at}, beyond its {self.size} bytes")
        return struct.unpack_from("<" + fmt, self.buf, at)[0]

    def table(self, position: int) -> tuple[int, int, int]:
        """(table position, vtable position, vtable size) of the table at `position`."""
        if position % 4:
            self.bad(f"a table at the misaligned offset {position}")
        vtable = position - self.u("i", position)
        vtable_size, table_size = self.u("H", vtable), self.u("H", vtable + 2)
        if vtable % 2 or vtable_size < 4 or vtable_size % 2 or vtable + vtable_size > self.size:
            self.bad(f"a malformed vtable at {vtable}")
        if table_size < 4 or position + table_size > self.size:
            self.bad(f"a table of {table_size} bytes at {position}, beyond the buffer")
        self.table_size = table_size
        return position, vtable, vtable_size

    def field(self, table: tuple[int, int, int], slot: int, width: int) -> int:
        """Absolute position of the field, or 0 when absent; checks it lies inside the table."""
        position, vtable, vtable_size = table
        entry = 4 + 2 * slot
        if entry + 2 > vtable_size:
            return 0
        offset = self.u("H", vtable + entry)
        if offset == 0:
            return 0
        table_size = self.u("H", vtable + 2)
        if offset + width > table_size:
            self.bad(f"field {slot} of the table at {position} beyond the table")
        return position + offset

    def target(self, at: int) -> int:
        return at + self.u("I", at)

    def vector(self, at: int, element_size: int) -> tuple[int, int]:
        start = self.target(at)
        if start % 4:
            self.bad(f"a vector at the misaligned offset {start}")
        count = self.u("I", start)
        if start + 4 + count * element_size > self.size:
            self.bad(f"a vector of {count} elements at {start}, beyond the buffer")
        return start + 4, count

    def string(self, at: int) -> None:
        data, count = self.vector(at, 1)
        if data + count >= self.size or self.buf[data + count] != 0:
            self.bad(f"a string at {data - 4} without its terminating zero")


def check_buffer(buf: bytes):
    """Steps 2-4 of the document's list: identifier, bounds of everything, the union.
    Returns (payload type, payload table position)."""
    if len(buf) < 8:
        raise ProtocolError("buffer", "a FlatBuffers message of at least 8 bytes", f"{len(buf)} bytes")
    if buf[4:8] != IDENTIFIER:
        received = buf[4:8].decode("latin-1").encode("unicode_escape").decode("ascii")
        raise ProtocolError("buffer.file_identifier", '"CSM1"', f'"{received}"')
    verifier = _Verifier(buf)
    root = verifier.table(verifier.u("I", 0))
    type_at = verifier.field(root, 0, 1)
    payload_type = verifier.u("B", type_at) if type_at else 0
    payload_at = verifier.field(root, 1, 4)
    if payload_type not in TABLES:
        raise ProtocolError("message.payload", "a known payload type (1..5)", f"type {payload_type}")
    if not payload_at:
        raise ProtocolError("message.payload", f"a {PAYLOAD_NAMES[payload_type]} table", "none (a null payload)")
    table = verifier.table(verifier.target(payload_at))
    prefix, fields = TABLES[payload_type]
    for slot, (name, kind) in enumerate(fields):
        if isinstance(kind, tuple):
            at = verifier.field(table, slot, 4)
            if at:
                data, count = verifier.vector(at, SCALAR_SIZE[kind[1]])
                if kind[1] == "d" and count > 0 and data % 8:  # step 6
                    raise ProtocolError(f"{prefix}.{name}", "a vector of 8-byte aligned doubles",
                                        "a misaligned vector")
        elif kind == "string":
            at = verifier.field(table, slot, 4)
            if at:
                verifier.string(at)
        elif kind == "strings":
            at = verifier.field(table, slot, 4)
            if at:
                data, count = verifier.vector(at, 4)
                for i in range(count):
                    verifier.string(data + 4 * i)
        else:
            verifier.field(table, slot, SCALAR_SIZE[kind])
    return payload_type, table[0]


def _read(buf: bytes, payload_type: int, position: int) -> dict:
    """Every field through the generated accessors (after check_buffer): numpy copies of vectors,
    None for an absent vector or string."""
    obj = getattr(MODULES[payload_type], PAYLOAD_NAMES[payload_type])()
    obj.Init(buf, position)
    values = {}
    for slot, (name, kind) in enumerate(TABLES[payload_type][1]):
        present = obj._tab.Offset(4 + 2 * slot) != 0
        if isinstance(kind, tuple):
            values[name] = np.array(getattr(obj, _camel(name) + "AsNumpy")(), copy=True) if present else None
            if present and getattr(obj, _camel(name) + "Length")() == 0:
                values[name] = np.zeros(0)
        elif kind == "string":
            text = getattr(obj, _camel(name))()
            limit = REASON_LIMIT if name == "reason" else NAME_LIMIT
            values[name] = partner_text(text, limit) if text is not None else None
        elif kind == "strings":
            values[name] = [partner_text(getattr(obj, _camel(name))(i), NAME_LIMIT)
                            for i in range(getattr(obj, _camel(name) + "Length")())]
        else:
            values[name] = getattr(obj, _camel(name))()
    return values


@dataclass
class Received:
    kind: int  # Payload type
    fields: dict

    @property
    def kind_name(self) -> str:
        return PAYLOAD_NAMES[self.kind]


NAME_LIMIT, REASON_LIMIT = 128, 1024  # [B] of a partner's Hello strings and of an Abort's reason


def partner_text(raw: bytes, limit: int) -> str:
    """A partner's free text as it may enter the logs (the C++ sides' partner_text): control
    characters (a line break could forge a log line) as '?', at most `limit` bytes, the rest counted."""
    cut = bytes(b if b >= 0x20 and b != 0x7F else 0x3F for b in raw[:limit])
    text = cut.decode("utf-8", "replace")
    return text + (f" ... ({len(raw)} bytes in all)" if len(raw) > limit else "")


def decode(buf: bytes) -> Received:
    payload_type, position = check_buffer(buf)
    return Received(payload_type, _read(buf, payload_type, position))


def require_finite(prefix: str, name: str, value, positive: bool = False) -> None:
    """Step 7 for one field: finite (and > 0 where the document says so), naming the element."""
    array = np.atleast_1d(np.asarray(value, dtype=np.float64))
    bad = ~np.isfinite(array) | ((array <= 0) if positive else False)
    if bad.any():
        i = int(np.argmax(bad))
        where = f"{prefix}.{name}" + (f"[{i}]" if np.ndim(value) else "")
        wanted = "a finite number > 0" if positive else "a finite number"
        raise ProtocolError(where, wanted, "%.17g" % array[i] if np.isfinite(array[i]) else str(array[i]))


def check_window(fields: dict, segments: int) -> None:
    """Steps 5 and 7 for a WorkpieceToTool: arrays present, of S values, every value finite."""
    for name in WINDOW_SEGMENT_ARRAYS:
        if fields[name] is None:
            raise ProtocolError(f"window.{name}", f"an array of {segments} values", "none (absent)")
        if len(fields[name]) != segments:
            raise ProtocolError(f"window.{name}.length", str(segments), str(len(fields[name])))
    for name in ["start_time", "tool_position_x", "tool_position_y", "heat_out_of_workpiece",
                 "friction_heat_to_tool"] + WINDOW_SEGMENT_ARRAYS:
        require_finite("window", name, fields[name])
    require_finite("window", "length", fields["length"], positive=True)


# ------------------------------------------------------------------------------------ encoding


NUMPY_TYPES = {"B": np.uint8, "H": np.uint16, "I": np.uint32, "Q": np.uint64, "d": np.float64}
MODULES = {Payload.Hello: Hello, Payload.InterfaceDefinition: InterfaceDefinition,
           Payload.WorkpieceToTool: WorkpieceToTool, Payload.ToolToWorkpiece: ToolToWorkpiece,
           Payload.Control: Control}


def encode(payload_type: int, values: dict) -> bytes:
    """A Message with one payload table, every field of `values` (names as in the schema) set
    through the generated builder functions; vectors from anything numpy takes."""
    module, table = MODULES[payload_type], PAYLOAD_NAMES[payload_type]
    fields = TABLES[payload_type][1]
    builder = flatbuffers.Builder(1024)
    builder.ForceDefaults(True)
    offsets = {}
    for name, kind in fields:  # vectors and strings first: they cannot be built inside the table
        if name not in values:
            continue
        if isinstance(kind, tuple):
            offsets[name] = builder.CreateNumpyVector(np.asarray(values[name], dtype=NUMPY_TYPES[kind[1]]).ravel())
        elif kind == "string":
            offsets[name] = builder.CreateString(values[name])
        elif kind == "strings":
            strings = [builder.CreateString(text) for text in values[name]]
            builder.StartVector(4, len(strings), 4)
            for offset in reversed(strings):
                builder.PrependUOffsetTRelative(offset)
            offsets[name] = builder.EndVector()
    getattr(module, f"{table}Start")(builder)
    for name, _ in fields:
        if name in values:
            getattr(module, f"{table}Add{_camel(name)}")(builder, offsets.get(name, values[name]))
    payload = getattr(module, f"{table}End")(builder)
    Message.MessageStart(builder)
    Message.MessageAddPayloadType(builder, payload_type)
    Message.MessageAddPayload(builder, payload)
    builder.Finish(Message.MessageEnd(builder), file_identifier=IDENTIFIER)
    return bytes(builder.Output())


def encode_hello(solver_name: str, solver_version: str, role: int, scene_hash: int,
                 capabilities: list[str], major: int = PROTOCOL_MAJOR) -> bytes:
    return encode(Payload.Hello, dict(protocol_major=major, protocol_minor=PROTOCOL_MINOR, solver_name=solver_name,
                                      solver_version=solver_version, role=role, scene_hash=scene_hash, units="SI",
                                      capabilities=capabilities))


def encode_interface(node_ids, node_x, node_y, segment_nodes, segment_may_contact,
                     initial_position, velocity, initial_temperature) -> bytes:
    return encode(Payload.InterfaceDefinition, dict(
        node_ids=node_ids, node_x=node_x, node_y=node_y, segment_nodes=segment_nodes,
        segment_may_contact=segment_may_contact, initial_position_x=initial_position[0],
        initial_position_y=initial_position[1], velocity_x=velocity[0], velocity_y=velocity[1],
        initial_temperature=initial_temperature))


def encode_result(window_index: int, boundary_temperature, heat_into_tool: float,
                  tool_internal_energy: float) -> bytes:
    return encode(Payload.ToolToWorkpiece, dict(window_index=window_index, boundary_temperature=boundary_temperature,
                                                heat_into_tool=heat_into_tool,
                                                tool_internal_energy=tool_internal_energy))


def encode_control(kind: int, window_index: int, reason: str = "") -> bytes:
    return encode(Payload.Control, dict(kind=kind, window_index=window_index, reason=reason))
