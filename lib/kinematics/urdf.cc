// SPDX-License-Identifier: Apache-2.0
#include "kinematics/urdf.h"

#include <algorithm>
#include <mutex>
#include <string>
#include <vector>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "kinematics/file.h"
#include "kinematics/text.h"
#include "kinematics/urdf_scan.h"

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

// At most 8 of `links`, each echoed bounded, joined by `separator`; `*shown` is how many.
std::string EchoSome(const std::vector<std::string>& links, absl::string_view separator,
                     size_t* shown) {
  *shown = std::min<size_t>(links.size(), 8);
  return absl::StrJoin(
      links.begin(), links.begin() + *shown, separator,
      [](std::string* out, const std::string& link) { out->append(Echo(link, 32)); });
}

// The error for the cycle closed by `path` (links from child to parent) when its last link's
// parent is `back` (which is on the path).
absl::Status CycleError(const std::vector<std::string>& path, const std::string& back) {
  // The cycle parent -> child, starting from its first link in name order.
  std::vector<std::string> cycle(std::find(path.begin(), path.end(), back), path.end());
  std::reverse(cycle.begin(), cycle.end());
  std::rotate(cycle.begin(), std::min_element(cycle.begin(), cycle.end()), cycle.end());
  cycle.push_back(cycle.front());
  size_t shown;
  std::string text = EchoSome(cycle, " -> ", &shown);
  if (shown < cycle.size()) absl::StrAppend(&text, " -> ... (", cycle.size() - 1, " links)");
  return absl::InvalidArgumentError(
      absl::StrCat("urdf: the links form a cycle (", text, "); a URDF skeleton is a tree"));
}

// CheckLinkTree
//
// urdfdom (3.0) accepts a link that is the child of two joints (the second parent silently
// wins), and links joined in a cycle make it keep its link objects alive through shared_ptrs
// after it rejects the document (a leak per request, found by fuzzing). So the joint graph is
// checked first, on the same TinyXML parse urdfdom itself uses: every link is the child of at
// most one joint and following parents from any link never comes back to it. Joints without a
// name, parent or child are left to urdfdom, which rejects them with its own message.
absl::Status CheckLinkTree(const TiXmlElement* robot) {
  struct Parent {
    std::string link;
    std::string joint;
  };
  absl::flat_hash_map<std::string, Parent> parent_of;  // child link -> its parent
  std::vector<std::string> children;                   // in document order
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
       joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    const TiXmlElement* parent = joint->FirstChildElement("parent");
    const TiXmlElement* child = joint->FirstChildElement("child");
    const char* parent_link = parent != nullptr ? parent->Attribute("link") : nullptr;
    const char* child_link = child != nullptr ? child->Attribute("link") : nullptr;
    if (name == nullptr || parent_link == nullptr || child_link == nullptr) continue;
    const auto [it, inserted] = parent_of.try_emplace(child_link, Parent{parent_link, name});
    if (inserted) children.push_back(child_link);
    if (!inserted) {
      return absl::InvalidArgumentError(absl::StrCat(
          "urdf: link ", Echo(child_link), " is the child of two joints, ", Echo(it->second.joint),
          " and ", Echo(name), "; a URDF skeleton is a tree (one parent joint per link)"));
    }
  }
  absl::flat_hash_set<std::string> acyclic;  // links whose ancestry reaches a root
  for (const std::string& start : children) {
    std::vector<std::string> path = {start};
    absl::flat_hash_set<std::string> on_path = {start};
    while (true) {
      const auto up = parent_of.find(path.back());
      if (up == parent_of.end() || acyclic.contains(up->second.link)) break;
      if (!on_path.insert(up->second.link).second) return CycleError(path, up->second.link);
      path.push_back(up->second.link);
    }
    acyclic.insert(path.begin(), path.end());
  }
  return absl::OkStatus();
}

// Names of the mimic joints whose <limit> states neither lower nor upper. urdfdom reads such
// a limit as [0, 0] (the URDF default of each side), and a mimic's own limits narrow its
// leader's range: [0, 0] would pin the leader. Such an element is there because urdfdom
// requires one on a revolute or prismatic joint (for effort and velocity), not to bound the
// mimic, so these mimics keep no limits of their own.
absl::flat_hash_set<std::string> MimicsWithoutStatedLimits(const TiXmlElement* robot) {
  absl::flat_hash_set<std::string> names;
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
       joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    const TiXmlElement* limit = joint->FirstChildElement("limit");
    if (name == nullptr || limit == nullptr || joint->FirstChildElement("mimic") == nullptr) {
      continue;
    }
    if (limit->Attribute("lower") == nullptr && limit->Attribute("upper") == nullptr) {
      names.insert(name);
    }
  }
  return names;
}

