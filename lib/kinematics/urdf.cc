#include "kinematics/urdf.h"

#include <fstream>
#include <mutex>
#include <sstream>
#include <string>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace kin {
namespace {

// urdfdom reports why a document is rejected only through console_bridge. While parsing, we
// capture its messages (instead of printing them) to put them in the returned status.
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::mutex& ParseMutex() {
  static std::mutex* mu = new std::mutex;
  return *mu;
}

Eigen::Vector3d ToEigen(const urdf::Vector3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

}  // namespace

absl::StatusOr<Skeleton> SkeletonFromUrdf(absl::string_view urdf_xml) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  CapturingHandler handler;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    console_bridge::useOutputHandler(&handler);
    urdf_model = urdf::parseURDF(std::string(urdf_xml));
    console_bridge::restorePreviousOutputHandler();
  }
  if (!urdf_model) {
    return absl::InvalidArgumentError(absl::StrCat(
        "urdf: not a valid URDF document",
        handler.messages.empty() ? "" : absl::StrCat(" (", absl::StrJoin(handler.messages, "; "), ")")));
  }
  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  if (!root) return absl::InvalidArgumentError("urdf: the document has no root link");

  Skeleton skeleton;
  skeleton.name = urdf_model->getName();
  FrameSpec root_frame;
  root_frame.name = root->name;
  skeleton.frames.push_back(root_frame);

  // Breadth-first over the link tree, children in urdfdom's (joint-name) order.
  std::vector<urdf::LinkConstSharedPtr> queue = {root};
  for (size_t head = 0; head < queue.size(); ++head) {
    const urdf::LinkConstSharedPtr link = queue[head];
    for (const urdf::JointSharedPtr& joint : link->child_joints) {
      FrameSpec f;
      f.name = joint->child_link_name;
      f.parent = link->name;
      f.joint_name = joint->name;
      const urdf::Pose& origin = joint->parent_to_joint_origin_transform;
      f.position = ToEigen(origin.position);
      f.orientation = Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y,
                                         origin.rotation.z);
      f.axis = ToEigen(joint->axis);
      switch (joint->type) {
        case urdf::Joint::REVOLUTE:
          f.type = JointType::kRevolute;
          if (joint->limits) {
            f.lower = {joint->limits->lower};
            f.upper = {joint->limits->upper};
          }
          break;
        case urdf::Joint::CONTINUOUS:
          f.type = JointType::kRevolute;
          break;
        case urdf::Joint::PRISMATIC:
          f.type = JointType::kPrismatic;
          if (joint->limits) {
            f.lower = {joint->limits->lower};
            f.upper = {joint->limits->upper};
          }
          break;
        case urdf::Joint::FIXED:
          f.type = JointType::kFixed;
          break;
        case urdf::Joint::FLOATING:
          f.type = JointType::kFree;
          break;
        case urdf::Joint::PLANAR:
          return absl::InvalidArgumentError(absl::StrCat(
              "urdf: joint '", joint->name,
              "' is planar, which this service cannot represent exactly (use two prismatic and "
              "one revolute joint instead)"));
        default:
          return absl::InvalidArgumentError(
              absl::StrCat("urdf: joint '", joint->name, "' has an unknown type"));
      }
      if (f.type == JointType::kFixed || f.type == JointType::kFree) {
        f.axis = Eigen::Vector3d::UnitZ();  // URDF's axis is meaningless for these joints
      }
      if (joint->mimic && (f.type == JointType::kRevolute || f.type == JointType::kPrismatic)) {
        f.mimic = Mimic{joint->mimic->joint_name, joint->mimic->multiplier, joint->mimic->offset};
        // A mimic joint's own limits do not constrain anything: it has no DOF.
      }
      skeleton.frames.push_back(std::move(f));
      urdf::LinkConstSharedPtr child = urdf_model->getLink(joint->child_link_name);
      if (child) queue.push_back(child);
    }
  }
  return skeleton;
}

absl::StatusOr<Skeleton> LoadUrdfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read URDF file '", path, "'"));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return SkeletonFromUrdf(buffer.str());
}

}  // namespace kin
