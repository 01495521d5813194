// SPDX-License-Identifier: Apache-2.0
// File: server/pose_output.cc

#include "server/pose_output.h"

#include "absl/strings/str_cat.h"
#include "server/core.h"

namespace kin::server {
namespace {

int PoseSize(v1::PoseLayout layout) { return layout == v1::POSE_LAYOUT_MATRIX_4X4 ? 16 : 7; }

// Writes reference_T_frame in the layout of `pose_size` values.
inline void WritePose(const Pose& p, int pose_size, double* out) {
  if (pose_size == 7) {
    out[0] = p.translation.x();
    out[1] = p.translation.y();
    out[2] = p.translation.z();
    Eigen::Quaterniond q(p.rotation);
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    out[3] = q.w();
    out[4] = q.x();
    out[5] = q.y();
    out[6] = q.z();
    return;
  }
  for (int r = 0; r < 3; ++r) {
    out[4 * r + 0] = p.rotation(r, 0);
    out[4 * r + 1] = p.rotation(r, 1);
    out[4 * r + 2] = p.rotation(r, 2);
    out[4 * r + 3] = p.translation[r];
  }
  out[12] = 0.0;
  out[13] = 0.0;
  out[14] = 0.0;
  out[15] = 1.0;
}

}  // namespace

absl::StatusOr<PoseSelection> SelectPoses(
    const Model& model, v1::PoseLayout layout,
    const google::protobuf::RepeatedPtrField<std::string>& frames,
    const std::string& reference_frame) {
  switch (layout) {
    case v1::POSE_LAYOUT_UNSPECIFIED:
    case v1::POSE_LAYOUT_POSITION_QUATERNION:
    case v1::POSE_LAYOUT_MATRIX_4X4: break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("layout: unknown PoseLayout value ", static_cast<int>(layout)));
  }
  PoseSelection selection;
  if (frames.empty()) {
    selection.frames.reserve(model.num_frames());
    for (int i = 0; i < model.num_frames(); ++i) selection.frames.push_back(FrameIndex(i));
  } else {
    for (int i = 0; i < frames.size(); ++i) {
      absl::StatusOr<FrameIndex> f = LookupFrame(model, frames[i], absl::StrCat("frames[", i, "]"));
      if (!f.ok()) return f.status();
      selection.frames.push_back(*f);
    }
  }
  if (!reference_frame.empty()) {
    absl::StatusOr<FrameIndex> f = LookupFrame(model, reference_frame, "reference_frame");
    if (!f.ok()) return f.status();
    selection.reference = *f;
  }
  selection.pose_size = PoseSize(layout);
  return selection;
}

absl::StatusOr<int64_t> PoseAnswerValues(const PoseSelection& selection, int64_t count,
                                         size_t max_message_bytes, absl::string_view field,
                                         absl::string_view what, absl::string_view advice) {
  const int64_t num_frames = static_cast<int64_t>(selection.frames.size());
  const int64_t values = count * num_frames * selection.pose_size;
  if (values * static_cast<int64_t>(sizeof(double)) > static_cast<int64_t>(max_message_bytes)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        field, ": the answer (", count, " ", what, " x ", num_frames, " frames x ",
        selection.pose_size, " values) would exceed the server's message limit --max_message_mb = ",
        max_message_bytes >> 20, "; ", advice));
  }
  return values;
}

double* WritePoses(const PoseSelection& selection, const Workspace& ws, double* out) {
  const int pose_size = selection.pose_size;
  if (selection.reference == kRootFrame) {
    for (const FrameIndex f : selection.frames) {
      WritePose(ws.world_T_frame[f.value], pose_size, out);
      out += pose_size;
    }
  } else {
    const Pose reference_T_world = ws.world_T_frame[selection.reference.value].Inverse();
    for (const FrameIndex f : selection.frames) {
      WritePose(reference_T_world * ws.world_T_frame[f.value], pose_size, out);
      out += pose_size;
    }
  }
  return out;
}

}  // namespace kin::server
