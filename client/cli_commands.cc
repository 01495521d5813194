// SPDX-License-Identifier: Apache-2.0
// File: client/cli_commands.cc
//
// The handlers of kinematics-cli's subcommands and the command table. Each handler builds its
// request from --request and the flags (Build*, returning a status), makes the call and prints the
// answer as JSON or, with --output=table, as a table.

#include "client/cli_commands.h"

#include <iostream>
#include <optional>
#include <utility>

#include "absl/flags/flag.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/cli_flags.h"
#include "client/cli_ik_flags.h"
#include "client/cli_input.h"
#include "client/cli_output.h"
#include "client/cli_solutions.h"
#include "kinematics/file.h"

namespace kin::cli {
namespace {

using client::KinematicsClient;

bool Table() { return Output() == OutputFormat::kTable; }

// The info of skeleton `id` for naming rows and columns; nullopt when it cannot be had.
std::optional<v1::SkeletonInfo> InfoOf(KinematicsClient& client, const std::string& id) {
  if (id.empty()) return std::nullopt;
  absl::StatusOr<v1::GetSkeletonResponse> r = client.GetSkeleton(id);
  if (!r.ok()) return std::nullopt;
  return r->info();
}

// Sets the layout of a request from --layout when it is given.
template <typename Request>
void SetLayout(Request* request) {
  if (std::optional<v1::PoseLayout> layout = Layout(); layout.has_value()) {
    request->set_layout(*layout);
  }
}

int RunHealth(CommandContext& c) {
  absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> status =
      c.client.Health(absl::GetFlag(FLAGS_service));
  if (!status.ok()) return Fail(status.status());
  grpc::health::v1::HealthCheckResponse response;
  response.set_status(*status);
  PrintJson(response);
  return *status == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
}

int RunInfo(CommandContext& c) {
  absl::StatusOr<v1::GetServerInfoResponse> r = c.client.GetServerInfo();
  if (!r.ok()) return Fail(r.status());
  return PrintJson(*r);
}

int RunRegister(CommandContext& c) {
  if (c.args.empty()) {
    return Fail(absl::InvalidArgumentError("register: give a FILE (.urdf, .bvh or .json)"));
  }
  absl::StatusOr<v1::SkeletonSource> source = SkeletonSourceFromFile(c.args[0]);
  if (!source.ok()) return Fail(source.status());
  absl::StatusOr<v1::RegisterSkeletonResponse> r = c.client.Register(*source);
  if (!r.ok()) return Fail(r.status());
  return Table() ? PrintSkeletonTable(r->info()) : PrintJson(*r);
}

int RunGet(CommandContext& c) {
  absl::StatusOr<v1::GetSkeletonResponse> r =
      c.client.GetSkeleton(absl::GetFlag(FLAGS_skeleton_id));
  if (!r.ok()) return Fail(r.status());
  return Table() ? PrintSkeletonTable(r->info()) : PrintJson(*r);
}

absl::Status BuildFk(v1::ForwardKinematicsRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetSkeletonRef(request); !s.ok()) return s;
  if (absl::Status s = NumbersFlag(FLAGS_q, "--q", request->mutable_configurations()); !s.ok()) {
    return s;
  }
  for (const std::string& f : absl::GetFlag(FLAGS_frames)) request->add_frames(f);
  if (!absl::GetFlag(FLAGS_reference).empty()) {
    request->set_reference_frame(absl::GetFlag(FLAGS_reference));
  }
  SetLayout(request);
  return absl::OkStatus();
}

int RunFk(CommandContext& c) {
  v1::ForwardKinematicsRequest request;
  if (absl::Status s = BuildFk(&request); !s.ok()) return Fail(s);
  absl::StatusOr<v1::ForwardKinematicsResponse> r = c.client.ForwardKinematics(request);
  if (!r.ok()) return Fail(r.status());
  if (!Table()) return PrintJson(*r);
  std::vector<int> sets(r->num_configurations());
  for (int i = 0; i < r->num_configurations(); ++i) sets[i] = i;
  return PrintPoseTable("config", sets, r->frames(), r->pose_size(), r->poses());
}

absl::Status BuildJacobian(v1::ComputeJacobianRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetSkeletonRef(request); !s.ok()) return s;
  if (absl::Status s = NumbersFlag(FLAGS_q, "--q", request->mutable_configuration()); !s.ok()) {
    return s;
  }
  if (!absl::GetFlag(FLAGS_frame).empty()) request->set_frame(absl::GetFlag(FLAGS_frame));
  if (absl::Status s = PointFlag(request->mutable_point()); !s.ok()) return s;
  if (!absl::GetFlag(FLAGS_expressed_in).empty()) {
    request->set_expressed_in(absl::GetFlag(FLAGS_expressed_in));
  }
  return absl::OkStatus();
}

