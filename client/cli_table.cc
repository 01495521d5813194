// SPDX-License-Identifier: Apache-2.0
// File: client/cli_table.cc
//
// The --output=table forms of kinematics-cli's answers (declared in cli_output.h).

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/cli_output.h"

namespace kin::cli {
namespace {

constexpr double kDegrees = 180.0 / M_PI;

// Table: columns aligned on the widest cell; the first column left-aligned, the others right.
class Table {
 public:
  explicit Table(std::vector<std::string> header) { rows_.push_back(std::move(header)); }
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void Print(std::ostream& out) const {
    std::vector<size_t> width;
    for (const auto& row : rows_) {
      width.resize(std::max(width.size(), row.size()), 0);
      for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    }
    for (const auto& row : rows_) {
      std::string line;
      for (size_t c = 0; c < row.size(); ++c) {
        const std::string pad(width[c] - row[c].size(), ' ');
        absl::StrAppend(&line, c == 0 ? "" : "  ", c == 0 ? row[c] + pad : pad + row[c]);
      }
      out << line.substr(0, line.find_last_not_of(' ') + 1) << "\n";
    }
  }

 private:
  std::vector<std::vector<std::string>> rows_;
};

std::string Num(double v) { return absl::StrFormat("%.6f", v); }
std::string Deg(double v) { return absl::StrFormat("%.3f", v); }

struct Quaternion {
  double w, x, y, z;
};

// The quaternion of a row-major 3x3 rotation `r` (Shepperd's method; w >= 0).
Quaternion FromMatrix(const double r[9]) {
  Quaternion q;
  const double trace = r[0] + r[4] + r[8];
  if (trace > 0) {
    const double s = 2 * std::sqrt(1 + trace);
    q = {s / 4, (r[7] - r[5]) / s, (r[2] - r[6]) / s, (r[3] - r[1]) / s};
  } else if (r[0] > r[4] && r[0] > r[8]) {
    const double s = 2 * std::sqrt(1 + r[0] - r[4] - r[8]);
    q = {(r[7] - r[5]) / s, s / 4, (r[1] + r[3]) / s, (r[2] + r[6]) / s};
  } else if (r[4] > r[8]) {
    const double s = 2 * std::sqrt(1 + r[4] - r[0] - r[8]);
    q = {(r[2] - r[6]) / s, (r[1] + r[3]) / s, s / 4, (r[5] + r[7]) / s};
  } else {
    const double s = 2 * std::sqrt(1 + r[8] - r[0] - r[4]);
    q = {(r[3] - r[1]) / s, (r[2] + r[6]) / s, (r[5] + r[7]) / s, s / 4};
  }
  if (q.w < 0) q = {-q.w, -q.x, -q.y, -q.z};
  return q;
}

// Roll, pitch, yaw (radians) of `q`: R = Rz(yaw) Ry(pitch) Rx(roll), as URDF's rpy.
std::array<double, 3> RollPitchYaw(const Quaternion& q) {
  const double sin_pitch = std::clamp(2 * (q.w * q.y - q.z * q.x), -1.0, 1.0);
  return {std::atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y)),
          std::asin(sin_pitch),
          std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))};
}

// The cells x y z qw qx qy qz roll pitch yaw of one pose (7 or 16 values at `p`).
std::vector<std::string> PoseCells(const double* p, int pose_size) {
  double t[3];
  Quaternion q;
  if (pose_size == 16) {
    const double r[9] = {p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10]};
    t[0] = p[3], t[1] = p[7], t[2] = p[11];
    q = FromMatrix(r);
  } else {
    t[0] = p[0], t[1] = p[1], t[2] = p[2];
    q = {p[3], p[4], p[5], p[6]};
  }
  const std::array<double, 3> rpy = RollPitchYaw(q);
  return {Num(t[0]),
          Num(t[1]),
          Num(t[2]),
          Num(q.w),
          Num(q.x),
          Num(q.y),
          Num(q.z),
          Deg(rpy[0] * kDegrees),
          Deg(rpy[1] * kDegrees),
          Deg(rpy[2] * kDegrees)};
}

}  // namespace

int PrintPoseTable(absl::string_view set_label, const std::vector<int>& set_ids,
                   const google::protobuf::RepeatedPtrField<std::string>& frames, int pose_size,
                   const google::protobuf::RepeatedField<double>& poses) {
  const bool many = set_ids.size() > 1;
  std::vector<std::string> header = {"frame", "x",  "y",        "z",         "qw",     "qx",
                                     "qy",    "qz", "roll_deg", "pitch_deg", "yaw_deg"};
  if (many) header.insert(header.begin(), std::string(set_label));
  Table table(header);
  const size_t per_set = static_cast<size_t>(frames.size()) * pose_size;
  for (size_t s = 0; s < set_ids.size(); ++s) {
    for (int f = 0; f < frames.size(); ++f) {
      const size_t at = s * per_set + static_cast<size_t>(f) * pose_size;
      if (at + pose_size > static_cast<size_t>(poses.size())) break;
      std::vector<std::string> row = PoseCells(poses.data() + at, pose_size);
      row.insert(row.begin(), frames[f]);
      if (many) row.insert(row.begin(), absl::StrCat(set_ids[s]));
      table.Add(std::move(row));
    }
  }
  table.Print(std::cout);
  return 0;
}

