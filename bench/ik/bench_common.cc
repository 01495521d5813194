// SPDX-License-Identifier: Apache-2.0
// File: bench/ik/bench_common.cc

#include "bench/ik/bench_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <limits>
#include <sstream>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <Eigen/Geometry>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/rotation.h"
#include "kinematics/samples.h"
#include "kinematics/urdf.h"
#include "kinematics/workspace.h"

namespace kin_bench {

using ::kin::kPi;

std::vector<ChainSpec> SharedChains(const std::string& models) {
  const std::string dir = models + "/urdf/";
  return {
      {"ur5", dir + "ur5.urdf", "base_link", "tool0"},
      {"panda", dir + "panda.urdf", "panda_link0", "panda_link8"},
      {"iiwa14", dir + "iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"},
      {"talos_arm", dir + "talos_full_v2.urdf", "torso_2_link", "gripper_left_base_link"},
      {"talos_torso_arm", dir + "talos_full_v2.urdf", "base_link", "gripper_left_base_link"},
      {"talos_leg", dir + "talos_full_v2.urdf", "base_link", "left_sole_link"},
      {"anymal_leg", dir + "anymal_c.urdf", "base", "LF_FOOT"},
      {"planar2", "", "base", "tip"},
  };
}

std::vector<ChainSpec> SampleChains() {
  return {
      {"ur5_dh", "", "base_link", "tool0", "ur5_dh"},
      {"puma560_dh", "", "base_link", "flange", "puma560_dh"},
      {"iiwa14_dh", "", "base_link", "flange", "iiwa14_dh"},
  };
}

namespace {

absl::StatusOr<kin::Skeleton> SampleSkeleton(const std::string& name) {
  if (name.empty()) return kin::samples::PlanarTwoLink();
  if (name == "ur5_dh") return kin::samples::Ur5Dh();
  if (name == "puma560_dh") return kin::samples::Puma560Dh();
  if (name == "iiwa14_dh") return kin::samples::Iiwa14Dh();
  return absl::InvalidArgumentError(absl::StrCat("unknown sample '", name, "'"));
}

// KDL's chain base -> tip from the skeleton's frames (a fixed segment for each rest placement,
// then a segment for the joint about its axis), as kdl_parser builds one from a URDF. Revolute,
// prismatic and fixed frames only; false otherwise.
bool KdlChainFromSkeleton(const kin::Skeleton& skeleton, const std::string& base,
                          const std::string& tip, KDL::Chain* chain) {
  std::vector<const kin::FrameSpec*> path;
  for (std::string name = tip; name != base;) {
    const kin::FrameSpec* found = nullptr;
    for (const kin::FrameSpec& f : skeleton.frames) {
      if (f.name == name) found = &f;
    }
    if (found == nullptr || found->parent.empty() || found->mimic.has_value()) return false;
    path.insert(path.begin(), found);
    name = found->parent;
  }
  *chain = KDL::Chain();
  for (const kin::FrameSpec* f : path) {
    const Eigen::Matrix3d r = f->orientation.normalized().toRotationMatrix();
    KDL::Frame rest;
    for (int i = 0; i < 3; ++i) {
      rest.p(i) = f->position[i];
      for (int j = 0; j < 3; ++j) rest.M(i, j) = r(i, j);
    }
    chain->addSegment(KDL::Segment(f->name + "_rest", KDL::Joint(KDL::Joint::None), rest));
    if (f->type == kin::JointType::kFixed) continue;
    const Eigen::Vector3d a = f->axis.normalized();
    const KDL::Vector axis(a.x(), a.y(), a.z());
    KDL::Joint::JointType type;
    if (f->type == kin::JointType::kRevolute) {
      type = KDL::Joint::RotAxis;
    } else if (f->type == kin::JointType::kPrismatic) {
      type = KDL::Joint::TransAxis;
    } else {
      return false;
    }
    const std::string joint = f->joint_name.empty() ? f->name : f->joint_name;
    chain->addSegment(KDL::Segment(f->name, KDL::Joint(joint, KDL::Vector::Zero(), axis, type)));
  }
  return true;
}

std::string Stem(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = name.find('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

std::string Directory(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

}  // namespace

absl::Status CommandLineChains(const Options& opt, std::vector<ChainSpec>* chains) {
  chains->clear();
  if (!opt.urdf.empty()) {
    chains->push_back({opt.name.empty() ? Stem(opt.urdf) : opt.name, opt.urdf, opt.base, opt.tip});
  }
  if (opt.chains_file.empty()) return absl::OkStatus();
  std::ifstream in(opt.chains_file);
  if (!in) return absl::NotFoundError(absl::StrCat("--chains: cannot read ", opt.chains_file));
  const std::string dir = Directory(opt.chains_file);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells = absl::StrSplit(line, '\t');
    if (cells.size() != 4 || cells[0].empty() || cells[1].empty() || cells[2].empty() ||
        cells[3].empty()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s:%d: expected 4 tab-separated cells (name, urdf, base, tip), got %d",
                          opt.chains_file, number, cells.size()));
    }
    std::string urdf = cells[1];
    if (urdf[0] != '/') urdf = dir + "/" + urdf;
    chains->push_back({cells[0], urdf, cells[2], cells[3]});
  }
  if (chains->empty()) {
    return absl::InvalidArgumentError(absl::StrCat("--chains: no chain in ", opt.chains_file));
  }
  return absl::OkStatus();
}

double SampleJoint(const kin::Model& model, int f, double u01) {
  const int v = model.idx_v[f];
  double lo = model.lower[v], hi = model.upper[v];
  if (!std::isfinite(lo)) lo = -kPi;
  if (!std::isfinite(hi)) hi = kPi;
  return lo + (hi - lo) * u01;
}

absl::Status BuildProblem(const ChainSpec& spec, int samples, uint64_t seed, Problem* p) {
  p->spec = spec;
  kin::Skeleton skeleton;
  if (spec.urdf.empty()) {
    absl::StatusOr<kin::Skeleton> s = SampleSkeleton(spec.sample);
    if (!s.ok()) return s.status();
    skeleton = *std::move(s);
  } else {
    absl::StatusOr<kin::Skeleton> s = kin::LoadUrdfFile(spec.urdf);
    if (!s.ok()) return s.status();
    skeleton = *std::move(s);
  }
  absl::StatusOr<std::shared_ptr<const kin::Model>> m = kin::CompileSkeleton(skeleton);
  if (!m.ok()) return m.status();
  p->model = *m;
  const kin::Model& model = *p->model;
  absl::StatusOr<kin::FrameIndex> base = model.FindFrame(spec.base);
  if (!base.ok()) return base.status();
  absl::StatusOr<kin::FrameIndex> tip = model.FindFrame(spec.tip);
  if (!tip.ok()) return tip.status();
  p->base = base->value;
  p->tip = tip->value;
  std::vector<char> on_chain(model.num_frames(), 0);
  for (int g = p->tip; g != p->base; g = model.parent[g]) {
    if (g <= 0) return absl::InvalidArgumentError(spec.base + " is not an ancestor of " + spec.tip);
    if (model.idx_v[g] < 0 || model.mimic_leader[g] >= 0 ||
        model.joint_type[g] == kin::JointType::kFixed) {
      continue;
    }
    if (!kin::IsScalarJoint(model.joint_type[g])) {
      return absl::InvalidArgumentError(absl::StrCat(
          "chain ", spec.name, ": joint ", model.joint_names[g], " is not revolute or prismatic"));
    }
    on_chain[g] = 1;
    p->chain_frames.insert(p->chain_frames.begin(), g);
  }
  for (int f : model.actuated_frames) {
    if (!on_chain[f]) p->locked.push_back(model.joint_names[f]);
  }
  p->mid = kin::MidRangeConfiguration(model);
  kin::Workspace ws(model);
  kin::Rng rng(seed);
  for (int i = 0; i < samples; ++i) {
    Eigen::VectorXd q = p->mid;
    for (int f : p->chain_frames) q[model.idx_q[f]] = SampleJoint(model, f, rng.Uniform01());
    p->samples.push_back(q);
    absl::StatusOr<kin::Pose> bt = kin::ComputeFramePose(model, ws, q, *tip, *base);
    if (!bt.ok()) return bt.status();
    absl::StatusOr<kin::Pose> wt = kin::ComputeFramePose(model, ws, q, *tip);
    if (!wt.ok()) return wt.status();
    p->base_T_tip.push_back(*bt);
    p->world_T_tip.push_back(*wt);
  }
  if (spec.urdf.empty()) {
    // The planar sample has no KDL peer (its protocol is position-only); the DH samples do.
    if (spec.sample.empty() ||
        !KdlChainFromSkeleton(skeleton, spec.base, spec.tip, &p->kdl_chain)) {
      return absl::OkStatus();
    }
  } else {
    KDL::Tree tree;
    if (!kdl_parser::treeFromFile(spec.urdf, tree) ||
        !tree.getChain(spec.base, spec.tip, p->kdl_chain)) {
      return absl::OkStatus();  // no KDL peer for this chain
    }
  }
  const unsigned nj = p->kdl_chain.getNrOfJoints();
  p->kdl_min.resize(nj);
  p->kdl_max.resize(nj);
  for (const KDL::Segment& seg : p->kdl_chain.segments) {
    const KDL::Joint& joint = seg.getJoint();
    if (joint.getType() == KDL::Joint::None) continue;
    absl::StatusOr<kin::FrameIndex> f = model.FindJoint(joint.getName());
    if (!f.ok()) return f.status();
    const int v = model.idx_v[f->value];
    const int k = static_cast<int>(p->kdl_q_index.size());
    p->kdl_q_index.push_back(model.idx_q[f->value]);
    p->kdl_min(k) = std::isfinite(model.lower[v]) ? model.lower[v] : -kPi;
    p->kdl_max(k) = std::isfinite(model.upper[v]) ? model.upper[v] : kPi;
  }
  p->has_kdl = true;
  return absl::OkStatus();
}

double PositionDeviation(const kin::Pose& got, const kin::Pose& want) {
  return (got.translation - want.translation).cwiseAbs().maxCoeff();
}

double RotationDeviation(const kin::Pose& got, const kin::Pose& want) {
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(want.rotation.transpose() * got.rotation));
  return (aa.axis() * aa.angle()).cwiseAbs().maxCoeff();
}

