"""The viser page: the robot, the two foot gizmos, the balance on the ground, plots and controls.

Callbacks run on viser's threads and never touch the simulation: a gizmo drag becomes a
validated message in the mailbox (:mod:`app.live.gizmos`), a button a command for the loop,
both through the page's one door into the app (:class:`~app.live.page_api.PageApi`). One
thread of its own (:meth:`TeleopUI.start`) draws the loop's latest snapshot at about 30 Hz.
One browser at a time drives (:mod:`app.live.control_lock`); the others watch.
"""

from __future__ import annotations

import logging
import math
import pathlib
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import viser

from app.live.control_lock import ControlLock
from app.live.gizmos import FootGizmos
from app.live.meshes import body_meshes
from app.live.page_api import PageApi, PageRefused
from app.live.push_panel import PushPanel
from app.live.record_panel import RecordPanel, notify_refused
from app.live.runner import Snapshot
from app.live.settings import COM_GENERATORS, LiveSettings
from app.live.zenoh_devices import device_lines
from app.session.pointers import SIDE_NAME
from app.sim.terrain import TERRAINS

log = logging.getLogger("biped.ui")

FRAME_HZ = 30.0
CAMERA_POSITION, CAMERA_LOOK_AT = (1.25, -1.45, 1.05), (0.0, 0.0, 0.45)
TEXT_HZ = 4.0
ZMP_RGB, ZMP_REF_RGB, COM_RGB = (0, 170, 60), (200, 0, 200), (20, 20, 20)
HELP = """**How to drive it**
1. Drag a foot handle's **vertical arrow up**: the robot shifts its weight and lifts that foot.
2. Carry the handle where the foot should go and **lower it to the ground**: the foot lands there.
   Turn the **ring** around the handle to turn the foot (it turns while it is lifted; the body
   follows the feet).
3. Step with the other foot the same way.

The red sphere is where you point; the footprint is where the foot would land.
**Push** (its panel) shoves the torso; the orange sphere is the capture point, and when it
leaves the feet an orange footprint shows where a step catches the robot."""


def catch_text(snap: Snapshot) -> str:
    """The mode line's note when the capture point has left the support polygon."""
    c = snap.capture
    if c is None or c.step is None or snap.fell:
        return ""
    foot = "left" if c.step.side == "l" else "right"
    return (
        f"\n\n**Pushed: the capture point is {-100 * c.margin:.0f} cm outside the feet.** Step the {foot} foot "
        "onto the footprint shown to catch the robot."
    )


def wait_text(snap: Snapshot) -> str:
    """The mode line's note on a lifted foot that waits in the air before it lands."""
    if snap.fell or snap.paused or not snap.swing_wait or snap.mode not in ("SL", "SR"):
        return ""
    foot = "right" if snap.mode == "SL" else "left"
    if snap.swing_wait == "target":
        return f"\n\nThe {foot} handle was lowered before the foot was over it: the foot lands once it is."
    return f"\n\nThe {foot} foot waits above the ground until it has turned to its handle's heading."


MODE_TEXT = {
    "D": "**D: both feet on the ground.** Raise the left or the right handle to step with that foot.",
    "TL": "**TL: moving the weight onto the left foot.** Keep the right handle up: the right foot lifts "
    "once the weight is over the left foot.",
    "TR": "**TR: moving the weight onto the right foot.** Keep the left handle up: the left foot lifts "
    "once the weight is over the right foot.",
    "SL": "**SL: standing on the left foot.** Carry the right handle where the right foot should go, "
    "then lower it to the ground to set the foot down.",
    "SR": "**SR: standing on the right foot.** Carry the left handle where the left foot should go, "
    "then lower it to the ground to set the foot down.",
}


@dataclass
class SceneHandles:
    bodies: dict[int, viser.FrameHandle]
    support: viser.LineSegmentsHandle
    zmp: viser.IcosphereHandle
    zmp_ref: viser.IcosphereHandle
    com: viser.IcosphereHandle
    blocks: list = field(default_factory=list)


