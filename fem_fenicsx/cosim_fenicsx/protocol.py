"""The tool's side of the coupling protocol (docs/protocol.md) over one ZeroMQ PAIR socket:
endpoint rules, socket options, the handshake checks, deadlines by poll, a socket monitor that
sees the partner leave, the state machine of the windows, and aborts both ways."""

from __future__ import annotations

import ipaddress
import logging
import os
import re
import stat
import time

import numpy as np
import zmq
from zmq.utils.monitor import recv_monitor_message

from . import wire
from .config import ChannelSettings
from .errors import InputError, PartnerAborted, PartnerError, ProtocolError
from .stop import raise_if_stop_requested

log = logging.getLogger("fenicsx_partner")
STOP_CHECK_S = 0.1  # [s] the longest a wait goes without looking at the stop flag


def check_endpoint(endpoint: str, named_by_scene: bool) -> None:
    """ipc:///absolute/path (< 108 characters) or tcp://host:port on loopback (exit 2 otherwise)."""
    if endpoint.startswith("ipc://"):
        path = endpoint[len("ipc://"):]
        if not path.startswith("/"):
            raise InputError(f"endpoint '{endpoint}': an ipc path must be absolute (ipc:///path.sock)")
        if len(path) >= 108:
            raise InputError(f"endpoint '{endpoint}': the ipc path is {len(path)} characters, at most 107")
        return
    match = re.fullmatch(r"tcp://(\[[^\]]+\]|[^:\[\]]+):(\d+)", endpoint)
    if not match:
        raise InputError(f"endpoint '{endpoint}': expected ipc:///path.sock or tcp://host:port")
    host, port = match.group(1).strip("[]"), int(match.group(2))
    if not 1 <= port <= 65535:
        raise InputError(f"endpoint '{endpoint}': port {port} outside 1..65535")
    if host in ("*", "0.0.0.0", "::"):
        raise InputError(f"endpoint '{endpoint}': would listen on all interfaces without CURVE encryption: refused")
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        where = "named by the scene" if named_by_scene else "given on the command line only"
        raise InputError(f"endpoint '{endpoint}' ({where}) leaves the machine, which needs ZeroMQ CURVE; "
                         "the FEniCSx partner has no CURVE support: use ipc:// or a loopback address")


