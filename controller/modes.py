"""Mode machine of Fig. 4, with the trigger events of eq. (14).

D (double support), TL/TR (transfer of the ZMP to the left/right foot), SL/SR (single
support on the left/right foot). Events:

- e_DTL / e_DTR (14a-b): the right / left pointer raised above its own grounded sole. The
  test is on the level, not the edge: a pointer already held up when the robot enters D
  starts that foot's step. If both pointers are up in D, the robot waits in D (and says
  so in ``status``) until one is lowered: it cannot know which foot the operator means.
- e_TS (14e): ``||r - r_ref|| <= r_lift`` (with ``Deviations.lift_capture_point`` also
  ``||xi - r_ref|| <= r_lift``, xi the capture point ``p_G + v_Gd / omega``).
- e_SDL / e_SDR (14c-d): the swing foot grounded, seen by its load cells.

Inputs a mode does not allow (the support foot's pointer in single support, say) are
ignored.
"""

from __future__ import annotations

import enum
from typing import NamedTuple


class Mode(enum.Enum):
    """A mode of Fig. 4. Each has plain attributes, set once below (the controller asks many
    times a step, and a plain attribute costs a fraction of a property):

    - ``support``: the support foot of (15d) and the constraint (10), "l" in D, TL, SL;
    - ``other``: the "S" foot of (15d): the swing foot in SL/SR, the other grounded foot else;
    - ``single``: single support (SL, SR).
    """

    D = "D"
    TL = "TL"
    TR = "TR"
    SL = "SL"
    SR = "SR"

    support: str
    other: str
    single: bool


for _mode in Mode:
    _mode.support = "r" if _mode in (Mode.TR, Mode.SR) else "l"
    _mode.other = "l" if _mode.support == "r" else "r"
    _mode.single = _mode in (Mode.SL, Mode.SR)
del _mode


class ModeInputs(NamedTuple):
    """What the mode machine looks at in one control step (a named tuple: one is built every
    step, and a frozen dataclass costs several times more to build)."""

    left_raised: bool
    right_raised: bool
    zmp_error: float  # ||r - r_ref|| [m]
    r_lift: float  # [m]
    touchdown_left: bool
    touchdown_right: bool
    capture_error: float = 0.0  # ||xi - r_ref|| [m] in TL/TR (Deviations.lift_capture_point; 0: not tested)
    swing_grounded: bool = False  # SL/SR: the swing sole has not left the floor (Deviations.abort_before_liftoff)
    moved: bool = False  # TL/TR, SL/SR: the lifting foot's pointer is away from its sole (Deviations.late_step_tol)


class Transition(NamedTuple):
    mode: Mode
    event: str | None
    status: str


def next_mode(mode: Mode, x: ModeInputs, abort_transfer: bool, abort_before_liftoff: bool = False) -> Transition:
    """One step of Fig. 4: the new mode, the event that fired (or None) and a status line.

    ``abort_transfer``: in TL/TR a lowered pointer returns to D; ``abort_before_liftoff``:
    so it does in SL/SR while ``x.swing_grounded`` (``Deviations``); neither where the
    pointer was lowered away from the foot (``x.moved``: a late step, not a cancel)."""
    if mode is Mode.D:
        if x.left_raised and x.right_raised:
            return Transition(mode, None, "both pointers raised: lower one to choose a foot")
        if x.right_raised:
            return Transition(Mode.TL, "e_DTL", "shifting the ZMP onto the left foot")
        if x.left_raised:
            return Transition(Mode.TR, "e_DTR", "shifting the ZMP onto the right foot")
        return Transition(mode, None, "double support")
    if mode in (Mode.TL, Mode.TR):
        raised = x.right_raised if mode is Mode.TL else x.left_raised
        if abort_transfer and not raised and not x.moved:
            return Transition(Mode.D, "abort", "pointer lowered before lift: back to D")
        if x.zmp_error <= x.r_lift and x.capture_error <= x.r_lift:
            new = Mode.SL if mode is Mode.TL else Mode.SR
            return Transition(new, "e_TS", "single support: the swing foot follows its pointer")
        return Transition(mode, None, "shifting the ZMP")
    lowered = not (x.right_raised if mode is Mode.SL else x.left_raised)
    if abort_before_liftoff and x.swing_grounded and lowered and not x.moved:
        return Transition(Mode.D, "abort", "pointer lowered before the foot left the floor: back to D")
    if mode is Mode.SL and x.touchdown_right:
        return Transition(Mode.D, "e_SDL", "touchdown: double support")
    if mode is Mode.SR and x.touchdown_left:
        return Transition(Mode.D, "e_SDR", "touchdown: double support")
    return Transition(mode, None, "single support: the swing foot follows its pointer")


class TouchdownDetector:
    """Touchdown of one sole from its load cells (e_SDL/e_SDR).

    With ``hysteresis`` (the project's default) the detector arms once the sole carried
    less than ``arm_n`` [N] for ``arm_s`` [s], then fires after ``fire_samples`` samples
    above ``fire_n`` [N]. Without it (the paper's bare "detected through load cells"), it
    fires on the first sample above ``fire_n``.
    """

    def __init__(self, hysteresis: bool, arm_n: float, arm_s: float, fire_n: float, fire_samples: int) -> None:
        self.hysteresis, self.arm_n, self.arm_s = hysteresis, arm_n, arm_s
        self.fire_n, self.fire_samples = fire_n, fire_samples
        self.reset()

    def reset(self) -> None:
        self.unloaded_for = 0.0
        self.armed = not self.hysteresis
        self.count = 0

    def update(self, force: float, dt: float) -> bool:
        if not self.armed:
            self.unloaded_for = self.unloaded_for + dt if force < self.arm_n else 0.0
            self.armed = self.unloaded_for >= self.arm_s
            return False
        self.count = self.count + 1 if force > self.fire_n else 0
        return self.count >= (self.fire_samples if self.hysteresis else 1)
