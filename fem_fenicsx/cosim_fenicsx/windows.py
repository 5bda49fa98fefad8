"""A window from the workpiece against the scene both sides read: its length, start time and
index the scene's windows' (as fem_solver checks them, fem_solver/src/partner_run.cpp), and a
whole number of FEM steps, at most fem.max_steps_per_window; else a protocol error (exit 3)."""

from __future__ import annotations

from .config import SceneWindows
from .errors import ProtocolError
from .units import count_text, with_unit


def check_scene_window(window: dict, scene: SceneWindows) -> None:
    """Its index below the scene's count, its length the scene's, its start index x length."""
    def digits(a: float, b: float) -> int:  # ten where the values are close (else both print alike)
        return 10 if abs(a - b) < 1e-3 * abs(b) else 4

    index, length, start_time = window["window_index"], window["length"], window["start_time"]
    rule = (f"coupling.window_steps x sph.time.max_dt = {scene.steps} x "
            f"{with_unit(scene.length / scene.steps, 's')}")
    if not index < scene.count:
        raise ProtocolError("window.window_index", f"below the scene's window count {scene.count} "
                            f"(sph.time.end / window length {with_unit(scene.length, 's')})", str(index))
    if not abs(length - scene.length) <= 1e-9 * scene.length:
        raise ProtocolError("window.length", f"the scene's window {with_unit(scene.length, 's')} ({rule})",
                            with_unit(length, "s", digits(length, scene.length)), f"window {index}")
    start = index * scene.length
    if not abs(start_time - start) <= 1e-9 * (start + scene.length):
        raise ProtocolError("window.start_time", "window_index x the scene's window length = "
                            f"{with_unit(start, 's', digits(start + scene.length, start_time))}",
                            with_unit(start_time, "s", digits(start_time, start + scene.length)),
                            f"window {index}")


def whole_steps(length: float, time_step: float, max_steps: int) -> int:
    """The window's number of FEM steps; a window that is not a whole number of them, or asks for
    more than fem.max_steps_per_window (a window that does not fit the scene), is refused."""
    count = length / time_step
    if not count <= max_steps * (1 + 1e-9):
        raise ProtocolError("window.length", f"at most fem.max_steps_per_window = {count_text(max_steps)} steps "
                            f"of fem.time_step = {with_unit(time_step, 's')}",
                            f"{with_unit(length, 's')} ({count_text(count)} steps)")
    steps = int(round(count))
    if steps < 1 or abs(steps * time_step - length) > 1e-9 * length:
        raise ProtocolError("window.length", f"a whole number of fem.time_step = {with_unit(time_step, 's')}",
                            f"{with_unit(length, 's')} ({count_text(count)} steps)")
    return steps