class ToolChannel:
    """The bound PAIR socket, its monitor (the partner's connection fd) and bounded sends/receives."""

    def __init__(self, settings: ChannelSettings, endpoint: str):
        self.settings, self.endpoint = settings, endpoint
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.PAIR)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.HEARTBEAT_IVL, int(round(settings.heartbeat_interval * 1000)))
        self.socket.setsockopt(zmq.HEARTBEAT_TIMEOUT, int(round(settings.heartbeat_timeout * 1000)))
        self.socket.setsockopt(zmq.HEARTBEAT_TTL, int(round(settings.heartbeat_timeout * 1000)))
        self.socket.setsockopt(zmq.MAXMSGSIZE, settings.max_message_bytes)
        self.monitor = self.socket.get_monitor_socket(zmq.EVENT_ACCEPTED | zmq.EVENT_DISCONNECTED)
        self.partner_fd: int | None = None
        self.partner_gone = False
        self.bound_file = None
        # An ipc socket file is created owner-only (0600): the connecting side refuses a socket
        # that group or others may write to (docs/protocol.md, Security).
        mask = os.umask(0o177)
        try:
            self.socket.bind(endpoint)
            if endpoint.startswith("ipc://"):
                self.bound_file = endpoint[len("ipc://"):]
        except zmq.ZMQError as error:
            self.close()
            raise InputError(f"endpoint '{endpoint}': cannot bind: {error}") from None
        finally:
            os.umask(mask)

    def _read_monitor(self) -> None:
        while self.monitor.poll(0):
            event = recv_monitor_message(self.monitor)
            if event["event"] == zmq.EVENT_ACCEPTED and self.partner_fd is None:
                self.partner_fd = event["value"]
            elif event["event"] == zmq.EVENT_DISCONNECTED and event["value"] == self.partner_fd:
                self.partner_gone = True

    def _lost(self) -> PartnerError:
        return PartnerError("the connection to the partner was lost (it closed, crashed or stopped "
                            "answering ZeroMQ heartbeats)")

    def receive(self, timeout: float, what: str) -> bytes:
        """The next message within `timeout` seconds; a message that came before the partner
        left is still delivered."""
        deadline = time.monotonic() + timeout
        poller = zmq.Poller()
        poller.register(self.socket, zmq.POLLIN)
        poller.register(self.monitor, zmq.POLLIN)
        while True:
            raise_if_stop_requested(f"while waiting for {what}")
            remaining = deadline - time.monotonic()
            events = dict(poller.poll(int(min(remaining, STOP_CHECK_S) * 1000) if remaining > 0 else 0))
            if self.socket in events:
                return self.socket.recv(copy=True)
            if self.monitor in events:
                self._read_monitor()
            if self.partner_gone:
                try:
                    return self.socket.recv(zmq.NOBLOCK)
                except zmq.Again:
                    raise self._lost() from None
            if deadline - time.monotonic() <= 0:
                if self.partner_fd is None:
                    raise PartnerError(f"no {what} within {timeout:g} s: the partner never connected "
                                       f"to {self.endpoint}")
                raise PartnerError(f"no {what} within {timeout:g} s: the partner stopped answering")

    def send(self, data: bytes, timeout: float, stoppable: bool = True) -> None:
        """Within `timeout` seconds; a stop signal ends the wait unless not `stoppable` (the abort
        that tells the partner of the stop)."""
        deadline = time.monotonic() + timeout
        while True:
            if stoppable:
                raise_if_stop_requested("while waiting to send to the partner")
            self._read_monitor()
            if self.partner_gone:
                raise self._lost()
            try:
                self.socket.send(data, zmq.NOBLOCK, copy=False)
                return
            except zmq.Again:
                if time.monotonic() > deadline:
                    if self.partner_fd is None:
                        raise PartnerError(f"the partner never connected to {self.endpoint} within "
                                           f"{timeout:g} s") from None
                    raise PartnerError(f"could not send within {timeout:g} s: the partner does not read") from None
                self.socket.poll(50, zmq.POLLOUT)

    def drain(self, seconds: float) -> None:
        """Reads and drops whatever comes until the partner leaves or `seconds` pass (a stop
        signal does not cut it short: this is the way out)."""
        deadline = time.monotonic() + seconds
        while not self.partner_gone and time.monotonic() < deadline:
            if self.socket.poll(int(max(0.0, min(deadline - time.monotonic(), STOP_CHECK_S)) * 1000), zmq.POLLIN):
                try:
                    self.socket.recv(zmq.NOBLOCK)
                except zmq.Again:
                    pass
            self._read_monitor()

    def close(self, linger_ms: int = 0) -> None:
        if self.socket.closed:
            return
        try:
            self.socket.disable_monitor()
        except zmq.ZMQError:
            pass
        self.monitor.close(0)
        self.socket.close(linger_ms)
        self.context.term()
        # libzmq 4.3.4 leaves the socket file of a bound ipc endpoint behind: remove ours (the
        # connecting side may be removing it at the same moment).
        if self.bound_file:
            try:
                if stat.S_ISSOCK(os.stat(self.bound_file).st_mode):
                    os.unlink(self.bound_file)
            except FileNotFoundError:
                pass


