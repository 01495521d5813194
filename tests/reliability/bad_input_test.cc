// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/bad_input_test.cc
//
// The bad-input catalogue: one table of malformed requests sent to the real kinematics-server
// (a child process on a loopback port) through the raw generated stub, each answered with its
// exact status code and a message naming the field (a substring is asserted). NaN and +-Inf in
// every numeric field, empty and oversized messages, wrong configuration lengths, unknown frames
// and ids, cycles, duplicate names, zero axes, non-unit quaternions, inverted limits, DOF and
// batch sizes past the limits, unknown enum values, negative or absurd timeouts, targets with
// neither position nor orientation, malformed URDF / BVH text, IkSession protocol errors. After
// the whole table the server must still be alive and SERVING.

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <future>
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

#include <grpcpp/generic/generic_stub.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/reliability/rel_support.h"

namespace kin::reliability {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr char kUnknownId[] = "0000000000000000000000000000000000000000000000000000000000000000";

using Stub = v1::Kinematics::Stub;
using grpc::StatusCode;

struct Case {
  std::string name;
  std::function<grpc::Status(Stub&)> call;
  StatusCode code;
  std::string substring;  // must appear in the message
};

template <typename Req, typename Resp>
grpc::Status Call(Stub& stub, grpc::Status (Stub::*method)(grpc::ClientContext*, const Req&, Resp*),
                  const Req& req) {
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(20)));
  Resp resp;
  return (stub.*method)(&ctx, req, &resp);
}

// Sends `messages` on one IkSession, reading one answer after each; the final status.
grpc::Status Session(Stub& stub, const std::vector<v1::IkSessionRequest>& messages) {
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(20)));
  auto stream = stub.IkSession(&ctx);
  for (const v1::IkSessionRequest& m : messages) {
    v1::IkSessionResponse resp;
    if (!stream->Write(m) || !stream->Read(&resp)) break;
  }
  stream->WritesDone();
  return stream->Finish();
}

// Sends raw bytes as the request of `method` ("RegisterSkeleton", ...): for inputs the
// generated stub refuses to serialize (invalid UTF-8 in a string field) or cannot express
// (undecodable or truncated bytes).
grpc::Status RawCall(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                     const std::string& bytes) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(20)));
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&ctx, "/kinematics.v1.Kinematics/" + method, grpc::StubOptions(), &request,
                 &response, [&done](grpc::Status s) { done.set_value(std::move(s)); });
  return done.get_future().get();
}

// Opens an IkSession and sends `bytes` as its first message; the stream's final status.
grpc::Status RawSession(const std::shared_ptr<grpc::Channel>& channel, const std::string& bytes) {
  class Reactor final : public grpc::ClientBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
   public:
    explicit Reactor(const std::string& bytes) {
      grpc::Slice slice(bytes);
      request_ = grpc::ByteBuffer(&slice, 1);
    }
    void Start() {
      StartWrite(&request_);
      StartRead(&response_);
      StartCall();
    }
    void OnWriteDone(bool ok) override {
      if (ok) StartWritesDone();
    }
    void OnReadDone(bool ok) override {
      if (ok) StartRead(&response_);
    }
    void OnDone(const grpc::Status& s) override { done.set_value(s); }
    std::promise<grpc::Status> done;

   private:
    grpc::ByteBuffer request_;
    grpc::ByteBuffer response_;
  };
  grpc::GenericStub stub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(20)));
  Reactor reactor(bytes);
  stub.PrepareBidiStreamingCall(&ctx, "/kinematics.v1.Kinematics/IkSession", grpc::StubOptions(),
                                &reactor);
  reactor.Start();
  return reactor.done.get_future().get();
}

// Length-delimited protobuf field `number` holding `payload` (payload < 128 bytes).
std::string LenField(int number, const std::string& payload) {
  return std::string(1, static_cast<char>(number << 3 | 2)) +
         std::string(1, static_cast<char>(payload.size())) + payload;
}

// The catalogue's base skeleton: base -> link1 (joint1) -> link2 (joint2) -> tip.
v1::Skeleton Base() { return ChainSkeleton(2, 0.5, "catalogue_arm"); }

grpc::Status RegisterSkel(Stub& stub, const v1::Skeleton& s) {
  v1::RegisterSkeletonRequest req;
  *req.mutable_source()->mutable_skeleton() = s;
  return Call(stub, &Stub::RegisterSkeleton, req);
}

// A Register case from a mutation of Base().
Case Skel(std::string name, std::function<void(v1::Skeleton*)> mutate, StatusCode code,
          std::string substring) {
  return Case{std::move(name),
              [mutate](Stub& stub) {
                v1::Skeleton s = Base();
                mutate(&s);
                return RegisterSkel(stub, s);
              },
              code, std::move(substring)};
}

grpc::Status RegisterSource(Stub& stub, const v1::SkeletonSource& source) {
  v1::RegisterSkeletonRequest req;
  *req.mutable_source() = source;
  return Call(stub, &Stub::RegisterSkeleton, req);
}

v1::SkeletonSource Urdf(const std::string& text) {
  v1::SkeletonSource s;
  s.set_urdf(text);
  return s;
}

