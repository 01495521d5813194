// SPDX-License-Identifier: Apache-2.0
// File: client/cli_motion.cc
//
// kinematics-cli's motion tools (issue 18): edit-motion, contacts, solve-motion, retarget and
// export-bvh. A clip comes from --bvh=FILE (its HIERARCHY and MOTION, imported with --scale,
// --bvh_joints, --bvh_limits, --keep_euler_flips, --file_channel_order), or from
// --skeleton_id / --skeleton with --motion frames and --frame_time. --out=FILE writes the
// resulting clip as BVH (through ExportBvh) in the units the clip was read in (--scale), and the
// printed answer then omits its frames.

#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/cli_commands.h"
#include "client/cli_flags.h"
#include "client/cli_input.h"
#include "client/cli_output.h"
#include "kinematics/file.h"

namespace kin::cli {
namespace {

// The BVH import flags on a BVH source.
absl::Status SetBvhImport(v1::SkeletonSource* source) {
  if (absl::GetFlag(FLAGS_scale) != 0.0) source->set_bvh_scale(absl::GetFlag(FLAGS_scale));
  v1::BvhImportOptions options;
  if (std::optional<v1::BvhJoints> joints = BvhJointsFlag(); joints.has_value()) {
    options.set_joints(*joints);
  }
  if (absl::GetFlag(FLAGS_keep_euler_flips)) options.set_keep_euler_flips(true);
  if (absl::GetFlag(FLAGS_file_channel_order)) {
    options.set_channel_order(v1::BVH_CHANNEL_ORDER_FILE);
  }
  if (const std::string limits = absl::GetFlag(FLAGS_bvh_limits); !limits.empty()) {
    absl::StatusOr<std::string> text = ReadFile(limits);
    if (!text.ok()) return text.status();
    options.set_limits(*std::move(text));
  }
  if (options.ByteSizeLong() > 0) *source->mutable_bvh_options() = std::move(options);
  return absl::OkStatus();
}

// The clip `motion` from `bvh_flag`'s file, else the skeleton flags with --motion.
absl::Status MotionFromFlags(const std::string& bvh_file, v1::Motion* motion) {
  if (!bvh_file.empty()) {
    absl::StatusOr<std::string> text = ReadFile(bvh_file);
    if (!text.ok()) return text.status();
    motion->clear_skeleton_id();
    motion->mutable_inline_skeleton()->set_bvh(*std::move(text));
  } else if (motion->skeleton_ref_case() == v1::Motion::SKELETON_REF_NOT_SET ||
             !absl::GetFlag(FLAGS_skeleton_id).empty() || !absl::GetFlag(FLAGS_skeleton).empty()) {
    if (!SetSkeletonRef(motion).ok()) {
      return absl::InvalidArgumentError(
          "give --bvh=FILE, or --skeleton_id=ID|--skeleton=FILE with --motion='[[..],..]' "
          "--frame_time=S");
    }
  }
  if (motion->has_inline_skeleton() && motion->inline_skeleton().has_bvh()) {
    if (absl::Status s = SetBvhImport(motion->mutable_inline_skeleton()); !s.ok()) return s;
  }
  if (absl::Status s = NumbersFlag(FLAGS_motion, "--motion", motion->mutable_frames()); !s.ok()) {
    return s;
  }
  if (absl::GetFlag(FLAGS_frame_time) != 0.0) {
    motion->set_frame_time(absl::GetFlag(FLAGS_frame_time));
  }
  return absl::OkStatus();
}

absl::Status ContactsFromFlags(v1::ContactOptions* options) {
  if (std::optional<v1::Axis> up = UpFlag(); up.has_value()) options->set_up_axis(*up);
  if (absl::GetFlag(FLAGS_height) != 0.0)
    options->set_height_threshold(absl::GetFlag(FLAGS_height));
  if (absl::GetFlag(FLAGS_speed) != 0.0) options->set_speed_threshold(absl::GetFlag(FLAGS_speed));
  return absl::OkStatus();
}

// `text` into the file at `path` (--out); kPermissionDenied naming it when that fails.
absl::Status WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
  file.close();
  if (!file) {
    return absl::PermissionDeniedError(absl::StrCat("--out=", path, ": cannot write the file"));
  }
  return absl::OkStatus();
}

// With --out: `clip` written as a BVH file (ExportBvh) and its frames dropped from the answer.
absl::Status WriteOut(client::KinematicsClient& client, v1::MotionClip* clip) {
  const std::string path = absl::GetFlag(FLAGS_out);
  if (path.empty()) return absl::OkStatus();
  v1::ExportBvhRequest request;
  // In the units the clip was read in (--scale): a centimetre file comes back in centimetres.
  if (absl::GetFlag(FLAGS_scale) != 0.0) request.set_scale(absl::GetFlag(FLAGS_scale));
  request.mutable_motion()->set_skeleton_id(clip->skeleton_id());
  *request.mutable_motion()->mutable_frames() = clip->frames();
  request.mutable_motion()->set_frame_time(clip->frame_time());
  absl::StatusOr<v1::ExportBvhResponse> r = client.ExportBvh(request);
  if (!r.ok()) return r.status();
  if (absl::Status s = WriteTextFile(path, r->bvh()); !s.ok()) return s;
  clip->clear_frames();
  return absl::OkStatus();
}

absl::Status BuildEdit(v1::EditMotionRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = MotionFromFlags(absl::GetFlag(FLAGS_bvh), request->mutable_motion());
      !s.ok())
    return s;
  switch (EditFlag().value_or(0)) {
    case 1: {
      v1::ResampleEdit* e = request->mutable_resample();
      e->set_rate_hz(absl::GetFlag(FLAGS_rate));
      if (std::optional<v1::ScalarInterpolation> v = Scalar(); v.has_value()) e->set_scalar(*v);
      if (std::optional<v1::RotationInterpolation> v = Rotation(); v.has_value()) {
        e->set_rotation(*v);
      }
      break;
    }
    case 2:
      request->mutable_cut()->set_first_frame(absl::GetFlag(FLAGS_first));
      request->mutable_cut()->set_frame_count(absl::GetFlag(FLAGS_count));
      break;
    case 3: request->mutable_loop()->set_blend_frames(absl::GetFlag(FLAGS_blend)); break;
    case 4: {
      v1::CrossfadeEdit* e = request->mutable_crossfade();
      e->set_blend_frames(absl::GetFlag(FLAGS_blend));
      const std::string next = absl::GetFlag(FLAGS_next_bvh);
      if (next.empty() && !e->has_next()) {
        return absl::InvalidArgumentError("--edit=crossfade: give --next_bvh=FILE");
      }
      if (!next.empty()) {
        absl::StatusOr<std::string> text = ReadFile(next);
        if (!text.ok()) return text.status();
        e->mutable_next()->mutable_inline_skeleton()->set_bvh(*std::move(text));
        if (absl::Status s = SetBvhImport(e->mutable_next()->mutable_inline_skeleton()); !s.ok())
          return s;
      }
      break;
    }
    case 5:
      if (std::optional<v1::Axis> axis = AxisFlag(); axis.has_value()) {
        request->mutable_mirror()->set_axis(*axis);
      } else {
        request->mutable_mirror();
      }
      break;
    case 6:
      request->mutable_root_motion()->set_up_axis(UpFlag().value_or(v1::AXIS_UNSPECIFIED));
      break;
    default:
      if (request->edit_case() == v1::EditMotionRequest::EDIT_NOT_SET) {
        return absl::InvalidArgumentError(
            "give --edit=resample|cut|loop|crossfade|mirror|root-motion");
      }
  }
  return absl::OkStatus();
}

