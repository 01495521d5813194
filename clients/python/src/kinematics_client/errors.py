# SPDX-License-Identifier: Apache-2.0
# File: kinematics_client/errors.py
#
# KinematicsError: the one exception the package raises for a failed call.

from __future__ import annotations

import grpc


class KinematicsError(Exception):
    """A call the server (or gRPC) refused.

    Attributes:
      code: the grpc.StatusCode (NOT_FOUND, INVALID_ARGUMENT, DEADLINE_EXCEEDED, ...).
      message: the status message (the server's names the field and the value at fault).
      method: the RPC, e.g. "ForwardKinematics".
    """

    def __init__(self, code: grpc.StatusCode, message: str, method: str = "") -> None:
        self.code = code
        self.message = message
        self.method = method
        where = method + ": " if method else ""
        super().__init__("%s%s%s" % (where, code.name, ": " + message if message else ""))

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError, method: str = "") -> "KinematicsError":
        code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
        details = error.details() if hasattr(error, "details") else str(error)
        return cls(code or grpc.StatusCode.UNKNOWN, details or "", method)
