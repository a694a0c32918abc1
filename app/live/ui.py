"""The viser page: the robot, two foot gizmos, the balance on the ground, plots and controls.

Callbacks run on viser's threads and never touch the simulation: a gizmo drag becomes a
validated message in the mailbox, a button a command for the loop. One thread of its own
(:meth:`TeleopUI.start`) draws the loop's latest snapshot at about 30 Hz. One browser at a
time drives (the operator); the others watch.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import viser

from app.live.meshes import body_meshes
from app.live.record_panel import RecordPanel
from app.live.runner import Snapshot
from app.live.server import COM_GENERATORS, LiveApp, LiveSettings
from app.session.pointers import SIDE_NAME, InvalidPointer, parse_pointer
from app.sim.terrain import TERRAINS

log = logging.getLogger("biped.ui")

FRAME_HZ = 30.0
CAMERA_POSITION, CAMERA_LOOK_AT = (1.25, -1.45, 1.05), (0.0, 0.0, 0.45)
TEXT_HZ = 4.0
SIDE_RGB = {"l": (40, 120, 255), "r": (255, 140, 0)}
ZMP_RGB, ZMP_REF_RGB, COM_RGB, TARGET_RGB = (0, 170, 60), (200, 0, 200), (20, 20, 20), (230, 20, 20)
REST_DEPTH = 0.01  # a grounded foot's target lies this far under its sole [m]
LIFT_HEIGHT = 0.02  # a pointer this far above its sole counts as raised [m] (ControllerConfig.default)
HELP = """**How to drive it**
1. Drag a foot handle's **vertical arrow up**: the robot shifts its weight and lifts that foot.
2. Carry the handle where the foot should go and **lower it to the ground**: the foot lands there.
3. Step with the other foot the same way.

The red sphere is where you point; the footprint is where the foot would land."""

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
    gizmo: dict[str, viser.TransformControlsHandle]
    target: dict[str, viser.IcosphereHandle]
    footprint: dict[str, viser.BoxHandle]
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


@dataclass
class ClientPanel:
    """Each browser's own control-lock line and button."""

    text: viser.GuiMarkdownHandle
    button: viser.GuiButtonHandle


