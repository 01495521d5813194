# SPDX-License-Identifier: Apache-2.0
# File: kinematics_client/_stubs.py
#
# The generated protobuf / gRPC modules (built at install time from proto/ by setup.py), under
# short names: `pb` (kinematics.v1 messages), `pb_grpc` (its stub), `health_pb`, `health_grpc`.

try:
    from kinematics_client._generated.grpc.health.v1 import health_pb2 as health_pb
    from kinematics_client._generated.grpc.health.v1 import health_pb2_grpc as health_grpc
    from kinematics_client._generated.kinematics.v1 import kinematics_pb2 as pb
    from kinematics_client._generated.kinematics.v1 import kinematics_pb2_grpc as pb_grpc
except ImportError as e:  # pragma: no cover - only when imported from an unbuilt source tree
    raise ImportError(
        "kinematics_client: the generated stubs are missing (%s). They are built when the "
        "package is installed: pip install --no-build-isolation --no-index clients/python" % e
    ) from e

__all__ = ["pb", "pb_grpc", "health_pb", "health_grpc"]