// A clip answer: --out written (WriteOut), then printed as JSON; the exit status.
template <typename Response>
int PrintClipAnswer(client::KinematicsClient& client, absl::StatusOr<Response> r) {
  if (!r.ok()) return Fail(r.status());
  if (absl::Status s = WriteOut(client, r->mutable_motion()); !s.ok()) return Fail(s);
  return PrintJson(*r);
}

int RunEdit(CommandContext& c) {
  v1::EditMotionRequest request;
  if (absl::Status s = BuildEdit(&request); !s.ok()) return Fail(s);
  return PrintClipAnswer(c.client, c.client.EditMotion(request));
}

int RunContacts(CommandContext& c) {
  v1::DetectContactsRequest request;
  if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
  if (absl::Status s = MotionFromFlags(absl::GetFlag(FLAGS_bvh), request.mutable_motion()); !s.ok())
    return Fail(s);
  for (const std::string& f : absl::GetFlag(FLAGS_frames)) request.add_frames(f);
  for (const std::string& f : absl::GetFlag(FLAGS_plant)) request.add_frames(f);
  if (absl::Status s = ContactsFromFlags(request.mutable_options()); !s.ok()) return Fail(s);
  absl::StatusOr<v1::DetectContactsResponse> r = c.client.DetectContacts(request);
  if (!r.ok()) return Fail(r.status());
  return PrintJson(*r);
}

