// SPDX-License-Identifier: Apache-2.0
// File: fuzz/service/hostile_register_fuzzer.cc
//
// fuzz_hostile_register: structure-aware generation of the input classes of issue 11 that
// byte-level mutation of a protobuf rarely reaches. The first byte picks a generator, the rest
// parameterize it (FuzzedDataProvider), so libFuzzer explores depths, declared counts, code
// points, name lengths and magnitudes directly:
//   0 nested XML elements (depth up to 20 000)       1 nested BVH joints (up to 5 000)
//   2 BVH frames x channels declared vs values sent 3 code points as XML character references
//   4 long names (proto skeleton, FK frame name)     5 chained origins, mimic factors, q values
//   6 many small XML elements                        7 Interpolate key times (cubic)
//   8 a valid URDF prefix followed by raw bytes
// Every request goes through the in-process KinematicsCore; every outcome is checked with
// CheckOutcome (finite, clean answers; documented codes; bounded messages), and a skeleton that
// registers is run through FK and a Jacobian with fuzzed configurations. The sizes stay far
// above every limit of the fuzzing server (64 frames: 3 072 XML nodes, depth 64; BVH depth
// 256; names 256 bytes) yet small enough for thousands of executions per second; the
// hostile-client test (tests/reliability/hostile_test.cc) sends the full-size versions.

#include <fuzzer/FuzzedDataProvider.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "fuzz/service/service_fuzz.h"