int RunJacobian(CommandContext& c) {
  v1::ComputeJacobianRequest request;
  if (absl::Status s = BuildJacobian(&request); !s.ok()) return Fail(s);
  absl::StatusOr<v1::ComputeJacobianResponse> r = c.client.ComputeJacobian(request);
  if (!r.ok()) return Fail(r.status());
  if (!Table()) return PrintJson(*r);
  const std::string id = r->skeleton_id().empty() ? request.skeleton_id() : r->skeleton_id();
  return PrintJacobianTable(*r, DofNames(InfoOf(c.client, id), r->cols()));
}

absl::Status BuildIk(v1::SolveIkRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetSkeletonRef(request); !s.ok()) return s;
  if (absl::Status s = ParseOptions(request->mutable_options()); !s.ok()) return s;
  const std::string joined = absl::GetFlag(FLAGS_target);
  if (joined.empty() && absl::GetFlag(FLAGS_seed).empty()) return absl::OkStatus();
  if (request->problems().empty()) request->add_problems();
  v1::IkProblem* problem = request->mutable_problems(0);
  if (!joined.empty()) {
    problem->clear_targets();
    for (absl::string_view t : absl::StrSplit(joined, ';', absl::SkipWhitespace())) {
      if (absl::Status s = ParseJson(std::string(t), problem->add_targets(), "--target"); !s.ok()) {
        return s;
      }
    }
  }
  return NumbersFlag(FLAGS_seed, "--seed", problem->mutable_seed());
}

// The chain, weight, objective, joint-step and per-target flags (cli_ik_flags.h) into the options
// and the first problem's targets: a value they cannot read is a usage error.
absl::Status IkFlags(v1::SolveIkRequest* request) {
  if (absl::Status s = IkOptionFlags(request->mutable_options()); !s.ok()) return s;
  if (!IkTargetFlagsGiven()) return absl::OkStatus();
  google::protobuf::RepeatedPtrField<v1::IkTarget> none;
  return IkTargetFlags(
      request->problems().empty() ? &none : request->mutable_problems(0)->mutable_targets());
}

int RunIk(CommandContext& c) {
  v1::SolveIkRequest request;
  if (absl::Status s = BuildIk(&request); !s.ok()) return Fail(s);
  if (absl::Status s = IkFlags(&request); !s.ok()) return FailUsage(s);
  absl::StatusOr<v1::SolveIkResponse> r = c.client.SolveIk(request);
  if (!r.ok()) return Fail(r.status());
  if (!Table()) return PrintJson(*r);  // the JSON answer holds every solution
  const std::string id = r->skeleton_id().empty() ? request.skeleton_id() : r->skeleton_id();
  const int nq = r->results().empty() ? 0 : r->results(0).configuration_size();
  const std::vector<std::string> names = ConfigurationNames(InfoOf(c.client, id), nq);
  if (!absl::GetFlag(FLAGS_all_solutions)) return PrintIkTable(request, *r, names);
  std::vector<std::vector<SolutionCheck>> checks;
  for (int i = 0; i < r->results_size() && i < request.problems_size(); ++i) {
    absl::StatusOr<std::vector<SolutionCheck>> check =
        CheckSolutions(c.client, id, request.options(), request.problems(i), r->results(i));
    if (!check.ok()) return Fail(check.status());
    checks.push_back(*std::move(check));
  }
  return PrintIkTable(request, *r, names, &checks);
}

absl::Status BuildDescribeChain(v1::DescribeChainRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetSkeletonRef(request); !s.ok()) return s;
  if (!absl::GetFlag(FLAGS_base).empty()) request->set_base(absl::GetFlag(FLAGS_base));
  if (!absl::GetFlag(FLAGS_tip).empty()) request->set_tip(absl::GetFlag(FLAGS_tip));
  if (request->tip().empty()) {
    return absl::InvalidArgumentError("--tip: missing; name the chain's tip frame");
  }
  if (const std::vector<std::string> locked = absl::GetFlag(FLAGS_locked_joints); !locked.empty()) {
    request->mutable_locked_joints()->Assign(locked.begin(), locked.end());
  }
  return NumbersFlag(FLAGS_q, "--q", request->mutable_configuration());
}

