// SPDX-License-Identifier: Apache-2.0
// File: client/cli_solutions.cc

#include "client/cli_solutions.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"

namespace kin::cli {
namespace {

// The index of `name` in `frames`, appended when absent.
int FrameSlot(const std::string& name, std::vector<std::string>* frames) {
  auto it = std::find(frames->begin(), frames->end(), name);
  if (it != frames->end()) return static_cast<int>(it - frames->begin());
  frames->push_back(name);
  return static_cast<int>(frames->size()) - 1;
}

// The pose of 7 values x y z qw qx qy qz.
Eigen::Isometry3d PoseAt(const double* p) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  pose.linear() = Eigen::Quaterniond(p[3], p[4], p[5], p[6]).normalized().toRotationMatrix();
  return pose;
}

// What is checked of one target: its FK frames (slots in the request's frame list) and goals.
struct TargetCheck {
  int frame = 0;
  int reference = -1;  // -1: the root
  Eigen::Isometry3d frame_T_tool = Eigen::Isometry3d::Identity();
  bool position = false;
  bool orientation = false;
  Eigen::Vector3d target_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond target_orientation = Eigen::Quaterniond::Identity();
};

Eigen::Vector3d ToEigen(const v1::Vector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
Eigen::Quaterniond ToEigen(const v1::Quaternion& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
}

// The checks of `problem`'s targets (those without bounds, cone or look-at) and their frames.
std::vector<TargetCheck> TargetChecks(const v1::IkOptions& options, const v1::IkProblem& problem,
                                      std::vector<std::string>* frames) {
  std::vector<TargetCheck> checks;
  for (const v1::IkTarget& t : problem.targets()) {
    if (t.has_position_bounds() || t.has_orientation_bounds() || t.has_cone() || t.has_look_at()) {
      continue;
    }
    TargetCheck c;
    c.frame = FrameSlot(t.frame(), frames);
    const std::string& reference =
        !t.reference_frame().empty() ? t.reference_frame() : options.base();
    if (!reference.empty()) c.reference = FrameSlot(reference, frames);
    c.frame_T_tool.translation() = ToEigen(t.point());
    if (t.has_tool_orientation()) {
      c.frame_T_tool.linear() = ToEigen(t.tool_orientation()).toRotationMatrix();
    }
    c.position = t.has_position();
    c.orientation = t.has_orientation();
    c.target_position = ToEigen(t.position());
    if (c.orientation) c.target_orientation = ToEigen(t.orientation());
    checks.push_back(c);
  }
  return checks;
}

// Keeps the larger of `*worst` (unset: none yet) and `error`.
void Worst(std::optional<double>* worst, double error) {
  *worst = worst->has_value() ? std::max(**worst, error) : error;
}

}  // namespace

absl::StatusOr<std::vector<SolutionCheck>> CheckSolutions(client::KinematicsClient& client,
                                                          const std::string& skeleton_id,
                                                          const v1::IkOptions& options,
                                                          const v1::IkProblem& problem,
                                                          const v1::IkResult& result) {
  std::vector<SolutionCheck> out(result.solutions_size());
  std::vector<std::string> frames;
  const std::vector<TargetCheck> targets = TargetChecks(options, problem, &frames);
  if (targets.empty() || result.solutions().empty()) return out;
  v1::ForwardKinematicsRequest request;
  request.set_skeleton_id(skeleton_id);
  for (const v1::Configuration& q : result.solutions()) {
    request.mutable_configurations()->Add(q.values().begin(), q.values().end());
  }
  request.mutable_frames()->Assign(frames.begin(), frames.end());
  absl::StatusOr<v1::ForwardKinematicsResponse> fk = client.ForwardKinematics(request);
  if (!fk.ok()) {
    return absl::Status(
        fk.status().code(),
        absl::StrCat("checking the solutions by ForwardKinematics: ", fk.status().message()));
  }
  const size_t per_solution = frames.size() * 7;
  if (fk->pose_size() != 7 || static_cast<size_t>(fk->poses_size()) != per_solution * out.size()) {
    return absl::InternalError("ForwardKinematics answered with an unexpected pose layout");
  }
  for (size_t s = 0; s < out.size(); ++s) {
    const double* poses = fk->poses().data() + s * per_solution;
    for (const TargetCheck& t : targets) {
      const Eigen::Isometry3d world_T_reference =
          t.reference < 0 ? Eigen::Isometry3d::Identity() : PoseAt(poses + size_t{7} * t.reference);
      const Eigen::Isometry3d reference_T_tool =
          world_T_reference.inverse() * PoseAt(poses + size_t{7} * t.frame) * t.frame_T_tool;
      if (t.position) {
        Worst(&out[s].position_error, (reference_T_tool.translation() - t.target_position).norm());
      }
      if (t.orientation) {
        const Eigen::Quaterniond tool(reference_T_tool.linear());
        Worst(&out[s].orientation_error, t.target_orientation.angularDistance(tool));
      }
    }
  }
  return out;
}

}  // namespace kin::cli
