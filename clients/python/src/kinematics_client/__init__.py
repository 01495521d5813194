# SPDX-License-Identifier: Apache-2.0
# File: kinematics_client/__init__.py
#
# The Python client of the kinematics.v1.Kinematics gRPC service (FK, Jacobian, IK of robot and
# character skeletons). Start with Client; messages (pb.IkOptions, pb.SkeletonSource, ...) are
# in `kinematics_client.pb`, generated at install time from the repository's proto/.

from kinematics_client._stubs import health_pb, pb
from kinematics_client.client import Client
from kinematics_client.errors import KinematicsError
from kinematics_client.session import IkSession
from kinematics_client.types import (IkSolution, Poses, Skeleton, Trajectory,
                                     quaternion_from_matrix, target)

__version__ = "1.0.0"

__all__ = ["Client", "IkSession", "IkSolution", "KinematicsError", "Poses", "Skeleton",
           "Trajectory", "health_pb", "pb", "quaternion_from_matrix", "target"]