int RunDescribeChain(CommandContext& c) {
  v1::DescribeChainRequest request;
  if (absl::Status s = BuildDescribeChain(&request); !s.ok()) return Fail(s);
  absl::StatusOr<v1::DescribeChainResponse> r = c.client.DescribeChain(request);
  if (!r.ok()) return Fail(r.status());
  return Table() ? PrintChainTable(*r) : PrintJson(*r);
}

// One stdin line of `session`: an IkSessionTargets ({"targets": [..]}) or a single IkTarget.
absl::Status ParseSessionLine(const std::string& line, v1::IkSessionTargets* targets) {
  if (absl::StrContains(line, "\"targets\"")) return ParseJson(line, targets, "stdin line");
  return ParseJson(line, targets->add_targets(), "stdin line");
}

int RunSession(CommandContext& c) {
  v1::IkSessionOpen open;
  if (absl::Status s = SetSkeletonRef(&open); !s.ok()) return Fail(s);
  if (absl::Status s = ParseOptions(open.mutable_options()); !s.ok()) return Fail(s);
  if (absl::Status s = IkOptionFlags(open.mutable_options()); !s.ok()) return FailUsage(s);
  if (absl::Status s = NumbersFlag(FLAGS_seed, "--seed", open.mutable_seed()); !s.ok()) {
    return Fail(s);
  }
  absl::StatusOr<std::unique_ptr<client::IkSessionClient>> session = c.client.OpenIkSession(open);
  if (!session.ok()) return Fail(session.status());
  std::string line;
  uint64_t sequence = 0;
  while (std::getline(std::cin, line)) {
    if (absl::StripAsciiWhitespace(line).empty()) continue;
    v1::IkSessionTargets targets;
    if (absl::Status s = ParseSessionLine(line, &targets); !s.ok()) return Fail(s);
    if (IkTargetFlagsGiven()) {
      if (absl::Status s = IkTargetFlags(targets.mutable_targets()); !s.ok()) return FailUsage(s);
    }
    if (targets.sequence() == 0) targets.set_sequence(++sequence);
    absl::StatusOr<v1::IkResult> result = (*session)->Solve(targets);
    if (!result.ok()) return Fail(result.status());
    v1::IkSessionResponse response;
    *response.mutable_result() = *std::move(result);
    response.set_sequence(targets.sequence());
    // protobuf's JSON mapping writes a uint64 as a string ("sequence":"1"); the CLI prints the
    // sequence as a JSON number.
    std::string json = ToJson(response, /*compact=*/true);
    const std::string quoted = absl::StrCat("\"sequence\":\"", targets.sequence(), "\"");
    if (const size_t at = json.rfind(quoted); at != std::string::npos) {
      json.replace(at, quoted.size(), absl::StrCat("\"sequence\":", targets.sequence()));
    }
    std::cout << json << std::endl;
  }
  if (absl::Status s = (*session)->Close(); !s.ok()) return Fail(s);
  return 0;
}

absl::Status BuildInterpolate(v1::InterpolateRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetSkeletonRef(request); !s.ok()) return s;
  if (!absl::GetFlag(FLAGS_keys).empty()) {
    request->clear_keyframes();
    if (absl::Status s = ParseRepeated(absl::GetFlag(FLAGS_keys), "keyframes", "--keys", request);
        !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = NumbersFlag(FLAGS_times, "--times", request->mutable_sample_times());
      !s.ok()) {
    return s;
  }
  if (absl::GetFlag(FLAGS_rate) != 0.0) request->set_rate_hz(absl::GetFlag(FLAGS_rate));
  if (std::optional<v1::ScalarInterpolation> v = Scalar(); v.has_value()) request->set_scalar(*v);
  if (std::optional<v1::RotationInterpolation> v = Rotation(); v.has_value()) {
    request->set_rotation(*v);
  }
  if (absl::GetFlag(FLAGS_clamp)) request->set_clamp_to_limits(true);
  return absl::OkStatus();
}

int RunInterpolate(CommandContext& c) {
  v1::InterpolateRequest request;
  if (absl::Status s = BuildInterpolate(&request); !s.ok()) return Fail(s);
  absl::StatusOr<v1::InterpolateResponse> r = c.client.Interpolate(request);
  if (!r.ok()) return Fail(r.status());
  return PrintJson(*r);
}