class TeleopUI:
    def __init__(self, server: viser.ViserServer, app: LiveApp, bridge=None) -> None:
        self.server, self.app, self.bridge = server, app, bridge
        self.operator: int | None = None  # client id of the browser that drives
        self.panels: dict[int, ClientPanel] = {}
        self.dragging = {"l": False, "r": False}
        self._placed: dict[str, np.ndarray | None] = {"l": None, "r": None}  # where we last put each gizmo
        self.frames = 0  # scene updates drawn (for the benchmark)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._camera_target: dict[int, np.ndarray] = {}
        sim = app.loop.session.sim
        self.sole_half = sim.sole_half
        self._meshes = body_meshes(sim.model)
        server.scene.set_up_direction("+z")
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT
        self.scene = self._build_scene()
        self.gui = self._build_gui()
        server.on_client_connect(self._on_connect)
        server.on_client_disconnect(self._on_disconnect)
        app.on_reset.append(lambda _app: self._on_reset())

    # ------------------------------------------------------------------ building
    def _build_scene(self) -> SceneHandles:
        sc = self.server.scene
        sc.configure_default_lights()
        sc.add_grid("/floor", width=8.0, height=8.0, cell_size=0.1, section_size=1.0, plane="xy", position=(0, 0, 0))
        bodies: dict[int, viser.FrameHandle] = {}
        for i, m in enumerate(self._meshes):
            if m.body not in bodies:
                bodies[m.body] = sc.add_frame(f"/robot/{m.name}", show_axes=False)
            sc.add_mesh_simple(f"/robot/{m.name}/mesh{i}", m.vertices, m.faces, color=m.rgb, flat_shading=False)
        snap = self.app.loop.snapshot
        gizmo, target, footprint = {}, {}, {}
        a, b = self.sole_half
        for s in ("l", "r"):
            name = SIDE_NAME[s]
            g = sc.add_transform_controls(
                f"/pointer/{name}", scale=0.28, disable_rotations=True, depth_test=False, position=snap.feet[s]
            )
            sc.add_label(f"/pointer/{name}/label", f"{name} foot", position=(0.0, 0.0, 0.32))
            sc.add_icosphere(f"/pointer/{name}/handle", radius=0.03, color=SIDE_RGB[s])
            g.on_update(self._gizmo_callback(s))
            gizmo[s] = g
            target[s] = sc.add_icosphere(f"/target/{name}", radius=0.022, color=TARGET_RGB, position=snap.feet[s])
            footprint[s] = sc.add_box(
                f"/footprint/{name}", dimensions=(2 * a, 2 * b, 0.004), color=SIDE_RGB[s], opacity=0.45, visible=False
            )
        handles = SceneHandles(
            bodies=bodies,
            gizmo=gizmo,
            target=target,
            footprint=footprint,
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
            for blk in TERRAINS[self.app.loop.session.cfg.sim.terrain or "flat"]
        ]

    def _build_gui(self) -> GuiHandles:
        gui, st = self.server.gui, self.app.settings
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
        self.record_panel = RecordPanel(gui, self.app, self._operator_only)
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
        pause.on_click(self._operator_only(lambda _e: self._toggle_pause()))
        reset.on_click(self._operator_only(lambda _e: self.app.reset()))
        for handle in (terrain, rotator, com_gen, model_errors):
            handle.on_update(self._operator_only(lambda _e: self._apply_settings(), revert=True))
        devices.on_update(self._operator_only(lambda _e: self._allow_devices(devices.value), revert=True))
        for s, button in take_back.items():
            button.on_click(self._operator_only(lambda _e, s=s: self.app.mailbox.claim(s, "browser")))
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
    def _is_operator(self, client_id: int | None) -> bool:
        with self._lock:
            return client_id is not None and client_id == self.operator

    def _operator_only(self, fn, revert: bool = False):
        """Wrap a GUI callback so that only the operator's browser acts; a watcher is told."""

        def wrapped(event) -> None:
            if event.client is None or self._is_operator(event.client_id):
                fn(event)
                return
            event.client.add_notification(
                "Watching", "Another browser drives: take control first.", auto_close_seconds=3
            )
            if revert:
                self._show_settings(self.app.settings)

        return wrapped

    def _gizmo_callback(self, side: str):
        """An ``async`` callback: viser runs those in order on its event loop (synchronous ones
        run on a thread pool, concurrently and out of order, so a late "update" could follow
        the "end" of a drag). It only validates and hands the target to the mailbox."""

        async def on_update(event: viser.TransformControlsEvent) -> None:
            self._on_gizmo(side, event)

        return on_update

    def _on_gizmo(self, side: str, event: viser.TransformControlsEvent) -> None:
        mailbox, raw = self.app.mailbox, {"position": [float(v) for v in event.target.position]}
        self._placed[side] = None  # a refused drag is undone: the gizmo goes back where it rests
        if not self._is_operator(event.client_id):
            mailbox.refuse(
                side, f"browser {event.client_id}", raw, "a watching browser moved a gizmo", "not the operator"
            )
            return
        self.dragging[side] = event.phase != "end"
        snap = self.app.loop.snapshot
        if snap is not None and snap.fell:  # a fallen robot takes no pointer input until Reset
            mailbox.refuse(side, "browser", raw, "the robot has fallen: press Reset", "fallen")
            return
        if self.app.replay is not None:
            mailbox.refuse(side, "browser", raw, "a replay drives the feet: press Take over", "replaying")
            return
        try:
            msg = parse_pointer(raw)
        except InvalidPointer as exc:
            mailbox.refuse(side, "browser", raw, str(exc))
            return
        mailbox.offer(side, msg, "browser")

    def _allow_devices(self, allowed: bool) -> None:
        """The operator's lock over Zenoh devices: off, every device sample is refused (counted)."""
        if self.bridge is not None:
            self.bridge.devices_allowed = allowed
        if not allowed:
            for s in ("l", "r"):
                if self.app.mailbox.owner(s) != "browser":
                    self.app.mailbox.claim(s, "browser")

    def _toggle_pause(self) -> None:
        self.app.set_paused(not self.app.loop.paused)

    def _apply_settings(self) -> None:
        g = self.gui
        generator = next(k for k, v in COM_GENERATORS.items() if v == g.com_generator.value)
        new = LiveSettings(
            terrain=g.terrain.value,
            config=self.app.settings.config,
            seed=self.app.settings.seed,
            model_errors=g.model_errors.value,
            body_rotator=g.rotator.value,
            com_generator=generator,
        )
        if new != self.app.settings:
            self.app.reset(new)

    def _show_settings(self, st: LiveSettings) -> None:
        g = self.gui
        g.devices.value = self.bridge is None or self.bridge.devices_allowed
        g.terrain.value, g.rotator.value, g.model_errors.value = st.terrain, st.body_rotator, st.model_errors
        g.com_generator.value = COM_GENERATORS[st.com_generator]

    def _on_reset(self) -> None:
        """After a reset (loop thread): the terrain may have changed; the gizmos go back to the soles."""
        self._draw_terrain(self.scene)
        self.dragging = {"l": False, "r": False}

    def _on_connect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            if self.operator is None:
                self.operator = client.client_id
        panel = ClientPanel(client.gui.add_markdown("", order=-2), client.gui.add_button("Take control", order=-1))
        panel.button.on_click(lambda _e, c=client: self._take_or_release(c))
        with self._lock:
            self.panels[client.client_id] = panel
        self._refresh_panels()

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self.panels.pop(client.client_id, None)
            self._camera_target.pop(client.client_id, None)
            if self.operator == client.client_id:
                self.operator = min(self.panels) if self.panels else None
                self.dragging = {"l": False, "r": False}
        self._refresh_panels()

    def _take_or_release(self, client: viser.ClientHandle) -> None:
        with self._lock:
            if self.operator == client.client_id:
                others = [c for c in self.panels if c != client.client_id]
                self.operator = min(others) if others else client.client_id
            elif self.operator is None or self.operator not in self.panels:
                self.operator = client.client_id
            else:
                client.add_notification("Control is taken", "Another browser drives; you get control when it "
                                        "releases it or leaves.", auto_close_seconds=4)  # fmt: skip
        self._refresh_panels()

    def _refresh_panels(self) -> None:
        with self._lock:
            items, operator = list(self.panels.items()), self.operator
        for cid, panel in items:
            if cid == operator:
                panel.text.content = "**You are driving.** The other browsers watch."
                panel.button.label, panel.button.disabled = "Release control", len(items) == 1
            else:
                panel.text.content = "**Watching:** another browser drives. You get control when it leaves."
                panel.button.label, panel.button.disabled = "Take control", operator is not None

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
            next_frame = max(next_frame + 1.0 / FRAME_HZ, time.monotonic() - 1.0 / FRAME_HZ)  # by deadline
            snap = self.app.loop.snapshot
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
        status = self.app.mailbox.status()
        with self.server.atomic():
            for b, frame in sc.bodies.items():
                frame.position, frame.wxyz = snap.body_pos[b], snap.body_quat[b]
            for s in ("l", "r"):
                self._draw_pointer(s, snap, status[SIDE_NAME[s]])
            pts = np.c_[snap.support, np.full(len(snap.support), 0.002)]
            sc.support.points = np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)
            sc.zmp.position = (*snap.zmp, 0.004)
            sc.zmp_ref.position = (*snap.zmp_ref, 0.004)
            sc.com.position = (snap.com[0], snap.com[1], 0.004)
        if self.gui.follow.value:
            self._follow(snap)

    def _draw_pointer(self, s: str, snap: Snapshot, status: dict) -> None:
        sc, target = self.scene, snap.targets[s]
        sole = snap.feet[s]
        grounded = snap.mode == "D" or s == ("r" if snap.mode in ("TR", "SR") else "l")
        raised = target is not None and target[2] - sole[2] > LIFT_HEIGHT
        if self.app.replay is not None:
            rest = target if target is not None else sole
        elif status["source"] != "browser":
            rest = np.array(status["position"]) if status["position"] is not None else sole
        elif grounded and not raised:
            # A grounded foot's gizmo rests on its sole and snaps back there after a step; its
            # target rests just under the sole, so that sensor noise never reads as a raise.
            rest = sole
            resting = sole - [0.0, 0.0, REST_DEPTH]
            if not self.dragging[s] and not snap.fell and (target is None or np.abs(target - resting).max() > 0.005):
                self.app.mailbox.offer(s, parse_pointer({"position": resting.tolist()}), "browser")
        else:
            rest = target if target is not None else sole
        # Re-place the gizmo only when where it rests changes (or after a refused drag): comparing
        # with its current position, which the browser moves during a drag, would undo drags
        # whose "start" has not reached us yet.
        placed = self._placed[s]
        if not self.dragging[s] and (placed is None or np.abs(placed - rest).max() > 1e-3):
            sc.gizmo[s].position = rest
            self._placed[s] = np.array(rest, dtype=float)
        sc.target[s].position = target if target is not None else sole
        sc.target[s].visible = not (grounded and not raised)
        swinging = snap.mode in ("SL", "SR") and s != ("l" if snap.mode == "SL" else "r")
        sc.footprint[s].visible = swinging
        if swinging:
            sc.footprint[s].position = (snap.swing_ref[0], snap.swing_ref[1], 0.002)

    def _follow(self, snap: Snapshot) -> None:
        """Keep each camera's offset to the robot as it walks: to the midpoint of the soles,
        in 5 cm moves, only in double support and never during a drag (a camera that moves
        under the mouse would carry the gizmo away with it)."""
        if snap.mode != "D" or any(self.dragging.values()):
            return
        centre = np.array([*(0.5 * (snap.feet["l"][:2] + snap.feet["r"][:2])), 0.0])
        for cid, client in self.server.get_clients().items():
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
        g.mode.content = "**Paused.** Press Resume." if snap.paused else MODE_TEXT[snap.mode]
        if g.pause.label != ("Resume" if snap.paused else "Pause"):
            g.pause.label = "Resume" if snap.paused else "Pause"
            g.pause.icon = viser.Icon.PLAYER_PLAY if snap.paused else viser.Icon.PLAYER_PAUSE
        rej = self.app.rejects.total
        g.stats.content = f"t = {snap.t:6.1f} s · realtime x{snap.realtime_factor:.2f} · steps {snap.steps}" + (
            f" · {rej} pointer samples refused" if rej else ""
        )
        status = self.app.mailbox.status()
        lines = []
        for s in ("l", "r"):
            st = status[SIDE_NAME[s]]
            stale = " (stale)" if st["stale"] and st["source"] != "browser" else ""
            lines.append(f"- {SIDE_NAME[s]} foot: **{st['source']}**{stale}")
            g.take_back[s].visible = st["source"] != "browser"
        if self.bridge is not None:
            devices = self.bridge.devices()
            lines.append("- devices: " + (", ".join(sorted(devices)) if devices else "none connected"))
        g.sources.content = "\n".join(lines)
        self.record_panel.write()
        hist = list(self.app.loop.history)[::4]
        if hist:
            a = np.array(hist)
            g.plot_x.data = (a[:, 0], a[:, 1], a[:, 3], a[:, 5])
            g.plot_y.data = (a[:, 0], a[:, 2], a[:, 4], a[:, 6])