@dataclass
class GuiHandles:
    banner: viser.GuiMarkdownHandle
    mode: viser.GuiMarkdownHandle
    stats: viser.GuiMarkdownHandle
    sources: viser.GuiMarkdownHandle
    take_back: dict[str, viser.GuiButtonHandle]
    devices: viser.GuiCheckboxHandle
    pause: viser.GuiButtonHandle
    reset: viser.GuiButtonHandle
    terrain: viser.GuiDropdownHandle
    rotator: viser.GuiCheckboxHandle
    com_generator: viser.GuiDropdownHandle
    model_errors: viser.GuiCheckboxHandle
    follow: viser.GuiCheckboxHandle
    plot_x: viser.GuiUplotHandle
    plot_y: viser.GuiUplotHandle


class TeleopUI:
    """The page of ``server``: the widgets, asking ``page``; ``lock`` says who drives.
    ``plain_light``: no environment map and no shadows, for browsers without a GPU;
    ``frame_hz``: how often the scene is sent (each update redraws every page)."""

    def __init__(
        self, server: viser.ViserServer, page: PageApi, lock: ControlLock, plain_light: bool = False,
        frame_hz: float = FRAME_HZ,
    ) -> None:  # fmt: skip
        self.server, self.page, self.lock = server, page, lock
        self._plain_light, self._frame_s = plain_light, 1.0 / frame_hz
        self.frames = 0  # scene updates drawn (for the benchmark)
        self._showing = False  # the page's settings are being set to what runs (no reset)
        self._show_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._camera_target: dict[int, np.ndarray] = {}
        self._meshes = body_meshes(page.model, page.drawn_groups)
        server.scene.set_up_direction("+z")
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT
        lock.on_change.append(lambda: self.gizmos.release())
        self.scene = self._build_scene()
        self.gizmos = FootGizmos(server, page, lock.is_operator)
        self.gui = self._build_gui()
        page.on_reset(self._on_reset)

    # ------------------------------------------------------------------ building
    def _build_scene(self) -> SceneHandles:
        sc = self.server.scene
        if self._plain_light:  # in software WebGL the environment map costs 15 s per page load, shadows 1/3 a frame
            sc.configure_environment_map(None)
        sc.configure_default_lights(cast_shadow=not self._plain_light)
        sc.add_grid("/floor", width=8.0, height=8.0, cell_size=0.1, section_size=1.0, plane="xy", position=(0, 0, 0))
        bodies: dict[int, viser.FrameHandle] = {}
        for i, m in enumerate(self._meshes):
            if m.body not in bodies:
                bodies[m.body] = sc.add_frame(f"/robot/{m.name}", show_axes=False)
            sc.add_mesh_simple(f"/robot/{m.name}/mesh{i}", m.vertices, m.faces, color=m.rgb, flat_shading=False)
        handles = SceneHandles(
            bodies=bodies,
            support=sc.add_line_segments(
                "/ground/support", np.zeros((1, 2, 3)), colors=(30, 30, 30), thickness=3.0, thickness_units="screen"
            ),
            zmp=sc.add_icosphere("/ground/zmp", radius=0.018, color=ZMP_RGB),
            zmp_ref=sc.add_icosphere("/ground/zmp_ref", radius=0.014, color=ZMP_REF_RGB),
            com=sc.add_icosphere("/ground/com", radius=0.014, color=COM_RGB),
        )
        self._draw_terrain(handles)
        return handles

    def _draw_terrain(self, handles: SceneHandles) -> None:
        for h in handles.blocks:
            h.remove()
        handles.blocks = [
            self.server.scene.add_box(
                f"/terrain/{blk.name}",
                dimensions=tuple(2 * v for v in blk.half),
                color=tuple(round(c * 255) for c in blk.rgba[:3]),
                position=(blk.x, blk.y, blk.half[2]),
            )
            for blk in TERRAINS[self.page.running().terrain]
        ]

    def _build_gui(self) -> GuiHandles:
        gui, st, only = self.server.gui, self.page.settings, self.lock.operator_only
        gui.configure_theme(control_width="large")
        banner = gui.add_markdown("", visible=False)
        mode = gui.add_markdown(MODE_TEXT["D"])
        stats = gui.add_markdown("")
        with gui.add_folder("Controls"):
            pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            reset = gui.add_button("Reset", icon=viser.Icon.REFRESH)
            terrain = gui.add_dropdown("Terrain", tuple(TERRAINS), initial_value=st.terrain)
            rotator = gui.add_checkbox("Body rotator", st.body_rotator)
            com_gen = gui.add_dropdown("COM generator", tuple(COM_GENERATORS.values()),
                                       initial_value=COM_GENERATORS[st.com_generator])  # fmt: skip
            model_errors = gui.add_checkbox("Model errors", st.model_errors)
            follow = gui.add_checkbox("Camera follows", True)
        self.record_panel = RecordPanel(gui, self.page, only)
        self.push_panel = PushPanel(self.server, self.page, only)
        with gui.add_folder("Pointer sources"):
            sources = gui.add_markdown("")
            take_back = {s: gui.add_button(f"Take the {SIDE_NAME[s]} foot back", visible=False) for s in ("l", "r")}
            devices = gui.add_checkbox("Devices may drive", True, hint="the operator's lock covers Zenoh devices too")
        with gui.add_folder("ZMP and COM, last 10 s"):
            plot_x = self._add_plot("x (forward) [m]")
            plot_y = self._add_plot("y (left) [m]")
        with gui.add_folder("Help"):
            gui.add_markdown(HELP)
        h = GuiHandles(banner, mode, stats, sources, take_back, devices, pause, reset, terrain, rotator, com_gen,
                       model_errors, follow, plot_x, plot_y)  # fmt: skip
        undo = self._show_running  # a watcher's click is put back
        pause.on_click(only(lambda _e: self.page.set_paused(not self.page.paused)))
        reset.on_click(only(lambda _e: self.page.reset()))
        for handle in (terrain, rotator, com_gen, model_errors):
            handle.on_update(only(lambda e: self._apply_settings(e.client), undo))
        devices.on_update(only(lambda _e: self._allow_devices(devices.value), undo))
        for s, button in take_back.items():
            button.on_click(only(lambda _e, s=s: self.page.take_back(s)))
        return h

    def _add_plot(self, title: str) -> viser.GuiUplotHandle:
        empty = tuple(np.zeros(1) for _ in range(4))
        series = (
            viser.uplot.Series(label="t [s]"),
            viser.uplot.Series(label="ZMP", stroke="#00aa3c", width=2),
            viser.uplot.Series(label="ZMP ref", stroke="#c800c8", width=2, dash=[6, 4]),
            viser.uplot.Series(label="COM", stroke="#141414", width=2),
        )
        scales = {"x": viser.uplot.Scale(time=False, auto=True), "y": viser.uplot.Scale(auto=True)}
        return self.server.gui.add_uplot(empty, series, title=title, aspect=2.0, scales=scales)

    # ------------------------------------------------------------------ callbacks (viser threads)
    def _allow_devices(self, allowed: bool) -> None:
        """The operator's lock over Zenoh devices: off, every device sample is refused (counted)."""
        self.page.allow_devices(allowed)

    def _apply_settings(self, client: viser.ClientHandle | None = None) -> None:
        if self._showing:  # our own assignment in _on_reset, not the operator's choice
            return
        g, live = self.gui, self.page.settings
        generator = next((k for k, v in COM_GENERATORS.items() if v == g.com_generator.value), g.com_generator.value)
        new = LiveSettings(
            terrain=g.terrain.value,
            config=live.config,
            seed=live.seed,
            model_errors=g.model_errors.value,
            body_rotator=g.rotator.value,
            com_generator=generator,
            robot=live.robot,
        )
        if new == live:
            return
        try:
            self.page.reset(new)
        except PageRefused as exc:
            notify_refused(client, "Settings", exc)
            self._show_running()

    def _show_settings(self, st: LiveSettings) -> None:
        g = self.gui
        g.devices.value = self.page.devices_allowed
        g.terrain.value, g.rotator.value, g.model_errors.value = st.terrain, st.body_rotator, st.model_errors
        g.com_generator.value = COM_GENERATORS[st.com_generator]

    def _show_running(self) -> None:
        """Show the settings of the session that runs (a replay's own, or one taken over from
        a replay) without acting on them: after a reset, and to put back a watcher's click."""
        with self._show_lock:
            self._showing = True
            try:
                self._show_settings(self.page.running())
            finally:
                self._showing = False

    def _on_reset(self) -> None:
        """After a reset or the start of a replay (loop thread): the terrain may have changed,
        the settings show what runs, the gizmos go back to the soles."""
        self._draw_terrain(self.scene)
        self.gizmos.reset()
        self._show_running()

    # ------------------------------------------------------------------ drawing (its own thread)
    def start(self) -> TeleopUI:
        self._thread = threading.Thread(target=self._run, name="biped-ui", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)

    def _run(self) -> None:
        next_text, next_frame = 0.0, time.monotonic()
        while not self._stop.wait(max(0.0, next_frame - time.monotonic())):
            next_frame = max(next_frame + self._frame_s, time.monotonic() - self._frame_s)  # by deadline
            snap = self.page.snapshot
            if snap is None:
                continue
            try:
                self.draw(snap)
                self.frames += 1
                now = time.monotonic()
                if now >= next_text:
                    next_text = now + 1.0 / TEXT_HZ
                    self.write(snap)
            except Exception:
                log.exception("drawing the page failed")

    def draw(self, snap: Snapshot) -> None:
        sc = self.scene
        status = self.page.pointers()
        with self.server.atomic():
            for b, frame in sc.bodies.items():
                frame.position, frame.wxyz = snap.body_pos[b], snap.body_quat[b]
            self.gizmos.draw(snap, status)
            pts = np.c_[snap.support, np.full(len(snap.support), 0.002)]
            sc.support.points = np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)
            sc.zmp.position = (*snap.zmp, 0.004)
            sc.zmp_ref.position = (*snap.zmp_ref, 0.004)
            sc.com.position = (snap.com[0], snap.com[1], 0.004)
            self.push_panel.draw(snap)
        if self.gui.follow.value:
            self._follow(snap)

    def _follow(self, snap: Snapshot) -> None:
        """Keep each camera's offset to the robot as it walks: to the midpoint of the soles,
        in 5 cm moves, only in double support and never during a drag (a camera that moves
        under the mouse would carry the gizmo away with it)."""
        if snap.mode != "D" or any(self.gizmos.dragging.values()):
            return
        centre = np.array([*(0.5 * (snap.feet["l"][:2] + snap.feet["r"][:2])), 0.0])
        clients = self.server.get_clients()
        for gone in self._camera_target.keys() - clients.keys():  # (here, not in a disconnect callback:
            del self._camera_target[gone]  # viser runs those on its thread pool, racing this loop)
        for cid, client in clients.items():
            last = self._camera_target.setdefault(cid, centre)
            if np.linalg.norm(centre - last) < 0.05:
                continue
            delta = centre - last
            self._camera_target[cid] = centre
            with client.atomic():
                client.camera.position = np.asarray(client.camera.position) + delta
                client.camera.look_at = np.asarray(client.camera.look_at) + delta

    def write(self, snap: Snapshot) -> None:
        g = self.gui
        if snap.fell:
            g.banner.content = f"## The robot fell\n{snap.fall_reason}. Pointer input is ignored: press **Reset**."
        g.banner.visible = snap.fell
        text = "**Paused.** Press Resume." if snap.paused else MODE_TEXT[snap.mode]
        g.mode.content = text + wait_text(snap) + catch_text(snap)
        if g.pause.label != ("Resume" if snap.paused else "Pause"):
            g.pause.label = "Resume" if snap.paused else "Pause"
            g.pause.icon = viser.Icon.PLAYER_PLAY if snap.paused else viser.Icon.PLAYER_PAUSE
        rej = self.page.pointer_refusals
        g.stats.content = f"t = {snap.t:6.1f} s · realtime x{snap.realtime_factor:.2f} · steps {snap.steps}" + (
            f" · {rej} pointer samples refused" if rej else ""
        )
        status, replay = self.page.pointers(), self.page.replay
        lines = []
        for s in ("l", "r"):
            st = status[SIDE_NAME[s]]
            source = f"replay of {pathlib.Path(replay['path']).name}" if replay else st["source"]
            stale = " (stale)" if st["stale"] and not replay and source != "browser" else ""
            heading = f", heading {math.degrees(snap.feet_yaw[s]):+.0f} deg" if abs(snap.feet_yaw[s]) > 0.01 else ""
            lines.append(f"- {SIDE_NAME[s]} foot: **{source}**{stale}{heading}")
            g.take_back[s].visible = not replay and source != "browser"
        devices = self.page.devices()
        if devices is not None:
            lines += device_lines(devices)
        g.sources.content = "\n".join(lines)
        self.record_panel.write()
        hist = self.page.history()[::4]
        if hist:
            a = np.array(hist)
            g.plot_x.data = (a[:, 0], a[:, 1], a[:, 3], a[:, 5])
            g.plot_y.data = (a[:, 0], a[:, 2], a[:, 4], a[:, 6])
