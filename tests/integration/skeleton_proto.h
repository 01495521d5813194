// SPDX-License-Identifier: Apache-2.0
// File: tests/integration/skeleton_proto.h
//
// Test support: the proto form of the library's skeletons, written here independently of the
// server's converter (so a converter bug cannot hide in both).

#ifndef KINEMATICS_TESTS_INTEGRATION_SKELETON_PROTO_H_
#define KINEMATICS_TESTS_INTEGRATION_SKELETON_PROTO_H_

#include "kinematics/skeleton.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::testing {

// Proto form of a library skeleton (every field set).
::kinematics::v1::Skeleton ToProto(const Skeleton& skeleton);

}  // namespace kin::testing

#endif  // KINEMATICS_TESTS_INTEGRATION_SKELETON_PROTO_H_
