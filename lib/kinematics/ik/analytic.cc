// File: kinematics/ik/analytic.cc
//
// DescribeChain and SolveAnalytic: see analytic.h and analytic_6r.cc.

#include "kinematics/ik/analytic.h"

#include "absl/status/status.h"

namespace kin {

const char* ChainGeometryName(ChainGeometry geometry) {
  switch (geometry) {
    case ChainGeometry::kNone: return "none";
    case ChainGeometry::kTwoLinkPlanar: return "two_link_planar";
    case ChainGeometry::kSphericalWristParallel: return "spherical_wrist_parallel";
    case ChainGeometry::kSphericalWristIntersecting: return "spherical_wrist_intersecting";
    case ChainGeometry::kThreeParallel: return "three_parallel";
  }
  return "unknown";
}

absl::StatusOr<ChainDescription> DescribeChain(const Model& model, std::string_view base,
                                               std::string_view tip, const Eigen::VectorXd& q,
                                               const std::vector<std::string>& locked_joints) {
  return absl::UnimplementedError("DescribeChain: not yet");
}

}  // namespace kin
