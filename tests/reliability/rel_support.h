// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/rel_support.h
//
// Support for the reliability and security tests: skeleton builders written here, independently
// of the server's converter. The server process, commands and files are tests/support's.

#ifndef KINEMATICS_TESTS_RELIABILITY_REL_SUPPORT_H_
#define KINEMATICS_TESTS_RELIABILITY_REL_SUPPORT_H_

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/time/time.h"
#include "kinematics/v1/kinematics.grpc.pb.h"
#include "kinematics/v1/kinematics.pb.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin::reliability {

namespace v1 = ::kinematics::v1;

// The shared support (tests/support), under the names these tests have always used.
using ::kin::testing::CliBinary;
using ::kin::testing::DeadlineIn;
using ::kin::testing::ReadFileOrEmpty;
using ::kin::testing::RunCommand;
using ::kin::testing::ServerBinary;
using ::kin::testing::ServerOptions;
using ::kin::testing::ServerProcess;
using ::kin::testing::TempDir;
using ::kin::testing::WithFlags;
using ::kin::testing::WriteFile;

// Skeleton builders (proto form).
// A root "base" and a chain of `n` revolute links about z, lengths `length`, names prefixed by
// `prefix`, the last frame followed by a fixed frame "tip".
v1::Skeleton ChainSkeleton(int n, double length = 0.3, const std::string& name = "chain");
// The lecture's 2-link arm (l1 = l2 = 1, frames base, link1, link2, tip).
v1::Skeleton PlanarTwoLink();
// Registers `skeleton` through the raw stub; its id, "" on failure.
std::string RegisterOrEmpty(v1::Kinematics::Stub& stub, const v1::Skeleton& skeleton);

}  // namespace kin::reliability

#endif  // KINEMATICS_TESTS_RELIABILITY_REL_SUPPORT_H_
