// SPDX-License-Identifier: Apache-2.0
// File: proto/skeleton_file.cc

#include "proto/skeleton_file.h"

#include <utility>

#include <google/protobuf/util/json_util.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/file.h"
#include "kinematics/text.h"

namespace kin {
namespace {

// Offset of the first byte that is not part of valid UTF-8, or npos. A binary or corrupted file
// would otherwise fail in serialization (and reach the server as an undecodable message)
// instead of giving a clear error here.
size_t FirstInvalidUtf8(absl::string_view text) {
  char32_t code_point;
  for (size_t i = 0; i < text.size();) {
    const size_t n = DecodeUtf8(text, i, &code_point);
    if (n == 0) return i;
    i += n;
  }
  return absl::string_view::npos;
}

}  // namespace

absl::StatusOr<::kinematics::v1::SkeletonSource> SkeletonSourceFromFile(const std::string& path) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  if (const size_t bad = FirstInvalidUtf8(*text); bad != absl::string_view::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": byte ", bad, " is not UTF-8 text (a binary or corrupted file?)"));
  }
  ::kinematics::v1::SkeletonSource source;
  if (absl::EndsWithIgnoreCase(path, ".urdf") || absl::EndsWithIgnoreCase(path, ".xml")) {
    source.set_urdf(*std::move(text));
  } else if (absl::EndsWithIgnoreCase(path, ".bvh")) {
    source.set_bvh(*std::move(text));
  } else if (absl::EndsWithIgnoreCase(path, ".json")) {
    google::protobuf::util::Status s =
        google::protobuf::util::JsonStringToMessage(*text, source.mutable_skeleton());
    if (!s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": not valid JSON for kinematics.v1.Skeleton: ", s.message().as_string()));
    }
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat(path,
                     ": unknown skeleton file type (expected .urdf, .bvh or .json): rename it, or "
                     "give a kinematics.v1.Skeleton in JSON as a .json file"));
  }
  return source;
}

}  // namespace kin
