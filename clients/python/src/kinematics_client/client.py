# SPDX-License-Identifier: Apache-2.0
# File: kinematics_client/client.py
#
# Client: typed calls of kinematics.v1.Kinematics (and grpc.health.v1) over one channel.
#   - Every call carries a deadline: the client's `timeout` (seconds) unless the call gives its
#     own `timeout=`.
#   - Failures raise KinematicsError (grpc.StatusCode + the server's message).
#   - The client remembers the source of every skeleton it registered. When the server answers
#     NOT_FOUND with "is not registered" for such an id (evicted from the cache, a restarted or
#     another replica), it retries the call once with the skeleton inline (the replica that
#     answers caches it under the same id), and sends it inline on the next INLINE_WINDOW calls
#     of that id too, so that behind a balancer every replica learns it whichever one answers;
#     requests without an inline_skeleton field (GetSkeleton) register it again, then retry.
#     `reregistrations` counts the retries; as client/kinematics_client.h does.
# Arrays are numpy: configurations (nq,) or (n, nq) in, poses (…, 4, 4), Jacobians (6, nv) out.
# Thread-safe: one Client may be shared by threads (an IkSession may not).

from __future__ import annotations

import threading
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import grpc
import numpy as np
import numpy.typing as npt

from kinematics_client._stubs import health_grpc, health_pb, pb, pb_grpc
from kinematics_client.errors import KinematicsError
from kinematics_client.session import IkSession
from kinematics_client.types import (IkSolution, PathOrText, Poses, Skeleton, SkeletonRef,
                                     Trajectory, read_text, skeleton_id, targets_list, vector3)

NOT_REGISTERED = "is not registered"
INLINE_WINDOW = 16  # calls of an id sent with its skeleton inline after a NOT_FOUND
DEFAULT_TIMEOUT_S = 10.0
DEFAULT_SESSION_TIMEOUT_S = 600.0


