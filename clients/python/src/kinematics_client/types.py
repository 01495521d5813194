# SPDX-License-Identifier: Apache-2.0
# File: kinematics_client/types.py
#
# The results the client returns (numpy arrays, frame names) and the helpers that build
# request messages from Python values: `target` (an IkTarget), pose <-> matrix conversions.
# Conventions are the proto's: metres, radians, quaternions (w, x, y, z), a pose
# reference_T_frame as a 4 x 4 homogeneous matrix (p_ref = R p_frame + t).

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from kinematics_client._stubs import pb

PathOrText = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Skeleton:
    """A registered skeleton (SkeletonInfo): pass it, or its `id`, to the client's calls."""

    id: str
    name: str
    nq: int  # size of a configuration
    nv: int  # degrees of freedom (Jacobian columns)
    frame_names: Tuple[str, ...]
    joint_names: Tuple[str, ...]
    lower: np.ndarray  # (nv,) limits, -inf / +inf when unbounded
    upper: np.ndarray
    already_registered: bool = False
    info: Any = field(default=None, repr=False, compare=False)  # the pb.SkeletonInfo

    @classmethod
    def from_info(cls, info: Any, already_registered: bool = False) -> "Skeleton":
        return cls(id=info.skeleton_id, name=info.name, nq=info.nq, nv=info.nv,
                   frame_names=tuple(info.frame_names), joint_names=tuple(info.joint_names),
                   lower=np.array(info.lower, dtype=float), upper=np.array(info.upper, dtype=float),
                   already_registered=already_registered, info=info)


SkeletonRef = Union[Skeleton, str]


def skeleton_id(skeleton: SkeletonRef) -> str:
    return skeleton.id if isinstance(skeleton, Skeleton) else str(skeleton)


@dataclass(frozen=True)
class Poses:
    """Forward kinematics: reference_T_frame for each configuration and frame.

    `matrices` is (len(frames), 4, 4) for one configuration given as a (nq,) array, and
    (n, len(frames), 4, 4) for an (n, nq) batch. `poses["tip"]` is the (…, 4, 4) of one frame.
    """

    frames: Tuple[str, ...]
    matrices: np.ndarray

    def index(self, frame: str) -> int:
        try:
            return self.frames.index(frame)
        except ValueError:
            raise KeyError("frame %r is not in this answer (%s)" % (frame, ", ".join(self.frames)))

    def __getitem__(self, frame: str) -> np.ndarray:
        return self.matrices[..., self.index(frame), :, :]

    def position(self, frame: str) -> np.ndarray:
        """(…, 3) origin of `frame` in the reference frame, metres."""
        return self[frame][..., :3, 3]

    def rotation(self, frame: str) -> np.ndarray:
        """(…, 3, 3) rotation reference_R_frame."""
        return self[frame][..., :3, :3]


@dataclass(frozen=True)
class IkSolution:
    """One IK answer (IkResult): converged or not, it is an answer, never an error."""

    configuration: np.ndarray  # (nq,)
    converged: bool
    position_error: float  # metres, worst over the targets
    orientation_error: float  # radians, worst over the targets
    iterations: int
    stop_reason: str  # e.g. "STOP_REASON_CONVERGED"
    max_joint_step: float  # largest per-joint change from the seed
    sequence: int = 0  # IkSession: the echo of the step's sequence number
    result: Any = field(default=None, repr=False, compare=False)  # the pb.IkResult

    @classmethod
    def from_result(cls, r: Any, sequence: int = 0) -> "IkSolution":
        return cls(configuration=np.array(r.configuration, dtype=float), converged=r.converged,
                   position_error=r.position_error, orientation_error=r.orientation_error,
                   iterations=r.iterations, stop_reason=pb.StopReason.Name(r.stop_reason),
                   max_joint_step=r.max_joint_step, sequence=sequence, result=r)


@dataclass(frozen=True)
class Trajectory:
    """Interpolate's samples: times (count,), positions (count, nq), velocities and
    accelerations (count, nv), joint-limit violations counted before any clamping."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    limit_violations: int


def vector3(v: Optional[npt.ArrayLike]) -> Any:
    if v is None:
        return None
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,):
        raise ValueError("expected 3 numbers, got shape %s" % (np.shape(v),))
    return pb.Vector3(x=a[0], y=a[1], z=a[2])


def quaternion(q: Optional[npt.ArrayLike]) -> Any:
    if q is None:
        return None
    a = np.asarray(q, dtype=float).reshape(-1)
    if a.shape != (4,):
        raise ValueError("expected a quaternion (w, x, y, z), got shape %s" % (np.shape(q),))
    return pb.Quaternion(w=a[0], x=a[1], y=a[2], z=a[3])


def quaternion_from_matrix(m: npt.ArrayLike) -> np.ndarray:
    """(w, x, y, z) of the rotation part of a 3 x 3 or 4 x 4 matrix (w >= 0)."""
    r = np.asarray(m, dtype=float)[:3, :3]
    t = np.trace(r)
    if t > 0.0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def target(frame: str, position: Optional[npt.ArrayLike] = None,
           orientation: Optional[npt.ArrayLike] = None, *, pose: Optional[npt.ArrayLike] = None,
           point: Optional[npt.ArrayLike] = None, reference_frame: str = "",
           **fields: Any) -> Any:
    """An IkTarget: move `frame` (its `point`, in frame coordinates) to `position` (3,) and / or
    `orientation` (w, x, y, z), or to `pose`, a 4 x 4 matrix reference_T_frame (position and
    orientation both). Other IkTarget fields (priority, cone, look_at, ...) as keywords."""
    if pose is not None:
        m = np.asarray(pose, dtype=float)
        if m.shape != (4, 4):
            raise ValueError("pose must be a 4 x 4 matrix, got shape %s" % (m.shape,))
        position, orientation = m[:3, 3], quaternion_from_matrix(m)
    msg = pb.IkTarget(frame=frame, reference_frame=reference_frame, **fields)
    if position is not None:
        msg.position.CopyFrom(vector3(position))
    if orientation is not None:
        msg.orientation.CopyFrom(quaternion(orientation))
    if point is not None:
        msg.point.CopyFrom(vector3(point))
    return msg


def targets_list(targets: Any) -> list:
    """One IkTarget or a sequence of them, as a list."""
    if isinstance(targets, pb.IkTarget):
        return [targets]
    out = list(targets)
    for t in out:
        if not isinstance(t, pb.IkTarget):
            raise TypeError("targets must be IkTarget messages (see kinematics_client.target), "
                            "got %s" % type(t).__name__)
    return out


def read_text(text_or_path: PathOrText, looks_like_text: Sequence[str]) -> str:
    """The text itself, or the contents of the file it names (a path-like, or a str that does
    not start like the format's text and names an existing file)."""
    if isinstance(text_or_path, os.PathLike):
        with open(text_or_path, encoding="utf-8") as f:
            return f.read()
    s = str(text_or_path)
    head = s.lstrip()[:64]
    if not any(head.startswith(p) for p in looks_like_text) and "\n" not in s and os.path.isfile(s):
        with open(s, encoding="utf-8") as f:
            return f.read()
    return s
