// SPDX-License-Identifier: Apache-2.0
#include "kinematics/samples.h"

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "kinematics/rotation.h"

namespace kin::samples {
namespace {

FrameSpec Revolute(std::string name, std::string parent, std::string joint,
                   const Eigen::Vector3d& position) {
  FrameSpec f;
  f.name = std::move(name);
  f.parent = std::move(parent);
  f.joint_name = std::move(joint);
  f.type = JointType::kRevolute;
  f.position = position;
  f.axis = Eigen::Vector3d::UnitZ();
  return f;
}

FrameSpec Root(std::string name) {
  FrameSpec f;
  f.name = std::move(name);
  return f;
}

FrameSpec FixedTip(std::string name, std::string parent, const Eigen::Vector3d& position,
                   const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  FrameSpec f;
  f.name = std::move(name);
  f.parent = std::move(parent);
  f.type = JointType::kFixed;
  f.position = position;
  f.orientation = orientation;
  return f;
}

Skeleton PlanarChain(std::string name, const std::vector<double>& lengths) {
  Skeleton s;
  s.name = std::move(name);
  s.frames.push_back(Root("base"));
  std::string parent = "base";
  double offset = 0.0;
  for (size_t i = 0; i < lengths.size(); ++i) {
    std::string link = absl::StrCat("link", i + 1);
    s.frames.push_back(
        Revolute(link, parent, absl::StrCat("theta", i + 1), Eigen::Vector3d(offset, 0, 0)));
    parent = link;
    offset = lengths[i];
  }
  s.frames.push_back(FixedTip("tip", parent, Eigen::Vector3d(offset, 0, 0)));
  return s;
}

struct Dh {
  double a, d, alpha;
};

// A revolute chain from standard Denavit-Hartenberg rows: T_i = Rz(theta_i) Tz(d_i) Tx(a_i)
// Rx(alpha_i). Joint i rotates about the z axis of frame i-1; the constant part of row i is the
// rest placement of joint i+1 (or of the tip).
Skeleton DhChain(std::string name, const std::vector<Dh>& rows, const std::vector<double>& lower,
                 const std::vector<double>& upper, const std::string& tip) {
  Skeleton s;
  s.name = std::move(name);
  s.frames.push_back(Root("base_link"));
  std::string parent = "base_link";
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  for (size_t i = 0; i < rows.size(); ++i) {
    std::string link = absl::StrCat("link", i + 1);
    FrameSpec f = Revolute(link, parent, absl::StrCat("joint", i + 1), position);
    f.orientation = orientation;
    f.lower = {lower[i]};
    f.upper = {upper[i]};
    s.frames.push_back(std::move(f));
    parent = link;
    position = Eigen::Vector3d(rows[i].a, 0, rows[i].d);
    orientation = Eigen::Quaterniond(Eigen::AngleAxisd(rows[i].alpha, Eigen::Vector3d::UnitX()));
  }
  s.frames.push_back(FixedTip(tip, parent, position, orientation));
  return s;
}

// Symmetric limits +-limits[i].
Skeleton DhChain(std::string name, const std::vector<Dh>& rows, const std::vector<double>& limits,
                 const std::string& tip) {
  std::vector<double> lower(limits.size());
  for (size_t i = 0; i < limits.size(); ++i) lower[i] = -limits[i];
  return DhChain(std::move(name), rows, lower, limits, tip);
}

}  // namespace

Skeleton PlanarTwoLink(double l1, double l2) { return PlanarChain("planar_2link", {l1, l2}); }

Skeleton PlanarThreeLink(double l1, double l2, double l3) {
  return PlanarChain("planar_3link", {l1, l2, l3});
}

Skeleton Ur5Dh() {
  const std::vector<Dh> rows = {{0, 0.089159, kPi / 2}, {-0.425, 0, 0},         {-0.39225, 0, 0},
                                {0, 0.10915, kPi / 2},  {0, 0.09465, -kPi / 2}, {0, 0.0823, 0}};
  return DhChain("ur5_dh", rows, std::vector<double>(6, 2 * kPi), "tool0");
}

Skeleton Iiwa14Dh() {
  const std::vector<Dh> rows = {{0, 0.36, -kPi / 2}, {0, 0, kPi / 2},     {0, 0.42, kPi / 2},
                                {0, 0, -kPi / 2},    {0, 0.40, -kPi / 2}, {0, 0, kPi / 2},
                                {0, 0.126, 0}};
  const double deg = kPi / 180.0;
  const std::vector<double> limits = {170 * deg, 120 * deg, 170 * deg, 120 * deg,
                                      170 * deg, 120 * deg, 175 * deg};
  return DhChain("iiwa14_dh", rows, limits, "flange");
}

Skeleton Puma560Dh() {
  const std::vector<Dh> rows = {{0, 0, kPi / 2},      {0.4318, 0, 0},   {0.0203, 0.15005, -kPi / 2},
                                {0, 0.4318, kPi / 2}, {0, 0, -kPi / 2}, {0, 0, 0}};
  const double deg = kPi / 180.0;
  const std::vector<double> lower = {-160 * deg, -45 * deg,  -225 * deg,
                                     -110 * deg, -100 * deg, -266 * deg};
  const std::vector<double> upper = {160 * deg, 225 * deg, 45 * deg,
                                     170 * deg, 100 * deg, 266 * deg};
  return DhChain("puma560_dh", rows, lower, upper, "flange");
}

}  // namespace kin::samples
