// SPDX-License-Identifier: Apache-2.0
// File: tests/core/test_support.h
//
// Small helpers shared by the core tests: status assertions on the exact code and on message
// substrings, the location of the shared robot models, rotation helpers written independently
// of the library.

#ifndef KIN_TESTS_CORE_TEST_SUPPORT_H_
#define KIN_TESTS_CORE_TEST_SUPPORT_H_

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"

#ifndef KIN_DEFAULT_MODELS_DIR
#define KIN_DEFAULT_MODELS_DIR "../shared/models"
#endif

namespace kin::testing {

// HasCodeAndMessage
//
// Success when `status` has exactly `code` and its message contains every one of `substrings`
// (case-insensitively).
inline ::testing::AssertionResult HasCodeAndMessage(
    const absl::Status& status, absl::StatusCode code,
    std::initializer_list<std::string> substrings = {}) {
  if (status.code() != code) {
    return ::testing::AssertionFailure()
           << "expected code " << absl::StatusCodeToString(code) << ", got " << status;
  }
  const std::string message = absl::AsciiStrToLower(status.message());
  for (const std::string& s : substrings) {
    if (!absl::StrContains(message, absl::AsciiStrToLower(s))) {
      return ::testing::AssertionFailure()
             << "message of " << status << " does not contain \"" << s << "\"";
    }
  }
  return ::testing::AssertionSuccess();
}

#define EXPECT_STATUS(expr, code, ...) \
  EXPECT_TRUE(::kin::testing::HasCodeAndMessage((expr), (code), ##__VA_ARGS__))

#define KIN_ASSERT_OK(expr)                       \
  do {                                            \
    const ::absl::Status kin_status_ = (expr);    \
    ASSERT_TRUE(kin_status_.ok()) << kin_status_; \
  } while (0)

// ModelsDir
//
// $KIN_MODELS_DIR, else the build's default (the repo's ../shared/models). Empty when the
// folder does not hold urdf/.
inline std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  std::string dir = (env != nullptr && *env != '\0') ? env : KIN_DEFAULT_MODELS_DIR;
  std::error_code ec;
  if (!std::filesystem::is_directory(std::filesystem::path(dir) / "urdf", ec)) return "";
  return dir;
}

#define KIN_SKIP_IF_NO_MODELS(dir_var)                                                      \
  const std::string dir_var = ::kin::testing::ModelsDir();                                  \
  if (dir_var.empty()) {                                                                    \
    GTEST_SKIP() << "shared robot models not found (set KIN_MODELS_DIR to the folder with " \
                    "urdf/, default " KIN_DEFAULT_MODELS_DIR ")";                           \
  }

inline Eigen::Matrix3d Rx(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
inline Eigen::Matrix3d Ry(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
inline Eigen::Matrix3d Rz(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// RotationLog
//
// The rotation vector w with exp([w]) = r (angle in [0, pi]).
inline Eigen::Vector3d RotationLog(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

inline double MaxAbs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

}  // namespace kin::testing

#endif  // KIN_TESTS_CORE_TEST_SUPPORT_H_
