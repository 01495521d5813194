// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/hostile_test.cc
//
// The hostile client (issue 11): inputs built to attack structure and scale rather than single
// values, sent to the real kinematics-server over loopback. One generator per class:
//   1. deep structure (nested XML elements, nested BVH joints, nested JSON at startup);
//   2. declared sizes larger than the data (BVH frames x channels);
//   3. text hygiene (char references to surrogates / NUL / controls, raw control characters,
//      a second <robot>, random code points with the Unicode classification as the oracle);
//   4. error size (10 MB names and ids: the documented code, a bounded message and log);
//   5. uncancellable work (SIGTERM during a registration that ignores everything: the process
//      exits after --grace_period_ms all the same);
//   6. numeric closure (denormal key spacing, huge configuration values, origins and mimic
//      factors whose products overflow: refused; every OK answer finite);
//   7. limits checked while parsing (too many links, too many small elements: refused cheaply,
//      the server's peak memory bounded);
//  10. off-by-ones (--max_frames counts frames, an axis of norm 1e-200 is an axis).
// For each case: the exact code, a message under the server's bound naming the field, and the
// server still SERVING. Prints the case count and the server's peak RSS for docs/reliability.md.

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/reliability/rel_support.h"

namespace kin::reliability {
namespace {

using Stub = v1::Kinematics::Stub;

// Under ThreadSanitizer the client's handling of multi-megabyte strings is slow enough (minutes)
// to hit the per-test timeout, so the sizes shrink there. Every shrunken input is still far past
// the limit it probes (names of 256 bytes, 4 096 raw attribute bytes, 132 096 XML nodes, depth 64
// / 256): the same classes, the same codes; the full sizes run in the Release and ASan suites.
#if defined(__SANITIZE_THREAD__)
constexpr size_t kHugeBytes = size_t{256} << 10;
constexpr int kManyElements = 200000;
constexpr int kDeep = 10000;
#else
constexpr size_t kHugeBytes = size_t{10} << 20;
constexpr int kManyElements = 3000000;
constexpr int kDeep = 100000;
#endif

// Longest message the server promises (server/status_mapping.h: 2048 bytes, plus the "… (N
// bytes in all)" tail).
constexpr size_t kMessageBound = 2048 + 64;

std::shared_ptr<grpc::Channel> Channel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(96 << 20);
  args.SetMaxReceiveMessageSize(96 << 20);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

grpc::Status Register(Stub& stub, const v1::SkeletonSource& source) {
  grpc::ClientContext ctx;
  ctx.set_deadline(DeadlineIn(absl::Seconds(60)));
  v1::RegisterSkeletonRequest req;
  *req.mutable_source() = source;
  v1::RegisterSkeletonResponse resp;
  return stub.RegisterSkeleton(&ctx, req, &resp);
}

v1::SkeletonSource Urdf(const std::string& text) {
  v1::SkeletonSource s;
  s.set_urdf(text);
  return s;
}

v1::SkeletonSource Bvh(const std::string& text) {
  v1::SkeletonSource s;
  s.set_bvh(text);
  return s;
}

v1::SkeletonSource Proto(const v1::Skeleton& skeleton) {
  v1::SkeletonSource s;
  *s.mutable_skeleton() = skeleton;
  return s;
}

// A URDF robot: base, then `body` verbatim inside <robot>.
std::string Robot(const std::string& body, const std::string& name = "r") {
  return absl::StrCat("<?xml version=\"1.0\"?>\n<robot name=\"", name, "\">\n", body,
                      "\n</robot>\n");
}

// A two-link URDF whose second link is named `link_name` (raw attribute text).
std::string UrdfWithLinkName(const std::string& link_name) {
  return Robot(absl::StrCat(
      "<link name=\"base\"/><link name=\"", link_name,
      "\"/>\n"
      "<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"",
      link_name,
      "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
      "</joint>"));
}

// `depth` nested <visual> elements inside the base link.
std::string DeepUrdf(int depth) {
  std::string body = "<link name=\"base\">";
  for (int i = 0; i < depth; ++i) body += "<visual>";
  for (int i = 0; i < depth; ++i) body += "</visual>";
  body += "</link>";
  return Robot(body);
}

// A BVH hierarchy `depth` joints deep, one frame of motion.
std::string DeepBvh(int depth) {
  std::string s = "HIERARCHY\nROOT hips\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n";
  for (int i = 0; i < depth; ++i)
    absl::StrAppend(&s, "JOINT j", i, "\n{\nOFFSET 0 1 0\nCHANNELS 0\n");
  for (int i = 0; i < depth; ++i) s += "}\n";
  s += "}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0\n";
  return s;
}

// A BVH with `joints` joints of 6 channels declaring `frames` frames, followed by `values`
// numbers only.
std::string DeclaredBvh(int joints, long frames, int values) {
  std::string s =
      "HIERARCHY\nROOT hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition "
      "Zposition Zrotation Xrotation Yrotation\n";
  for (int i = 1; i < joints; ++i) {
    absl::StrAppend(&s, "JOINT j", i,
                    "\n{\nOFFSET 0 1 0\nCHANNELS 6 Xposition Yposition "
                    "Zposition Zrotation Xrotation Yrotation\n}\n");
  }
  absl::StrAppend(&s, "}\nMOTION\nFrames: ", frames, "\nFrame Time: 0.01\n");
  for (int i = 0; i < values; ++i) s += "0 ";
  return s + "\n";
}

// A BVH with one joint named `name` (raw).
std::string BvhWithJointName(const std::string& name) {
  return absl::StrCat("HIERARCHY\nROOT hips\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\nJOINT ", name,
                      "\n{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n"
                      "}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0\n");
}

// The hex character reference of `code_point`.
std::string CharRef(uint32_t code_point) { return absl::StrCat("&#x", absl::Hex(code_point), ";"); }

// Whether a code point may appear in a name: a Unicode scalar value (not a surrogate, at most
// U+10FFFF) that is not a control character (C0, DEL, C1). The oracle of the random-name case,
// from the Unicode definitions, independent of the server's decoder.
bool NameCodePointOk(uint32_t c) {
  if (c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return false;
  if (c < 0x20 || (c >= 0x7F && c <= 0x9F)) return false;
  return true;
}

// A skeleton frame chain `n` long whose frames are `offset` apart along x.
v1::Skeleton OffsetChain(int n, double offset) {
  v1::Skeleton sk = ChainSkeleton(n, 0.1, "offsets");
  for (int i = 1; i < sk.frames_size(); ++i)
    sk.mutable_frames(i)->mutable_position()->set_x(offset);
  return sk;
}

struct Case {
  std::string name;
  std::function<grpc::Status(Stub&)> run;
  grpc::StatusCode code;
  std::string substring;  // in the message (empty: any)
};

bool Serving(const std::string& address) {
  auto health = grpc::health::v1::Health::NewStub(Channel(address));
  for (int attempt = 0; attempt < 20; ++attempt) {
    grpc::ClientContext ctx;
    ctx.set_deadline(DeadlineIn(absl::Seconds(5)));
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    if (health->Check(&ctx, req, &resp).ok() &&
        resp.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
      return true;
    }
    absl::SleepFor(absl::Milliseconds(100));
  }
  return false;
}

class Hostile : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new ServerProcess(WithFlags({"--max_message_mb=64", "--threads=2"}));
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(server_->ok()) << "kinematics-server did not start";
    stub_ = v1::Kinematics::NewStub(Channel(server_->address()));
  }
  static ServerProcess* server_;
  std::unique_ptr<Stub> stub_;
};
ServerProcess* Hostile::server_ = nullptr;

std::vector<Case> Catalogue() {
  const auto IA = grpc::StatusCode::INVALID_ARGUMENT;
  const auto NF = grpc::StatusCode::NOT_FOUND;
  const auto OK = grpc::StatusCode::OK;
  std::vector<Case> c;
  auto reg = [](v1::SkeletonSource source) {
    return [source](Stub& s) { return Register(s, source); };
  };
  // 1. Deep structure.
  for (int depth : {65, 1000, kDeep}) {
    c.push_back({absl::StrCat("urdf: ", depth, " nested elements"), reg(Urdf(DeepUrdf(depth))), IA,
                 "urdf"});
  }
  c.push_back({"urdf: 30 nested elements (allowed)", reg(Urdf(DeepUrdf(30))), OK, ""});
  for (int depth : {257, kDeep}) {
    c.push_back(
        {absl::StrCat("bvh: ", depth, " nested joints"), reg(Bvh(DeepBvh(depth))), IA, "bvh"});
  }
  // 2. Declared sizes.
  c.push_back({"bvh: 1e6 frames x 600 channels declared, 10 values sent",
               reg(Bvh(DeclaredBvh(100, 1000000, 10))), IA, "bvh"});
  c.push_back({"bvh: 2^31 frames declared", reg(Bvh(DeclaredBvh(1, 2147483648L, 6))), IA, "bvh"});
  // 3. Text hygiene.
  for (const char* ref : {"&#xD800;", "&#xDFFF;", "&#0;", "&#x1;", "&#x7F;", "&#x85;", "&#x110000;",
                          "&#xFFFFFFFF;"}) {
    c.push_back({absl::StrCat("urdf: link name with ", ref),
                 reg(Urdf(UrdfWithLinkName(absl::StrCat("a", ref, "b")))), IA, "urdf"});
  }
  c.push_back({"urdf: raw control character in a name",
               reg(Urdf(UrdfWithLinkName(std::string("a\x01"
                                                     "b")))),
               IA, "urdf"});
  c.push_back({"urdf: NUL byte inside the document",
               reg(Urdf(UrdfWithLinkName("ab") + std::string(1, '\0') + "<robot name=\"x\"/>")), IA,
               "urdf"});
  c.push_back({"urdf: a second <robot>",
               reg(Urdf(UrdfWithLinkName("l1") + Robot("<link name=\"other\"/>", "second"))), IA,
               "urdf"});
  c.push_back({"urdf: U+00E9 and U+1F600 in a name (allowed)",
               reg(Urdf(UrdfWithLinkName("caf\xC3\xA9-\xF0\x9F\x98\x80"))), OK, ""});
  c.push_back({"bvh: control character in a joint name",
               reg(Bvh(BvhWithJointName(std::string("arm\x02")))), IA, "bvh"});
  {
    v1::Skeleton sk = ChainSkeleton(2);
    sk.mutable_frames(1)->set_name(std::string("link\x1b[31m", 9));
    sk.mutable_frames(2)->set_parent(sk.frames(1).name());
    c.push_back(
        {"skeleton: escape sequence in a frame name", reg(Proto(sk)), IA, "frames[1].name"});
  }
  // 4. Error size.
  const std::string huge(kHugeBytes, 'n');
  const std::string huge_count = absl::StrCat("(", kHugeBytes, " bytes)");
  {
    v1::Skeleton sk = ChainSkeleton(2);
    sk.mutable_frames(1)->set_name(huge);
    sk.mutable_frames(2)->set_parent(huge);
    c.push_back({"skeleton: huge frame name", reg(Proto(sk)), IA, "frames[1].name"});
  }
  c.push_back({"urdf: huge link name", reg(Urdf(UrdfWithLinkName(huge))), IA, "urdf"});
  c.push_back({"fk: huge skeleton_id",
               [huge](Stub& s) {
                 grpc::ClientContext ctx;
                 ctx.set_deadline(DeadlineIn(absl::Seconds(30)));
                 v1::ForwardKinematicsRequest req;
                 req.set_skeleton_id(huge);
                 v1::ForwardKinematicsResponse resp;
                 return s.ForwardKinematics(&ctx, req, &resp);
               },
               NF, huge_count});
  c.push_back({"fk: huge frame name",
               [huge](Stub& s) {
                 grpc::ClientContext ctx;
                 ctx.set_deadline(DeadlineIn(absl::Seconds(30)));
                 v1::ForwardKinematicsRequest req;
                 *req.mutable_inline_skeleton()->mutable_skeleton() = ChainSkeleton(2);
                 req.add_configurations(0);
                 req.add_configurations(0);
                 req.add_frames(huge);
                 v1::ForwardKinematicsResponse resp;
                 return s.ForwardKinematics(&ctx, req, &resp);
               },
               NF, huge_count});
  // 6. Numeric closure.
  c.push_back({"interpolate: cubic keys a denormal apart",
               [](Stub& s) {
                 grpc::ClientContext ctx;
                 ctx.set_deadline(DeadlineIn(absl::Seconds(30)));
                 v1::InterpolateRequest req;
                 *req.mutable_inline_skeleton()->mutable_skeleton() = ChainSkeleton(2);
                 req.set_scalar(v1::SCALAR_INTERPOLATION_CUBIC);
                 for (double t : {0.0, 5e-324, 1.0}) {
                   v1::Keyframe* k = req.add_keyframes();
                   k->set_time(t);
                   k->add_configuration(t);
                   k->add_configuration(-t);
                 }
                 req.set_rate_hz(10);
                 v1::InterpolateResponse resp;
                 return s.Interpolate(&ctx, req, &resp);
               },
               IA, "keyframes[1].time"});
  c.push_back({"fk: configuration value 1e300",
               [](Stub& s) {
                 grpc::ClientContext ctx;
                 ctx.set_deadline(DeadlineIn(absl::Seconds(30)));
                 v1::ForwardKinematicsRequest req;
                 *req.mutable_inline_skeleton()->mutable_skeleton() = ChainSkeleton(2);
                 req.add_configurations(1e300);
                 req.add_configurations(0);
                 v1::ForwardKinematicsResponse resp;
                 return s.ForwardKinematics(&ctx, req, &resp);
               },
               IA, "configuration"});
  c.push_back({"skeleton: 100 origins of 1e306 chained", reg(Proto(OffsetChain(100, 1e306))), IA,
               "position"});
  {
    v1::Skeleton sk = ChainSkeleton(2);
    v1::Frame* f = sk.mutable_frames(2);
    f->set_type(v1::JOINT_TYPE_PRISMATIC);
    f->mutable_mimic()->set_leader("joint1");
    f->mutable_mimic()->set_multiplier(1e300);
    c.push_back({"skeleton: mimic multiplier 1e300", reg(Proto(sk)), IA, "mimic"});
  }
  // 7. Limits while parsing.
  {
    std::string body = "<link name=\"base\"/>";
    for (int i = 0; i < 5000; ++i) {
      absl::StrAppend(&body, "<link name=\"l", i, "\"/><joint name=\"j", i,
                      "\" type=\"fixed\"><parent link=\"base\"/><child link=\"l", i,
                      "\"/></joint>\n");
    }
    c.push_back({"urdf: 5001 links (> --max_frames 4096)", reg(Urdf(Robot(body))), IA, "urdf"});
  }
  {
    std::string body = "<link name=\"base\"/>";
    body.reserve(4 * static_cast<size_t>(kManyElements) + 64);
    for (int i = 0; i < kManyElements; ++i) body += "<a/>";
    c.push_back({absl::StrCat("urdf: ", kManyElements, " small elements"), reg(Urdf(Robot(body))),
                 IA, "urdf"});
  }
  // 10. Off-by-ones.
  {
    v1::Skeleton sk = ChainSkeleton(2);
    sk.mutable_frames(1)->mutable_axis()->set_z(1e-200);
    c.push_back({"skeleton: axis of norm 1e-200 (an axis)", reg(Proto(sk)), OK, ""});
  }
  c.push_back({"urdf: simple DOCTYPE",
               reg(Urdf(absl::StrCat("<?xml version=\"1.0\"?>\n<!DOCTYPE robot>\n",
                                     "<robot name=\"d\"><link name=\"base\"/></robot>\n"))),
               OK, ""});
  c.push_back({"urdf: DOCTYPE with entities",
               reg(Urdf(absl::StrCat("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [ <!ENTITY a "
                                     "\"aaaaaaaaaa\"> ]>\n",
                                     "<robot name=\"d\"><link name=\"&a;\"/></robot>\n"))),
               IA, "DOCTYPE"});
  return c;
}

TEST_F(Hostile, EveryClassGetsItsCodeABoundedMessageAndTheServerKeepsServing) {
  const long rss_start = server_->VmHwmKb();
  int passed = 0;
  const std::vector<Case> cases = Catalogue();
  for (const Case& k : cases) {
    const grpc::Status s = k.run(*stub_);
    const bool code_ok = s.error_code() == k.code;
    const bool bounded = s.error_message().size() <= kMessageBound;
    const bool named = k.substring.empty() || absl::StrContains(s.error_message(), k.substring);
    EXPECT_TRUE(code_ok && bounded && named)
        << "case '" << k.name << "': expected code " << k.code << " with '" << k.substring
        << "', got code " << s.error_code() << " (" << s.error_message().size()
        << " bytes): " << s.error_message().substr(0, 600);
    const bool serving = Serving(server_->address());
    EXPECT_TRUE(serving) << "not SERVING after case '" << k.name << "'";
    passed += code_ok && bounded && named && serving;
    std::printf("hostile: %-55s code %d, %zu-byte message, server peak RSS %ld KiB\n",
                k.name.c_str(), s.error_code(), s.error_message().size(), server_->VmHwmKb());
  }
  std::printf(
      "hostile catalogue: %zu cases, %d answered as expected; server peak RSS %ld -> %ld "
      "KiB\n",
      cases.size(), passed, rss_start, server_->VmHwmKb());
  EXPECT_TRUE(server_->Alive());
  // Log lines are bounded too (the messages above echoed the huge names).
  size_t longest = 0;
  for (absl::string_view line : absl::StrSplit(server_->log(), '\n')) {
    longest = std::max(longest, line.size());
  }
  EXPECT_LT(longest, 4096u);
  // Peak memory: the largest input is 12 MB; the server must not have blown up on any of them.
  EXPECT_LT(server_->VmHwmKb(), 512L * 1024) << "peak RSS " << server_->VmHwmKb() << " KiB";
}

// Random code points as URDF character references, 200 names (fixed seed): each is refused
// exactly when it holds a code point that is not a Unicode scalar value or is a control.
TEST_F(Hostile, RandomCodePointsInNamesAreRefusedExactlyWhenInvalid) {
  std::mt19937 rng(20261216);
  std::uniform_int_distribution<uint32_t> any(0, 0x10FFFF + 0x100);
  std::uniform_int_distribution<uint32_t> low(0, 0x200);
  std::uniform_int_distribution<uint32_t> near_surrogates(0xD700, 0xE100);
  int refused = 0, accepted = 0;
  for (int n = 0; n < 200; ++n) {
    std::string name = absl::StrCat("n", n, "_");
    bool valid = true;
    for (int k = 0; k < 3; ++k) {
      const uint32_t c = n % 3 == 0 ? any(rng) : n % 3 == 1 ? low(rng) : near_surrogates(rng);
      // Markup characters would change the document, not the name: skip them.
      if (c == '<' || c == '&' || c == '"' || c == '>' || c == '\'') continue;
      name += CharRef(c);
      valid = valid && NameCodePointOk(c);
    }
    const grpc::Status s = Register(*stub_, Urdf(UrdfWithLinkName(name)));
    if (valid) {
      EXPECT_TRUE(s.ok()) << name << ": " << s.error_message();
      ++accepted;
    } else {
      EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
      EXPECT_LE(s.error_message().size(), kMessageBound);
      ++refused;
    }
  }
  std::printf("random code points: %d names accepted, %d refused\n", accepted, refused);
  EXPECT_GT(accepted, 20);
  EXPECT_GT(refused, 20);
  EXPECT_TRUE(Serving(server_->address()));
}

// Every OK answer is finite: FK and Jacobians of random in-range configurations of skeletons
// with large but accepted placements (1e6 per frame, 50 frames) and prismatic joints.
TEST_F(Hostile, OkAnswersHoldOnlyFiniteNumbers) {
  v1::Skeleton sk = OffsetChain(50, 1e6);
  for (int i = 1; i < sk.frames_size() - 1; i += 2)
    sk.mutable_frames(i)->set_type(v1::JOINT_TYPE_PRISMATIC);
  const std::string id = RegisterOrEmpty(*stub_, sk);
  ASSERT_FALSE(id.empty());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> value(-1e9, 1e9);
  for (int trial = 0; trial < 20; ++trial) {
    grpc::ClientContext ctx;
    ctx.set_deadline(DeadlineIn(absl::Seconds(30)));
    v1::ForwardKinematicsRequest req;
    req.set_skeleton_id(id);
    for (int i = 0; i < 50; ++i) req.add_configurations(value(rng));
    v1::ForwardKinematicsResponse resp;
    ASSERT_TRUE(stub_->ForwardKinematics(&ctx, req, &resp).ok());
    for (double v : resp.poses()) ASSERT_TRUE(std::isfinite(v));
    grpc::ClientContext jctx;
    jctx.set_deadline(DeadlineIn(absl::Seconds(30)));
    v1::ComputeJacobianRequest jreq;
    jreq.set_skeleton_id(id);
    jreq.set_frame("tip");
    *jreq.mutable_configuration() = req.configurations();
    v1::ComputeJacobianResponse jresp;
    ASSERT_TRUE(stub_->ComputeJacobian(&jctx, jreq, &jresp).ok());
    for (double v : jresp.jacobian()) ASSERT_TRUE(std::isfinite(v));
  }
}

// --max_frames counts frames: exactly the limit is accepted, one more refused.
TEST(HostileLimits, MaxFramesCountsFrames) {
  ServerProcess server(WithFlags({"--max_frames=10", "--log_errors=false"}));
  ASSERT_TRUE(server.ok());
  auto stub = v1::Kinematics::NewStub(Channel(server.address()));
  EXPECT_TRUE(Register(*stub, Proto(ChainSkeleton(8))).ok());  // base + 8 links + tip
  const grpc::Status s = Register(*stub, Proto(ChainSkeleton(9)));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(absl::StrContains(s.error_message(),
                                "11 frames, more than the server's limit "
                                "--max_frames = 10"))
      << s.error_message();
}

// A JSON skeleton file nested 100000 deep given to --skeleton: the server refuses to start
// with an error line, it does not crash.
TEST(HostileStartup, DeeplyNestedJsonSkeletonFileIsAnError) {
  TempDir dir;
  std::string json = "{\"frames\": ";
  for (int i = 0; i < 100000; ++i) json += "[";
  for (int i = 0; i < 100000; ++i) json += "]";
  json += "}";
  ASSERT_TRUE(WriteFile(dir.File("deep.json"), json));
  ServerOptions options = WithFlags({"--skeleton=" + dir.File("deep.json")});
  options.start_timeout = absl::Seconds(20);
  ServerProcess server(options);
  EXPECT_FALSE(server.ok());
  const int status = server.Wait();
  EXPECT_EQ(status, 1) << server.log();  // an exit status, not -signal
  EXPECT_TRUE(absl::StrContains(server.log(), "error: preloading")) << server.log();
}

// SIGTERM while a registration ignores deadlines, cancellation and shutdown (fault injection):
// the process exits once --grace_period_ms is over, long before the stalled work would end.
TEST(HostileStop, SigtermEndsTheProcessAfterTheGracePeriodWhateverRuns) {
  ServerProcess server(WithFlags({"--grace_period_ms=500", "--testing_stall_register_ms=120000"}));
  ASSERT_TRUE(server.ok());
  std::thread caller([&] {
    auto stub = v1::Kinematics::NewStub(Channel(server.address()));
    (void)Register(*stub, Proto(ChainSkeleton(3)));  // cut off by the exit
  });
  // Wait until the registration is running (its worker is stalled), then stop.
  absl::SleepFor(absl::Milliseconds(300));
  server.Signal(SIGTERM);
  // The stall is 120 s: exiting within this timeout is the hard stop at work.
  const int status = server.Wait(absl::Seconds(60));
  caller.join();
  EXPECT_EQ(status, 0) << server.log();
  EXPECT_TRUE(absl::StrContains(server.log(), "still not stopped: exiting now")) << server.log();
}

}  // namespace
}  // namespace kin::reliability
