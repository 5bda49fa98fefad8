"""fenicsx_partner: the command line and the run. Binds the endpoint, greets the workpiece, sends
the tool's boundary, answers every window with one dolfinx solve per FEM step, acknowledges the
finish; every expected failure is one line on stderr and its exit code (0/1/2/3/4)."""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time

import numpy as np

from . import __version__
from .boundary import check_mesh, extract_boundary, require_groups, segments_in
from .config import read_settings
from .errors import CosimError, InputError, InternalError, NumericalError, ProtocolError
from .msh import read_msh
from .scene import Scene
from .stop import StopRequested, install_stop_handlers, raise_if_stop_requested, signal_name, stop_behind
from .windows import check_scene_window, whole_steps

PROGRAM = "fenicsx_partner"
log = logging.getLogger(PROGRAM)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and exit 2, not argparse's usage block
        raise InputError(f"command line: {message} (see --help)")


def parse(argv):
    parser = _Parser(prog=PROGRAM, description="The FEM tool partner of the cosim coupling on FEniCSx "
                     "(dolfinx): binds the endpoint, the workpiece connects.")
    parser.add_argument("--scene", required=True, help="scene file (TOML)")
    parser.add_argument("--endpoint", help="ipc:///path.sock or tcp://host:port (overrides coupling.channel.endpoint)")
    parser.add_argument("--out", help="output folder (summary.json, probes.csv, energy.csv, tool.pvd)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="scene override (repeatable, applied in order before the hash)")
    parser.add_argument("--mesh", help="tool mesh (MSH 4.1) for a scene that gives the tool by geometry")
    parser.add_argument("--check", action="store_true", help="validate the scene's tool tables, mesh and probes "
                        "(builds the dolfinx model, so its forms are compiled and cached), exit")
    parser.add_argument("--print-scene-hash", action="store_true", help="print the scene hash (16 hex digits), exit")
    parser.add_argument("--print-canonical-text", action="store_true", help="print the scene's canonical text, exit")
    parser.add_argument("--log-level", default="info", choices=["debug", "info", "warn", "error"])
    return parser.parse_args(argv)


def resolve_mesh(file: str, scene_file: str) -> str:
    """A relative mesh path is relative to the working directory (as fem_solver reads it)."""
    if os.path.isabs(file) or os.path.exists(file):
        return file
    raise InputError(f"{scene_file}: tool.mesh = \"{file}\" does not exist (relative paths are from the "
                     f"working directory, {os.getcwd()})")


def load(args):
    scene = Scene(args.scene, args.set)
    settings = read_settings(scene, args.mesh)
    mesh = read_msh(resolve_mesh(settings.mesh_file, args.scene))
    check_mesh(mesh)
    boundary = extract_boundary(mesh)
    require_groups(mesh, settings.contact_groups, "fem.boundary.contact")
    require_groups(mesh, settings.dirichlet_groups, "fem.boundary.dirichlet")
    for i, entry in enumerate(settings.convection):
        require_groups(mesh, entry.groups, f"fem.boundary.convection[{i}].groups")
    return scene, settings, mesh, boundary


def run(args) -> int:
    scene = Scene(args.scene, args.set)
    if args.print_scene_hash:
        print(f"{scene.canonical_hash():016x}")
        return 0
    if args.print_canonical_text:
        sys.stdout.write(scene.canonical_text())
        return 0
    scene, settings, mesh, boundary = load(args)
    if args.check:  # builds the dolfinx model too: probes inside the mesh, forms compiled and cached
        from .tool_model import ToolModel

        ToolModel(settings, mesh, boundary)
        log.info(f"{args.scene}: the scene is valid for {PROGRAM} ({len(mesh.points)} nodes, "
                 f"{len(mesh.triangles)} triangles, {len(boundary.segments)} boundary segments)")
        return 0
    endpoint = args.endpoint or settings.channel.endpoint
    if not endpoint:
        raise InputError(f"{args.scene}: no endpoint: give --endpoint or [coupling.channel] endpoint")
    if not args.out:
        raise InputError("command line: --out DIR is required for a run")
    return serve(args, scene, settings, mesh, boundary, endpoint)


def serve(args, scene, settings, mesh, boundary, endpoint) -> int:
    from .outputs import RunOutputs
    from .protocol import ToolSession

    scene_hash = scene.canonical_hash()
    outputs = RunOutputs(args.out, [p.name for p in settings.probes],
                         bool(settings.dirichlet_groups) or bool(settings.convection))
    session = None
    state = dict(windows=0, heat=0.0, friction=0.0, claimed=0.0, claimed_friction=0.0, peak=settings.initial_temperature,
                 solve_time=0.0, model=None)
    try:
        session = ToolSession(settings.channel, endpoint, scene_hash)
        answer_windows(args, session, settings, mesh, boundary, outputs, state)
    except Exception as error:
        # The partner first (it stops waiting), then the record of why and how far; a failure
        # that follows a stop signal (the partner gone, a wait cut short) is recorded as the stop.
        stop = stop_behind(error)
        failure = stop or error
        if session is not None:
            session.abort(f"{PROGRAM}: {describe(failure)}")
            session.close()
        try:
            finish_outputs(outputs, state, failure_record(failure),
                           lambda outcome: summary_fields(args, scene, settings, mesh, boundary, endpoint, state,
                                                          outcome))
        except Exception as also:  # the failure is what the run ends with; this is a warning
            log.warning(f"the outputs after the failure: {also}")
        if stop is not None:
            raise stop from None
        raise
    session.close()
    finish_outputs(outputs, state, {"status": "completed", "exit_code": 0},
                   lambda outcome: summary_fields(args, scene, settings, mesh, boundary, endpoint, state, outcome))
    return 0


def answer_windows(args, session, settings, mesh, boundary, outputs, state) -> None:
    """Handshake, interface, then every window until the workpiece's finish."""
    hello = session.handshake(PROGRAM, __version__)
    log.info(f"partner {hello['solver_name']} {hello['solver_version']} (protocol "
             f"{hello['protocol_major']}.{hello['protocol_minor']}) on {session.channel.endpoint}")
    from .tool_model import ToolModel  # dolfinx: imported after the handshake (a second or two)

    model = ToolModel(settings, mesh, boundary)
    state["model"] = model
    log.info(f"tool mesh {settings.mesh_file}: {len(mesh.points)} nodes, {len(mesh.triangles)} triangles, "
             f"{len(boundary.segments)} boundary segments; {settings.scheme}, "
             f"{'lumped' if settings.lumped_mass else 'consistent'} mass, PETSc LU")
    contact = segments_in(boundary, settings.contact_groups)
    points = mesh.points[boundary.node_index]
    session.send_interface(mesh.node_tags[boundary.node_index], points[:, 0], points[:, 1], boundary.segments,
                           contact.astype(np.uint8), settings.initial_position, settings.velocity,
                           settings.initial_temperature)
    initial_energy = state["initial_energy"] = model.internal_energy()
    outputs.row(0.0, model.probe_temperatures(), model.peak_temperature(), 0.0, 0.0, initial_energy,
                initial_energy)
    outputs.frame(model, 0.0)
    while True:
        raise_if_stop_requested(f"before answering window {session.next_window}")
        kind, message = session.receive_event()
        if kind == "finish":
            session.acknowledge_finish()
            break
        if kind == "checkpoint":
            outputs.checkpoint(window_index=session.next_window, time=model.time, temperature=model.T.x.array,
                               dof_of_node=model.dof_of_node)
            session.confirm_checkpoint()
            continue
        window = message
        if settings.scene_windows is not None:
            check_scene_window(window, settings.scene_windows)
        steps = whole_steps(window["length"], settings.time_step, settings.max_steps_per_window)
        if abs(window["start_time"] - model.time) > 1e-9 * max(window["length"], abs(model.time)):
            log.warning(f"window {window['window_index']} starts at {window['start_time']:.17g} s, "
                        f"the tool is at {model.time:.17g} s")
        began = time.perf_counter()
        heat, friction = model.advance(window, steps)
        state["solve_time"] += time.perf_counter() - began
        temperature = model.boundary_temperature()
        bad = ~np.isfinite(temperature) | (temperature <= 0)
        if bad.any():
            k = int(np.argmax(bad))
            raise NumericalError(f"result.boundary_temperature[{k}] = {temperature[k]} K (expected finite, > 0)")
        energy = model.internal_energy()
        if not (math.isfinite(heat) and math.isfinite(energy)):
            raise NumericalError(f"window {window['window_index']}: heat into the tool {heat} J/m, "
                                 f"internal energy {energy} J/m")
        session.send_result(temperature, heat, energy)
        state["windows"] += 1
        state["heat"] += heat
        state["friction"] += friction
        state["claimed"] += window["heat_out_of_workpiece"]
        state["claimed_friction"] += window["friction_heat_to_tool"]
        state["peak"] = max(state["peak"], model.peak_temperature())
        outputs.row(model.time, model.probe_temperatures(), model.peak_temperature(), state["heat"],
                    state["friction"], energy, initial_energy)
        log.debug(f"window {window['window_index']}: heat into the tool {heat:.9g} J/m, the workpiece "
                  f"claims {window['heat_out_of_workpiece'] + window['friction_heat_to_tool']:.9g} J/m")
    log.info(f"finished after {state['windows']} windows ({model.steps} steps), heat into the tool "
             f"{state['heat']:.6g} J/m")


def describe(error: BaseException) -> str:
    return str(error) if isinstance(error, CosimError) else f"internal error: {type(error).__name__}: {error}"


def failure_record(error: BaseException) -> dict:
    """status, exit code, reason (and the signal of a stop): fem_solver's io::record_failure."""
    record = {"status": "stopped" if isinstance(error, StopRequested) else
              "numerical_failure" if isinstance(error, NumericalError) else "failed",
              "exit_code": error.exit_code if isinstance(error, CosimError) else InternalError.exit_code,
              "reason": describe(error)}
    if isinstance(error, StopRequested):
        record["signal"] = signal_name(error.signal)
    return record


def finish_outputs(outputs, state, outcome: dict, summary_of) -> None:
    """The last frame, summary.json (`summary_of(outcome)`), the files closed (the CSVs hold whole
    rows all along). A last frame that cannot be written (a full disk) still leaves the summary,
    which records that failure when the run had none, and is raised after it."""
    failure = None
    try:
        model = state["model"]
        if model is not None:
            try:
                outputs.frame(model, model.time)
            except InputError as error:
                failure = error
                if outcome["status"] == "completed":
                    outcome = failure_record(error)
        outputs.summary(summary_of(outcome))
    finally:
        outputs.close()
    if failure is not None:
        raise failure


def summary_fields(args, scene, settings, mesh, boundary, endpoint, state, outcome: dict) -> dict:
    """fem_solver's summary keys: `outcome` (status, exit code, reason, signal), how far the run
    came (windows_completed, last_complete_window: null before the first), the books."""
    model = state["model"]
    steps = model.steps if model else 0
    energy_change = model.internal_energy() - state["initial_energy"] if "initial_energy" in state else 0.0
    return {
        **outcome, "program": PROGRAM, "mode": "tool_partner",
        "windows_completed": state["windows"],
        "last_complete_window": state["windows"] - 1 if state["windows"] > 0 else None,
        "scene": settings.name, "scene_hash": f"{scene.canonical_hash():016x}", "endpoint": endpoint,
        "backend": "cpu", "device_name": "dolfinx 0.5 / PETSc LU, one MPI rank",
        "scheme": settings.scheme, "mass": "lumped" if settings.lumped_mass else "consistent",
        "linear_solver": "PETSc KSP preonly + PC LU" if settings.theta > 0 else "none (explicit, lumped mass)",
        "nodes": int(len(mesh.points)), "triangles": int(len(mesh.triangles)),
        "interface_segments": int(len(boundary.segments)), "windows": state["windows"], "steps": steps,
        "time_step_s": settings.time_step, "end_time_s": model.time if model else 0.0,
        "linear_iterations": int(getattr(model, "linear_iterations", 0)) if model else 0,
        "solve_wall_time_s": state["solve_time"], "time_per_step_s": state["solve_time"] / steps if steps else 0.0,
        "heat_into_tool_J_per_m": state["heat"], "friction_heat_to_tool_J_per_m": state["friction"],
        "heat_out_of_workpiece_claimed_by_partner_J_per_m": state["claimed"],
        "friction_heat_to_tool_claimed_by_partner_J_per_m": state["claimed_friction"],
        "tool_internal_energy_change_J_per_m": energy_change, "peak_tool_temperature_K": state["peak"],
    }


def main(argv=None) -> int:
    for level in ("debug", "info", "warning", "error"):
        logging.addLevelName(getattr(logging, level.upper()), "warn" if level == "warning" else level)
    logging.getLogger().addHandler(logging.NullHandler())  # the form compiler logs its gcc lines at
    logging.getLogger().setLevel(logging.WARNING)  # info on the root logger: they stay quiet
    handler = logging.StreamHandler(sys.stderr)  # our logger only: the form compiler's build
    handler.setFormatter(logging.Formatter(f"[{PROGRAM}] %(levelname)s: %(message)s"))  # lines stay quiet
    log.addHandler(handler)
    log.propagate = False
    log.setLevel(logging.INFO)
    install_stop_handlers()
    args = None
    try:
        args = parse(sys.argv[1:] if argv is None else argv)
        log.setLevel({"warn": "WARNING"}.get(args.log_level, args.log_level.upper()))
        return run_with_summary(args)
    except CosimError as error:
        print(f"{PROGRAM}: error: {error}", file=sys.stderr)
        return error.exit_code
    except Exception as error:  # a bug: one line, and the traceback only when asked for
        print(f"{PROGRAM}: internal error: {type(error).__name__}: {error}", file=sys.stderr)
        if log.isEnabledFor(logging.DEBUG):
            import traceback

            traceback.print_exc()
        return InternalError.exit_code


def run_with_summary(args) -> int:
    """The run; when it fails before writing a summary.json of its own (its set-up: the scene,
    the mesh, the endpoint) and --out names a folder, a summary.json of the failure there,
    stage "setup" (fem_solver's io::run_with_summary)."""
    from .outputs import summary_written_at, write_json

    path = os.path.join(args.out, "summary.json") if args.out and not (
        args.check or args.print_scene_hash or args.print_canonical_text) else None
    before = summary_written_at(path) if path else None
    try:
        return run(args)
    except Exception as error:
        if path and summary_written_at(path) == before:
            try:
                os.makedirs(args.out, exist_ok=True)
                write_json(path, {**failure_record(error), "program": PROGRAM, "stage": "setup"})
            except (OSError, CosimError):  # no folder to write into: the error message says why
                pass
        raise
