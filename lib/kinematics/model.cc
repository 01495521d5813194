// SPDX-License-Identifier: Apache-2.0
#include "kinematics/model.h"

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "kinematics/text.h"

namespace kin {

absl::StatusOr<FrameIndex> Model::FindFrame(absl::string_view name) const {
  auto it = frame_by_name.find(name);
  if (it == frame_by_name.end()) {
    // "world" names the root whatever the root link is called (URDF roots often are not).
    if (name == "world") return FrameIndex(0);
    return absl::NotFoundError(
        absl::StrCat("frame ", Echo(name), " is not in skeleton ", Echo(skeleton.name)));
  }
  return FrameIndex(it->second);
}

absl::StatusOr<FrameIndex> Model::FindJoint(absl::string_view name) const {
  auto it = joint_frame_by_name.find(name);
  if (it != joint_frame_by_name.end()) return FrameIndex(it->second);
  auto f = frame_by_name.find(name);
  if (f != frame_by_name.end() && f->second != 0) return FrameIndex(f->second);
  return absl::NotFoundError(
      absl::StrCat("joint ", Echo(name), " is not in skeleton ", Echo(skeleton.name)));
}

bool IsContinuousJoint(const Model& model, int32_t frame) {
  if (model.joint_type[frame] != JointType::kRevolute || model.mimic_leader[frame] >= 0) {
    return false;
  }
  const int v = model.idx_v[frame];
  return !std::isfinite(model.lower[v]) && !std::isfinite(model.upper[v]);
}

size_t Model::MemoryBytes() const {
  size_t bytes = sizeof(Model);
  const size_t n = frame_names.size();
  for (const auto& s : frame_names) bytes += s.capacity() * 3 + 96;  // names, joint names, maps
  bytes +=
      n * (sizeof(int32_t) * 4 + sizeof(Pose) + sizeof(Eigen::Vector3d) + 2 + sizeof(double) * 2);
  bytes += static_cast<size_t>(nv) * (sizeof(int32_t) + 2 * sizeof(double) + 32);
  bytes += n * (sizeof(FrameSpec) + 64);
  return bytes;
}

namespace {

// Depth-first order from the root, children in input order: parents before children and each
// chain contiguous in memory. `skeleton` is valid.
std::vector<int> DepthFirstOrder(const Skeleton& skeleton) {
  const int n = static_cast<int>(skeleton.frames.size());
  absl::flat_hash_map<std::string, int> input_index;
  for (int i = 0; i < n; ++i) input_index.emplace(skeleton.frames[i].name, i);
  std::vector<std::vector<int>> children(n);
  int root = 0;
  for (int i = 0; i < n; ++i) {
    const FrameSpec& f = skeleton.frames[i];
    if (f.parent.empty()) {
      root = i;
    } else {
      children[input_index.at(f.parent)].push_back(i);
    }
  }
  std::vector<int> order;
  order.reserve(n);
  std::vector<int> stack = {root};
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    order.push_back(i);
    for (auto it = children[i].rbegin(); it != children[i].rend(); ++it) stack.push_back(*it);
  }
  return order;
}

// The frame as the model keeps it: joint name filled in, unit quaternion, unit axis (+z for
// the joints that have none).
FrameSpec NormalizedFrame(FrameSpec f) {
  if (!f.parent.empty() && f.joint_name.empty()) f.joint_name = f.name;
  // Normalization is idempotent (a vector already unit to a few ulps is kept bit for bit), so
  // compiling a model's normalized skeleton again gives the same skeleton.
  const double qn = f.orientation.norm();
  if (std::abs(qn - 1.0) > 4 * std::numeric_limits<double>::epsilon()) f.orientation.coeffs() /= qn;
  if (IsScalarJoint(f.type)) {
    // Scale by the largest component first: exact for any finite non-zero length (1e-200,
    // denormals, 1e300), which ValidateSkeleton accepts.
    const double largest = f.axis.cwiseAbs().maxCoeff();
    const Eigen::Vector3d scaled = f.axis / largest;
    const double an = scaled.norm() * largest;
    if (!(std::abs(an - 1.0) <= 4 * std::numeric_limits<double>::epsilon())) {
      f.axis = scaled / scaled.norm();
    }
  } else {
    f.axis = Eigen::Vector3d::UnitZ();  // unused by this joint type
  }
  return f;
}

// Classifies the rest rotation (see PlacementKind). For a signed permutation, sets `perm` and
// `sign` and makes the rotation's entries exactly 0 / +-1.
PlacementKind ClassifyRotation(Eigen::Matrix3d* rotation, std::array<int8_t, 3>* perm,
                               std::array<double, 3>* sign) {
  *perm = {0, 1, 2};
  *sign = {1, 1, 1};
  bool permutation = true;
  for (int c = 0; c < 3 && permutation; ++c) {
    int nonzero = -1;
    for (int r = 0; r < 3; ++r) {
      const double x = (*rotation)(r, c);
      if (std::abs(x) <= 1e-12) continue;
      if (std::abs(std::abs(x) - 1.0) <= 1e-12 && nonzero < 0) {
        nonzero = r;
      } else {
        permutation = false;
      }
    }
    if (nonzero < 0) permutation = false;
    if (permutation) {
      (*perm)[c] = static_cast<int8_t>(nonzero);
      (*sign)[c] = (*rotation)(nonzero, c) > 0 ? 1.0 : -1.0;
    }
  }
  if (!permutation) return PlacementKind::kGeneral;
  rotation->setZero();
  for (int c = 0; c < 3; ++c) (*rotation)((*perm)[c], c) = (*sign)[c];
  const bool identity =
      *perm == std::array<int8_t, 3>{0, 1, 2} && (*sign)[0] > 0 && (*sign)[1] > 0 && (*sign)[2] > 0;
  return identity ? PlacementKind::kIdentity : PlacementKind::kSignedPermutation;
}

AxisKind ClassifyAxis(const FrameSpec& f) {
  AxisKind kind = AxisKind::kGeneral;
  if (IsScalarJoint(f.type)) {
    if (f.axis == Eigen::Vector3d::UnitX()) kind = AxisKind::kX;
    if (f.axis == Eigen::Vector3d::UnitY()) kind = AxisKind::kY;
    if (f.axis == Eigen::Vector3d::UnitZ()) kind = AxisKind::kZ;
  }
  return kind;
}

// Appends frame `f` as model frame k (its parent is already in the model).
void AppendFrame(FrameSpec f, int k, Model* model) {
  Model& m = *model;
  m.frame_names.push_back(f.name);
  m.joint_names.push_back(f.joint_name);
  m.parent.push_back(f.parent.empty() ? -1 : m.frame_by_name.at(f.parent));
  m.joint_type.push_back(f.type);
  Pose placement;
  placement.rotation = f.orientation.toRotationMatrix();
  placement.translation = f.position;
  std::array<int8_t, 3> perm;
  std::array<double, 3> sign;
  m.placement_kind.push_back(ClassifyRotation(&placement.rotation, &perm, &sign));
  m.placement_perm.push_back(perm);
  m.placement_sign.push_back(sign);
  m.placement_has_translation.push_back(placement.translation.isZero(0.0) ? 0 : 1);
  m.parent_T_joint.push_back(placement);
  m.axis.push_back(f.axis);
  m.axis_kind.push_back(ClassifyAxis(f));
  m.frame_by_name.emplace(f.name, k);
  if (!f.parent.empty()) m.joint_frame_by_name.emplace(f.joint_name, k);
  m.skeleton.frames.push_back(std::move(f));
}

// Configuration layout: non-mimic joints in model order, then mimics share their leader's.
void LayOutConfiguration(Model* model) {
  Model& m = *model;
  const int n = m.num_frames();
  m.idx_q.assign(n, -1);
  m.idx_v.assign(n, -1);
  m.mimic_leader.assign(n, -1);
  m.mimic_multiplier.assign(n, 1.0);
  m.mimic_offset.assign(n, 0.0);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> lower, upper;
  for (int k = 0; k < n; ++k) {
    const FrameSpec& f = m.skeleton.frames[k];
    if (f.mimic || f.type == JointType::kFixed) continue;
    m.idx_q[k] = m.nq;
    m.idx_v[k] = m.nv;
    const int nv = JointNv(f.type);
    for (int d = 0; d < nv; ++d) {
      m.dof_frame.push_back(k);
      lower.push_back(f.lower.empty() ? -kInf : f.lower[d]);
      upper.push_back(f.upper.empty() ? kInf : f.upper[d]);
    }
    m.nq += JointNq(f.type);
    if (f.type == JointType::kBall || f.type == JointType::kFree) m.has_quaternions = true;
    m.nv += nv;
    m.dof_joint_names.push_back(f.joint_name);
    m.actuated_frames.push_back(k);
  }
  for (int k = 0; k < n; ++k) {
    const FrameSpec& f = m.skeleton.frames[k];
    if (!f.mimic) continue;
    const int leader = m.joint_frame_by_name.at(f.mimic->leader);
    m.mimic_leader[k] = leader;
    m.mimic_multiplier[k] = f.mimic->multiplier;
    m.mimic_offset[k] = f.mimic->offset;
    m.idx_q[k] = m.idx_q[leader];
    m.idx_v[k] = m.idx_v[leader];
    // The mimic's own limits narrow its leader's, so that both stay within their limits
    // (ValidateSkeleton has checked that something is left).
    if (f.lower.empty()) continue;
    const int v = m.idx_v[leader];
    const ScalarInterval narrowed =
        Meet({lower[v], upper[v]}, MimicLeaderRange(*f.mimic, {f.lower[0], f.upper[0]}));
    lower[v] = narrowed.lower;
    upper[v] = narrowed.upper;
  }
  m.lower = Eigen::Map<const Eigen::VectorXd>(lower.data(), lower.size());
  m.upper = Eigen::Map<const Eigen::VectorXd>(upper.data(), upper.size());
}

// Packs the per-frame arrays into the records FK walks.
void PackFkSteps(Model* model) {
  Model& m = *model;
  const int n = m.num_frames();
  m.fk_steps.resize(n);
  for (int k = 0; k < n; ++k) {
    FkStep& st = m.fk_steps[k];
    st.parent_T_joint = m.parent_T_joint[k];
    st.axis = m.axis[k];
    st.sign = m.placement_sign[k];
    st.perm = m.placement_perm[k];
    st.mimic = m.mimic_leader[k] >= 0;
    st.mimic_multiplier = m.mimic_multiplier[k];
    st.mimic_offset = m.mimic_offset[k];
    st.parent = m.parent[k];
    st.idx_q = m.idx_q[k];
    st.type = m.joint_type[k];
    st.axis_kind = m.axis_kind[k];
    st.placement_kind = m.placement_kind[k];
    st.has_translation = m.placement_has_translation[k] != 0;
    st.chain_prefix = k == 0 || (m.parent[k] == k - 1 && m.fk_steps[k - 1].chain_prefix);
  }
}

}  // namespace

absl::StatusOr<std::shared_ptr<const Model>> CompileSkeleton(const Skeleton& skeleton,
                                                             const ValidationOptions& options) {
  if (absl::Status s = ValidateSkeleton(skeleton, options); !s.ok()) return s;
  const int n = static_cast<int>(skeleton.frames.size());
  const std::vector<int> order = DepthFirstOrder(skeleton);
  auto model = std::make_shared<Model>();
  model->skeleton.name = skeleton.name;
  model->skeleton.frames.reserve(n);
  model->frame_names.reserve(n);
  for (int k = 0; k < n; ++k) {
    AppendFrame(NormalizedFrame(skeleton.frames[order[k]]), k, model.get());
  }
  LayOutConfiguration(model.get());
  PackFkSteps(model.get());
  return std::shared_ptr<const Model>(std::move(model));
}

}  // namespace kin
