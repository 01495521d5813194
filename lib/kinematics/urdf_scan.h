// SPDX-License-Identifier: Apache-2.0
// File: kinematics/urdf_scan.h
//
// The URDF pre-scan (internal to the importer, kinematics/urdf.cc): one linear pass over the
// bytes of a document before TinyXML and urdfdom build anything. It is not an XML parser; it
// checks the properties the parsers after it cannot be trusted with — UTF-8, characters and
// character references XML forbids, well-formed markup, one <robot>, nesting depth, element /
// node / attribute counts, name lengths, DOCTYPE — so that refusing a hostile document costs
// no more than reading it. The rules and limits: UrdfOptions and SkeletonFromUrdf (urdf.h).

#ifndef KINEMATICS_URDF_SCAN_H_
#define KINEMATICS_URDF_SCAN_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "kinematics/urdf.h"

namespace kin::internal {

// ScanUrdf
//
// OK when `xml` passes every check; otherwise kInvalidArgument "urdf line N: ...".
[[nodiscard]] absl::Status ScanUrdf(absl::string_view xml, const UrdfOptions& options);

}  // namespace kin::internal

#endif  // KINEMATICS_URDF_SCAN_H_
