// SPDX-License-Identifier: Apache-2.0
// File: server/pose_output.h
//
// The pose answers of ForwardKinematics and PlayMotion: which frames' poses an answer holds
// (the `layout`, `frames` and `reference_frame` fields both requests share), whether the
// answer fits the message limit, and the poses written as flat doubles.

#ifndef KINEMATICS_SERVER_POSE_OUTPUT_H_
#define KINEMATICS_SERVER_POSE_OUTPUT_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include <google/protobuf/repeated_field.h>

#include "absl/container/inlined_vector.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::server {

namespace v1 = ::kinematics::v1;

// PoseSelection: which frames' poses an answer holds, relative to which frame, in which layout
// (the `layout`, `frames` and `reference_frame` fields ForwardKinematics and PlayMotion share).
struct PoseSelection {
  absl::InlinedVector<FrameIndex, 8> frames;  // empty request field: every frame
  FrameIndex reference = kRootFrame;
  int pose_size = 7;
};

// SelectPoses
//
// The selection a request's `layout`, `frames` and `reference_frame` ask for.
// kInvalidArgument for an unknown layout; kNotFound for an unknown frame name.
absl::StatusOr<PoseSelection> SelectPoses(
    const Model& model, v1::PoseLayout layout,
    const google::protobuf::RepeatedPtrField<std::string>& frames,
    const std::string& reference_frame);
template <typename Request>
absl::StatusOr<PoseSelection> SelectPoses(const Model& model, const Request& req) {
  return SelectPoses(model, req.layout(), req.frames(), req.reference_frame());
}

// PoseAnswerValues
//
// The number of doubles of an answer with the poses of `selection` for `count` configurations,
// kResourceExhausted when they would exceed `max_message_bytes`: "<field>: the answer (<count>
// <what> x F frames x P values) would exceed ...; <advice>".
absl::StatusOr<int64_t> PoseAnswerValues(const PoseSelection& selection, int64_t count,
                                         size_t max_message_bytes, absl::string_view field,
                                         absl::string_view what, absl::string_view advice);

// WritePoses
//
// Writes reference_T_frame of each selected frame, from `ws` as ForwardKinematics left it,
// at `out` (selection.pose_size values each: x y z qw qx qy qz with qw >= 0, or a row-major
// 4x4 matrix). Returns the end of what it wrote.
double* WritePoses(const PoseSelection& selection, const Workspace& ws, double* out);

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_POSE_OUTPUT_H_
