// SPDX-License-Identifier: Apache-2.0
// File: server/skeleton_handlers.cc
//
// Skeletons: the RegisterSkeleton and GetSkeleton handlers, and what every other handler uses
// to find its skeleton — Register (one parse + compile per distinct source), Resolve and
// CompileChecked (the server's size limits).

#include <memory>
#include <string>
#include <utility>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "kinematics/text.h"
#include "server/convert.h"
#include "server/core.h"

namespace kin::server {
namespace {

std::string SourceKey(const v1::SkeletonSource& source) {
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    source.SerializeToCodedStream(&coded);
  }
  return Sha256Hex(bytes);
}

}  // namespace

absl::StatusOr<EntryPtr> KinematicsCore::RegisterSkeleton(const Skeleton& skeleton,
                                                          absl::string_view field, bool* already) {
  absl::StatusOr<std::shared_ptr<const Model>> model = CompileChecked(skeleton, field);
  if (!model.ok()) return model.status();
  return cache_->Insert(*std::move(model), /*source_key=*/"", already);
}

absl::StatusOr<EntryPtr> KinematicsCore::Register(const v1::SkeletonSource& source,
                                                  absl::string_view field, bool* already,
                                                  const CallContext* cc) {
  const auto live = [&](absl::string_view phase) {
    return cc == nullptr ? absl::OkStatus() : cc->Check(absl::StrCat(field, ": ", phase));
  };
  // One parse + compile per distinct source, also when many clients send the same inline
  // skeleton at once (their first requests wait for the one build).
  return cache_->FindOrBuildBySource(
      SourceKey(source),
      [&]() -> absl::StatusOr<std::shared_ptr<const Model>> {
        if (absl::Status s = live("before parsing"); !s.ok()) return s;
        if (options_.testing_register_stall > absl::ZeroDuration()) {
          absl::SleepFor(options_.testing_register_stall);
        }
        absl::StatusOr<Skeleton> parsed = SkeletonFromSource(source, field, options_.max_frames);
        if (!parsed.ok()) return parsed.status();
        if (absl::Status s = live("after parsing, before compiling"); !s.ok()) return s;
        absl::StatusOr<std::shared_ptr<const Model>> model = CompileChecked(*parsed, field);
        if (!model.ok()) return model.status();
        if (absl::Status s = live("after compiling"); !s.ok()) return s;
        return model;
      },
      already, cc == nullptr ? absl::InfiniteFuture() : cc->deadline);
}

absl::StatusOr<std::shared_ptr<const Model>> KinematicsCore::CompileChecked(
    const Skeleton& skeleton, absl::string_view field) const {
  // --max_frames counts frames (links, bones, BVH channels and end sites), not joints.
  if (skeleton.frames.size() > static_cast<size_t>(options_.max_frames)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": skeleton ", Echo(skeleton.name), " has ", skeleton.frames.size(),
                     " frames, more than the server's limit --max_frames = ", options_.max_frames));
  }
  ValidationOptions validation;
  validation.max_joints = options_.max_frames;
  absl::StatusOr<std::shared_ptr<const Model>> model = CompileSkeleton(skeleton, validation);
  if (!model.ok()) return Prefixed(model.status(), field);
  if ((*model)->nv > options_.max_dof) {
    return absl::ResourceExhaustedError(absl::StrCat(
        field, ": skeleton '", skeleton.name, "' has ", (*model)->nv,
        " degrees of freedom, more than the server's limit --max_dof = ", options_.max_dof));
  }
  return model;
}

absl::StatusOr<EntryPtr> KinematicsCore::Resolve(const v1::SkeletonSource* inline_skeleton,
                                                 const std::string& skeleton_id,
                                                 const CallContext& cc) {
  if (inline_skeleton != nullptr) {
    bool already = false;
    return Register(*inline_skeleton, "inline_skeleton", &already, &cc);
  }
  if (skeleton_id.empty()) {
    return absl::InvalidArgumentError(
        "skeleton_id: empty; give a registered skeleton_id or an inline_skeleton");
  }
  return cache_->Find(skeleton_id);
}

absl::Status KinematicsCore::RegisterSkeleton(const v1::RegisterSkeletonRequest& req,
                                              v1::RegisterSkeletonResponse* resp,
                                              const CallContext& cc) {
  if (!req.has_source()) {
    return absl::InvalidArgumentError("source: not set; give a skeleton, urdf or bvh");
  }
  bool already = false;
  absl::StatusOr<EntryPtr> entry = Register(req.source(), "source", &already, &cc);
  if (!entry.ok()) return entry.status();
  FillSkeletonInfo((*entry)->model(), (*entry)->id(), resp->mutable_info());
  resp->set_already_registered(already);
  return absl::OkStatus();
}

absl::Status KinematicsCore::GetSkeleton(const v1::GetSkeletonRequest& req,
                                         v1::GetSkeletonResponse* resp, const CallContext& /*cc*/) {
  if (req.skeleton_id().empty()) return absl::InvalidArgumentError("skeleton_id: empty");
  absl::StatusOr<EntryPtr> entry = cache_->Find(req.skeleton_id());
  if (!entry.ok()) return entry.status();
  SkeletonToProto((*entry)->model().skeleton, resp->mutable_skeleton());
  FillSkeletonInfo((*entry)->model(), (*entry)->id(), resp->mutable_info());
  return absl::OkStatus();
}

}  // namespace kin::server
