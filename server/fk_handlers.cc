// SPDX-License-Identifier: Apache-2.0
// File: server/fk_handlers.cc
//
// The ForwardKinematics handler (single and batch FK; a large batch is shared with idle CPU
// pool workers through CpuPool::ParallelFor) and the ComputeJacobian handler.

#include <algorithm>
#include <cstdint>
#include <utility>

#include "absl/strings/str_cat.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "server/convert.h"
#include "server/core.h"
#include "server/pose_output.h"

namespace kin::server {

absl::Status KinematicsCore::ForwardKinematics(const v1::ForwardKinematicsRequest& req,
                                               v1::ForwardKinematicsResponse* resp,
                                               const CallContext& cc) {
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  const int nq = model.nq;
  const int values = req.configurations_size();
  int64_t n = 0;
  if (nq == 0) {
    if (values != 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("configurations: ", values, " values given but skeleton '",
                       model.skeleton.name, "' has nq = 0 (give none)"));
    }
    n = 1;
  } else {
    if (values == 0 || values % nq != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "configurations: ", values, " values is not a positive multiple of nq = ", nq,
          " (skeleton '", model.skeleton.name, "')"));
    }
    n = values / nq;
  }
  if (n > options_.max_batch) {
    return absl::ResourceExhaustedError(absl::StrCat("configurations: ", n,
                                                     " configurations, more than the server's "
                                                     "limit --max_batch = ",
                                                     options_.max_batch));
  }
  absl::StatusOr<PoseSelection> selection = SelectPoses(model, req);
  if (!selection.ok()) return selection.status();
  absl::StatusOr<int64_t> out_values =
      PoseAnswerValues(*selection, n, options_.max_message_bytes, "configurations",
                       "configurations", "ask for fewer frames or split the batch");
  if (!out_values.ok()) return out_values.status();
  google::protobuf::RepeatedField<double>* poses = resp->mutable_poses();
  poses->Resize(static_cast<int>(*out_values), 0.0);
  double* out = poses->mutable_data();
  const double* q = req.configurations().data();

  // FK of configurations [k0, k1) with `ws`, into their slots of `out`.
  const int64_t stride = static_cast<int64_t>(selection->frames.size()) * selection->pose_size;
  auto process = [&](int64_t k0, int64_t k1, Workspace& ws) -> absl::Status {
    double* o = out + k0 * stride;
    for (int64_t k = k0; k < k1; ++k) {
      absl::Status s =
          kin::ForwardKinematics(model, ws, Eigen::Map<const Eigen::VectorXd>(q + k * nq, nq));
      if (!s.ok()) {
        return Prefixed(s, absl::StrCat("configurations[", k, "] (values ", k * nq, "..",
                                        k * nq + nq - 1, ")"));
      }
      o = WritePoses(*selection, ws, o);
    }
    return absl::OkStatus();
  };
  constexpr int64_t kChunk = 2048;  // configurations per chunk (deadline checked between)
  if (pool_ == nullptr || n < 2 * kChunk || pool_->num_threads() < 2) {
    SkeletonEntry::Lease lease = entry->Acquire();
    for (int64_t k0 = 0; k0 < n; k0 += kChunk) {
      if (k0 > 0) {
        if (absl::Status s = cc.Check("ForwardKinematics"); !s.ok()) return s;
      }
      if (absl::Status s = process(k0, std::min(n, k0 + kChunk), lease->ws); !s.ok()) return s;
    }
  } else {
    // A large batch is split in chunks that this thread and idle pool workers claim in turn
    // (each chunk with a leased workspace; the first error by chunk order wins).
    absl::Status s = pool_->ParallelFor(n, kChunk, [&](int64_t k0, int64_t k1) {
      if (absl::Status live = cc.Check("ForwardKinematics"); !live.ok()) return live;
      SkeletonEntry::Lease lease = entry->Acquire();
      return process(k0, k1, lease->ws);
    });
    if (!s.ok()) return s;
  }
  for (const FrameIndex f : selection->frames) resp->add_frames(model.frame_names[f.value]);
  resp->set_num_configurations(static_cast<int32_t>(n));
  resp->set_pose_size(selection->pose_size);
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

absl::Status KinematicsCore::ComputeJacobian(const v1::ComputeJacobianRequest& req,
                                             v1::ComputeJacobianResponse* resp,
                                             const CallContext& cc) {
  EntryPtr entry;
  if (absl::Status s = Resolve(req, cc, &entry); !s.ok()) return s;
  const Model& model = entry->model();
  if (absl::Status s = CheckConfigurationSize(model, req.configuration_size(), "configuration");
      !s.ok()) {
    return s;
  }
  if (req.frame().empty()) return absl::InvalidArgumentError("frame: empty, name a frame");
  absl::StatusOr<FrameIndex> frame = LookupFrame(model, req.frame(), "frame");
  if (!frame.ok()) return frame.status();
  FrameIndex expressed_in = kRootFrame;
  if (!req.expressed_in().empty()) {
    absl::StatusOr<FrameIndex> f = LookupFrame(model, req.expressed_in(), "expressed_in");
    if (!f.ok()) return f.status();
    expressed_in = *f;
  }
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  if (req.has_point()) {
    absl::StatusOr<Eigen::Vector3d> p = FiniteVectorFromProto(req.point(), "point");
    if (!p.ok()) return p.status();
    point = *p;
  }
  SkeletonEntry::Lease lease = entry->Acquire();
  absl::Status s = kin::ComputeJacobian(
      model, lease->ws, Eigen::Map<const Eigen::VectorXd>(req.configuration().data(), model.nq),
      *frame, point, expressed_in, lease->jacobian);
  if (!s.ok()) return Prefixed(s, "configuration");
  const int nv = model.nv;
  resp->set_rows(6);
  resp->set_cols(nv);
  google::protobuf::RepeatedField<double>* j = resp->mutable_jacobian();
  j->Resize(6 * nv, 0.0);
  double* out = j->mutable_data();
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < nv; ++c) *out++ = lease->jacobian(r, c);
  }
  if (req.has_inline_skeleton()) resp->set_skeleton_id(entry->id());
  return absl::OkStatus();
}

}  // namespace kin::server