class BadInputCatalogue : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions options;
    options.flags = {"--max_message_mb=1",
                     "--max_dof=16",
                     "--max_frames=64",
                     "--max_batch=64",
                     "--threads=2",
                     "--max_ik_timeout_ms=1000",
                     "--default_ik_timeout_ms=20",
                     "--log_errors=false"};
    server_ = std::make_unique<ServerProcess>(options);
    ASSERT_TRUE(server_->ok()) << server_->log();
    grpc::ChannelArguments args;
    args.SetMaxSendMessageSize(64 << 20);
    args.SetMaxReceiveMessageSize(64 << 20);
    channel_ =
        grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), args);
    stub_ = v1::Kinematics::NewStub(channel_);
    id_ = RegisterOrEmpty(*stub_, Base());
    ASSERT_FALSE(id_.empty());
    v1::Skeleton fixed_only;
    fixed_only.set_name("fixed_only");
    fixed_only.add_frames()->set_name("base");
    v1::Frame* f = fixed_only.add_frames();
    f->set_name("tool");
    f->set_parent("base");
    f->set_type(v1::JOINT_TYPE_FIXED);
    fixed_id_ = RegisterOrEmpty(*stub_, fixed_only);
    ASSERT_FALSE(fixed_id_.empty());
    chain3_id_ = RegisterOrEmpty(*stub_, ChainSkeleton(3, 0.4, "catalogue_3link"));
    ASSERT_FALSE(chain3_id_.empty());
  }

  std::vector<Case> Catalogue();
  void ExpectStillServing();

  std::unique_ptr<ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<Stub> stub_;
  std::string id_, fixed_id_, chain3_id_;
};

