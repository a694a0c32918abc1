"""The page's "Push" panel: a direction in the robot's heading frame, an impulse over a
duration, and a Push button; and the capture point and catching footprint on the ground.

The button only asks the :class:`~app.live.page_api.PageApi` (which validates, counts and
hands the push to the mailbox: the loop applies it at its next tick). Only the operator
pushes: a click of another browser is refused and counted (a watch-only page's never gets
past the page gate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import viser

from app.live.gizmos import wxyz_of_yaw
from app.live.page_api import PUSH_DIRECTIONS, PUSH_DURATION_S, PUSH_IMPULSE_NS, PageApi, PageRefused
from app.live.record_panel import notify_refused
from app.live.runner import Snapshot

CAPTURE_RGB, CATCH_RGB = (240, 140, 0), (240, 140, 0)
IMPULSE_0_NS, DURATION_0_S = 20.0, 0.1  # the panel's initial push: under every measured limit (push-limits)


@dataclass
class PushHandles:
    direction: viser.GuiDropdownHandle
    impulse: viser.GuiSliderHandle
    duration: viser.GuiSliderHandle
    push: viser.GuiButtonHandle
    status: viser.GuiMarkdownHandle


@dataclass
class CaptureHandles:
    point: viser.IcosphereHandle  # the capture point on the ground
    catch: viser.BoxHandle  # the footprint of the step that would catch the robot


class PushPanel:
    def __init__(self, server: viser.ViserServer, page: PageApi, guard: Callable) -> None:
        """``guard(fn, on_refused)`` wraps a callback so that only the operator's browser acts."""
        self.page = page
        gui, sc = server.gui, server.scene
        with gui.add_folder("Push"):
            self.h = PushHandles(
                direction=gui.add_dropdown(
                    "Push direction",
                    tuple(PUSH_DIRECTIONS),
                    initial_value="forward",
                    hint="in the robot's heading frame",
                ),
                impulse=gui.add_slider(
                    "Impulse [N s]",
                    min=PUSH_IMPULSE_NS[0],
                    max=PUSH_IMPULSE_NS[1],
                    step=1.0,
                    initial_value=IMPULSE_0_NS,
                ),
                duration=gui.add_slider(
                    "Duration [s]",
                    min=PUSH_DURATION_S[0],
                    max=PUSH_DURATION_S[1],
                    step=0.05,
                    initial_value=DURATION_0_S,
                ),
                push=gui.add_button("Push the robot", icon=viser.Icon.HAND_STOP),
                status=gui.add_markdown("The orange sphere on the ground is the capture point."),
            )
        a, b = page.sole_half
        self.scene = CaptureHandles(
            point=sc.add_icosphere("/ground/capture", radius=0.016, color=CAPTURE_RGB, visible=False),
            catch=sc.add_box(
                "/ground/catch", dimensions=(2 * a, 2 * b, 0.004), color=CATCH_RGB, opacity=0.35, visible=False
            ),
        )
        self.h.push.on_click(guard(lambda e: self._push(e.client), self._refused))

    def _refused(self) -> None:
        """Another browser clicked Push: counted (it was told to take control first)."""
        self.page.refuse_push("not the operator", "a push from a browser that does not drive")

    def _push(self, client: viser.ClientHandle | None) -> None:
        h = self.h
        try:
            force = self.page.push(h.direction.value, h.impulse.value, h.duration.value)
        except PageRefused as exc:
            notify_refused(client, "Cannot push", exc)
            return
        h.status.content = (
            f"Pushed {h.direction.value}: {h.impulse.value:g} N s over {h.duration.value:g} s "
            f"({(force[0] ** 2 + force[1] ** 2) ** 0.5:.0f} N)."
        )

    def draw(self, snap: Snapshot) -> None:
        """The capture point, and the catching footprint while it is outside the feet (inside
        ``server.atomic()``)."""
        c, sc = snap.capture, self.scene
        sc.point.visible = c is not None
        if c is not None:
            sc.point.position = (*c.point, 0.005)
        step = None if c is None or snap.fell else c.step
        sc.catch.visible = step is not None
        if step is not None:
            ground = snap.feet["r" if step.side == "l" else "l"][2]  # the level the other sole stands on
            sc.catch.position = (*step.position, ground + 0.002)
            sc.catch.wxyz = wxyz_of_yaw(step.yaw)