namespace {

using namespace kin::fuzz;

std::string Robot(const std::string& body) {
  return "<?xml version=\"1.0\"?><robot name=\"h\"><link name=\"base\"/>" + body + "</robot>";
}

std::string UrdfLink(const std::string& name) {
  return Robot("<link name=\"" + name + "\"/><joint name=\"j\" type=\"continuous\"><parent " +
               "link=\"base\"/><child link=\"" + name + "\"/><axis xyz=\"0 0 1\"/></joint>");
}

void Exercise(FuzzServer& s, const v1::SkeletonInfo& info, FuzzedDataProvider& in) {
  for (int trial = 0; trial < 2; ++trial) {
    v1::ForwardKinematicsRequest fk;
    fk.set_skeleton_id(info.skeleton_id());
    for (int k = 0; k < info.nq(); ++k) fk.add_configurations(in.ConsumeFloatingPoint<double>());
    v1::ForwardKinematicsResponse fk_resp;
    CheckOutcome(s.core.ForwardKinematics(fk, &fk_resp, kin::server::CallContext()), fk_resp);
    if (info.frame_names_size() == 0) continue;
    v1::ComputeJacobianRequest jac;
    jac.set_skeleton_id(info.skeleton_id());
    *jac.mutable_configuration() = fk.configurations();
    jac.set_frame(info.frame_names(info.frame_names_size() - 1));
    v1::ComputeJacobianResponse jac_resp;
    CheckOutcome(s.core.ComputeJacobian(jac, &jac_resp, kin::server::CallContext()), jac_resp);
  }
}

void RegisterAndExercise(FuzzServer& s, const v1::SkeletonSource& source, FuzzedDataProvider& in) {
  v1::RegisterSkeletonRequest req;
  *req.mutable_source() = source;
  v1::RegisterSkeletonResponse resp;
  const absl::Status status = s.core.RegisterSkeleton(req, &resp, kin::server::CallContext());
  CheckOutcome(status, resp);
  if (status.ok()) Exercise(s, resp.info(), in);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzServer& s = Server();
  FuzzedDataProvider in(data, size);
  v1::SkeletonSource source;
  switch (in.ConsumeIntegralInRange<int>(0, 8)) {
    case 0: {  // nested XML elements
      const int depth = in.ConsumeIntegralInRange<int>(0, 20000);
      const std::string tag = in.ConsumeBool() ? "visual" : "a";
      std::string body = "<link name=\"l\">";
      for (int i = 0; i < depth; ++i) body += "<" + tag + ">";
      for (int i = 0; i < depth; ++i) body += "</" + tag + ">";
      source.set_urdf(Robot(body + "</link><joint name=\"j\" type=\"fixed\"><parent "
                                   "link=\"base\"/><child link=\"l\"/></joint>"));
      break;
    }
    case 1: {  // nested BVH joints
      const int depth = in.ConsumeIntegralInRange<int>(0, 5000);
      std::string b = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n";
      for (int i = 0; i < depth; ++i)
        absl::StrAppend(&b, "JOINT j", i, "\n{\nOFFSET 0 1 0\nCHANNELS 0\n");
      for (int i = 0; i < depth; ++i) b += "}\n";
      source.set_bvh(b + "}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0\n");
      break;
    }
    case 2: {  // declared sizes
      const int joints = in.ConsumeIntegralInRange<int>(1, 64);
      const uint64_t frames = in.ConsumeIntegral<uint64_t>() >> in.ConsumeIntegralInRange(0, 63);
      const int values = in.ConsumeIntegralInRange<int>(0, 20000);
      std::string b =
          "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
      for (int i = 1; i < joints; ++i)
        absl::StrAppend(&b, "JOINT j", i,
                        "\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n");
      absl::StrAppend(&b, "}\nMOTION\nFrames: ", frames, "\nFrame Time: 0.01\n");
      for (int i = 0; i < values; ++i) b += "1 ";
      source.set_bvh(b);
      break;
    }
    case 3: {  // code points as character references (and raw valid UTF-8 around them)
      std::string name = "n";
      const int count = in.ConsumeIntegralInRange<int>(1, 8);
      for (int i = 0; i < count; ++i) {
        const uint32_t c = in.ConsumeIntegral<uint32_t>() >> in.ConsumeIntegralInRange(0, 31);
        if (c == '<' || c == '&' || c == '"') continue;
        name +=
            in.ConsumeBool() ? absl::StrCat("&#x", absl::Hex(c), ";") : absl::StrCat("&#", c, ";");
      }
      source.set_urdf(UrdfLink(name));
      break;
    }
    case 4: {  // long names
      const size_t length = in.ConsumeIntegralInRange<size_t>(0, 1 << 16);
      const std::string name(length, static_cast<char>(in.ConsumeIntegralInRange<int>('a', 'z')));
      if (in.ConsumeBool()) {
        v1::ForwardKinematicsRequest fk;
        fk.set_skeleton_id(s.ids[0]);
        fk.add_configurations(0);
        fk.add_configurations(0);
        fk.add_frames(name);
        v1::ForwardKinematicsResponse resp;
        CheckOutcome(s.core.ForwardKinematics(fk, &resp, kin::server::CallContext()), resp);
        return 0;
      }
      v1::Skeleton* sk = source.mutable_skeleton();
      sk->set_name(in.ConsumeBool() ? name : "long");
      sk->add_frames()->set_name("base");
      v1::Frame* f = sk->add_frames();
      f->set_name(name.empty() ? "x" : name);
      f->set_parent("base");
      f->set_joint_name(in.ConsumeBool() ? name : "j");
      f->set_type(v1::JOINT_TYPE_REVOLUTE);
      f->mutable_axis()->set_z(1);
      break;
    }
    case 5: {  // magnitudes: chained origins, prismatic joints, mimic factors
      v1::Skeleton* sk = source.mutable_skeleton();
      sk->set_name("magnitudes");
      sk->add_frames()->set_name("base");
      const int n = in.ConsumeIntegralInRange<int>(1, 40);
      for (int i = 0; i < n; ++i) {
        v1::Frame* f = sk->add_frames();
        f->set_name(absl::StrCat("f", i));
        f->set_parent(i == 0 ? "base" : absl::StrCat("f", i - 1));
        f->set_joint_name(absl::StrCat("j", i));
        f->set_type(in.ConsumeBool() ? v1::JOINT_TYPE_PRISMATIC : v1::JOINT_TYPE_REVOLUTE);
        f->mutable_position()->set_x(in.ConsumeFloatingPoint<double>());
        f->mutable_position()->set_z(in.ConsumeFloatingPoint<double>());
        f->mutable_axis()->set_x(in.ConsumeFloatingPoint<double>());
        f->mutable_axis()->set_z(in.ConsumeProbability<double>());
        if (i > 0 && in.ConsumeBool()) {
          f->mutable_mimic()->set_leader("j0");
          f->mutable_mimic()->set_multiplier(in.ConsumeFloatingPoint<double>());
          f->mutable_mimic()->set_offset(in.ConsumeFloatingPoint<double>());
        }
        if (in.ConsumeBool()) {
          f->add_lower(in.ConsumeFloatingPoint<double>());
          f->add_upper(in.ConsumeFloatingPoint<double>());
        }
      }
      break;
    }
    case 6: {  // many small elements
      const int count = in.ConsumeIntegralInRange<int>(0, 20000);
      std::string body;
      body.reserve(4 * static_cast<size_t>(count));
      for (int i = 0; i < count; ++i) body += "<a/>";
      source.set_urdf(Robot(body));
      break;
    }
    case 7: {  // key times
      v1::InterpolateRequest req;
      req.set_skeleton_id(s.ids[0]);  // planar_2link, nq 2
      req.set_scalar(in.ConsumeBool() ? v1::SCALAR_INTERPOLATION_CUBIC
                                      : v1::SCALAR_INTERPOLATION_LINEAR);
      double t = in.ConsumeFloatingPoint<double>();
      const int keys = in.ConsumeIntegralInRange<int>(1, 6);
      for (int k = 0; k < keys; ++k) {
        v1::Keyframe* key = req.add_keyframes();
        key->set_time(t);
        key->add_configuration(in.ConsumeFloatingPoint<double>());
        key->add_configuration(in.ConsumeFloatingPoint<double>());
        t += in.ConsumeFloatingPoint<double>();
      }
      if (in.ConsumeBool()) {
        req.set_rate_hz(in.ConsumeFloatingPointInRange<double>(0, 1000));
      } else {
        for (int k = 0; k < 4; ++k) req.add_sample_times(in.ConsumeFloatingPoint<double>());
      }
      v1::InterpolateResponse resp;
      CheckOutcome(s.core.Interpolate(req, &resp, kin::server::CallContext()), resp);
      return 0;
    }
    default: {  // a valid prefix, then whatever bytes follow (valid UTF-8 only: proto strings)
      std::string tail = in.ConsumeRemainingBytesAsString();
      if (!kin::IsValidUtf8(tail)) return 0;
      source.set_urdf("<?xml version=\"1.0\"?><robot name=\"t\"><link name=\"base\"/>" + tail);
      break;
    }
  }
  RegisterAndExercise(s, source, in);
  return 0;
}