class Client:
    """A connection to a kinematics server, e.g. Client("127.0.0.1:50051").

    timeout: default deadline of every unary call, seconds (each method takes `timeout=`).
    session_timeout: default deadline of a whole IkSession stream, seconds.
    credentials: grpc.ChannelCredentials (grpc.ssl_channel_credentials(...)) or None for
      plaintext.
    reregister: re-register remembered skeletons on NOT_FOUND and retry once.
    options: extra gRPC channel options, [(name, value), ...].
    """

    def __init__(self, address: str, timeout: float = DEFAULT_TIMEOUT_S,
                 credentials: Optional[grpc.ChannelCredentials] = None, *,
                 session_timeout: float = DEFAULT_SESSION_TIMEOUT_S, reregister: bool = True,
                 max_receive_message_bytes: int = 64 << 20,
                 options: Sequence[tuple] = ()) -> None:
        opts = [("grpc.max_receive_message_length", max_receive_message_bytes)] + list(options)
        if credentials is None:
            self._channel = grpc.insecure_channel(address, options=opts)
        else:
            self._channel = grpc.secure_channel(address, credentials, options=opts)
        self.address = address
        self.timeout = timeout
        self.session_timeout = session_timeout
        self.reregister = reregister
        self._stub = pb_grpc.KinematicsStub(self._channel)
        self._health = health_grpc.HealthStub(self._channel)
        self._lock = threading.Lock()
        self._sources: Dict[str, Any] = {}  # skeleton id -> pb.SkeletonSource that registered it
        self._reregistrations = 0
        self._inline_left: Dict[str, int] = {}  # skeleton id -> inline calls left in its window

    # -- lifetime ---------------------------------------------------------------------------

    def close(self) -> None:
        """Closes the channel (calls in flight are cancelled)."""
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def channel(self) -> grpc.Channel:
        return self._channel

    @property
    def stub(self) -> Any:
        """The generated KinematicsStub, for RPCs without a typed method (no re-registration)."""
        return self._stub

    @property
    def reregistrations(self) -> int:
        """Transparent re-registrations done so far."""
        with self._lock:
            return self._reregistrations

    # -- service information ----------------------------------------------------------------

    def health(self, service: str = "", timeout: Optional[float] = None) -> str:
        """grpc.health.v1 status of `service` ("" for the whole server, or
        "kinematics.v1.Kinematics"): "SERVING", "NOT_SERVING", ..."""
        try:
            r = self._health.Check(health_pb.HealthCheckRequest(service=service),
                                   timeout=self._deadline(timeout))
        except grpc.RpcError as e:
            raise KinematicsError.from_rpc_error(e, "Health.Check") from None
        return health_pb.HealthCheckResponse.ServingStatus.Name(r.status)

    def server_info(self, timeout: Optional[float] = None) -> Any:
        """GetServerInfo: version, build and limits (pb.GetServerInfoResponse). A server built
        before this RPC raises KinematicsError with code UNIMPLEMENTED."""
        return self.call("GetServerInfo", pb.GetServerInfoRequest(), timeout)

    # -- skeletons --------------------------------------------------------------------------

    def register(self, source: Any, timeout: Optional[float] = None) -> Skeleton:
        """Registers a skeleton: a pb.SkeletonSource (URDF / BVH text or a message) or a
        pb.Skeleton. The source is remembered for re-registration."""
        if isinstance(source, pb.Skeleton):
            source = pb.SkeletonSource(skeleton=source)
        if not isinstance(source, pb.SkeletonSource):
            raise TypeError("register takes a pb.SkeletonSource or pb.Skeleton, got %s"
                            % type(source).__name__)
        try:
            r = self._stub.RegisterSkeleton(pb.RegisterSkeletonRequest(source=source),
                                            timeout=self._deadline(timeout))
        except grpc.RpcError as e:
            raise KinematicsError.from_rpc_error(e, "RegisterSkeleton") from None
        with self._lock:
            self._sources[r.info.skeleton_id] = source
        return Skeleton.from_info(r.info, r.already_registered)

    def register_urdf(self, urdf: PathOrText, timeout: Optional[float] = None) -> Skeleton:
        """Registers URDF text, or the URDF file at a path."""
        return self.register(pb.SkeletonSource(urdf=read_text(urdf, ("<",))), timeout)

    def register_bvh(self, bvh: PathOrText, scale: float = 0.0,
                     timeout: Optional[float] = None) -> Skeleton:
        """Registers BVH text, or the BVH file at a path; `scale` multiplies its lengths (0: 1;
        0.01 for centimetres)."""
        text = read_text(bvh, ("HIERARCHY",))
        return self.register(pb.SkeletonSource(bvh=text, bvh_scale=scale), timeout)

    def get_skeleton(self, skeleton: SkeletonRef, timeout: Optional[float] = None) -> Any:
        """GetSkeleton: the normalized skeleton and its info (pb.GetSkeletonResponse)."""
        return self.call("GetSkeleton", pb.GetSkeletonRequest(skeleton_id=skeleton_id(skeleton)),
                         timeout)

    # -- kinematics -------------------------------------------------------------------------

    def forward_kinematics(self, skeleton: SkeletonRef, configurations: npt.ArrayLike,
                           frames: Sequence[str] = (), reference_frame: str = "",
                           timeout: Optional[float] = None) -> Poses:
        """Poses of `frames` (empty: every frame) for a configuration (nq,) or a batch (n, nq),
        in `reference_frame` (empty: the world). Poses.matrices: (frames, 4, 4) or
        (n, frames, 4, 4)."""
        q = np.asarray(configurations, dtype=float)
        if q.ndim not in (1, 2):
            raise ValueError("configurations must be (nq,) or (n, nq), got shape %s" % (q.shape,))
        request = pb.ForwardKinematicsRequest(
            skeleton_id=skeleton_id(skeleton), configurations=q.reshape(-1).tolist(),
            frames=list(frames), reference_frame=reference_frame,
            layout=pb.POSE_LAYOUT_MATRIX_4X4)
        r = self.call("ForwardKinematics", request, timeout)
        m = np.array(r.poses, dtype=float).reshape(r.num_configurations, len(r.frames), 4, 4)
        return Poses(frames=tuple(r.frames), matrices=m[0] if q.ndim == 1 else m)

    def compute_jacobian(self, skeleton: SkeletonRef, configuration: npt.ArrayLike, frame: str,
                         point: Optional[npt.ArrayLike] = None, expressed_in: str = "",
                         timeout: Optional[float] = None) -> np.ndarray:
        """The geometric Jacobian (6, nv) of `point` (frame coordinates, metres; None: the
        origin) on `frame`: linear velocity rows first, then angular, in the axes of
        `expressed_in` (empty: the world)."""
        q = np.asarray(configuration, dtype=float).reshape(-1)
        request = pb.ComputeJacobianRequest(skeleton_id=skeleton_id(skeleton),
                                            configuration=q.tolist(), frame=frame,
                                            expressed_in=expressed_in)
        if point is not None:
            request.point.CopyFrom(vector3(point))
        r = self.call("ComputeJacobian", request, timeout)
        return np.array(r.jacobian, dtype=float).reshape(r.rows, r.cols)

    def solve_ik(self, skeleton: SkeletonRef, targets: Any,
                 seed: Optional[npt.ArrayLike] = None, options: Any = None, *,
                 method: Union[str, int, None] = None,
                 timeout: Optional[float] = None) -> IkSolution:
        """Inverse kinematics of `targets` (one pb.IkTarget or a list; see `target`) from
        `seed` (nq,) (None: the mid-range configuration).

        options: a pb.IkOptions or a dict of its fields; method: "DAMPED_LEAST_SQUARES",
          "ANALYTIC_2LINK", ... (the IkMethod name with or without "IK_METHOD_").
        Not converging is an answer (converged False), not an error.
        """
        problem = pb.IkProblem(targets=targets_list(targets))
        if seed is not None:
            problem.seed.extend(_row(seed, "seed"))
        return self._solve(skeleton, [problem], options, method, timeout)[0]

    def solve_ik_batch(self, skeleton: SkeletonRef, targets: Any, seeds: npt.ArrayLike,
                       options: Any = None, *, method: Union[str, int, None] = None,
                       timeout: Optional[float] = None) -> List[IkSolution]:
        """One problem per row of `seeds` (n, nq), all with the same `targets` and options,
        solved in one call (n at most the server's --max_batch); solutions in row order."""
        rows = np.asarray(seeds, dtype=float)
        if rows.ndim != 2:
            raise ValueError("seeds must be (n, nq), got shape %s" % (rows.shape,))
        goals = targets_list(targets)
        problems = [pb.IkProblem(seed=r.tolist(), targets=goals) for r in rows]
        return self._solve(skeleton, problems, options, method, timeout)

    def _solve(self, skeleton: SkeletonRef, problems: List[Any], options: Any,
               method: Union[str, int, None], timeout: Optional[float]) -> List[IkSolution]:
        request = pb.SolveIkRequest(skeleton_id=skeleton_id(skeleton),
                                    options=_ik_options(options, method), problems=problems)
        r = self.call("SolveIk", request, timeout)
        return [IkSolution.from_result(x) for x in r.results]

    def interpolate(self, skeleton: SkeletonRef, key_times: npt.ArrayLike,
                    key_configurations: npt.ArrayLike, *,
                    sample_times: Optional[npt.ArrayLike] = None, rate_hz: float = 0.0,
                    cubic: bool = False, clamp_to_limits: bool = False,
                    timeout: Optional[float] = None) -> Trajectory:
        """Keyframes (times (k,) s, configurations (k, nq)) sampled at `sample_times` or at
        `rate_hz`, linear or natural cubic (`cubic`) for scalars, slerp for rotations."""
        times = np.asarray(key_times, dtype=float).reshape(-1)
        qs = np.asarray(key_configurations, dtype=float).reshape(len(times), -1)
        request = pb.InterpolateRequest(
            skeleton_id=skeleton_id(skeleton),
            keyframes=[pb.Keyframe(time=t, configuration=q.tolist()) for t, q in zip(times, qs)],
            rate_hz=rate_hz, clamp_to_limits=clamp_to_limits,
            scalar=pb.SCALAR_INTERPOLATION_CUBIC if cubic else pb.SCALAR_INTERPOLATION_LINEAR)
        if sample_times is not None:
            request.sample_times.extend(np.asarray(sample_times, dtype=float).reshape(-1).tolist())
        r = self.call("Interpolate", request, timeout)
        return Trajectory(times=np.array(r.times),
                          positions=np.array(r.positions).reshape(r.count, r.nq),
                          velocities=np.array(r.velocities).reshape(r.count, r.nv),
                          accelerations=np.array(r.accelerations).reshape(r.count, r.nv),
                          limit_violations=r.limit_violations)

    def ik_session(self, skeleton: SkeletonRef, seed: Optional[npt.ArrayLike] = None,
                   options: Any = None, *, method: Union[str, int, None] = None,
                   timeout: Optional[float] = None) -> IkSession:
        """Opens an IkSession stream (each step warm-started from the previous solution) and
        waits for the server's `opened` answer. `timeout` bounds the whole session (default
        session_timeout). Use it as a context manager: leaving the block closes and drains it."""
        open_msg = pb.IkSessionOpen(skeleton_id=skeleton_id(skeleton),
                                    options=_ik_options(options, method))
        if seed is not None:
            open_msg.seed.extend(_row(seed, "seed"))
        session_timeout = self.session_timeout if timeout is None else timeout
        try:
            return IkSession(self._stub, open_msg, session_timeout)
        except KinematicsError as e:
            missing = self._missing_ids(e, open_msg.skeleton_id)
            if not missing:
                raise
        retry = self._with_source(open_msg, open_msg.skeleton_id, True)
        with self._lock:
            self._reregistrations += 1
        return IkSession(self._stub, retry, session_timeout)

    # -- any RPC ----------------------------------------------------------------------------

    def call(self, method: str, request: Any, timeout: Optional[float] = None) -> Any:
        """Any unary RPC by name ("DescribeChain", "ComputeCartesianPath", "EditMotion", ...)
        with the full request message: deadline, KinematicsError and re-registration as the
        typed methods."""
        rpc: Callable[..., Any] = getattr(self._stub, method)
        request_id = getattr(request, "skeleton_id", "")
        try:
            return self._checked(rpc, self._with_source(request, request_id, False), request_id,
                                 timeout, method)
        except grpc.RpcError as e:
            error = KinematicsError.from_rpc_error(e, method)
        missing = self._missing_ids(error, request_id)
        if not missing:
            raise error
        retry = self._with_source(request, request_id, True)
        if retry is request:
            self._reregister(missing, timeout)
        else:
            with self._lock:
                self._reregistrations += 1
        try:
            return self._checked(rpc, retry, request_id, timeout, method)
        except grpc.RpcError as e:
            raise KinematicsError.from_rpc_error(e, method) from None

    def _checked(self, rpc: Callable[..., Any], request: Any, request_id: str,
                 timeout: Optional[float], method: str) -> Any:
        """rpc(request); an answer to an inline skeleton must name the id it was sent for."""
        response = rpc(request, timeout=self._deadline(timeout))
        if (request_id and getattr(request, "skeleton_id", "") != request_id
                and getattr(response, "skeleton_id", request_id) != request_id):
            raise KinematicsError(
                grpc.StatusCode.INTERNAL,
                "%s: skeleton_id '%s' sent inline was cached as '%s' (server version mismatch?)"
                % (method, request_id, response.skeleton_id))
        return response

    def _with_source(self, request: Any, request_id: str, after_miss: bool) -> Any:
        """`request`, or a copy carrying its remembered skeleton inline: after a NOT_FOUND
        (opening the window of INLINE_WINDOW calls) and inside that window."""
        if (not self.reregister or not request_id
                or "inline_skeleton" not in request.DESCRIPTOR.fields_by_name):
            return request
        with self._lock:
            source = self._sources.get(request_id)
            if source is None:
                return request
            if after_miss:
                self._inline_left[request_id] = INLINE_WINDOW
            else:
                left = self._inline_left.get(request_id, 0)
                if left <= 0:
                    return request
                if left == 1:
                    del self._inline_left[request_id]
                else:
                    self._inline_left[request_id] = left - 1
        copy = type(request)()
        copy.CopyFrom(request)
        copy.inline_skeleton.CopyFrom(source)  # the oneof: clears skeleton_id
        return copy

    # -- internals --------------------------------------------------------------------------

    def _deadline(self, timeout: Optional[float]) -> float:
        return self.timeout if timeout is None else timeout

    def _missing_ids(self, error: KinematicsError, request_id: str) -> List[str]:
        """The remembered ids a NOT_FOUND "is not registered" names (those in its message, else
        the request's own id); empty when the error is something else."""
        if (not self.reregister or error.code != grpc.StatusCode.NOT_FOUND
                or NOT_REGISTERED not in error.message):
            return []
        with self._lock:
            named = [i for i in self._sources if i in error.message]
            if not named and request_id in self._sources:
                named = [request_id]
        return named

    def _reregister(self, ids: List[str], timeout: Optional[float]) -> None:
        for i in ids:
            with self._lock:
                source = self._sources[i]
            try:
                self._stub.RegisterSkeleton(pb.RegisterSkeletonRequest(source=source),
                                            timeout=self._deadline(timeout))
            except grpc.RpcError as e:
                raise KinematicsError.from_rpc_error(e, "RegisterSkeleton") from None
            with self._lock:
                self._reregistrations += 1


def _row(values: npt.ArrayLike, name: str) -> List[float]:
    a = np.asarray(values, dtype=float)
    if a.ndim != 1:
        raise ValueError("%s must be one configuration (nq,), got shape %s" % (name, a.shape))
    return a.tolist()


def _ik_options(options: Any, method: Union[str, int, None]) -> Any:
    if options is None:
        opts = pb.IkOptions()
    elif isinstance(options, pb.IkOptions):
        opts = pb.IkOptions()
        opts.CopyFrom(options)
    elif isinstance(options, dict):
        opts = pb.IkOptions(**options)
    else:
        raise TypeError("options must be a pb.IkOptions or a dict, got %s" % type(options).__name__)
    if method is not None:
        if isinstance(method, str):
            name = method if method.startswith("IK_METHOD_") else "IK_METHOD_" + method
            opts.method = pb.IkMethod.Value(name)
        else:
            opts.method = int(method)
    return opts