// The checks and facts that need the document itself rather than urdfdom's model, from one
// TinyXML parse (freed before urdfdom parses again): CheckLinkTree, then the mimics of
// MimicsWithoutStatedLimits. XML errors are left to urdfdom, which reports them.
absl::StatusOr<absl::flat_hash_set<std::string>> CheckDocument(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) return absl::flat_hash_set<std::string>();
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return absl::flat_hash_set<std::string>();
  if (absl::Status tree = CheckLinkTree(robot); !tree.ok()) return tree;
  return MimicsWithoutStatedLimits(robot);
}

// Bounded rendering of urdfdom's messages (they quote the document): the first one, cut.
std::string UrdfdomReasons(const std::vector<std::string>& messages) {
  if (messages.empty()) return "";
  std::string text = Echo(messages.front(), 160);
  if (messages.size() > 1) absl::StrAppend(&text, "; ", messages.size() - 1, " more");
  return absl::StrCat(" (", text, ")");
}

// TinyXML reads a document without a byte order mark or an encoding="UTF-8" declaration as
// "legacy" text and then writes a character reference above U+00FF as one truncated byte
// ("j&#x141;k" became "jAk", "&#x100;" a NUL that cut the name): names silently changed. The
// scan has checked that the text is UTF-8, so say so with a byte order mark, which makes
// TinyXML decode references as UTF-8 whatever the declaration says.
std::string WithByteOrderMark(absl::string_view urdf_xml) {
  constexpr absl::string_view kBom = "\xEF\xBB\xBF";
  return absl::StartsWith(urdf_xml, kBom) ? std::string(urdf_xml) : absl::StrCat(kBom, urdf_xml);
}

// urdfdom's model of `xml`, with urdfdom's reasons in the error when it refuses it.
absl::StatusOr<urdf::ModelInterfaceSharedPtr> ParseWithUrdfdom(const std::string& xml) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  CapturingHandler handler;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    console_bridge::useOutputHandler(&handler);
    urdf_model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
  }
  if (!urdf_model) {
    return absl::InvalidArgumentError(
        absl::StrCat("urdf: not a valid URDF document", UrdfdomReasons(handler.messages)));
  }
  return urdf_model;
}

// The joint type a URDF joint becomes; planar and unknown joints have none.
absl::StatusOr<JointType> ConvertJointType(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS: return JointType::kRevolute;
    case urdf::Joint::PRISMATIC: return JointType::kPrismatic;
    case urdf::Joint::FIXED: return JointType::kFixed;
    case urdf::Joint::FLOATING: return JointType::kFree;
    case urdf::Joint::PLANAR:
      return absl::InvalidArgumentError(absl::StrCat(
          "urdf: joint ", Echo(joint.name),
          " is planar, which this service cannot represent exactly (use two prismatic and "
          "one revolute joint instead)"));
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("urdf: joint ", Echo(joint.name), " has an unknown type"));
  }
}

// The frame of `joint`'s child link, hanging from `parent_link`; `keep_limits` is false for a
// mimic whose <limit> states no bound (MimicsWithoutStatedLimits).
absl::StatusOr<FrameSpec> FrameFromJoint(const urdf::Joint& joint, const std::string& parent_link,
                                         bool keep_limits) {
  if (absl::Status s = CheckName(joint.name, "urdf: <joint> name"); !s.ok()) return s;
  if (absl::Status s = CheckName(joint.child_link_name, "urdf: <link> name"); !s.ok()) return s;
  FrameSpec f;
  f.name = joint.child_link_name;
  f.parent = parent_link;
  f.joint_name = joint.name;
  const urdf::Pose& origin = joint.parent_to_joint_origin_transform;
  f.position = ToEigen(origin.position);
  f.orientation = Eigen::Quaterniond(origin.rotation.w, origin.rotation.x, origin.rotation.y,
                                     origin.rotation.z);
  f.axis = ToEigen(joint.axis);
  absl::StatusOr<JointType> type = ConvertJointType(joint);
  if (!type.ok()) return type.status();
  f.type = *type;
  // Revolute and prismatic joints keep their limits, mimics too (theirs narrow the leader's
  // range: MimicLeaderRange, skeleton.h); a continuous joint is unbounded.
  if ((joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::PRISMATIC) &&
      joint.limits && keep_limits) {
    f.lower = {joint.limits->lower};
    f.upper = {joint.limits->upper};
  }
  if (f.type == JointType::kFixed || f.type == JointType::kFree) {
    f.axis = Eigen::Vector3d::UnitZ();  // URDF's axis is meaningless for these joints
  }
  if (joint.mimic && IsScalarJoint(f.type)) {
    if (absl::Status s =
            CheckName(joint.mimic->joint_name,
                      absl::StrCat("urdf: <joint> ", Echo(joint.name), " <mimic> joint"));
        !s.ok()) {
      return s;
    }
    f.mimic = Mimic{joint.mimic->joint_name, joint.mimic->multiplier, joint.mimic->offset};
  }
  return f;
}