std::vector<Case> BadInputCatalogue::Catalogue() {
  const std::string id = id_;
  std::vector<Case> c;
  const auto IA = StatusCode::INVALID_ARGUMENT;
  const auto NF = StatusCode::NOT_FOUND;
  const auto RE = StatusCode::RESOURCE_EXHAUSTED;
  const auto FP = StatusCode::FAILED_PRECONDITION;

  // ---- RegisterSkeleton: message skeletons --------------------------------------------------
  c.push_back(
      {"register: empty request",
       [](Stub& s) { return Call(s, &Stub::RegisterSkeleton, v1::RegisterSkeletonRequest()); }, IA,
       "source: not set"});
  c.push_back({"register: source without kind",
               [](Stub& s) {
                 v1::SkeletonSource src;
                 src.set_bvh_scale(1.0);
                 return RegisterSource(s, src);
               },
               IA, "source: no skeleton given"});
  c.push_back(Skel(
      "register: zero frames", [](v1::Skeleton* s) { s->clear_frames(); }, IA,
      "source.skeleton.frames: empty"));
  c.push_back(Skel(
      "register: position.x NaN",
      [](v1::Skeleton* s) { s->mutable_frames(1)->mutable_position()->set_x(kNan); }, IA,
      "frame 'link1': position[0] = nan"));
  c.push_back(Skel(
      "register: position.y +Inf",
      [](v1::Skeleton* s) { s->mutable_frames(2)->mutable_position()->set_y(kInf); }, IA,
      "frame 'link2': position[1] = inf"));
  c.push_back(Skel(
      "register: position.z -Inf",
      [](v1::Skeleton* s) { s->mutable_frames(3)->mutable_position()->set_z(-kInf); }, IA,
      "frame 'tip': position[2] = -inf"));
  c.push_back(Skel(
      "register: orientation.w NaN",
      [](v1::Skeleton* s) {
        auto* q = s->mutable_frames(1)->mutable_orientation();
        q->set_w(kNan);
      },
      IA, "frame 'link1': orientation"));
  c.push_back(Skel(
      "register: orientation.x +Inf",
      [](v1::Skeleton* s) {
        auto* q = s->mutable_frames(2)->mutable_orientation();
        q->set_w(1);
        q->set_x(kInf);
      },
      IA, "frame 'link2': orientation"));
  c.push_back(Skel(
      "register: non-unit orientation quaternion",
      [](v1::Skeleton* s) { s->mutable_frames(1)->mutable_orientation()->set_w(0.5); }, IA,
      "frame 'link1': orientation has norm 0.5"));
  c.push_back(Skel(
      "register: zero orientation quaternion",
      [](v1::Skeleton* s) { s->mutable_frames(1)->mutable_orientation(); }, IA,
      "frame 'link1': orientation has norm 0"));
  c.push_back(Skel(
      "register: zero axis",
      [](v1::Skeleton* s) {
        auto* a = s->mutable_frames(1)->mutable_axis();
        a->set_x(0);
        a->set_y(0);
        a->set_z(0);
      },
      IA, "frame 'link1': axis = (0, 0, 0) is zero"));
  c.push_back(Skel(
      "register: axis.x NaN",
      [](v1::Skeleton* s) { s->mutable_frames(1)->mutable_axis()->set_x(kNan); }, IA,
      "frame 'link1': axis[0] = nan"));
  c.push_back(Skel(
      "register: axis.z -Inf",
      [](v1::Skeleton* s) { s->mutable_frames(2)->mutable_axis()->set_z(-kInf); }, IA,
      "frame 'link2': axis[2] = -inf"));
  c.push_back(Skel(
      "register: inverted limits",
      [](v1::Skeleton* s) {
        s->mutable_frames(1)->add_lower(1.0);
        s->mutable_frames(1)->add_upper(-1.0);
      },
      IA, "frame 'link1': lower[0] = 1 is greater than upper[0] = -1"));
  c.push_back(Skel(
      "register: lower NaN",
      [](v1::Skeleton* s) {
        s->mutable_frames(1)->add_lower(kNan);
        s->mutable_frames(1)->add_upper(1.0);
      },
      IA, "frame 'link1': lower[0] = nan"));
  c.push_back(Skel(
      "register: upper NaN",
      [](v1::Skeleton* s) {
        s->mutable_frames(1)->add_lower(-1.0);
        s->mutable_frames(1)->add_upper(kNan);
      },
      IA, "frame 'link1': upper[0] = nan"));
  c.push_back(Skel(
      "register: lower +Inf",
      [](v1::Skeleton* s) {
        s->mutable_frames(2)->add_lower(kInf);
        s->mutable_frames(2)->add_upper(kInf);
      },
      IA, "frame 'link2': lower[0] = inf"));
  c.push_back(Skel(
      "register: upper -Inf",
      [](v1::Skeleton* s) {
        s->mutable_frames(2)->add_lower(-kInf);
        s->mutable_frames(2)->add_upper(-kInf);
      },
      IA, "frame 'link2': upper[0] = -inf"));
  c.push_back(Skel(
      "register: limits of the wrong size",
      [](v1::Skeleton* s) {
        for (int k = 0; k < 2; ++k) {
          s->mutable_frames(1)->add_lower(-1);
          s->mutable_frames(1)->add_upper(1);
        }
      },
      IA, "frame 'link1': lower/upper have sizes 2/2"));
  c.push_back(Skel(
      "register: lower without upper", [](v1::Skeleton* s) { s->mutable_frames(1)->add_lower(-1); },
      IA, "frame 'link1': lower/upper have sizes 1/0"));
  c.push_back(Skel(
      "register: duplicate frame names",
      [](v1::Skeleton* s) { s->mutable_frames(2)->set_name("link1"); }, IA,
      "'link1' is a duplicate frame name"));
  c.push_back(Skel(
      "register: duplicate joint names",
      [](v1::Skeleton* s) { s->mutable_frames(2)->set_joint_name("joint1"); }, IA,
      "'joint1' is a duplicate joint name"));
  c.push_back(Skel(
      "register: cycle of two frames",
      [](v1::Skeleton* s) {
        v1::Frame* a = s->add_frames();
        a->set_name("loop_a");
        a->set_parent("loop_b");
        a->set_type(v1::JOINT_TYPE_FIXED);
        v1::Frame* b = s->add_frames();
        b->set_name("loop_b");
        b->set_parent("loop_a");
        b->set_type(v1::JOINT_TYPE_FIXED);
      },
      IA, "closes a cycle"));
  c.push_back(Skel(
      "register: frame is its own parent",
      [](v1::Skeleton* s) { s->mutable_frames(2)->set_parent("link2"); }, IA,
      "frame 'link2': parent is the frame itself (a cycle)"));
  c.push_back(Skel(
      "register: unknown parent",
      [](v1::Skeleton* s) { s->mutable_frames(2)->set_parent("nowhere"); }, IA,
      "frame 'link2': parent 'nowhere' is not a frame"));
  c.push_back(Skel(
      "register: two roots",
      [](v1::Skeleton* s) {
        s->mutable_frames(2)->clear_parent();
        s->mutable_frames(2)->set_type(v1::JOINT_TYPE_FIXED);
      },
      IA, "exactly one root"));
  c.push_back(Skel(
      "register: no root", [](v1::Skeleton* s) { s->mutable_frames(0)->set_parent("tip"); }, IA,
      "no root"));
  c.push_back(Skel(
      "register: unknown joint type enum",
      [](v1::Skeleton* s) { s->mutable_frames(1)->set_type(static_cast<v1::JointType>(99)); }, IA,
      "frames[1] ('link1').type: unknown joint type value 99"));
  c.push_back(Skel(
      "register: JOINT_TYPE_UNSPECIFIED on a child",
      [](v1::Skeleton* s) { s->mutable_frames(2)->set_type(v1::JOINT_TYPE_UNSPECIFIED); }, IA,
      "frames[2] ('link2').type: JOINT_TYPE_UNSPECIFIED"));
  c.push_back(Skel(
      "register: empty frame name", [](v1::Skeleton* s) { s->mutable_frames(3)->clear_name(); }, IA,
      "frames[3].name is empty"));
  c.push_back(Skel(
      "register: root with a position",
      [](v1::Skeleton* s) { s->mutable_frames(0)->mutable_position()->set_x(1); }, IA,
      "frame 'base': position"));
  c.push_back(Skel(
      "register: root orientation NaN",
      [](v1::Skeleton* s) { s->mutable_frames(0)->mutable_orientation()->set_w(kNan); }, IA,
      "frame 'base': orientation"));
  c.push_back(Skel(
      "register: mimic multiplier NaN",
      [](v1::Skeleton* s) {
        auto* m = s->mutable_frames(2)->mutable_mimic();
        m->set_leader("joint1");
        m->set_multiplier(kNan);
      },
      IA, "frame 'link2': mimic.multiplier = nan"));
  c.push_back(Skel(
      "register: mimic offset +Inf",
      [](v1::Skeleton* s) {
        auto* m = s->mutable_frames(2)->mutable_mimic();
        m->set_leader("joint1");
        m->set_multiplier(1);
        m->set_offset(kInf);
      },
      IA, "frame 'link2': mimic.offset = inf"));
  c.push_back(Skel(
      "register: mimic of an unknown leader",
      [](v1::Skeleton* s) {
        auto* m = s->mutable_frames(2)->mutable_mimic();
        m->set_leader("ghost");
        m->set_multiplier(1);
      },
      IA, "frame 'link2': mimic.leader 'ghost'"));
  c.push_back({"register: DOF past --max_dof (17 > 16)",
               [](Stub& s) { return RegisterSkel(s, ChainSkeleton(17, 0.1, "too_many_dof")); }, RE,
               "--max_dof = 16"});
  c.push_back(
      {"register: frames past --max_frames (71 > 64)",
       [](Stub& s) {
         v1::Skeleton sk;
         sk.set_name("too_many_frames");
         sk.add_frames()->set_name("base");
         for (int i = 0; i < 70; ++i) {
           v1::Frame* f = sk.add_frames();
           f->set_name(absl::StrCat("f", i));
           f->set_parent("base");
           f->set_type(v1::JOINT_TYPE_FIXED);
         }
         return RegisterSkel(s, sk);
       },
       IA, "source.skeleton.frames: 71 frames, more than the server's limit --max_frames = 64"});

  // ---- RegisterSkeleton: URDF and BVH text ---------------------------------------------------
  c.push_back({"register: empty URDF text", [](Stub& s) { return RegisterSource(s, Urdf("")); }, IA,
               "source.urdf: empty"});
  c.push_back({"register: truncated URDF",
               [](Stub& s) {
                 return RegisterSource(s, Urdf("<?xml version=\"1.0\"?><robot name=\"r\"><link "));
               },
               IA, "source.urdf"});
  c.push_back({"register: URDF that is not XML",
               [](Stub& s) { return RegisterSource(s, Urdf("\x01\x02{not xml at all")); }, IA,
               "source.urdf"});
  c.push_back({"register: URDF string with invalid UTF-8 (raw bytes)",
               [this](Stub&) {
                 return RawCall(channel_, "RegisterSkeleton",
                                LenField(1, LenField(2, std::string("<robot \xff\xfe/>"))));
               },
               IA, "SkeletonSource.urdf"});
  c.push_back({"register: bytes that are not a protobuf message (raw bytes)",
               [this](Stub&) { return RawCall(channel_, "RegisterSkeleton", "\xff\xff\xff\xff"); },
               IA,
               "RegisterSkeleton: the request (4 bytes) does not decode as a "
               "kinematics.v1.RegisterSkeletonRequest"});
  c.push_back({"register: URDF joint to a missing link",
               [](Stub& s) {
                 return RegisterSource(
                     s, Urdf("<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" "
                             "type=\"revolute\"><parent link=\"a\"/><child link=\"ghost\"/>"
                             "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
                             "</joint></robot>"));
               },
               IA, "source.urdf"});
  c.push_back({"register: URDF origin NaN",
               [](Stub& s) {
                 return RegisterSource(
                     s, Urdf("<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>"
                             "<joint name=\"j\" type=\"continuous\"><parent link=\"a\"/>"
                             "<child link=\"b\"/><origin xyz=\"nan 0 0\"/><axis xyz=\"0 0 1\"/>"
                             "</joint></robot>"));
               },
               IA, "source"});
  c.push_back({"register: URDF zero axis",
               [](Stub& s) {
                 return RegisterSource(
                     s, Urdf("<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>"
                             "<joint name=\"j\" type=\"continuous\"><parent link=\"a\"/>"
                             "<child link=\"b\"/><axis xyz=\"0 0 0\"/></joint></robot>"));
               },
               IA, "axis"});
  c.push_back({"register: BVH garbage",
               [](Stub& s) {
                 v1::SkeletonSource src;
                 src.set_bvh("HIERARCHY\nROOT hips\n{\n OFFSET 0 0\n");
                 return RegisterSource(s, src);
               },
               IA, "source.bvh"});
  c.push_back({"register: bvh_scale NaN",
               [](Stub& s) {
                 v1::SkeletonSource src;
                 src.set_bvh("HIERARCHY\n");
                 src.set_bvh_scale(kNan);
                 return RegisterSource(s, src);
               },
               IA, "source.bvh_scale: nan"});
  c.push_back({"register: bvh_scale negative",
               [](Stub& s) {
                 v1::SkeletonSource src;
                 src.set_bvh("HIERARCHY\n");
                 src.set_bvh_scale(-1);
                 return RegisterSource(s, src);
               },
               IA, "source.bvh_scale: -1"});

  // ---- GetSkeleton ----------------------------------------------------------------------------
  c.push_back({"get: empty request",
               [](Stub& s) { return Call(s, &Stub::GetSkeleton, v1::GetSkeletonRequest()); }, IA,
               "skeleton_id: empty"});
  c.push_back({"get: unknown id",
               [](Stub& s) {
                 v1::GetSkeletonRequest r;
                 r.set_skeleton_id(kUnknownId);
                 return Call(s, &Stub::GetSkeleton, r);
               },
               NF, "is not registered"});
  c.push_back({"get: control characters in the id",
               [](Stub& s) {
                 v1::GetSkeletonRequest r;
                 r.set_skeleton_id(std::string("\x00\x01\x7fid", 5));
                 return Call(s, &Stub::GetSkeleton, r);
               },
               NF, "is not registered"});
  c.push_back({"get: id with invalid UTF-8 (raw bytes)",
               [this](Stub&) {
                 return RawCall(channel_, "GetSkeleton", LenField(1, std::string("\xc3\x28id")));
               },
               IA, "GetSkeletonRequest.skeleton_id"});
  c.push_back({"raw sanity: a valid request sent as raw bytes",
               [this](Stub&) {
                 v1::GetSkeletonRequest r;
                 r.set_skeleton_id(id_);
                 return RawCall(channel_, "GetSkeleton", r.SerializeAsString());
               },
               StatusCode::OK, ""});
  c.push_back({"fk: truncated message (raw bytes)",
               [this](Stub&) {
                 v1::ForwardKinematicsRequest r;
                 r.set_skeleton_id(id_);
                 r.add_configurations(0.1);
                 r.add_configurations(0.2);
                 const std::string bytes = r.SerializeAsString();
                 return RawCall(channel_, "ForwardKinematics", bytes.substr(0, bytes.size() - 5));
               },
               IA, "kinematics.v1.ForwardKinematicsRequest"});
  c.push_back({"session: a stream message that is not a protobuf message (raw bytes)",
               [this](Stub&) { return RawSession(channel_, "\xff\xff\xff"); }, IA,
               "IkSession: message 1 of the stream (3 bytes) does not decode as a "
               "kinematics.v1.IkSessionRequest"});

  // ---- ForwardKinematics ------------------------------------------------------------------------
  auto fk = [id](std::function<void(v1::ForwardKinematicsRequest*)> m) {
    return [id, m](Stub& s) {
      v1::ForwardKinematicsRequest r;
      r.set_skeleton_id(id);
      r.add_configurations(0.1);
      r.add_configurations(0.2);
      m(&r);
      return Call(s, &Stub::ForwardKinematics, r);
    };
  };
  c.push_back(
      {"fk: empty request",
       [](Stub& s) { return Call(s, &Stub::ForwardKinematics, v1::ForwardKinematicsRequest()); },
       IA, "skeleton_id: empty"});
  c.push_back({"fk: unknown id", fk([](auto* r) { r->set_skeleton_id(kUnknownId); }), NF,
               "is not registered"});
  c.push_back({"fk: 3 values for nq = 2", fk([](auto* r) { r->add_configurations(0.3); }), IA,
               "configurations: 3 values is not a positive multiple of nq = 2"});
  c.push_back({"fk: no configuration", fk([](auto* r) { r->clear_configurations(); }), IA,
               "configurations: 0 values"});
  c.push_back({"fk: configuration NaN", fk([](auto* r) { r->set_configurations(0, kNan); }), IA,
               "configurations[0]"});
  c.push_back({"fk: configuration +Inf", fk([](auto* r) { r->set_configurations(1, kInf); }), IA,
               "configuration[1] = inf"});
  c.push_back({"fk: -Inf in the second configuration", fk([](auto* r) {
                 r->add_configurations(0.0);
                 r->add_configurations(-kInf);
               }),
               IA, "configurations[1]"});
  c.push_back({"fk: unknown frame", fk([](auto* r) { r->add_frames("ghost"); }), NF,
               "frames[0]: 'ghost' is not a frame"});
  c.push_back({"fk: second frame unknown", fk([](auto* r) {
                 r->add_frames("tip");
                 r->add_frames("ghost");
               }),
               NF, "frames[1]: 'ghost'"});
  c.push_back({"fk: unknown reference frame", fk([](auto* r) { r->set_reference_frame("ghost"); }),
               NF, "reference_frame: 'ghost'"});
  c.push_back({"fk: unknown layout enum",
               fk([](auto* r) { r->set_layout(static_cast<v1::PoseLayout>(7)); }), IA,
               "layout: unknown PoseLayout value 7"});
  c.push_back({"fk: batch past --max_batch (65 > 64)", fk([](auto* r) {
                 r->clear_configurations();
                 for (int i = 0; i < 65 * 2; ++i) r->add_configurations(0.01 * i);
               }),
               RE, "--max_batch = 64"});
  c.push_back({"fk: message past --max_message_mb (1.6 MB > 1 MiB)", fk([](auto* r) {
                 r->clear_configurations();
                 for (int i = 0; i < 200000; ++i) r->add_configurations(0.0);
               }),
               RE, "larger than max"});
  c.push_back({"fk: values for a skeleton with nq = 0",
               [this](Stub& s) {
                 v1::ForwardKinematicsRequest r;
                 r.set_skeleton_id(fixed_id_);
                 r.add_configurations(1.0);
                 return Call(s, &Stub::ForwardKinematics, r);
               },
               IA, "has nq = 0"});
  c.push_back({"fk: invalid inline skeleton",
               [](Stub& s) {
                 v1::ForwardKinematicsRequest r;
                 v1::Skeleton sk = Base();
                 sk.mutable_frames(1)->mutable_axis()->set_x(kNan);
                 *r.mutable_inline_skeleton()->mutable_skeleton() = sk;
                 r.add_configurations(0);
                 r.add_configurations(0);
                 return Call(s, &Stub::ForwardKinematics, r);
               },
               IA, "inline_skeleton: frame 'link1': axis[0] = nan"});
  c.push_back({"fk: malformed inline URDF",
               [](Stub& s) {
                 v1::ForwardKinematicsRequest r;
                 r.mutable_inline_skeleton()->set_urdf("<robot name=");
                 r.add_configurations(0);
                 return Call(s, &Stub::ForwardKinematics, r);
               },
               IA, "inline_skeleton.urdf"});

  // ---- ComputeJacobian ------------------------------------------------------------------------
  auto jac = [id](std::function<void(v1::ComputeJacobianRequest*)> m) {
    return [id, m](Stub& s) {
      v1::ComputeJacobianRequest r;
      r.set_skeleton_id(id);
      r.add_configuration(0.1);
      r.add_configuration(0.2);
      r.set_frame("tip");
      m(&r);
      return Call(s, &Stub::ComputeJacobian, r);
    };
  };
  c.push_back(
      {"jacobian: empty request",
       [](Stub& s) { return Call(s, &Stub::ComputeJacobian, v1::ComputeJacobianRequest()); }, IA,
       "skeleton_id: empty"});
  c.push_back({"jacobian: 1 value for nq = 2",
               jac([](auto* r) { r->mutable_configuration()->RemoveLast(); }), IA,
               "configuration: 1 values, expected nq = 2"});
  c.push_back({"jacobian: configuration NaN", jac([](auto* r) { r->set_configuration(0, kNan); }),
               IA, "configuration[0] = nan"});
  c.push_back({"jacobian: configuration -Inf", jac([](auto* r) { r->set_configuration(1, -kInf); }),
               IA, "configuration[1] = -inf"});
  c.push_back(
      {"jacobian: empty frame", jac([](auto* r) { r->clear_frame(); }), IA, "frame: empty"});
  c.push_back({"jacobian: unknown frame", jac([](auto* r) { r->set_frame("ghost"); }), NF,
               "frame: 'ghost'"});
  c.push_back({"jacobian: unknown expressed_in", jac([](auto* r) { r->set_expressed_in("ghost"); }),
               NF, "expressed_in: 'ghost'"});
  c.push_back({"jacobian: point NaN", jac([](auto* r) { r->mutable_point()->set_x(kNan); }), IA,
               "point: non-finite"});
  c.push_back({"jacobian: point +Inf", jac([](auto* r) { r->mutable_point()->set_z(kInf); }), IA,
               "point: non-finite"});
  c.push_back({"jacobian: unknown id", jac([](auto* r) { r->set_skeleton_id(kUnknownId); }), NF,
               "is not registered"});

  // ---- SolveIk --------------------------------------------------------------------------------
  auto ik = [id](std::function<void(v1::SolveIkRequest*)> m) {
    return [id, m](Stub& s) {
      v1::SolveIkRequest r;
      r.set_skeleton_id(id);
      v1::IkTarget* t = r.add_problems()->add_targets();
      t->set_frame("tip");
      t->mutable_position()->set_x(0.6);
      t->mutable_position()->set_y(0.3);
      r.mutable_options()->set_timeout_ms(20);
      m(&r);
      return Call(s, &Stub::SolveIk, r);
    };
  };
  auto target = [](v1::SolveIkRequest* r) { return r->mutable_problems(0)->mutable_targets(0); };
  c.push_back({"ik: empty request",
               [](Stub& s) { return Call(s, &Stub::SolveIk, v1::SolveIkRequest()); }, IA,
               "skeleton_id: empty"});
  c.push_back({"ik: unknown id", ik([](auto* r) { r->set_skeleton_id(kUnknownId); }), NF,
               "is not registered"});
  c.push_back({"ik: no problem", ik([](auto* r) { r->clear_problems(); }), IA, "problems: empty"});
  c.push_back({"ik: problem without target",
               ik([](auto* r) { r->mutable_problems(0)->clear_targets(); }), IA,
               "problems[0].targets: no target"});
  c.push_back({"ik: target with neither position nor orientation",
               ik([target](auto* r) { target(r)->clear_position(); }), IA,
               "problems[0].targets[0]: neither position nor orientation"});
  c.push_back({"ik: target without frame", ik([target](auto* r) { target(r)->clear_frame(); }), IA,
               "problems[0].targets[0].frame: empty"});
  c.push_back({"ik: target on an unknown frame",
               ik([target](auto* r) { target(r)->set_frame("ghost"); }), NF,
               "targets[0].frame: unknown frame 'ghost'"});
  c.push_back({"ik: position.x NaN",
               ik([target](auto* r) { target(r)->mutable_position()->set_x(kNan); }), IA,
               "problems[0].targets[0].position: non-finite or out-of-range value (nan"});
  c.push_back({"ik: position.y +Inf",
               ik([target](auto* r) { target(r)->mutable_position()->set_y(kInf); }), IA,
               "problems[0].targets[0].position: non-finite"});
  c.push_back({"ik: position.z -Inf in the second problem", ik([](auto* r) {
                 v1::IkTarget* t = r->add_problems()->add_targets();
                 t->set_frame("tip");
                 t->mutable_position()->set_z(-kInf);
               }),
               IA, "problems[1].targets[0].position: non-finite"});
  c.push_back({"ik: non-unit target orientation",
               ik([target](auto* r) { target(r)->mutable_orientation()->set_w(0.5); }), IA,
               "problems[0].targets[0].orientation: (0.5, 0, 0, 0) is not a unit quaternion"});
  c.push_back({"ik: zero target orientation",
               ik([target](auto* r) { target(r)->mutable_orientation(); }), IA,
               "problems[0].targets[0].orientation"});
  c.push_back({"ik: target orientation NaN", ik([target](auto* r) {
                 target(r)->mutable_orientation()->set_w(1);
                 target(r)->mutable_orientation()->set_z(kNan);
               }),
               IA, "problems[0].targets[0].orientation"});
  c.push_back({"ik: target point +Inf",
               ik([target](auto* r) { target(r)->mutable_point()->set_y(kInf); }), IA,
               "problems[0].targets[0].point: non-finite"});
  c.push_back({"ik: negative position_weight",
               ik([target](auto* r) { target(r)->set_position_weight(-1); }), IA,
               "problems[0].targets[0].position_weight: -1"});
  c.push_back({"ik: orientation_weight NaN",
               ik([target](auto* r) { target(r)->set_orientation_weight(kNan); }), IA,
               "problems[0].targets[0].orientation_weight: nan"});
  c.push_back({"ik: position_weight +Inf",
               ik([target](auto* r) { target(r)->set_position_weight(kInf); }), IA,
               "problems[0].targets[0].position_weight: inf"});
  c.push_back({"ik: seed of 3 values for nq = 2", ik([](auto* r) {
                 for (int i = 0; i < 3; ++i) r->mutable_problems(0)->add_seed(0.1);
               }),
               IA, "problems[0].seed: 3 values, expected nq = 2"});
  c.push_back({"ik: seed NaN", ik([](auto* r) {
                 r->mutable_problems(0)->add_seed(kNan);
                 r->mutable_problems(0)->add_seed(0);
               }),
               IA, "seed[0] = nan"});
  c.push_back({"ik: seed -Inf", ik([](auto* r) {
                 r->mutable_problems(0)->add_seed(0);
                 r->mutable_problems(0)->add_seed(-kInf);
               }),
               IA, "seed[1] = -inf"});
  c.push_back({"ik: unknown method enum",
               ik([](auto* r) { r->mutable_options()->set_method(static_cast<v1::IkMethod>(42)); }),
               IA, "options.method: unknown IkMethod value 42"});
  c.push_back({"ik: unknown continuity enum", ik([](auto* r) {
                 r->mutable_options()->set_continuity(static_cast<v1::Continuity>(9));
               }),
               IA, "options.continuity: unknown Continuity value 9"});
  c.push_back({"ik: negative timeout",
               ik([](auto* r) { r->mutable_options()->set_timeout_ms(-5); }), IA,
               "options.timeout_ms: -5"});
  c.push_back({"ik: timeout NaN", ik([](auto* r) { r->mutable_options()->set_timeout_ms(kNan); }),
               IA, "options.timeout_ms: nan"});
  c.push_back({"ik: timeout +Inf", ik([](auto* r) { r->mutable_options()->set_timeout_ms(kInf); }),
               IA, "options.timeout_ms: inf"});
  c.push_back({"ik: absurd timeout (1e12 ms)",
               ik([](auto* r) { r->mutable_options()->set_timeout_ms(1e12); }), IA,
               "--max_ik_timeout_ms = 1000"});
  c.push_back({"ik: position_tolerance NaN",
               ik([](auto* r) { r->mutable_options()->set_position_tolerance(kNan); }), IA,
               "options.position_tolerance: nan"});
  c.push_back({"ik: negative orientation_tolerance",
               ik([](auto* r) { r->mutable_options()->set_orientation_tolerance(-1); }), IA,
               "options.orientation_tolerance: -1"});
  c.push_back({"ik: position_tolerance +Inf",
               ik([](auto* r) { r->mutable_options()->set_position_tolerance(kInf); }), IA,
               "options.position_tolerance: inf"});
  c.push_back({"ik: negative max_iterations",
               ik([](auto* r) { r->mutable_options()->set_max_iterations(-1); }), IA,
               "options.max_iterations: -1"});
  c.push_back({"ik: negative max_restarts",
               ik([](auto* r) { r->mutable_options()->set_max_restarts(-3); }), IA,
               "options.max_restarts: -3"});
  c.push_back({"ik: negative max_attempt_iterations",
               ik([](auto* r) { r->mutable_options()->set_max_attempt_iterations(-2); }), IA,
               "options.max_attempt_iterations: -2"});
  c.push_back({"ik: step_length above 2",
               ik([](auto* r) { r->mutable_options()->set_step_length(3); }), IA,
               "options.step_length: 3"});
  c.push_back({"ik: step_length NaN",
               ik([](auto* r) { r->mutable_options()->set_step_length(kNan); }), IA,
               "options.step_length: nan"});
  c.push_back({"ik: initial_damping -Inf",
               ik([](auto* r) { r->mutable_options()->set_initial_damping(-kInf); }), IA,
               "options.initial_damping: -inf"});
  c.push_back({"ik: unknown locked joint",
               ik([](auto* r) { r->mutable_options()->add_locked_joints("ghost"); }), NF,
               "locked_joints[0]: unknown joint 'ghost'"});
  c.push_back({"ik: analytic_2link on a 3-link chain",
               [this](Stub& s) {
                 v1::SolveIkRequest r;
                 r.set_skeleton_id(chain3_id_);
                 r.mutable_options()->set_method(v1::IK_METHOD_ANALYTIC_2LINK);
                 v1::IkTarget* t = r.add_problems()->add_targets();
                 t->set_frame("tip");
                 t->mutable_position()->set_x(0.5);
                 return Call(s, &Stub::SolveIk, r);
               },
               IA, "analytic_2link"});
  c.push_back({"ik: batch past --max_batch (65 > 64)", ik([](auto* r) {
                 for (int i = 0; i < 64; ++i) *r->add_problems() = r->problems(0);
               }),
               RE, "--max_batch = 64"});

  // ---- IkSession --------------------------------------------------------------------------------
  auto open_msg = [id](std::function<void(v1::IkSessionOpen*)> m) {
    v1::IkSessionRequest r;
    r.mutable_open()->set_skeleton_id(id);
    m(r.mutable_open());
    return r;
  };
  auto step_msg = [](std::function<void(v1::IkSessionTargets*)> m) {
    v1::IkSessionRequest r;
    v1::IkTarget* t = r.mutable_targets()->add_targets();
    t->set_frame("tip");
    t->mutable_position()->set_x(0.5);
    t->mutable_position()->set_y(0.2);
    m(r.mutable_targets());
    return r;
  };
  auto none = [](auto*) {};
  auto session = [](std::vector<v1::IkSessionRequest> msgs) {
    return [msgs](Stub& s) { return Session(s, msgs); };
  };
  c.push_back(
      {"session: targets before open", session({step_msg(none)}), FP, "the session is not open"});
  c.push_back(
      {"session: open twice", session({open_msg(none), open_msg(none)}), FP, "already open"});
  c.push_back({"session: empty message", session({v1::IkSessionRequest()}), IA,
               "kind: neither open nor targets"});
  c.push_back({"session: open on an unknown id",
               session({open_msg([](auto* o) { o->set_skeleton_id(kUnknownId); })}), NF,
               "is not registered"});
  c.push_back({"session: open without skeleton",
               session({open_msg([](auto* o) { o->clear_skeleton_id(); })}), IA,
               "skeleton_id: empty"});
  c.push_back({"session: open seed of 1 value",
               session({open_msg([](auto* o) { o->add_seed(0.1); })}), IA,
               "open.seed: 1 values, expected nq = 2"});
  c.push_back({"session: open seed NaN", session({open_msg([](auto* o) {
                 o->add_seed(kNan);
                 o->add_seed(0.1);
               })}),
               IA, "open.seed"});
  c.push_back({"session: open timeout negative",
               session({open_msg([](auto* o) { o->mutable_options()->set_timeout_ms(-1); })}), IA,
               "open.options.timeout_ms: -1"});
  c.push_back({"session: open unknown method enum", session({open_msg([](auto* o) {
                 o->mutable_options()->set_method(static_cast<v1::IkMethod>(-7));
               })}),
               IA, "open.options.method: unknown IkMethod value -7"});
  c.push_back({"session: step without target",
               session({open_msg(none), step_msg([](auto* t) { t->clear_targets(); })}), IA,
               "targets.targets: no target"});
  c.push_back({"session: step position NaN",
               session({open_msg(none), step_msg([](auto* t) {
                          t->mutable_targets(0)->mutable_position()->set_y(kNan);
                        })}),
               IA, "targets.targets[0].position: non-finite"});
  c.push_back({"session: step non-unit orientation",
               session({open_msg(none), step_msg([](auto* t) {
                          t->mutable_targets(0)->mutable_orientation()->set_w(2);
                        })}),
               IA, "targets.targets[0].orientation: (2, 0, 0, 0) is not a unit quaternion"});
  c.push_back({"session: step on an unknown frame",
               session({open_msg(none),
                        step_msg([](auto* t) { t->mutable_targets(0)->set_frame("ghost"); })}),
               NF, "unknown frame 'ghost'"});
  c.push_back({"session: reseed of 3 values", session({open_msg(none), step_msg([](auto* t) {
                                                         for (int i = 0; i < 3; ++i)
                                                           t->add_reseed(0);
                                                       })}),
               IA, "targets.reseed: 3 values"});
  c.push_back({"session: reseed +Inf", session({open_msg(none), step_msg([](auto* t) {
                                                  t->add_reseed(kInf);
                                                  t->add_reseed(0);
                                                })}),
               IA, "targets.reseed"});
  return c;
}

