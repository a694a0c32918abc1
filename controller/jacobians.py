"""Constrained momentum Jacobians, eq. (8)-(13), from Pinocchio's centroidal map.

With the support foot grounded (10), the base velocity is eliminated through the foot's
contact constraint ``J_c v = 0``: ``v_base = K qdot_legs`` with
``K = -J_c,base^-1 J_c,legs`` (11). A task Jacobian ``J`` (COM velocity, angular momentum,
torso or swing-foot velocity) then becomes ``J_legs + J_base K`` (12)-(13): the linear rows
of the centroidal map divided by the mass give ``M_hat_G^*``, its angular rows ``H_G^*``.
This avoids the sign questions of (9) (see ERRATA.md) and is tested by finite differences.

Only the columns of the base and the legs enter (arm joints are held): the cost of a step
does not grow with the number of arm joints beyond Pinocchio's own passes.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
from numpy.lib.stride_tricks import as_strided

from controller.linalg import solve
from controller.model import RobotModel

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
POSITION = pin.KinematicLevel.POSITION

# Rows of :meth:`Kinematics.task_rows`, each priority of PDIK (19) a slice: J_1 = [M_hat_G (3); the
# "S" sole's angular rows (3)] and, with Deviations.grounded_foot_hard, its linear rows (3);
# J_2 = [H_G's x, y (2); the torso's angular rows (3); the "S" sole's linear rows (3)].
TASK_COM, TASK_1, TASK_1_HARD, TASK_2 = slice(0, 3), slice(0, 6), slice(0, 9), slice(9, 17)


class Kinematics:
    """All kinematic quantities of one control step, computed once from a configuration."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        # The leg joints are contiguous in v (RobotModel checks it): a slice, not a gather.
        self._legs = slice(int(robot.leg_v[0]), int(robot.leg_v[-1]) + 1)
        self._placements: dict[str, pin.SE3] = {}  # data.oMf[i] once per frame: it follows data.oMf
        self._views: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._rows: dict[tuple[tuple[str, ...], bool], np.ndarray | None] = {}
        self._live = _views_follow_data(robot)
        self._sole = {side: f"{side}_sole" for side in ("l", "r")}

    def update(self, q: np.ndarray) -> None:
        """Forward kinematics, frame Jacobians and the centroidal map at ``q`` (base at 0)."""
        m, d = self.robot.model, self.robot.data
        # One pass for all three: computeCentroidalMap runs forward kinematics and fills the
        # joint Jacobians ``data.J`` on its way to ``data.Ag`` (Pinocchio's ccrba backward step,
        # ``J_cols = oMi.act(S)``), the same floats computeJointJacobians gives (tested).
        pin.computeCentroidalMap(m, d, q)
        pin.updateFramePlacements(m, d)
        # The COM of the placements just computed: the values of centerOfMass(m, d, q), without
        # a third forward pass; it returns a new array.
        self.com = pin.centerOfMass(m, d, POSITION, False)
        self.ag = d.Ag

    def placement(self, frame: str) -> pin.SE3:
        """The frame's placement (``data.oMf``), as of the last :meth:`update`."""
        p = self._placements.get(frame)
        if p is None:
            p = self._placements[frame] = self.robot.data.oMf[self.robot.frame[frame]]
        return p

    def position(self, frame: str) -> np.ndarray:
        """The frame's world position (Pinocchio's origin at the base) as of the last
        :meth:`update`: a view into ``data.oMf``, overwritten by the next update."""
        return self._view(frame)[0]

    def rotation(self, frame: str) -> np.ndarray:
        """The frame's world attitude as of the last :meth:`update` (a view, as :meth:`position`)."""
        return self._view(frame)[1]

    def positions(self, frames: tuple[str, ...], xy: bool = False) -> np.ndarray:
        """World positions (n x 3, or n x 2 with ``xy``) of ``frames`` as of the last
        :meth:`update`. Frames that lie evenly spaced in ``data.oMf`` (a sole's load cells) get
        one strided, read-only view into it, made once and checked against :meth:`position`;
        others a new array each call."""
        rows = self._rows.get((frames, xy), False)
        if rows is False:
            rows = self._strided(frames)
            rows = self._rows[frames, xy] = rows if rows is None or not xy else rows[:, :2]
        if rows is None:
            rows = np.array([self.position(f) for f in frames])
            return rows[:, :2] if xy else rows
        return rows

    def _strided(self, frames: tuple[str, ...]) -> np.ndarray | None:
        if not self._live or len(frames) < 2:
            return None
        views = [self.position(f) for f in frames]
        address = [v.__array_interface__["data"][0] for v in views]
        step = address[1] - address[0]
        if step <= 0 or any(b - a != step for a, b in itertools.pairwise(address)):
            return None
        rows = as_strided(views[0], shape=(len(views), 3), strides=(step, views[0].strides[0]), writeable=False)
        return rows if np.array_equal(rows, np.array(views)) else None

    def _view(self, frame: str) -> tuple[np.ndarray, np.ndarray]:
        v = self._views.get(frame)
        if v is None:
            p = self.placement(frame)
            v = (p.translation, p.rotation)
            if not self._live:  # a binding that copies: fetch the values each time
                return v
            self._views[frame] = v
        return v

    def frame_jacobian(self, frame: str) -> np.ndarray:
        """6 x nv Jacobian (linear rows first) in the LOCAL_WORLD_ALIGNED frame."""
        r = self.robot
        return pin.getFrameJacobian(r.model, r.data, r.frame[frame], LWA)

    def constraint_map(self, support: str) -> np.ndarray:
        """``K`` of (11): base velocity (Pinocchio's, 6) per leg joint velocity (12)."""
        jc = self.frame_jacobian(f"{support}_sole")
        return -solve(jc[:, :6], jc[:, self._legs])

    def constrained(self, rows: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Task rows (``n x nv``) as functions of the 12 leg velocities under (10)."""
        return rows[:, self._legs] + rows[:, :6].dot(k)  # .dot: the values of @, at less cost per call

    def momentum_rows(self) -> np.ndarray:
        """``[M_hat_G; H_G]`` rows of (3): COM velocity (3) and angular momentum (3)."""
        ag = self.ag.copy()
        ag[:3] /= self.robot.mass
        return ag

    def task_rows(self, support: str, swing: str) -> np.ndarray:
        """Every task row of PDIK (19) under the ``support`` sole's constraint (10), in one
        product (17 x 12, laid out as :data:`TASK_1`, :data:`TASK_2`): row by row the values of
        :meth:`constrained` of :meth:`momentum_rows` and of the ``swing`` sole's and the
        torso's :meth:`frame_jacobian`."""
        r = self.robot
        m, d, frame, legs = r.model, r.data, r.frame, self._legs
        ag = self.ag
        js = pin.getFrameJacobian(m, d, frame[self._sole[swing]], LWA)
        jb = pin.getFrameJacobian(m, d, frame["torso"], LWA)
        jc = pin.getFrameJacobian(m, d, frame[self._sole[support]], LWA)
        rows = np.concatenate([ag[0:3], js[3:6], js[0:3], ag[3:5], jb[3:6], js[0:3]])
        rows[0:3] /= r.mass
        # constrained(rows, constraint_map(support)) with the minus of K folded into the sum:
        # a + B (-S) and a - B S are the same floats (negation is exact, so is each rounding's).
        return rows[:, legs] - rows[:, :6].dot(solve(jc[:, :6], jc[:, legs]))


def _views_follow_data(robot: RobotModel) -> bool:
    """Whether ``data.oMf[i].translation`` is a view that follows later updates (eigenpy
    returns references) rather than a copy: then the views are fetched once, not every step."""
    m, d = robot.model, robot.data
    q = pin.neutral(m)
    pin.framesForwardKinematics(m, d, q)
    frame = robot.frame["l_sole"]
    view, before = d.oMf[frame].translation, d.oMf[frame].translation.copy()
    pin.framesForwardKinematics(m, d, pin.integrate(m, q, np.full(m.nv, 0.1)))
    after = d.oMf[frame].translation
    return not np.array_equal(before, after) and np.array_equal(view, after)