// The clip of `motion`: --bvh, or a skeleton with --motion frames.
absl::Status SetMotionSource(v1::PlayMotionRequest* request) {
  const std::string bvh = absl::GetFlag(FLAGS_bvh);
  if (!bvh.empty()) {
    absl::StatusOr<std::string> text = ReadFile(bvh);
    if (!text.ok()) return text.status();
    request->set_bvh(*std::move(text));
    return absl::OkStatus();
  }
  if (!request->bvh().empty()) return absl::OkStatus();
  if (!SetSkeletonRef(request).ok()) {
    return absl::InvalidArgumentError(
        "give --bvh=FILE, or --skeleton_id=ID|--skeleton=FILE with --motion");
  }
  if (absl::Status s = NumbersFlag(FLAGS_motion, "--motion", request->mutable_motion()); !s.ok()) {
    return s;
  }
  if (absl::GetFlag(FLAGS_frame_time) != 0.0) {
    request->set_frame_time(absl::GetFlag(FLAGS_frame_time));
  }
  return absl::OkStatus();
}

absl::Status BuildMotion(v1::PlayMotionRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetMotionSource(request); !s.ok()) return s;
  if (absl::GetFlag(FLAGS_scale) != 0.0) request->set_bvh_scale(absl::GetFlag(FLAGS_scale));
  for (const std::string& f : absl::GetFlag(FLAGS_frames)) request->add_frames(f);
  if (absl::GetFlag(FLAGS_every) != 1) request->set_stride(absl::GetFlag(FLAGS_every));
  if (absl::GetFlag(FLAGS_first) != 0) request->set_first_frame(absl::GetFlag(FLAGS_first));
  if (absl::GetFlag(FLAGS_count) != 0) request->set_frame_count(absl::GetFlag(FLAGS_count));
  if (!absl::GetFlag(FLAGS_reference).empty()) {
    request->set_reference_frame(absl::GetFlag(FLAGS_reference));
  }
  SetLayout(request);
  return absl::OkStatus();
}

int RunMotion(CommandContext& c) {
  v1::PlayMotionRequest request;
  if (absl::Status s = BuildMotion(&request); !s.ok()) return Fail(s);
  absl::StatusOr<v1::PlayMotionResponse> r = c.client.PlayMotion(request);
  if (!r.ok()) return Fail(r.status());
  if (!Table()) return PrintJson(*r);
  const std::vector<int> sets(r->motion_frames().begin(), r->motion_frames().end());
  return PrintPoseTable("clip_frame", sets, r->frames(), r->pose_size(), r->poses());
}

absl::Status BuildCartesianPath(v1::ComputeCartesianPathRequest* request) {
  if (absl::Status s = ParseRequest(request); !s.ok()) return s;
  if (absl::Status s = SetSkeletonRef(request); !s.ok()) return s;
  if (absl::Status s = ParseOptions(request->mutable_ik_options()); !s.ok()) return s;
  if (absl::Status s = NumbersFlag(FLAGS_start, "--start", request->mutable_start()); !s.ok()) {
    return s;
  }
  if (!absl::GetFlag(FLAGS_frame).empty()) request->set_frame(absl::GetFlag(FLAGS_frame));
  if (absl::Status s = PointFlag(request->mutable_point()); !s.ok()) return s;
  if (!absl::GetFlag(FLAGS_waypoints).empty()) {
    request->clear_waypoints();
    if (absl::Status s =
            ParseRepeated(absl::GetFlag(FLAGS_waypoints), "waypoints", "--waypoints", request);
        !s.ok()) {
      return s;
    }
  }
  const double step_m = absl::GetFlag(FLAGS_max_step_m);
  const double step_rad = absl::GetFlag(FLAGS_max_step_rad);
  const double jump = absl::GetFlag(FLAGS_jump_threshold);
  if (step_m != 0.0) request->set_max_step_m(step_m);
  if (step_rad != 0.0) request->set_max_step_rad(step_rad);
  if (jump != 0.0) request->set_jump_threshold(jump);
  if (absl::GetFlag(FLAGS_free_orientation)) {
    request->mutable_constrain_orientation()->set_value(false);
  }
  return absl::OkStatus();
}

int RunCartesianPath(CommandContext& c) {
  v1::ComputeCartesianPathRequest request;
  if (absl::Status s = BuildCartesianPath(&request); !s.ok()) return Fail(s);
  absl::StatusOr<v1::ComputeCartesianPathResponse> r = c.client.ComputeCartesianPath(request);
  if (!r.ok()) return Fail(r.status());
  return PrintJson(*r);
}