// Cases named "... (raw bytes)" are sent through a generic stub: undecodable messages (invalid
// UTF-8 in a proto3 string, bytes that are no protobuf message, a truncated message), which the
// service parses itself so that they get INVALID_ARGUMENT like any other malformed input.
TEST_F(BadInputCatalogue, EveryMalformedRequestGetsItsCodeAndAFieldNamingMessage) {
  std::vector<Case> cases = Catalogue();
  ASSERT_GE(cases.size(), 40u);
  int passed = 0;
  for (const Case& c : cases) {
    const grpc::Status s = c.call(*stub_);
    const bool code_ok = s.error_code() == c.code;
    const bool message_ok = absl::StrContains(s.error_message(), c.substring);
    EXPECT_TRUE(code_ok && message_ok)
        << "case '" << c.name << "': expected code " << c.code << " with '" << c.substring
        << "', got code " << s.error_code() << ": " << s.error_message();
    if (code_ok && message_ok) ++passed;
    ASSERT_TRUE(server_->Alive()) << "server died on case '" << c.name << "'\n" << server_->log();
  }
  std::printf("bad-input catalogue: %zu cases, %d answered as expected\n", cases.size(), passed);
  ExpectStillServing();
}

void BadInputCatalogue::ExpectStillServing() {
  // Still serving, and still answering a correct request correctly.
  auto health = grpc::health::v1::Health::NewStub(channel_);
  for (const char* service : {"", "kinematics.v1.Kinematics"}) {
    grpc::ClientContext ctx;
    ctx.set_deadline(DeadlineIn(absl::Seconds(10)));
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse resp;
    ASSERT_TRUE(health->Check(&ctx, req, &resp).ok());
    EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }
  v1::ForwardKinematicsRequest fk;
  fk.set_skeleton_id(id_);
  fk.add_configurations(0.0);
  fk.add_configurations(0.0);
  fk.add_frames("tip");
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(10)));
  v1::ForwardKinematicsResponse resp;
  ASSERT_TRUE(stub_->ForwardKinematics(&ctx, fk, &resp).ok());
  ASSERT_EQ(resp.poses_size(), 7);
  EXPECT_NEAR(resp.poses(0), 1.0, 1e-12);  // tip at 2 x 0.5 m along x
}

}  // namespace
}  // namespace kin::reliability
