"""The view's server: a viser server on the loopback interface with the scene of
:mod:`serpentine.view.scene` and its controls (timeline, play/pause, camera presets, readouts in
mm and degrees), and for a live history the loop that follows the newest step.

The loop polls the source once per ``period`` seconds; with "follow newest" on (the default for
a live history) every new step is drawn at the next poll, so the view is at most one period
behind the writer.
"""

from __future__ import annotations

import contextlib
import io
import math
import threading

import numpy as np
import viser

from .scene import COLOURS, ArmScene, ramp
from .sources import HistoryFollower, Track

__all__ = ["View", "DEFAULT_PORT", "DEFAULT_PERIOD_S", "camera_presets", "readout", "legend"]

DEFAULT_PORT = 8080
DEFAULT_PERIOD_S = 0.1
HOST = "127.0.0.1"  # loopback only: the view has no authentication


def _hex(rgb) -> str:
    return "#" + "".join(f"{int(c):02x}" for c in rgb)


def legend(measured: bool) -> str:
    """The colour key shown in the panel (and the README's)."""
    lines = [
        "**Colours**",
        "",
        "- sections: chord deviation / (L/2) tan(limit/2): "
        f"<span style='color:{_hex(ramp(0))}'>0</span>, <span style='color:{_hex(ramp(0.5))}'>half</span>, "
        f"<span style='color:{_hex(ramp(1))}'>at the bound</span>",
        "- joints: share of the nearest joint limit used, same colours",
        f"- <span style='color:{_hex(COLOURS['travelled'])}'>path travelled</span>, "
        f"<span style='color:{_hex(COLOURS['ahead'])}'>path ahead</span>, "
        f"<span style='color:{_hex(COLOURS['targets'])}'>targets</span>",
    ]
    if measured:
        lines.append(f"- <span style='color:{_hex(COLOURS['measured'])}'>measured arm</span> (encoders)")
    return "\n".join(lines)