// The command table, in groups (in the order the help lists them) that follow the server's
// handler files.

// health, and the skeleton commands (skeleton_handlers.cc).
void AddServerAndSkeletonCommands(std::vector<Command>* commands) {
  commands->insert(
      commands->end(),
      {
          {"health",
           "grpc.health.v1 status of the server, or of one service (exit 0 only when SERVING)",
           "health [--service=NAME]",
           {"service"},
           "kinematics-cli health --service=kinematics.v1.Kinematics",
           false,
           RunHealth},
          {"info",
           "the server's version, build (compiler, gRPC, Protobuf, Eigen) and limits",
           "info",
           {},
           "kinematics-cli info",
           false,
           RunInfo},
          {"register",
           "register a skeleton file; prints its id (a content hash) and its frames",
           "register FILE   (.urdf, .bvh or .json holding a kinematics.v1.Skeleton)",
           {},
           "kinematics-cli register samples/planar_2link.urdf --output=table",
           true,
           RunRegister},
          {"get",
           "the normalized skeleton of a registered id (frames, joints, limits)",
           "get --skeleton_id=ID",
           {"skeleton_id"},
           "kinematics-cli get --skeleton_id=ID --output=table",
           true,
           RunGet},
      });
}

// `flags` and the flags of cli_ik_flags.h (ik and session read both).
std::vector<const char*> WithIkFlags(std::vector<const char*> flags) {
  for (const char* f :
       {"base", "tips", "active_joints", "joint_weights", "posture_weight", "posture",
        "limit_centering_weight", "manipulability_weight", "continuity_radius", "max_joint_step",
        "reference", "tool_orientation", "position_bounds", "orientation_bounds", "free_axis",
        "cone", "look_at", "priority"}) {
    flags.push_back(f);
  }
  for (const char* f : {"numeric_only", "redundancy_samples", "redundancy_joint"}) {
    flags.push_back(f);
  }
  return flags;
}

// FK and Jacobian (fk_handlers.cc), IK (ik_handlers.cc).
void AddKinematicsCommands(std::vector<Command>* commands) {
  commands->insert(
      commands->end(),
      {
          {"fk",
           "forward kinematics: the pose of each frame for one or many configurations",
           "fk (--skeleton_id=ID | --skeleton=FILE) --q='[..]' | --q='[[..],[..]]' [--frames=a,b] "
           "[--reference=FRAME] [--layout=matrix]",
           {"skeleton_id", "skeleton", "q", "frames", "reference", "layout", "request"},
           "kinematics-cli fk --skeleton=samples/planar_2link.urdf --q='[0.5,0.3]' --output=table",
           true,
           RunFk},
          {"jacobian",
           "the geometric Jacobian (6 x nv) of a point of a frame",
           "jacobian (--skeleton_id=ID | --skeleton=FILE) --q='[..]' --frame=F [--point='[x,y,z]'] "
           "[--expressed_in=F]",
           {"skeleton_id", "skeleton", "q", "frame", "point", "expressed_in", "request"},
           "kinematics-cli jacobian --skeleton=samples/planar_2link.urdf --q='[0.5,0.3]' "
           "--frame=tip "
           "--output=table",
           true,
           RunJacobian},
          {"ik", "inverse kinematics: a configuration that puts frames at targets",
           "ik (--skeleton_id=ID | --skeleton=FILE) --target='{IkTarget JSON}'[;'{..}'] "
           "[--seed='[..]'] [--method=M] [--options='{IkOptions JSON}'] [chain, weight, objective, "
           "joint-step and closed-form flags] [per-target flags: one value, or 'a;b', one per "
           "--target] [--all_solutions]",
           WithIkFlags({"skeleton_id", "skeleton", "target", "seed", "method", "options", "request",
                        "all_solutions"}),
           "kinematics-cli ik --skeleton=samples/planar_2link.urdf --seed='[0.3,0.3]' "
           "--target='{\"frame\":\"tip\",\"position\":{\"x\":1.2,\"y\":0.5}}' --output=table",
           true, RunIk},
          {"describe-chain",
           "the closed form `ik --method=analytic` would use for a chain (geometry, joints, "
           "solutions per pose), or why there is none",
           "describe-chain (--skeleton_id=ID | --skeleton=FILE) --tip=FRAME [--base=FRAME] "
           "[--q='[..]'] [--locked_joints=a,b]",
           {"skeleton_id", "skeleton", "tip", "base", "q", "locked_joints", "request"},
           "kinematics-cli describe-chain --skeleton_id=ID --tip=tool0 --output=table",
           true,
           RunDescribeChain},
          {"session",
           "an IK session: one JSON target per stdin line, one JSON answer per stdout line",
           "session (--skeleton_id=ID | --skeleton=FILE) [--seed='[..]'] [--method=M] "
           "[--options='{..}'] [the chain, weight, objective, joint-step, closed-form and "
           "per-target flags of ik]   then stdin lines: an IkSessionTargets or an IkTarget",
           WithIkFlags({"skeleton_id", "skeleton", "seed", "method", "options"}),
           "echo '{\"frame\":\"tip\",\"position\":{\"x\":1.2,\"y\":0.5}}' | kinematics-cli session "
           "--skeleton=samples/planar_2link.urdf --seed='[0.3,0.8]'",
           false, RunSession},
      });
}

