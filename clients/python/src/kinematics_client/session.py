# SPDX-License-Identifier: Apache-2.0
# File: kinematics_client/session.py
#
# IkSession: one open kinematics.v1 IkSession stream. send() queues a step's targets (each is
# solved warm-started from the previous solution, with continuity); iterating yields the
# solutions of the steps sent and not yet read, in order; solve() is send + next.
#
# close() half-closes the stream and DRAINS it: it reads every answer still on its way and the
# server's final status, so the server ends the session (and frees its --max_sessions slot) and
# nothing is left waiting for a stream end that never comes. The drain is bounded: after
# `drain_timeout` seconds the call is cancelled. Leaving a `with` block closes.
#
# Sessions never closed are closed (drained, 2 s at most each) by an atexit handler. That has to
# happen before the interpreter finalizes: gRPC's request-consuming and polling threads are
# daemons, frozen mid-way at finalization, and one frozen while holding a call's lock (it
# waits on it while the server does not read, i.e. while answers are left unread) makes the
# call's garbage collection (gRPC's own __del__, or a cancel) block forever: the process hangs at
# exit (seen here in about 1 run in 7). For the same reason __del__ does nothing once the
# interpreter is finalizing. The session starts no thread of its own.
#
# Not thread-safe: one thread sends and reads.

from __future__ import annotations

import atexit
import queue
import sys
import threading
import weakref
from typing import Any, Iterator, Optional

import grpc
import numpy as np
import numpy.typing as npt

from kinematics_client._stubs import pb
from kinematics_client.errors import KinematicsError
from kinematics_client.types import IkSolution, Skeleton, targets_list

_END = object()  # queued to half-close the request stream
_EXIT_DRAIN_TIMEOUT_S = 2.0
_open_sessions: "weakref.WeakSet[IkSession]" = weakref.WeakSet()


@atexit.register
def _close_open_sessions() -> None:
    for session in list(_open_sessions):
        try:
            session.close(drain_timeout=_EXIT_DRAIN_TIMEOUT_S)
        except Exception:  # an error status at exit has nobody to report to
            pass


class IkSession:
    """An open IkSession; made by Client.ik_session().

    info: the Skeleton the session runs on (the server's `opened` answer).
    pending: steps sent whose solution has not been read yet.
    drained: after close(), how many unread solutions the close read and dropped.
    """

    def __init__(self, stub: Any, open_msg: Any, timeout: Optional[float]) -> None:
        self._requests: "queue.Queue[Any]" = queue.Queue()
        # iter(get, _END): the stream's request iterator; it ends (half-close) at _END.
        self._call = stub.IkSession(iter(self._requests.get, _END), timeout=timeout)
        self._closed = False
        self._next_sequence = 1
        self.pending = 0
        self.drained = 0
        self._requests.put(pb.IkSessionRequest(open=open_msg))
        _open_sessions.add(self)
        first = self._receive("the server ended the session before answering `open`")
        self.info = Skeleton.from_info(first.opened)

    def _receive(self, ended_early: str) -> Any:
        """The next answer of the stream; an error or an early end finishes the session and
        raises KinematicsError (`ended_early` says what was missing)."""
        try:
            return next(self._call)
        except grpc.RpcError as e:
            self._finish()
            raise KinematicsError.from_rpc_error(e, "IkSession") from None
        except StopIteration:
            self._finish()
            raise KinematicsError(grpc.StatusCode.INTERNAL, ended_early, "IkSession") from None

    # -- steps ------------------------------------------------------------------------------

    def send(self, targets: Any, reseed: Optional[npt.ArrayLike] = None,
             sequence: Optional[int] = None) -> int:
        """Queues one step: `targets` (a pb.IkTarget or a list), optionally restarting from
        `reseed` (nq,) instead of the previous solution. Returns the step's sequence number
        (1, 2, ... unless given), echoed in its IkSolution."""
        if self._closed:
            raise KinematicsError(grpc.StatusCode.FAILED_PRECONDITION, "the session is closed",
                                  "IkSession")
        seq = self._next_sequence if sequence is None else int(sequence)
        self._next_sequence = seq + 1
        step = pb.IkSessionTargets(targets=targets_list(targets), sequence=seq)
        if reseed is not None:
            step.reseed.extend(np.asarray(reseed, dtype=float).reshape(-1).tolist())
        self._requests.put(pb.IkSessionRequest(targets=step))
        self.pending += 1
        return seq

    def __iter__(self) -> Iterator[IkSolution]:
        return self

    def __next__(self) -> IkSolution:
        """The next unread solution, in the order the steps were sent; StopIteration when every
        step sent has been read. An error ends the session (KinematicsError)."""
        if self.pending == 0 or self._closed:
            raise StopIteration
        r = self._receive("the server ended the session with %d steps unanswered" % self.pending)
        self.pending -= 1
        return IkSolution.from_result(r.result, r.sequence)

    def solve(self, targets: Any, reseed: Optional[npt.ArrayLike] = None) -> IkSolution:
        """Sends one step and returns its solution (read any earlier unread ones first)."""
        if self.pending:
            raise KinematicsError(grpc.StatusCode.FAILED_PRECONDITION,
                                  "%d earlier solutions are unread: iterate them first"
                                  % self.pending, "IkSession")
        self.send(targets, reseed)
        return next(self)

    # -- end --------------------------------------------------------------------------------

    def close(self, drain_timeout: float = 10.0) -> int:
        """Half-closes the stream, reads every answer still coming and the final status.
        Returns the number of unread solutions dropped. Raises KinematicsError when the server
        ended the session with an error, or DEADLINE_EXCEEDED when the drain outlasted
        `drain_timeout` seconds (the call is then cancelled). Idempotent."""
        if self._closed:
            return self.drained
        self._closed = True
        _open_sessions.discard(self)
        self._requests.put(_END)
        timer = threading.Timer(drain_timeout, self._call.cancel)
        timer.daemon = True
        timer.start()
        try:
            for _ in self._call:
                self.drained += 1
        except grpc.RpcError as e:
            if e.code() == grpc.StatusCode.CANCELLED and not timer.is_alive():
                raise KinematicsError(grpc.StatusCode.DEADLINE_EXCEEDED,
                                      "the session did not end within %g s of close(); cancelled"
                                      % drain_timeout, "IkSession") from None
            raise KinematicsError.from_rpc_error(e, "IkSession") from None
        finally:
            timer.cancel()
            self.pending = 0
        return self.drained

    def cancel(self) -> None:
        """Ends the session at once (the server sees CANCELLED); nothing is drained."""
        self._finish()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "IkSession":
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            self.close()
        else:  # do not mask the block's own exception
            try:
                self.close()
            except KinematicsError:
                pass

    def __del__(self) -> None:
        try:
            if not self._closed and not sys.is_finalizing():
                self._finish()
        except Exception:
            pass

    def _finish(self) -> None:
        self._closed = True
        _open_sessions.discard(self)
        self.pending = 0
        self._requests.put(_END)
        self._call.cancel()