double AxisDeviation(const kin::Pose& got, const kin::Pose& want, int axis) {
  const Eigen::Vector3d a = got.rotation.col(axis);
  const Eigen::Vector3d b = want.rotation.col(axis);
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

bool WithinChainLimits(const Problem& p, const Eigen::VectorXd& q) {
  const kin::Model& model = *p.model;
  for (int f : p.chain_frames) {
    const int v = model.idx_v[f];
    const double x = q[model.idx_q[f]];
    if (x < model.lower[v] - 1e-12 || x > model.upper[v] + 1e-12) return false;
  }
  return true;
}

double OffChainMotion(const Problem& p, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& reference) {
  const kin::Model& model = *p.model;
  double largest = 0.0;
  for (int f : model.actuated_frames) {
    if (std::find(p.chain_frames.begin(), p.chain_frames.end(), f) != p.chain_frames.end()) {
      continue;
    }
    const int nq = kin::JointNq(model.joint_type[f]);
    for (int k = 0; k < nq; ++k) {
      const int i = model.idx_q[f] + k;
      largest = std::max(largest, std::abs(q[i] - reference[i]));
    }
  }
  return largest;
}

namespace {

// Differences a - b over the chain's joints (unbounded revolute joints modulo 2 pi).
Eigen::VectorXd ChainDifference(const Problem& p, const Eigen::VectorXd& a,
                                const Eigen::VectorXd& b) {
  const kin::Model& model = *p.model;
  Eigen::VectorXd d(p.dof());
  for (int k = 0; k < p.dof(); ++k) {
    const int f = p.chain_frames[k];
    const int v = model.idx_v[f];
    double x = a[model.idx_q[f]] - b[model.idx_q[f]];
    const bool unbounded = !std::isfinite(model.lower[v]) && !std::isfinite(model.upper[v]);
    if (model.joint_type[f] == kin::JointType::kRevolute && unbounded) {
      x = std::remainder(x, 2.0 * kPi);
    }
    d[k] = x;
  }
  return d;
}

}  // namespace

double ChainMaxDifference(const Problem& p, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return p.dof() > 0 ? ChainDifference(p, a, b).cwiseAbs().maxCoeff() : 0.0;
}

double ChainDistance(const Problem& p, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return ChainDifference(p, a, b).norm();
}

KDL::Frame ToKdl(const kin::Pose& pose) {
  KDL::Frame frame;
  for (int r = 0; r < 3; ++r) {
    frame.p(r) = pose.translation[r];
    for (int c = 0; c < 3; ++c) frame.M(r, c) = pose.rotation(r, c);
  }
  return frame;
}

kin::Pose FromKdlFrame(const KDL::Frame& frame) {
  kin::Pose pose;
  for (int r = 0; r < 3; ++r) {
    pose.translation[r] = frame.p(r);
    for (int c = 0; c < 3; ++c) pose.rotation(r, c) = frame.M(r, c);
  }
  return pose;
}

bool KdlFrameMatches(const KDL::Frame& got, const KDL::Frame& want, double tolerance) {
  const KDL::Twist d = KDL::diff(want, got);
  for (int i = 0; i < 6; ++i) {
    if (!(std::abs(d[i]) <= tolerance)) return false;
  }
  return true;
}

void FromKdl(const Problem& p, const KDL::JntArray& kq, Eigen::VectorXd& q) {
  for (unsigned k = 0; k < kq.rows(); ++k) q[p.kdl_q_index[k]] = kq(k);
}

void ToKdlJoints(const Problem& p, const Eigen::VectorXd& q, KDL::JntArray& kq) {
  for (unsigned k = 0; k < kq.rows(); ++k) kq(k) = q[p.kdl_q_index[k]];
}

void WrapIntoLimits(const Problem& p, KDL::JntArray& q) {
  for (unsigned k = 0; k < q.rows(); ++k) {
    double x = q(k);
    const double lo = p.kdl_min(k), hi = p.kdl_max(k);
    while (x > hi && x - 2 * kPi >= lo) x -= 2 * kPi;
    while (x < lo && x + 2 * kPi <= hi) x += 2 * kPi;
    q(k) = x;
  }
}

bool KdlWithinLimits(const Problem& p, const KDL::JntArray& q) {
  for (unsigned k = 0; k < q.rows(); ++k) {
    if (q(k) < p.kdl_min(k) - 1e-12 || q(k) > p.kdl_max(k) + 1e-12) return false;
  }
  return true;
}

double ThreadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

void ApplyBudget(const Options& opt, kin::IkRequest& request) {
  if (opt.budget_ms > 0) {
    request.deadline = absl::Now() + absl::Microseconds(BudgetUs(opt));
  } else {
    request.deadline = absl::InfiniteFuture();
    request.max_iterations = 5000;  // deterministic runs: no clock
  }
}

int64_t BudgetUs(const Options& opt) { return static_cast<int64_t>(opt.budget_ms * 1000.0); }

double Mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Max(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(v.begin(), v.end());
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t rank =
      std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * v.size())) - (p > 0.0 ? 1 : 0));
  std::nth_element(v.begin(), v.begin() + rank, v.end());
  return v[rank];
}