// Every link must have been reached from the root (CheckLinkTree rules out the cycles that
// could hide links from it): nothing the user sent is dropped.
absl::Status CheckAllLinksReached(const Skeleton& skeleton, const urdf::ModelInterface& model) {
  if (skeleton.frames.size() == model.links_.size()) return absl::OkStatus();
  absl::flat_hash_set<absl::string_view> reached;
  for (const FrameSpec& f : skeleton.frames) reached.insert(f.name);
  std::vector<std::string> unreached;
  for (const auto& [name, link] : model.links_) {
    if (!reached.contains(name)) unreached.push_back(name);
  }
  std::sort(unreached.begin(), unreached.end());
  size_t shown;
  std::string text = EchoSome(unreached, ", ", &shown);
  if (shown < unreached.size()) {
    absl::StrAppend(&text, " and ", unreached.size() - shown, " more");
  }
  return absl::InvalidArgumentError(absl::StrCat("urdf: links not connected to the root link ",
                                                 Echo(skeleton.frames[0].name), ": ", text));
}

// Converts urdfdom's model: the root link is the root frame, then breadth-first over the link
// tree, children in urdfdom's (joint-name) order. `limitless_mimics` are the joints of
// MimicsWithoutStatedLimits.
absl::StatusOr<Skeleton> ConvertModel(const urdf::ModelInterface& urdf_model,
                                      const absl::flat_hash_set<std::string>& limitless_mimics) {
  const urdf::LinkConstSharedPtr root = urdf_model.getRoot();
  if (!root) return absl::InvalidArgumentError("urdf: the document has no root link");
  if (absl::Status s = CheckName(urdf_model.getName(), "urdf: <robot> name"); !s.ok()) return s;
  Skeleton skeleton;
  skeleton.name = urdf_model.getName();
  FrameSpec root_frame;
  root_frame.name = root->name;
  if (absl::Status s = CheckName(root->name, "urdf: <link> name"); !s.ok()) return s;
  skeleton.frames.push_back(root_frame);
  std::vector<urdf::LinkConstSharedPtr> queue = {root};
  for (size_t head = 0; head < queue.size(); ++head) {
    const urdf::LinkConstSharedPtr link = queue[head];
    for (const urdf::JointSharedPtr& joint : link->child_joints) {
      absl::StatusOr<FrameSpec> frame =
          FrameFromJoint(*joint, link->name, !limitless_mimics.contains(joint->name));
      if (!frame.ok()) return frame.status();
      skeleton.frames.push_back(*std::move(frame));
      urdf::LinkConstSharedPtr child = urdf_model.getLink(joint->child_link_name);
      if (child) queue.push_back(child);
    }
  }
  if (absl::Status s = CheckAllLinksReached(skeleton, urdf_model); !s.ok()) return s;
  return skeleton;
}

}  // namespace

absl::StatusOr<Skeleton> SkeletonFromUrdf(absl::string_view urdf_xml, const UrdfOptions& options) {
  if (absl::Status scan = internal::ScanUrdf(urdf_xml, options); !scan.ok()) return scan;
  const std::string xml = WithByteOrderMark(urdf_xml);
  absl::StatusOr<absl::flat_hash_set<std::string>> limitless_mimics = CheckDocument(xml);
  if (!limitless_mimics.ok()) return limitless_mimics.status();
  absl::StatusOr<urdf::ModelInterfaceSharedPtr> urdf_model = ParseWithUrdfdom(xml);
  if (!urdf_model.ok()) return urdf_model.status();
  return ConvertModel(**urdf_model, *limitless_mimics);
}

absl::StatusOr<Skeleton> LoadUrdfFile(const std::string& path, const UrdfOptions& options) {
  absl::StatusOr<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  return SkeletonFromUrdf(*text, options);
}

}  // namespace kin
