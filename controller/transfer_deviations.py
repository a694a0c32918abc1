"""The start of a transfer: departures from the paper about when D hands over to TL/TR.

Part of :class:`controller.deviations.Deviations` (a base class of it: every field is
``Deviations.<name>``); :meth:`Deviations.none` turns them off with the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TransferDeviations:
    """When a transfer may start, each field with its reason.

    ``transfer_settle_speed`` [m/s] (None: off; inf: on, never waiting): in D a raised
    pointer starts its transfer (e_DTL/e_DTR, (14a-b)) only once the commanded COM velocity
    v_Gd of (37) is at most this (paper: at once). Sized by the sole's ZMP room
    (:func:`controller.config.size_rules`): inf on the paper's robot and wherever the sole
    has at least a third of the paper's robot's room; on the G1 (soles 0.058 m wide under a
    0.65 m COM) 0.05 m/s.
    Measured on the G1 (assets/robots/README.md, seed 0 of side_steps_2): the shipped tracks
    raise the next pointer 0.87 s after a landing, while (37) is still carrying the COM from
    the sole that carried it toward the midpoint; the transfer then began with the COM
    moving 0.18 m/s toward the new support sole, (37) saturated toward it and the COM
    reached 0.31 m/s, which a_lim (0.23 m/s^2) could not stop over the sole: the robot fell
    over the new sole's outer edge in the second transfer on every seed of walk_forward_6,
    side_steps_2, turn_in_place_90 and stairs. With it (seeds 0-4, ``scripts/robots_walk.py``)
    side_steps_2 5 of 5 (second lift 0.49-0.71 s after e_DTR; 3 of 5 standing 3 s after the
    track: the support sole tips over in D), turn_in_place_90 1 of 5 (2 of
    5 before ``swing_tilt_first``), walk_forward_6 and stairs still 0 of 5 (what they fall
    of next: the README); before ``swing_tilt_first`` 0.04 m/s: side 4, turn 2 of 5; 0.06 m/s:
    side 5, turn 1 of 5; 0.0496 (sized): 5 and 2.
    """

    transfer_settle_speed: float | None = math.inf
