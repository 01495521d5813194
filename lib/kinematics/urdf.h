// SPDX-License-Identifier: Apache-2.0
// File: kinematics/urdf.h
//
// URDF import through urdfdom (Debian's liburdfdom-dev). Every link becomes a frame (the root
// link is the root frame); each joint attaches its child link: revolute -> kRevolute with its
// limits, continuous -> unbounded kRevolute, prismatic -> kPrismatic, fixed -> kFixed,
// floating -> kFree, <mimic> -> Mimic. The joint's origin xyz / rpy is the rest placement and
// its axis the joint axis. Planar joints have no exact representation and are rejected.
// A mimic keeps its own <limit>, which narrows its leader's range when the skeleton is compiled
// (MimicLeaderRange, skeleton.h; a mimic whose limits leave the leader no value is refused
// there), except a <limit> that states neither lower nor upper: urdfdom would read it as
// [0, 0] and pin the leader, so such a mimic has no limits of its own.

#ifndef KINEMATICS_URDF_H_
#define KINEMATICS_URDF_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "kinematics/skeleton.h"

namespace kin {

// UrdfOptions
//
// Limits applied while the text is scanned, before any XML parser builds anything, so that a
// document over them is refused at the cost of one linear pass (no DOM, no model).
struct UrdfOptions {
  // Maximum number of <link> elements (and of <joint> elements) directly in <robot>.
  int max_frames = 4096;
  // Maximum element nesting depth (<robot> is depth 1). TinyXML recurses per level: deep
  // nesting would overflow the stack, and its parse time grows quadratically with depth.
  int max_depth = 64;
  // Maximum number of XML nodes (elements, text runs, comments, CDATA sections, processing
  // instructions) in the document: 32 per frame plus 1024 (real robots use 14..31 per link:
  // inertial, visual, collision, transmission, gazebo...). With the attribute limit below it
  // bounds TinyXML's DOM for a document of many small elements.
  int max_nodes() const { return 32 * max_frames + 1024; }
  // Maximum number of attributes in the document: 2 per node (real robots use 1.1..1.5).
  int max_attributes() const { return 2 * max_nodes(); }
  // Memory (measured with the defaults, peak RSS growth of one SkeletonFromUrdf + compile):
  // real robots cost 15..20x the document (talos 0.11 MB -> 1.6 MB, a 4096-link chain of
  // 1.5 MB -> 29 MB); a document of tiny elements at the node and attribute limits costs at
  // most ~62 MB (131k `<a b="" c=""/>`, 1.8 MB); anything over a limit is refused by the scan
  // with no allocation beyond the input (a 15 MB, 40000-link document in 14 ms).
};

// SkeletonFromUrdf
//
// Imports a URDF document. Before TinyXML / urdfdom see it, one linear scan refuses, with
// kInvalidArgument and the line ("urdf line N: ..."): invalid UTF-8, characters XML forbids
// (NUL and other C0 controls but tab / LF / CR, U+FFFE, U+FFFF), character references to
// non-characters (&#0;, &#xD800;, above U+10FFFF) and undefined entities, a DOCTYPE with an
// internal subset (a plain `<!DOCTYPE robot>`, with or without an external id, is accepted and
// ignored), markup that is not well formed (unclosed or mismatched tags, unquoted attribute
// values), a top-level element other than a single <robot>, nesting deeper than
// options.max_depth, more than options.max_frames <link> or <joint> elements, and more nodes or
// attributes than options.max_nodes() / max_attributes().
// Then kInvalidArgument for XML urdfdom cannot parse (with its reason when known), a link graph
// that is not a tree, planar or unknown joints (naming the joint), and names (robot, link,
// joint, mimic joint) that fail CheckName (text.h). Messages echo user text bounded (Echo).
[[nodiscard]] absl::StatusOr<Skeleton> SkeletonFromUrdf(absl::string_view urdf_xml,
                                                        const UrdfOptions& options = {});

// LoadUrdfFile
//
// Reads `path` (ReadFile, file.h: its errors name the path and the reason) and imports it.
[[nodiscard]] absl::StatusOr<Skeleton> LoadUrdfFile(const std::string& path,
                                                    const UrdfOptions& options = {});

}  // namespace kin

#endif  // KINEMATICS_URDF_H_