int RunSolveMotion(CommandContext& c) {
  v1::SolveMotionRequest request;
  if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
  if (absl::Status s = MotionFromFlags(absl::GetFlag(FLAGS_bvh), request.mutable_motion()); !s.ok())
    return Fail(s);
  if (const std::string goals = absl::GetFlag(FLAGS_goals); !goals.empty()) {
    request.clear_goals();
    if (absl::Status s = ParseRepeated(goals, "goals", "--goals", &request); !s.ok()) {
      return Fail(s);
    }
  }
  for (const std::string& f : absl::GetFlag(FLAGS_plant)) request.add_contact_frames(f);
  if (absl::Status s = ContactsFromFlags(request.mutable_contacts()); !s.ok()) return Fail(s);
  if (absl::Status s = ParseOptions(request.mutable_ik_options()); !s.ok()) return Fail(s);
  if (absl::GetFlag(FLAGS_threads) != 0) request.set_threads(absl::GetFlag(FLAGS_threads));
  return PrintClipAnswer(c.client, c.client.SolveMotion(request));
}

absl::Status BuildRetarget(v1::RetargetMotionRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = MotionFromFlags(absl::GetFlag(FLAGS_bvh), request->mutable_source());
      !s.ok())
    return s;
  if (const std::string id = absl::GetFlag(FLAGS_target_skeleton_id); !id.empty()) {
    request->set_target_skeleton_id(id);
  } else if (const std::string file = absl::GetFlag(FLAGS_target_skeleton); !file.empty()) {
    absl::StatusOr<v1::SkeletonSource> source = SkeletonSourceFromFile(file);
    if (!source.ok()) return source.status();
    // A BVH target is imported with the same flags as the source clip.
    if (source->has_bvh()) {
      if (absl::Status s = SetBvhImport(&*source); !s.ok()) return s;
    }
    *request->mutable_target_inline_skeleton() = *std::move(source);
  } else if (request->target_ref_case() == v1::RetargetMotionRequest::TARGET_REF_NOT_SET) {
    return absl::InvalidArgumentError(
        "give the target with --target_skeleton_id=ID or --target_skeleton=FILE");
  }
  if (const std::string map = absl::GetFlag(FLAGS_map); !map.empty()) {
    request->clear_frame_map();
    for (absl::string_view pair : absl::StrSplit(map, ',', absl::SkipEmpty())) {
      const std::vector<std::string> sides = absl::StrSplit(pair, '=');
      if (sides.size() != 2 || sides[0].empty() || sides[1].empty()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--map: '", pair, "' is not source=target (pairs are separated by commas)"));
      }
      v1::FramePair* p = request->add_frame_map();
      p->set_first(sides[0]);
      p->set_second(sides[1]);
    }
  }
  for (const std::string& f : absl::GetFlag(FLAGS_end_effectors)) request->add_end_effectors(f);
  for (const std::string& f : absl::GetFlag(FLAGS_plant)) request->add_contact_frames(f);
  if (absl::Status s = ContactsFromFlags(request->mutable_contacts()); !s.ok()) return s;
  if (const std::string q = absl::GetFlag(FLAGS_source_to_target); !q.empty()) {
    google::protobuf::RepeatedField<double> values;
    if (absl::Status s = ParseNumbers(q, "--source_to_target", &values); !s.ok()) return s;
    if (values.size() != 4) {
      return absl::InvalidArgumentError(absl::StrCat("--source_to_target: ", values.size(),
                                                     " numbers; give a quaternion [w, x, y, z]"));
    }
    v1::Quaternion* out = request->mutable_source_to_target();
    out->set_w(values[0]);
    out->set_x(values[1]);
    out->set_y(values[2]);
    out->set_z(values[3]);
  }
  return ParseOptions(request->mutable_ik_options());
}

int RunRetarget(CommandContext& c) {
  v1::RetargetMotionRequest request;
  if (absl::Status s = BuildRetarget(&request); !s.ok()) return Fail(s);
  return PrintClipAnswer(c.client, c.client.RetargetMotion(request));
}

int RunExportBvh(CommandContext& c) {
  v1::ExportBvhRequest request;
  if (absl::Status s = ParseRequest(&request); !s.ok()) return Fail(s);
  // --scale: the units of the input BVH and of the output (a round trip keeps the file's units).
  if (absl::GetFlag(FLAGS_scale) != 0.0) request.set_scale(absl::GetFlag(FLAGS_scale));
  if (absl::Status s = MotionFromFlags(absl::GetFlag(FLAGS_bvh), request.mutable_motion()); !s.ok())
    return Fail(s);
  absl::StatusOr<v1::ExportBvhResponse> r = c.client.ExportBvh(request);
  if (!r.ok()) return Fail(r.status());
  const std::string path = absl::GetFlag(FLAGS_out);
  if (path.empty()) {
    std::cout << r->bvh();
    return 0;
  }
  if (absl::Status s = WriteTextFile(path, r->bvh()); !s.ok()) return Fail(s);
  return 0;
}