class View:
    """``serpentine view``: serve a Track or a followed history on ``http://127.0.0.1:PORT``.

    Parameters
    ----------
    source : Track or HistoryFollower
    port : int
        0 picks a free port (see :attr:`port`).
    period : float
        Poll period of a live history and frame period of play, s.
    """

    def __init__(self, source, *, port: int = DEFAULT_PORT, period: float = DEFAULT_PERIOD_S):
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ValueError(f"period: expected a number of seconds > 0, got {period!r}")
        self.follower = source if isinstance(source, HistoryFollower) else None
        self.period = float(period)
        # viser prints a banner (and "Server stopped") even when not verbose; the CLI says where
        # the view is in one line of its own.
        with contextlib.redirect_stdout(io.StringIO()):
            self.server = viser.ViserServer(host=HOST, port=port, verbose=False, label="serpentine view")
        self.server.gui.configure_theme(control_width="medium", show_share_button=False)
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.scene: ArmScene | None = None
        self.connections = 0
        self.server.on_client_connect(self._connected)
        self._waiting = self.server.gui.add_markdown("waiting for the history to be written ...")
        if self.follower is not None:
            self.follower.poll()
            source = self.follower.track
        if source is not None:
            self._build(source)
        self._thread = threading.Thread(target=self._loop, name="serpentine-view", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}"

    @property
    def track(self) -> Track | None:
        return None if self.scene is None else self.scene.track

    def _connected(self, client) -> None:
        self.connections += 1
        if self.scene is not None:
            self._camera(client, "oblique")

    # -- the panel --------------------------------------------------------------------------------

    def _build(self, track: Track) -> None:
        with self._lock:
            if self.scene is not None:  # a new run in a followed file: start again
                self.server.scene.reset()
                self.server.gui.reset()
            else:
                self._waiting.remove()
            self.scene = ArmScene(self.server, track)
            gui = self.server.gui
            m = track.manipulator
            gui.add_markdown(
                f"**{track.name}**  \n{m.sections} sections x {m.length[0]:g} mm, "
                f"diameter {2e3 * self.scene.radius:g} mm"
            )
            last = max(track.steps - 1, 0)
            self.slider = gui.add_slider("step", min=0, max=max(last, 1), step=1, initial_value=0)
            self.play = gui.add_button("play", icon=viser.Icon.PLAYER_PLAY)
            self.speed = gui.add_number("steps/s", initial_value=20.0, min=0.1, max=1000.0, step=1.0)
            self.follow = gui.add_checkbox("follow newest", initial_value=track.live, visible=track.live)
            self.cameras = gui.add_button_group("camera", ["along the rail", "top", "side"])
            if self.scene.measured:
                shown = gui.add_checkbox("measured arm", initial_value=True)
                shown.on_update(lambda _: self.scene.show_measured(shown.value))
            self.readout = gui.add_markdown("")
            gui.add_markdown(legend(track.measured_joints is not None))
            for note in track.notes:
                gui.add_markdown(note)
            self.playing = False
            self.slider.on_update(lambda _: self._draw())
            self.play.on_click(lambda _: self._toggle_play())
            self.cameras.on_click(self._camera_clicked)
            self._set_initial_camera()
            if track.live and track.steps:
                self.slider.value = last
            self._draw()

    def _toggle_play(self) -> None:
        self.playing = not self.playing
        self.play.label = "pause" if self.playing else "play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if self.playing else viser.Icon.PLAYER_PLAY
        if self.playing and self.slider.value >= self.track.steps - 1:
            self.slider.value = 0

    def _draw(self) -> None:
        with self._lock:
            track = self.track
            if track is None or track.steps == 0:
                return
            t = int(min(self.slider.value, track.steps - 1))
            self.scene.show(t)
            self.readout.content = readout(track, t)

    # -- cameras ----------------------------------------------------------------------------------

    def presets(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Camera (position, look_at) of every preset for this scene, metres."""
        return camera_presets(self.scene.extent_points())

    def _set_initial_camera(self) -> None:
        position, look_at = self.presets()["oblique"]
        self.server.initial_camera.position = tuple(position)
        self.server.initial_camera.look_at = tuple(look_at)
        self.server.initial_camera.near = 0.01
        self.server.initial_camera.far = 100.0

    def _camera_clicked(self, event) -> None:
        clients = [event.client] if event.client is not None else self.server.get_clients().values()
        for client in clients:
            self._camera(client, self.cameras.value)

    def _camera(self, client, preset: str) -> None:
        position, look_at = self.presets()[preset]
        with client.atomic():
            client.camera.position = tuple(position)
            client.camera.look_at = tuple(look_at)

    # -- the loop: live history, play ----------------------------------------------------------------

    def _loop(self) -> None:
        while not self._stop.wait(self.period):
            try:
                self.tick()
            except Exception as exc:  # keep serving what there is; say in the panel why it stopped
                self.follower = None
                self.server.gui.add_markdown(f"**stopped following:** {exc}")

    def tick(self) -> None:
        """One period: read what a followed history has new, then advance play."""
        if self.follower is not None and self.follower.poll():
            track = self.follower.track
            if self.scene is None or self.scene.track is not track:
                self._build(track)
            else:
                with self._lock:
                    self.slider.max = max(track.steps - 1, 1)
                    if self.follow.value:
                        self.slider.value = track.steps - 1
                    self._draw()
        if self.scene is not None and self.playing:
            t = self.slider.value + max(1, round(self.speed.value * self.period))
            if t >= self.track.steps - 1:
                t = self.track.steps - 1
                self._toggle_play()
            self.slider.value = t

    def show(self, track: Track) -> None:
        """Stop following and show ``track`` instead (the demo's report folder after its run)."""
        self.follower = None
        self._build(track)

    def close(self) -> None:
        """Stop the loop and the server (again: nothing)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(timeout=5 * self.period + 1.0)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


def camera_presets(points: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Camera (position, look_at), metres, of every preset over the scene's points (Z up):
    ``oblique`` (the start), ``along the rail`` (from behind the base, down +Y), ``top``, ``side``
    (from +X)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, size = (lo + hi) / 2, float(np.max(hi - lo)) + 0.2
    return {
        "oblique": (centre + np.array([0.52, -0.24, 0.30]) * size, centre),
        "along the rail": (np.array([0.0, lo[1] - 0.6 * size, hi[2] + 0.25 * size]), centre),
        "top": (centre + np.array([0.0, -1e-3, 1.0]) * size, centre),
        "side": (centre + np.array([1.0, 0.0, 0.05]) * size, centre),
    }


def readout(track: Track, t: int) -> str:
    """The panel's numbers for entry t: mm and degrees."""
    tip = track.joints[t, -1]
    dev = track.deviation[t]
    worst = int(np.nanargmax(dev)) if np.isfinite(dev).any() else 0
    limit = track.closest_limit(t)
    steps = f"step {int(track.step_numbers[t])} of {len(track.planned_tips) - 1}"
    if track.live:
        steps += f" ({track.steps} recorded)"
    lines = [
        f"**{steps}**",
        f"base {track.base[t]:.1f} mm",
        f"tip ({tip[0]:.1f}, {tip[1]:.1f}, {tip[2]:.1f}) mm",
        f"largest chord deviation {dev[worst]:.2f} mm (section {worst + 1})",
        f"closest limit: {limit}",
    ]
    if track.measured_joints is not None:
        gap = np.linalg.norm(track.measured_joints[t, -1] - tip)
        lines.append(f"measured tip {gap:.2f} mm from the planned one")
    return "  \n".join(lines)
