"""The two foot gizmos of the page: per foot a handle that moves (arrows along x, y, z) and a
ring that turns it about the vertical only, the red target sphere and the landing footprint.

A drag on either becomes one validated pointer message, ``{"position": ..., "yaw": ...}``,
in the mailbox (callbacks run on viser's event loop and never touch the simulation); the
drawing thread calls :meth:`FootGizmos.draw` to put them where the loop's snapshot says.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from app.live.page_api import PageApi
from app.live.runner import Snapshot
from app.session.pointers import SIDE_NAME, InvalidPointer, parse_pointer

SIDE_RGB = {"l": (40, 120, 255), "r": (255, 140, 0)}
TARGET_RGB = (230, 20, 20)
REST_DEPTH = 0.01  # a grounded foot's target lies this far under its sole [m]
LIFT_HEIGHT = 0.02  # a pointer this far above its sole counts as raised [m] (ControllerConfig.default)
MOVE_SCALE = 0.28  # length of the handle's arrows [m]
TURN_SCALE = 0.55  # the ring's drei scale: its radius, 0.65 of it (0.36 m), lies beyond the arrows' tips
YAW_RESOLUTION = math.radians(0.5)  # a rest heading that moved less than this is not re-sent


def yaw_of_wxyz(wxyz) -> float:
    """Heading [rad] of a unit quaternion (w, x, y, z): the angle of its x axis on the ground."""
    w, x, y, z = (float(v) for v in wxyz)
    return math.atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))


def wxyz_of_yaw(yaw: float) -> tuple[float, float, float, float]:
    """The rotation by ``yaw`` [rad] about z as a quaternion (w, x, y, z)."""
    return (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))


@dataclass
class FootHandles:
    move: viser.TransformControlsHandle  # arrows and plane sliders, no rotation
    turn: viser.TransformControlsHandle  # the heading ring, a child of ``move``
    target: viser.IcosphereHandle
    footprint: viser.BoxHandle


class FootGizmos:
    """The operator's hands on the page. ``is_operator(client_id)`` says who may drive."""

    def __init__(self, server: viser.ViserServer, page: PageApi, is_operator: Callable[[int | None], bool]) -> None:
        self.page, self.is_operator = page, is_operator
        self.yaw: dict[str, float | None] = {"l": None, "r": None}  # heading the browser asks [rad]
        self._drag = {(s, h): False for s in SIDE_NAME for h in ("move", "turn")}
        self._placed: dict[str, tuple | None] = {"l": None, "r": None}  # where we last put each gizmo
        sc, snap = server.scene, page.snapshot
        a, b = page.sole_half
        self.feet: dict[str, FootHandles] = {}
        for s, name in SIDE_NAME.items():
            move = sc.add_transform_controls(
                f"/pointer/{name}", scale=MOVE_SCALE, disable_rotations=True, depth_test=False, position=snap.feet[s]
            )
            turn = sc.add_transform_controls(
                f"/pointer/{name}/heading", scale=TURN_SCALE, active_axes=(True, True, False),
                disable_axes=True, disable_sliders=True, depth_test=False,
            )  # fmt: skip
            sc.add_label(f"/pointer/{name}/label", f"{name} foot", position=(0.0, 0.0, 0.32))
            sc.add_icosphere(f"/pointer/{name}/handle", radius=0.03, color=SIDE_RGB[s])
            move.on_update(self._callback(s, "move"))
            turn.on_update(self._callback(s, "turn"))
            self.feet[s] = FootHandles(
                move=move,
                turn=turn,
                target=sc.add_icosphere(f"/target/{name}", radius=0.022, color=TARGET_RGB, position=snap.feet[s]),
                footprint=sc.add_box(
                    f"/footprint/{name}", dimensions=(2 * a, 2 * b, 0.004), color=SIDE_RGB[s], opacity=0.45
                ),
            )

    @property
    def dragging(self) -> dict[str, bool]:
        """Per side whether the operator holds its handle or its ring."""
        return {s: self._drag[s, "move"] or self._drag[s, "turn"] for s in SIDE_NAME}

    def release(self) -> None:
        """Nothing is held (the operator left, or the robot was reset)."""
        self._drag = dict.fromkeys(self._drag, False)

    def reset(self) -> None:
        """After a reset: nothing held, no heading asked; the gizmos go back onto the soles."""
        self.release()
        self.yaw = {"l": None, "r": None}
        self._placed = {"l": None, "r": None}

    # ------------------------------------------------------------------ callbacks (viser's loop)
    def _callback(self, side: str, handle: str):
        """An ``async`` callback: viser runs those in order on its event loop (synchronous ones
        run on a thread pool, concurrently and out of order, so a late "update" could follow
        the "end" of a drag). It only validates and hands the target to the mailbox."""

        async def on_update(event: viser.TransformControlsEvent) -> None:
            self._on_drag(side, handle, event)

        return on_update

    def _on_drag(self, side: str, handle: str, event: viser.TransformControlsEvent) -> None:
        page = self.page
        if handle == "move":
            position, yaw = [float(v) for v in event.target.position], self.yaw[side]
        else:  # the ring turns the foot where its target is
            held = page.pointer_target(side)
            position = (held if held is not None else self._rest_target(side)).tolist()
            yaw = yaw_of_wxyz(event.target.wxyz)
        raw = {"position": position} if yaw is None else {"position": position, "yaw": yaw}
        self._placed[side] = None  # a refused drag is undone: the gizmo goes back where it rests
        if not self.is_operator(event.client_id):
            page.refuse_pointer(
                side, f"browser {event.client_id}", raw, "a watching browser moved a gizmo", "not the operator"
            )
            return
        self._drag[side, handle] = event.phase != "end"
        snap = page.snapshot
        if snap is not None and snap.fell:  # a fallen robot takes no pointer input until Reset
            page.refuse_pointer(side, "browser", raw, "the robot has fallen: press Reset", "fallen")
            return
        if page.replay is not None:
            page.refuse_pointer(side, "browser", raw, "a replay drives the feet: press Take over", "replaying")
            return
        try:
            msg = parse_pointer(raw)
        except InvalidPointer as exc:
            page.refuse_pointer(side, "browser", raw, str(exc))
            return
        if handle == "turn":
            self.yaw[side] = msg.yaw
        page.offer_pointer(side, msg)

    def _rest_target(self, side: str) -> np.ndarray:
        return self.page.snapshot.feet[side] - [0.0, 0.0, REST_DEPTH]

    # ------------------------------------------------------------------ drawing (the UI thread)
    def draw(self, snap: Snapshot, status: dict[str, dict]) -> None:
        """Place both gizmos, targets and the footprint for ``snap`` (inside ``server.atomic()``);
        ``status`` is the mailbox's."""
        for s, name in SIDE_NAME.items():
            self._draw_foot(s, snap, status[name])

    def _draw_foot(self, s: str, snap: Snapshot, status: dict) -> None:
        h, target, sole = self.feet[s], snap.targets[s], snap.feet[s]
        grounded = snap.mode == "D" or s == ("r" if snap.mode in ("TR", "SR") else "l")
        raised = target is not None and target[2] - sole[2] > LIFT_HEIGHT
        asked = snap.target_yaw[s]
        if self.page.replay is not None:
            rest = target if target is not None else sole
        elif status["source"] != "browser":
            rest = np.array(status["position"]) if status["position"] is not None else sole
            asked = status["yaw"]
        elif grounded and not raised:
            # A grounded foot's gizmo rests on its sole and snaps back there after a step; its
            # target rests just under the sole, so that sensor noise never reads as a raise.
            rest, resting = sole, self._rest_target(s)
            if not self.dragging[s] and not snap.fell and (target is None or np.abs(target - resting).max() > 0.005):
                self.page.offer_pointer(s, parse_pointer({"position": resting.tolist()}))
        else:
            rest = target if target is not None else sole
        if status["source"] == "browser" and self.page.replay is None:
            asked = self.yaw[s]
        heading = snap.feet_yaw[s] if asked is None else asked
        # Re-place a gizmo only when where it rests changes (or after a refused drag): comparing
        # with its current pose, which the browser moves during a drag, would undo drags whose
        # "start" has not reached us yet.
        placed = self._placed[s]
        moved = placed is None or np.abs(placed[0] - rest).max() > 1e-3
        if not self.dragging[s] and (moved or abs(placed[1] - heading) > YAW_RESOLUTION):
            h.move.position, h.turn.wxyz = rest, wxyz_of_yaw(heading)
            self._placed[s] = (np.array(rest, dtype=float), heading)
        h.target.position = target if target is not None else sole
        h.target.visible = not (grounded and not raised)
        swinging = snap.mode in ("SL", "SR") and s != ("l" if snap.mode == "SL" else "r")
        h.footprint.visible = swinging
        if swinging:
            h.footprint.position = (snap.swing_ref[0], snap.swing_ref[1], snap.swing_ground + 0.002)
            h.footprint.wxyz = wxyz_of_yaw(snap.swing_yaw_ref)