class ToolSession:
    """Handshake, interface, then the workpiece drives: windows, checkpoints, finish; abort."""

    def __init__(self, settings: ChannelSettings, endpoint: str, scene_hash: int):
        check_endpoint(endpoint, settings.endpoint_named_by_scene and endpoint == settings.endpoint)
        self.settings, self.scene_hash = settings, scene_hash
        self.channel = ToolChannel(settings, endpoint)
        self.next_window = 0
        self.segments = 0
        self.partner_aborted = False
        self.finished = False
        self.first_window_pending = True

    # -- handshake and interface
    def handshake(self, solver_name: str, solver_version: str) -> dict:
        deadline = self.settings.connect_deadline
        self.channel.send(wire.encode_hello(solver_name, solver_version, wire.ROLE_TOOL, self.scene_hash,
                                            ["serial-explicit", "checkpoint"]), deadline)
        message = self._receive(deadline, "Hello")
        if message.kind != wire.Payload.Hello:
            raise ProtocolError("message.payload", "Hello first", message.kind_name)
        hello = message.fields
        if hello["protocol_major"] != wire.PROTOCOL_MAJOR:
            raise ProtocolError("hello.protocol_major", str(wire.PROTOCOL_MAJOR), str(hello["protocol_major"]))
        if hello["role"] != wire.ROLE_WORKPIECE:
            raise ProtocolError("hello.role", "Workpiece", wire.ROLE_NAMES.get(hello["role"], str(hello["role"])))
        if hello["units"] != "SI":
            raise ProtocolError("hello.units", '"SI"', f'"{hello["units"]}"')
        if hello["scene_hash"] != self.scene_hash:
            raise ProtocolError("hello.scene_hash", f"{self.scene_hash:016x}", f"{hello['scene_hash']:016x} "
                                "(the partners do not run the same scene and overrides)")
        return hello

    def send_interface(self, node_ids, node_x, node_y, segment_nodes, may_contact, initial_position,
                       velocity, initial_temperature) -> None:
        self.segments = len(may_contact)
        self.nodes = len(node_ids)
        self.channel.send(wire.encode_interface(node_ids, node_x, node_y, segment_nodes, may_contact,
                                                initial_position, velocity, initial_temperature),
                          self.settings.connect_deadline)

    # -- the windows
    def _receive(self, timeout: float, what: str) -> wire.Received:
        message = wire.decode(self.channel.receive(timeout, what))
        if message.kind == wire.Payload.Control and message.fields["kind"] == wire.CONTROL_ABORT:
            self.partner_aborted = True
            raise PartnerAborted(f"the partner aborted: {message.fields['reason'] or '(no reason given)'}")
        return message

    def receive_event(self) -> tuple[str, dict]:
        """('window', fields) | ('checkpoint', {}) | ('finish', {}): the next thing the workpiece wants."""
        timeout = self.settings.connect_deadline if self.first_window_pending else self.settings.receive_deadline
        message = self._receive(timeout, f"message for window {self.next_window}")
        self.first_window_pending = False
        if message.kind == wire.Payload.WorkpieceToTool:
            window = message.fields
            wire.check_window(window, self.segments)
            if window["window_index"] != self.next_window:
                raise ProtocolError("window.window_index", str(self.next_window), str(window["window_index"]))
            return "window", window
        if message.kind == wire.Payload.Control:
            control = message.fields
            kinds = {wire.CONTROL_CHECKPOINT: "checkpoint", wire.CONTROL_FINISH: "finish"}
            if control["kind"] not in kinds:
                raise ProtocolError("control.kind", "Checkpoint, Finish or Abort", str(control["kind"]))
            if control["window_index"] != self.next_window:
                raise ProtocolError("control.window_index", str(self.next_window), str(control["window_index"]))
            return kinds[control["kind"]], control
        raise ProtocolError("message.payload", "WorkpieceToTool or Control", message.kind_name)

    def send_result(self, boundary_temperature: np.ndarray, heat_into_tool: float, internal_energy: float) -> None:
        self.channel.send(wire.encode_result(self.next_window, boundary_temperature, heat_into_tool,
                                             internal_energy), self.settings.receive_deadline)
        self.next_window += 1

    def confirm_checkpoint(self) -> None:
        self.channel.send(wire.encode_control(wire.CONTROL_CHECKPOINT, self.next_window),
                          self.settings.receive_deadline)

    def acknowledge_finish(self) -> None:
        self.channel.send(wire.encode_control(wire.CONTROL_FINISH, self.next_window), self.settings.receive_deadline)
        self.finished = True

    # -- the end
    def abort(self, reason: str) -> None:
        """Best effort: tell the partner why (0.2 s to queue it), read until it leaves (0.5 s)."""
        if self.partner_aborted or self.channel.partner_gone or self.channel.socket.closed:
            return
        line = " ".join(reason.split())[:1000]
        try:
            self.channel.send(wire.encode_control(wire.CONTROL_ABORT, self.next_window, line), 0.2,
                              stoppable=False)
        except PartnerError:
            return
        self.channel.drain(0.5)

    def close(self) -> None:
        self.channel.close(1000 if self.finished else 0)