// solve-motion, retarget and export-bvh (AddMotionCommands' second half).
void AddMotionSolverCommands(std::vector<Command>* commands) {
  commands->insert(
      commands->end(),
      {
          {"solve-motion",
           "re-solve a clip frame by frame with goals (planted feet, a moved hand, look-at)",
           "solve-motion --bvh=FILE [--plant=LeftToe_End,RightToe_End] "
           "[--goals='[{\"kind\":\"MOTION_GOAL_KIND_OFFSET\",\"frame\":\"LeftHand\",\"offset\":{..}"
           "}]'] "
           "[--options='{..}'] [--threads=N] [--out=FILE.bvh]",
           {"bvh",
            "scale",
            "bvh_joints",
            "bvh_limits",
            "keep_euler_flips",
            "file_channel_order",
            "skeleton_id",
            "skeleton",
            "motion",
            "frame_time",
            "plant",
            "up",
            "height",
            "speed",
            "goals",
            "options",
            "method",
            "threads",
            "out",
            "request"},
           "kinematics-cli solve-motion --bvh=walk.bvh --scale=0.05644 --bvh_joints=ball "
           "--plant=LeftToe_End,RightToe_End --goals='[{\"kind\":\"MOTION_GOAL_KIND_OFFSET\","
           "\"frame\":\"LeftHand\",\"offset\":{\"z\":0.1}}]' --out=edited.bvh",
           false,
           RunSolveMotion},
          {"retarget",
           "carry a clip onto another skeleton (other proportions, a humanoid robot)",
           "retarget --bvh=FILE (--target_skeleton=FILE | --target_skeleton_id=ID) "
           "[--map=src=dst,..] [--end_effectors=a,b] [--plant=a,b] "
           "[--source_to_target='[w,x,y,z]'] "
           "[--options='{..}'] [--out=FILE.bvh]",
           {"bvh",
            "scale",
            "bvh_joints",
            "bvh_limits",
            "keep_euler_flips",
            "file_channel_order",
            "skeleton_id",
            "skeleton",
            "motion",
            "frame_time",
            "target_skeleton",
            "target_skeleton_id",
            "map",
            "end_effectors",
            "plant",
            "up",
            "height",
            "speed",
            "source_to_target",
            "options",
            "method",
            "out",
            "request"},
           "kinematics-cli retarget --bvh=walk.bvh --scale=0.05644 --target_skeleton=big.bvh",
           false,
           RunRetarget},
          {"export-bvh",
           "write a clip (any skeleton, URDF robots too) as a BVH file",
           "export-bvh (--bvh=FILE | (--skeleton_id=ID | --skeleton=FILE) --motion='[[..],..]' "
           "--frame_time=S) [--out=FILE.bvh]",
           {"bvh", "scale", "bvh_joints", "bvh_limits", "keep_euler_flips", "file_channel_order",
            "skeleton_id", "skeleton", "motion", "frame_time", "out", "request"},
           "kinematics-cli export-bvh --skeleton=samples/planar_2link.urdf "
           "--motion='[[0,0],[0.5,-0.5]]' --frame_time=0.5",
           false,
           RunExportBvh},
      });
}

}  // namespace

void AddMotionCommands(std::vector<Command>* commands) {
  commands->insert(
      commands->end(),
      {
          {"edit-motion",
           "resample, cut, loop, crossfade, mirror a clip or extract its root motion",
           "edit-motion --bvh=FILE --edit=resample|cut|loop|crossfade|mirror|root-motion "
           "[--rate=HZ] [--first=K --count=N] [--blend=N] [--next_bvh=FILE] [--axis=x] [--up=y] "
           "[--out=FILE.bvh]",
           {"bvh",
            "scale",
            "bvh_joints",
            "bvh_limits",
            "keep_euler_flips",
            "file_channel_order",
            "skeleton_id",
            "skeleton",
            "motion",
            "frame_time",
            "edit",
            "rate",
            "scalar",
            "rotation",
            "first",
            "count",
            "blend",
            "next_bvh",
            "axis",
            "up",
            "out",
            "request"},
           "kinematics-cli edit-motion --bvh=walk.bvh --scale=0.05644 --edit=cut --first=0 "
           "--count=120 --out=cut.bvh",
           false,
           RunEdit},
          {"contacts",
           "foot contacts of a clip (height and speed thresholds)",
           "contacts --bvh=FILE --frames=LeftToe_End,RightToe_End [--up=y] [--height=M] "
           "[--speed=M_PER_S]",
           {"bvh", "scale", "bvh_joints", "bvh_limits", "keep_euler_flips", "file_channel_order",
            "skeleton_id", "skeleton", "motion", "frame_time", "frames", "plant", "up", "height",
            "speed", "request"},
           "kinematics-cli contacts --bvh=walk.bvh --scale=0.05644 "
           "--frames=LeftToe_End,RightToe_End",
           false,
           RunContacts},
      });
  AddMotionSolverCommands(commands);
}

}  // namespace kin::cli