Row& Row::Add(const std::string& key, const std::string& value) {
  std::string escaped;
  for (char c : value) {
    if (c == '"' || c == '\\') escaped += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      escaped += ' ';
      continue;
    }
    escaped += c;
  }
  fields_.push_back({key, escaped, true});
  return *this;
}

Row& Row::Add(const std::string& key, int value) {
  fields_.push_back({key, absl::StrCat(value), false});
  return *this;
}

Row& Row::Add(const std::string& key, bool value) {
  fields_.push_back({key, value ? "true" : "false", false});
  return *this;
}

Row& Row::Add(const std::string& key, double value, int precision) {
  fields_.push_back(
      {key, std::isfinite(value) ? absl::StrFormat("%.*f", precision, value) : "null", false});
  return *this;
}

Row& Row::AddNull(const std::string& key) {
  fields_.push_back({key, "null", false});
  return *this;
}

void Row::Print(bool json) const {
  if (json) {
    std::string line = "{";
    for (size_t i = 0; i < fields_.size(); ++i) {
      const Field& f = fields_[i];
      absl::StrAppend(&line, i ? "," : "", "\"", f.key, "\":", f.quoted ? "\"" : "", f.text,
                      f.quoted ? "\"" : "");
    }
    std::printf("%s}\n", line.c_str());
    std::fflush(stdout);
    return;
  }
  // Text: a header whenever the columns change.
  static std::string last_header;
  std::string header, line;
  char cell[256];
  for (const Field& f : fields_) {
    if (f.key == "bench") continue;
    const bool name = f.key == "method" || f.key == "variant";
    const int width = std::max<int>(static_cast<int>(f.key.size()), name ? 23 : f.quoted ? 15 : 8);
    std::snprintf(cell, sizeof(cell), "%-*s ", width, f.key.c_str());
    header += cell;
    const char* text = f.text == "null" ? "-" : f.text.c_str();
    std::snprintf(cell, sizeof(cell), f.quoted ? "%-*s " : "%*s ", width, text);
    line += cell;
  }
  if (header != last_header) {
    std::printf("\n%s\n", header.c_str());
    last_header = header;
  }
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

}  // namespace kin_bench