int PrintJacobianTable(const v1::ComputeJacobianResponse& r, const std::vector<std::string>& dofs) {
  static const char* const kRows[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
  std::vector<std::string> header = {""};
  header.insert(header.end(), dofs.begin(), dofs.end());
  Table table(header);
  for (int i = 0; i < r.rows(); ++i) {
    std::vector<std::string> row = {i < 6 ? kRows[i] : absl::StrCat("row", i)};
    for (int j = 0; j < r.cols() && i * r.cols() + j < r.jacobian_size(); ++j) {
      row.push_back(Num(r.jacobian(i * r.cols() + j)));
    }
    table.Add(std::move(row));
  }
  table.Print(std::cout);
  std::cout << "(rows: linear velocity m/s, then angular rad/s, per unit of each dof)\n";
  return 0;
}

namespace {

// names[i], or "q[i]" past them.
std::string Name(const std::vector<std::string>& names, int i) {
  return i < static_cast<int>(names.size()) ? names[i] : absl::StrCat("q[", i, "]");
}

// "three_parallel" for CHAIN_GEOMETRY_THREE_PARALLEL.
std::string GeometryName(v1::ChainGeometry geometry) {
  const std::string name = v1::ChainGeometry_Name(geometry);
  const std::string prefix = "CHAIN_GEOMETRY_";
  if (name.size() <= prefix.size()) return absl::StrCat(static_cast<int>(geometry));
  return absl::AsciiStrToLower(name.substr(prefix.size()));
}

void PrintIkResult(int index, const v1::IkProblem* problem, const v1::IkOptions& options,
                   const v1::IkResult& result, const std::vector<std::string>& names) {
  const double pos_tol = options.position_tolerance() > 0 ? options.position_tolerance() : 1e-5;
  const double ori_tol =
      options.orientation_tolerance() > 0 ? options.orientation_tolerance() : 1e-5;
  std::cout << absl::StrFormat(
      "problem %d: converged=%s method=%s stop=%s iterations=%d restarts=%d elapsed_ms=%.3f\n",
      index, result.converged() ? "yes" : "no", v1::IkMethod_Name(result.method()),
      v1::StopReason_Name(result.stop_reason()), result.iterations(), result.restarts(),
      result.elapsed_ms());
  Table targets({"target", "frame", "position_error_m", "orientation_error_deg", "converged"});
  for (int t = 0; t < result.target_errors_size(); ++t) {
    const v1::TargetError& e = result.target_errors(t);
    const bool ok = e.position_error() <= pos_tol && e.orientation_error() <= ori_tol;
    const std::string frame =
        problem != nullptr && t < problem->targets_size() ? problem->targets(t).frame() : "";
    targets.Add({absl::StrCat(t), frame, absl::StrFormat("%.3g", e.position_error()),
                 absl::StrFormat("%.3g", e.orientation_error() * kDegrees), ok ? "yes" : "no"});
  }
  targets.Print(std::cout);
  std::string steps = absl::StrFormat("max_joint_step=%.6f", result.max_joint_step());
  if (result.joint_step_exceeded()) absl::StrAppend(&steps, " joint_step_exceeded=yes");
  if (result.objective_iterations() > 0 || result.objective() != 0) {
    absl::StrAppend(&steps, absl::StrFormat(" objective=%.6g objective_iterations=%d",
                                            result.objective(), result.objective_iterations()));
  }
  std::cout << steps << "\n";
  if (result.levels_size() > 1) {
    Table levels({"priority", "position_error_m", "orientation_error_deg", "converged"});
    for (const v1::IkLevelResidual& l : result.levels()) {
      levels.Add({absl::StrCat(l.priority()), absl::StrFormat("%.3g", l.position_error()),
                  absl::StrFormat("%.3g", l.orientation_error() * kDegrees),
                  l.converged() ? "yes" : "no"});
    }
    levels.Print(std::cout);
  }
  Table configuration({"joint", "q"});
  for (int i = 0; i < result.configuration_size(); ++i) {
    configuration.Add({Name(names, i), Num(result.configuration(i))});
  }
  configuration.Print(std::cout);
}

// The closed form's line: geometry, solutions (and those dropped), when a closed form ran.
void PrintClosedForm(const v1::IkResult& result, bool listed) {
  if (result.geometry() == v1::CHAIN_GEOMETRY_UNSPECIFIED ||
      (result.geometry() == v1::CHAIN_GEOMETRY_NONE && result.solutions().empty())) {
    return;
  }
  std::string line =
      absl::StrFormat("closed form: geometry=%s reversed=%s solutions=%d outside_limits=%d",
                      GeometryName(result.geometry()), result.geometry_reversed() ? "yes" : "no",
                      result.solutions_size(), result.solutions_outside_limits());
  if (result.solution_continuum()) absl::StrAppend(&line, " continuum=yes");
  if (!result.redundancy_joint().empty()) {
    absl::StrAppend(&line, " redundancy_joint=", result.redundancy_joint());
  }
  if (!listed && result.solutions_size() > 1)
    absl::StrAppend(&line, " (--all_solutions lists them)");
  std::cout << line << "\n";
}

// A checked error times `scale`, or "-" when it was not checked.
std::string CheckedError(const std::optional<double>& error, double scale) {
  if (!error.has_value()) return "-";
  return absl::StrFormat("%.3g", error.value() * scale);
}

// One row per solution: index, joint values, errors checked by FK ("-" when not checked).
void PrintSolutions(const v1::IkResult& result, const std::vector<SolutionCheck>& checks,
                    const std::vector<std::string>& names) {
  if (result.solutions().empty()) return;
  const int nq = result.solutions(0).values_size();
  std::vector<std::string> header = {"solution"};
  for (int i = 0; i < nq; ++i) header.push_back(Name(names, i));
  header.push_back("position_error_m");
  header.push_back("orientation_error_deg");
  Table table(header);
  for (int s = 0; s < result.solutions_size(); ++s) {
    std::vector<std::string> row = {absl::StrCat(s)};
    for (double v : result.solutions(s).values()) row.push_back(Num(v));
    if (s < static_cast<int>(checks.size())) {
      row.push_back(CheckedError(checks[s].position_error, 1.0));
      row.push_back(CheckedError(checks[s].orientation_error, kDegrees));
    } else {
      row.insert(row.end(), {"-", "-"});
    }
    table.Add(std::move(row));
  }
  table.Print(std::cout);
  std::cout << "(solutions nearest the seed first; errors: ForwardKinematics of each solution "
               "against the targets)\n";
}

}  // namespace

int PrintIkTable(const v1::SolveIkRequest& request, const v1::SolveIkResponse& response,
                 const std::vector<std::string>& names,
                 const std::vector<std::vector<SolutionCheck>>* checks) {
  for (int i = 0; i < response.results_size(); ++i) {
    if (i > 0) std::cout << "\n";
    const v1::IkProblem* problem = i < request.problems_size() ? &request.problems(i) : nullptr;
    const v1::IkResult& result = response.results(i);
    PrintIkResult(i, problem, request.options(), result, names);
    PrintClosedForm(result, checks != nullptr);
    if (checks != nullptr) {
      PrintSolutions(
          result,
          i < static_cast<int>(checks->size()) ? (*checks)[i] : std::vector<SolutionCheck>(),
          names);
    }
  }
  return 0;
}

int PrintChainTable(const v1::DescribeChainResponse& chain) {
  std::cout << "geometry: " << GeometryName(chain.geometry()) << "\n";
  if (chain.geometry() == v1::CHAIN_GEOMETRY_NONE) {
    std::cout << "reason: " << chain.reason() << "\n";
  } else {
    std::cout << "reversed: " << (chain.reversed() ? "yes" : "no") << "\n";
    std::cout << "max_solutions: " << chain.max_solutions() << "\n";
  }
  std::cout << "joints: " << absl::StrJoin(chain.joints(), ", ") << "\n";
  if (!chain.redundancy_joint().empty()) {
    std::cout << "redundancy_joint: " << chain.redundancy_joint() << "\n";
  }
  return 0;
}

int PrintSkeletonTable(const v1::SkeletonInfo& info) {
  std::cout << "skeleton " << info.skeleton_id() << " '" << info.name() << "' nq=" << info.nq()
            << " nv=" << info.nv() << "\n";
  std::cout << "frames: " << absl::StrJoin(info.frame_names(), ", ") << "\n";
  Table joints({"joint", "type", "q_index", "v_index", "lower", "upper"});
  int dof = 0;
  for (int j = 0; j < info.joint_names_size(); ++j) {
    const v1::JointType type =
        j < info.joint_types_size() ? info.joint_types(j) : v1::JOINT_TYPE_UNSPECIFIED;
    std::string lower, upper;
    const int n = type == v1::JOINT_TYPE_BALL ? 3 : type == v1::JOINT_TYPE_FREE ? 6 : 1;
    for (int k = 0; k < n && dof < info.lower_size() && dof < info.upper_size(); ++k, ++dof) {
      absl::StrAppend(&lower, k ? " " : "", absl::StrFormat("%g", info.lower(dof)));
      absl::StrAppend(&upper, k ? " " : "", absl::StrFormat("%g", info.upper(dof)));
    }
    std::string type_name = v1::JointType_Name(type);
    type_name = absl::AsciiStrToLower(type_name.substr(std::string("JOINT_TYPE_").size()));
    joints.Add({info.joint_names(j), type_name,
                j < info.joint_q_index_size() ? absl::StrCat(info.joint_q_index(j)) : "",
                j < info.joint_v_index_size() ? absl::StrCat(info.joint_v_index(j)) : "", lower,
                upper});
  }
  joints.Print(std::cout);
  return 0;
}

}  // namespace kin::cli