// Animation (animation_handlers.cc).
void AddAnimationCommands(std::vector<Command>* commands) {
  commands->insert(
      commands->end(),
      {
          {"interpolate",
           "sample a trajectory through keyframes (positions, velocities, limits)",
           "interpolate (--skeleton_id=ID | --skeleton=FILE) --keys='[{\"time\":0,"
           "\"configuration\":[..]}, ..]' (--times='[..]' | --rate=HZ) [--scalar=S] "
           "[--rotation=R] [--clamp]",
           {"skeleton_id", "skeleton", "keys", "times", "rate", "scalar", "rotation", "clamp",
            "request"},
           "kinematics-cli interpolate --skeleton=samples/planar_2link.urdf --rate=4 "
           "--scalar=cubic "
           "--keys='[{\"time\":0,\"configuration\":[0,0]},{\"time\":1,\"configuration\":[1,-1]}]'",
           false,
           RunInterpolate},
          {"motion",
           "FK of the frames of a motion clip (a BVH file, or frames of a skeleton)",
           "motion --bvh=FILE [--scale=0.01] [--frames=a,b] [--every=N] [--first=K] [--count=N] "
           "[--reference=FRAME] [--layout=matrix]   (or (--skeleton_id=ID | --skeleton=FILE) "
           "--motion='[[..],..]' [--frame_time=S])",
           {"bvh", "scale", "skeleton_id", "skeleton", "motion", "frame_time", "frames", "every",
            "first", "count", "reference", "layout", "request"},
           "kinematics-cli motion --bvh=clip.bvh --scale=0.01 --frames=Hips --every=10 "
           "--output=table",
           true,
           RunMotion},
          {"cartesian-path",
           "joint path that moves a frame along straight lines between poses",
           "cartesian-path (--skeleton_id=ID | --skeleton=FILE) --start='[..]' --frame=F "
           "--waypoints='[{\"position\":{..},\"orientation\":{..}}, ..]' [--point='[x,y,z]'] "
           "[--max_step_m=M] [--max_step_rad=R] [--jump_threshold=J] [--free_orientation] "
           "[--method=M] [--options='{..}']",
           {"skeleton_id", "skeleton", "start", "frame", "point", "waypoints", "max_step_m",
            "max_step_rad", "jump_threshold", "free_orientation", "method", "options", "request"},
           "kinematics-cli cartesian-path --skeleton_id=ID --frame=tool0 --start='[0,-1.2,1.4,-1.5,"
           "-1.57,0]' --waypoints='[{\"position\":{\"x\":0.4,\"y\":0.1,\"z\":0.3}}]' "
           "--free_orientation",
           false,
           RunCartesianPath},
      });
}

}  // namespace

const std::vector<Command>& Commands() {
  static const std::vector<Command>* commands = [] {
    auto* table = new std::vector<Command>;
    AddServerAndSkeletonCommands(table);
    AddKinematicsCommands(table);
    AddAnimationCommands(table);
    AddMotionCommands(table);
    return table;
  }();
  return *commands;
}

const Command* FindCommand(absl::string_view name) {
  for (const Command& c : Commands()) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

const std::vector<const char*>& GlobalFlags() {
  static const std::vector<const char*>* flags =
      new std::vector<const char*>{"server",  "deadline_ms",    "tls",    "tls_ca", "tls_cert",
                                   "tls_key", "service_config", "output", "compact"};
  return *flags;
}

}  // namespace kin::cli
