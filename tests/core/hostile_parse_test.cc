// SPDX-License-Identifier: Apache-2.0
// Hostile structure and scale, class by class (issue 11): structure-aware generators for deep
// nesting, declared-vs-actual counts, names made of random UTF-8 / character references / NUL
// / controls, huge names, overflow-prone numbers and many small elements, fed to every source
// of skeletons (URDF text, BVH text, Skeleton structs as the proto gives them). Each refusal
// must be kInvalidArgument with a short, valid-UTF-8 message; each OK result must have clean
// names, equal to what the input spelled (never silently changed), and finite FK / Jacobians
// for random and extreme in-limit configurations. Seeds are fixed; nothing is timed.

#include <pthread.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "kinematics/bvh.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/jacobian.h"
#include "kinematics/model.h"
#include "kinematics/skeleton.h"
#include "kinematics/text.h"
#include "kinematics/urdf.h"
#include "tests/core/test_support.h"

namespace kin {
namespace {

constexpr size_t kMaxMessageBytes = 400;

// An independent reading of RFC 3629 (table 3-7 of Unicode), to judge the library's output:
// true when `s` is valid UTF-8 and (unless `allow_controls`) holds no C0, DEL or C1 control.
bool CleanText(const std::string& s, bool allow_controls = false) {
  size_t i = 0;
  auto in = [&](size_t k, int lo, int hi) {
    return i + k < s.size() && static_cast<uint8_t>(s[i + k]) >= lo &&
           static_cast<uint8_t>(s[i + k]) <= hi;
  };
  while (i < s.size()) {
    const int b = static_cast<uint8_t>(s[i]);
    if (!allow_controls && (b < 0x20 || b == 0x7F)) return false;
    if (b < 0x80) {
      i += 1;
      continue;
    }
    if (!allow_controls && b == 0xC2 && in(1, 0x80, 0x9F)) return false;  // C1
    if (b >= 0xC2 && b <= 0xDF && in(1, 0x80, 0xBF)) {
      i += 2;
      continue;
    }
    if (b == 0xE0 && in(1, 0xA0, 0xBF) && in(2, 0x80, 0xBF)) {
      i += 3;
      continue;
    }
    if (((b >= 0xE1 && b <= 0xEC) || b == 0xEE || b == 0xEF) && in(1, 0x80, 0xBF) &&
        in(2, 0x80, 0xBF)) {
      i += 3;
      continue;
    }
    if (b == 0xED && in(1, 0x80, 0x9F) && in(2, 0x80, 0xBF)) {
      i += 3;
      continue;
    }
    if (b == 0xF0 && in(1, 0x90, 0xBF) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF)) {
      i += 4;
      continue;
    }
    if (b >= 0xF1 && b <= 0xF3 && in(1, 0x80, 0xBF) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF)) {
      i += 4;
      continue;
    }
    if (b == 0xF4 && in(1, 0x80, 0x8F) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF)) {
      i += 4;
      continue;
    }
    return false;
  }
  return true;
}

// Bounded printable messages: Echo's output may hold "\xNN" escapes but no raw controls other
// than none at all.
::testing::AssertionResult RefusedCleanly(const absl::Status& status,
                                          std::initializer_list<std::string> substrings = {}) {
  ::testing::AssertionResult r =
      ::kin::testing::HasCodeAndMessage(status, absl::StatusCode::kInvalidArgument, substrings);
  if (!r) return r;
  const std::string message(status.message());
  if (message.size() > kMaxMessageBytes) {
    return ::testing::AssertionFailure()
           << "message of " << message.size() << " bytes: " << message.substr(0, 200);
  }
  if (!CleanText(message)) {
    return ::testing::AssertionFailure() << "message is not clean UTF-8: " << Echo(message, 400);
  }
  return ::testing::AssertionSuccess();
}

// Runs `body` on a thread with a `stack_bytes` stack (the server's pool threads may have less
// than the 8 MiB of the main thread).
void RunWithStack(size_t stack_bytes, const std::function<void()>& body) {
  pthread_attr_t attr;
  ASSERT_EQ(pthread_attr_init(&attr), 0);
  ASSERT_EQ(pthread_attr_setstacksize(&attr, stack_bytes), 0);
  pthread_t thread;
  auto trampoline = [](void* arg) -> void* {
    (*static_cast<const std::function<void()>*>(arg))();
    return nullptr;
  };
  ASSERT_EQ(pthread_create(&thread, &attr, trampoline, const_cast<std::function<void()>*>(&body)),
            0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
}

// The numeric-closure oracle: compile, then FK and the Jacobian of every frame's origin are
// finite for random configurations and for the extreme corners of the limits.
::testing::AssertionResult CompilesToFiniteFk(const Skeleton& skeleton, uint64_t seed = 1) {
  absl::StatusOr<std::shared_ptr<const Model>> compiled = CompileSkeleton(skeleton);
  if (!compiled.ok()) {
    // A refusal is fine if it is clean.
    return RefusedCleanly(compiled.status());
  }
  const Model& m = **compiled;
  for (const std::string& name : m.frame_names) {
    if (!CleanText(name)) return ::testing::AssertionFailure() << "frame name " << Echo(name);
  }
  for (const std::string& name : m.joint_names) {
    if (!CleanText(name)) return ::testing::AssertionFailure() << "joint name " << Echo(name);
  }
  if (!CleanText(m.skeleton.name)) return ::testing::AssertionFailure() << "skeleton name";
  Workspace ws(m);
  Rng rng(seed);
  std::vector<Eigen::VectorXd> qs = {NeutralConfiguration(m), RandomConfiguration(m, rng),
                                     RandomConfiguration(m, rng)};
  for (int corner = 0; corner < 2; ++corner) {  // every bounded scalar at one end
    Eigen::VectorXd q = NeutralConfiguration(m);
    for (int f : m.actuated_frames) {
      const JointType t = m.joint_type[f];
      if (t != JointType::kRevolute && t != JointType::kPrismatic) continue;
      const double bound = corner == 0 ? m.lower[m.idx_v[f]] : m.upper[m.idx_v[f]];
      if (std::isfinite(bound)) q[m.idx_q[f]] = bound;
    }
    qs.push_back(q);
  }
  Eigen::MatrixXd jacobian(6, m.nv);
  for (const Eigen::VectorXd& q : qs) {
    if (absl::Status s = ForwardKinematics(m, ws, q); !s.ok()) {
      return ::testing::AssertionFailure() << "FK refused an in-limit configuration: " << s;
    }
    for (int f = 0; f < m.num_frames(); ++f) {
      if (!ws.world_T_frame[f].translation.allFinite() ||
          !ws.world_T_frame[f].rotation.allFinite()) {
        return ::testing::AssertionFailure()
               << "FK of frame " << Echo(m.frame_names[f]) << " is not finite";
      }
    }
    const FrameIndex last(m.num_frames() - 1);
    if (absl::Status s =
            ComputeJacobian(m, ws, q, last, Eigen::Vector3d::Zero(), kRootFrame, jacobian);
        !s.ok() || !jacobian.allFinite()) {
      return ::testing::AssertionFailure() << "Jacobian not finite / refused: " << s;
    }
  }
  return ::testing::AssertionSuccess();
}

// ---------------------------------------------------------------------------------------------
// Generators.

// A URDF robot: a chain of `links` links joined by revolute joints, with `extra` inserted into
// the first link element.
std::string UrdfChain(int links, const std::string& extra = "",
                      const std::string& origin = "0 0 0.1") {
  std::string s = "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n";
  for (int i = 0; i < links; ++i) {
    absl::StrAppend(&s, "<link name=\"l", i, "\">", i == 0 ? extra : "", "</link>\n");
    if (i > 0) {
      absl::StrAppend(&s, "<joint name=\"j", i, "\" type=\"revolute\"><parent link=\"l", i - 1,
                      "\"/><child link=\"l", i, "\"/><origin xyz=\"", origin,
                      "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" "
                      "velocity=\"1\"/></joint>\n");
    }
  }
  return s + "</robot>\n";
}

std::string Nested(int depth, const std::string& open = "<x>", const std::string& close = "</x>") {
  std::string s;
  s.reserve(depth * (open.size() + close.size()));
  for (int i = 0; i < depth; ++i) s += open;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

// A name piece of one class; `bad` tells whether a name holding it must be refused.
struct Piece {
  std::string raw;  // bytes as they reach the skeleton
  std::string xml;  // how a URDF attribute spells it ("" when it cannot be spelled)
  bool bad;
};

Piece RandomPiece(std::mt19937_64& rng) {
  const auto cp_utf8 = [](uint32_t c) {
    std::string out;
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
    return out;
  };
  const auto ref = [](uint32_t c) { return absl::StrFormat("&#x%X;", c); };
  // Three pieces in four are clean, so that enough names pass to check them.
  const uint64_t roll =
      rng() % 4 == 0 ? 3 + rng() % 11 : std::array<uint64_t, 5>{0, 1, 2, 14, 15}[rng() % 5];
  switch (roll) {
    case 0: return {"a", "a", false};
    case 1: return {"_9", "_9", false};
    case 2: {  // a valid multibyte character, raw or as a reference
      const uint32_t cps[] = {0xE9, 0x141, 0x100, 0x3B1, 0x4E2D, 0xFFFD, 0x1F600, 0x10FFFD};
      const uint32_t c = cps[rng() % 8];
      return {cp_utf8(c), rng() % 2 ? cp_utf8(c) : ref(c), false};
    }
    case 3: return {"\xC0\x80", "", true};                    // overlong NUL
    case 4: return {"\xE0\x80\xAF", "", true};                // overlong '/'
    case 5: return {"\xED\xA0\x80", "&#xD800;", true};        // surrogate
    case 6: return {"\xF4\x90\x80\x80", "&#x110000;", true};  // above U+10FFFF
    case 7: return {"\xE2\x82", "", true};                    // truncated
    case 8: return {"\x80", "", true};                        // lone continuation
    case 9: return {std::string(1, '\0'), "&#0;", true};
    case 10: return {"\x01", "&#x1;", true};
    case 11: return {"\t", "&#9;", true};          // an XML character, but a control
    case 12: return {"\x7F", "&#x7F;", true};      // DEL
    case 13: return {"\xC2\x85", "&#x85;", true};  // C1 (NEL)
    case 14: return {"&", "&amp;", false};
    default: return {"<", "&lt;", false};
  }
}

struct GeneratedName {
  std::string raw;
  std::string xml;
  bool bad = false;
};

GeneratedName RandomName(std::mt19937_64& rng) {
  GeneratedName name;
  name.raw = name.xml = "n";
  const int pieces = 1 + static_cast<int>(rng() % 4);
  for (int k = 0; k < pieces; ++k) {
    Piece p = RandomPiece(rng);
    name.raw += p.raw;
    name.xml += p.xml.empty() ? p.raw : p.xml;  // raw bytes must be refused by the scan
  }
  // Pieces can combine ("\xE2\x82" then "\x80" is U+2080): judge the whole with the
  // independent validator. References decode to exactly the raw bytes.
  name.bad = !CleanText(name.raw);
  return name;
}

// A small valid skeleton for the struct source: world -> a (revolute) -> b (prismatic) -> c
// (revolute mimic of a).
Skeleton SmallSkeleton() {
  Skeleton s;
  s.name = "small";
  FrameSpec world;
  world.name = "world";
  s.frames.push_back(world);
  FrameSpec a;
  a.name = "a";
  a.parent = "world";
  a.type = JointType::kRevolute;
  a.lower = {-1};
  a.upper = {1};
  a.position = {0, 0, 0.5};
  s.frames.push_back(a);
  FrameSpec b;
  b.name = "b";
  b.parent = "a";
  b.type = JointType::kPrismatic;
  b.axis = {1, 0, 0};
  b.lower = {0};
  b.upper = {0.5};
  s.frames.push_back(b);
  FrameSpec c;
  c.name = "c";
  c.parent = "b";
  c.type = JointType::kRevolute;
  c.mimic = Mimic{"a", 2.0, 0.1};
  s.frames.push_back(c);
  return s;
}

Skeleton Chain(int joints, const Eigen::Vector3d& step = {0, 0, 0.01}) {
  Skeleton s;
  s.name = "chain";
  FrameSpec world;
  world.name = "f0";
  s.frames.push_back(world);
  for (int i = 1; i <= joints; ++i) {
    FrameSpec f;
    f.name = absl::StrCat("f", i);
    f.parent = absl::StrCat("f", i - 1);
    f.type = i % 3 == 0 ? JointType::kPrismatic : JointType::kRevolute;
    f.axis = i % 2 ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(1, 1e-3, 0);
    f.position = step;
    if (f.type == JointType::kPrismatic) {
      f.lower = {-0.01};
      f.upper = {0.01};
    }
    s.frames.push_back(f);
  }
  return s;
}

std::string BvhHeader(const std::string& joint, int depth, int channels_per_joint = 3) {
  std::string s = "HIERARCHY\nROOT " + joint + "\n{\n OFFSET 0 0 0\n";
  const std::string channels = channels_per_joint == 3
                                   ? " CHANNELS 3 Zrotation Yrotation Xrotation\n"
                                   : absl::StrCat(" CHANNELS ", channels_per_joint,
                                                  channels_per_joint > 0 ? " Xposition" : "", "\n");
  s += channels;
  for (int i = 0; i < depth; ++i) {
    absl::StrAppend(&s, "JOINT j", i, "\n{\n OFFSET 0 1 0\n", channels);
  }
  s += " End Site\n {\n  OFFSET 0 1 0\n }\n";
  for (int i = 0; i < depth; ++i) s += "}\n";
  return s + "}\n";
}

// ---------------------------------------------------------------------------------------------
// Text helpers.

TEST(TextTest, CheckNameRefusesEachClassNamingTheFieldAndByte) {
  KIN_ASSERT_OK(CheckName("abc", "f"));
  KIN_ASSERT_OK(CheckName("", "f"));
  KIN_ASSERT_OK(CheckName("j\xC3\xA9\xF0\x9F\x98\x80", "f"));
  EXPECT_TRUE(RefusedCleanly(CheckName("ab\xC3", "frames[3].name"),
                             {"frames[3].name: byte 2 is not valid UTF-8", "'ab\\xC3'"}));
  EXPECT_TRUE(RefusedCleanly(CheckName("a\xC0\x80", "f"), {"byte 1", "UTF-8"}));     // overlong
  EXPECT_TRUE(RefusedCleanly(CheckName("\xED\xA0\x80", "f"), {"byte 0", "UTF-8"}));  // surrogate
  EXPECT_TRUE(RefusedCleanly(CheckName("\xF4\x90\x80\x80", "f"), {"UTF-8"}));        // > 10FFFF
  EXPECT_TRUE(RefusedCleanly(CheckName(std::string("a\0b", 3), "f"), {"byte 1", "U+0000"}));
  EXPECT_TRUE(RefusedCleanly(CheckName("a\x7F", "f"), {"U+007F"}));
  EXPECT_TRUE(RefusedCleanly(CheckName("a\xC2\x9F", "f"), {"U+009F"}));
  EXPECT_TRUE(RefusedCleanly(CheckName(std::string(257, 'a'), "f"), {"257 bytes", "256"}));
  KIN_ASSERT_OK(CheckName(std::string(256, 'a'), "f"));
}

TEST(TextTest, EchoIsBoundedPrintableAndCutsOnCharacterBoundaries) {
  EXPECT_EQ(Echo("abc"), "'abc'");
  EXPECT_EQ(Echo(std::string("a\0\xFF", 3)), "'a\\x00\\xFF'");
  const std::string huge(10485760, 'a');
  const std::string e = Echo(huge);
  EXPECT_EQ(e, "'" + std::string(64, 'a') + "\xE2\x80\xA6' (10485760 bytes)");
  // 63 ASCII bytes then a 2-byte character straddling the cut: the character is not split.
  const std::string straddle = std::string(63, 'a') + "\xC3\xA9" + "zzz";
  EXPECT_EQ(Echo(straddle), "'" + std::string(63, 'a') + "\xE2\x80\xA6' (68 bytes)");
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    std::string s(rng() % 300, '\0');
    for (char& c : s) c = static_cast<char>(rng());
    const std::string echoed = Echo(s);
    EXPECT_TRUE(CleanText(echoed)) << echoed;
    EXPECT_LE(echoed.size(), 4 * kEchoBytes + 32);
    EXPECT_EQ(IsValidUtf8(s), CleanText(s, /*allow_controls=*/true)) << Echo(s);
  }
}

TEST(TextTest, FormatDoubleRoundTrips) {
  EXPECT_EQ(FormatDouble(10000.0001), "10000.0001");
  EXPECT_EQ(FormatDouble(1e300), "1e+300");
  EXPECT_EQ(FormatDouble(0.5), "0.5");
  EXPECT_EQ(FormatDouble(-std::numeric_limits<double>::infinity()), "-inf");
  std::mt19937_64 rng(3);
  for (int i = 0; i < 1000; ++i) {
    const uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    EXPECT_EQ(std::strtod(FormatDouble(v).c_str(), nullptr), v);
  }
}

// ---------------------------------------------------------------------------------------------
// Class 1: deep structure.

TEST(DeepStructureTest, UrdfNestingBeyondTheLimitIsRefusedWithoutParsing) {
  for (int depth : {65, 1000, 100000}) {
    const std::string doc = UrdfChain(2, Nested(depth));
    EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(doc).status(), {"nested deeper than 64"})) << depth;
  }
  // <robot> (1) and <link> (2) and 62 more: exactly the limit, parsed.
  absl::StatusOr<Skeleton> at_limit = SkeletonFromUrdf(UrdfChain(2, Nested(62)));
  ASSERT_TRUE(at_limit.ok()) << at_limit.status();
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(UrdfChain(2, Nested(63))).status(),
                             {"line 3", "nested deeper than 64"}));
  // Nesting spelled inside comments, CDATA and attribute values is not nesting.
  const std::string hidden = "<!--" + Nested(1000) + "--><![CDATA[" + Nested(1000, "<y>", "") +
                             "]]><note text=\"" + Nested(100, "&lt;z>", "") + "\"/>";
  absl::StatusOr<Skeleton> fine = SkeletonFromUrdf(UrdfChain(3, hidden));
  ASSERT_TRUE(fine.ok()) << fine.status();
  EXPECT_TRUE(CompilesToFiniteFk(*fine));
  // The options bound it.
  UrdfOptions options;
  options.max_depth = 3;
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(UrdfChain(2, "<a><b/></a>"), options).status(),
                             {"nested deeper than 3"}));
}

TEST(DeepStructureTest, DeepNestingIsRefusedOnASmallStackToo) {
  RunWithStack(256 << 10, [] {
    EXPECT_TRUE(
        RefusedCleanly(SkeletonFromUrdf(UrdfChain(2, Nested(100000))).status(), {"nested deeper"}));
    EXPECT_TRUE(RefusedCleanly(ParseBvh(BvhHeader("root", 100000) + "MOTION\n").status(),
                               {"deeper than 256"}));
  });
}

TEST(DeepStructureTest, BvhHierarchyOf256IsParsedOnA256KiBStackAnd257IsRefused) {
  RunWithStack(256 << 10, [] {
    const std::string motion = "MOTION\nFrames: 1\nFrame Time: 0.1\n" + [] {
      std::string v;
      for (int i = 0; i < 3 * 257; ++i) v += "1 ";
      return v;
    }();
    absl::StatusOr<BvhClip> clip = ParseBvh(BvhHeader("root", 256) + motion);
    ASSERT_TRUE(clip.ok()) << clip.status();
    EXPECT_EQ(clip->frames.rows(), 3 * 257);
    EXPECT_TRUE(CompilesToFiniteFk(clip->skeleton));
    EXPECT_TRUE(
        RefusedCleanly(ParseBvh(BvhHeader("root", 257) + motion).status(), {"deeper than 256"}));
  });
}

TEST(DeepStructureTest, LongChainsValidateCompileAndRunOnASmallStack) {
  RunWithStack(256 << 10, [] {
    const Skeleton chain = Chain(4096);
    KIN_ASSERT_OK(ValidateSkeleton(chain));
    EXPECT_TRUE(CompilesToFiniteFk(chain));
    // Far beyond the default limit, with the limit raised: still no recursion.
    ValidationOptions options;
    options.max_joints = 100000;
    Skeleton longer = Chain(100000, {0, 0, 1e-6});
    KIN_ASSERT_OK(ValidateSkeleton(longer, options));
    std::reverse(longer.frames.begin(), longer.frames.end());  // parents after children
    KIN_ASSERT_OK(ValidateSkeleton(longer, options));
    absl::StatusOr<std::shared_ptr<const Model>> m = CompileSkeleton(longer, options);
    ASSERT_TRUE(m.ok()) << m.status();
  });
}

TEST(DeepStructureTest, UrdfChainAtTheFrameLimitImportsOnAOneMiBStack) {
  // Links named so that urdfdom's link map is destroyed leaves first (the root last), the order
  // in which freeing one link could cascade down the whole chain.
  std::string doc = "<robot name=\"r\">";
  const int n = 4096;
  for (int i = 0; i < n; ++i)
    absl::StrAppend(&doc, "<link name=\"", absl::StrFormat("%05d", n - i), "\"/>");
  for (int i = 1; i < n; ++i) {
    absl::StrAppend(&doc, "<joint name=\"j", i, "\" type=\"continuous\"><parent link=\"",
                    absl::StrFormat("%05d", n - i + 1), "\"/><child link=\"",
                    absl::StrFormat("%05d", n - i), "\"/><origin xyz=\"0 0 0.001\"/></joint>");
  }
  doc += "</robot>";
  RunWithStack(1 << 20, [&] {
    absl::StatusOr<Skeleton> s = SkeletonFromUrdf(doc);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->frames.size(), 4096u);
    EXPECT_TRUE(CompilesToFiniteFk(*s));
  });
}

// ---------------------------------------------------------------------------------------------
// Class 2 and 7: declared sizes and limits checked while reading.

TEST(DeclaredSizeTest, BvhFrameCountBeyondTheDataIsRefusedBeforeSizing) {
  const std::string header = BvhHeader("root", 0);  // 3 channels
  EXPECT_TRUE(RefusedCleanly(
      ParseBvh(header + "MOTION\nFrames: 1000000\nFrame Time: 0.1\n1 2 3 4 5 6 7 8 9 10\n")
          .status(),
      {"bvh line 12", "declares 1000000 frames x 3 channels = 3000000 values", "bytes follow"}));
  // Declared = actual at the minimum spacing is accepted; one more value declared is refused.
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const int frames = static_cast<int>(rng() % 200);
    const int actual = std::max(0, frames + static_cast<int>(rng() % 3) - 1);
    std::string text = header + "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.1\n";
    for (int k = 0; k < actual * 3; ++k) text += k + 1 == actual * 3 ? "1" : "1 ";
    absl::StatusOr<BvhClip> clip = ParseBvh(text);
    if (actual == frames) {
      ASSERT_TRUE(clip.ok()) << clip.status();
      EXPECT_EQ(clip->frames.cols(), frames);
      EXPECT_TRUE(CompilesToFiniteFk(clip->skeleton));
    } else {
      EXPECT_TRUE(RefusedCleanly(clip.status())) << frames << " vs " << actual;
    }
  }
  // Huge options cannot overflow the product.
  BvhOptions options;
  options.max_frames = std::numeric_limits<int>::max();
  EXPECT_TRUE(RefusedCleanly(
      ParseBvh(header + "MOTION\nFrames: 2147483647\nFrame Time: 0.1\n1 2 3\n", options).status(),
      {"declares"}));
}

TEST(DeclaredSizeTest, UrdfCountsAreCheckedWhileScanning) {
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(UrdfChain(4097)).status(),
                             {"more than 4096 <link> elements"}));
  UrdfOptions small;
  small.max_frames = 10;
  EXPECT_TRUE(
      RefusedCleanly(SkeletonFromUrdf(UrdfChain(11), small).status(), {"more than 10 <link>"}));
  absl::StatusOr<Skeleton> ten = SkeletonFromUrdf(UrdfChain(10), small);
  ASSERT_TRUE(ten.ok()) << ten.status();
  // Many small elements: nodes, then attributes.
  std::string many;
  for (int i = 0; i < 140000; ++i) many += "<a/>";
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(UrdfChain(2, many)).status(), {"xml nodes"}));
  std::string attributes = "<a";
  for (int i = 0; i < 270000; ++i) absl::StrAppend(&attributes, " a", i, "=''");
  attributes += "/>";
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(UrdfChain(2, attributes)).status(), {"attributes"}));
  // Just under the node limit parses.
  std::string under;
  for (int i = 0; i < 100000; ++i) under += "<a/>";
  absl::StatusOr<Skeleton> fine = SkeletonFromUrdf(UrdfChain(2, under));
  EXPECT_TRUE(fine.ok()) << fine.status();
}

// ---------------------------------------------------------------------------------------------
// Class 3 and 4: text hygiene, error size.

TEST(TextHygieneTest, RandomNamesFromUrdfAttributesAreCleanOrRefused) {
  std::mt19937_64 rng(2024);
  int accepted = 0, refused = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const GeneratedName link = RandomName(rng);
    const GeneratedName joint = RandomName(rng);
    const std::string doc = "<robot name=\"r\"><link name=\"base\"/><link name=\"" + link.xml +
                            "\"/><joint name=\"" + joint.xml +
                            "\" type=\"continuous\"><parent link=\"base\"/><child link=\"" +
                            link.xml + "\"/></joint></robot>";
    absl::StatusOr<Skeleton> s = SkeletonFromUrdf(doc);
    if (link.bad || joint.bad) {
      EXPECT_TRUE(RefusedCleanly(s.status())) << Echo(doc, 200);
      ++refused;
      continue;
    }
    ASSERT_TRUE(s.ok()) << s.status() << " for " << Echo(doc, 200);
    ++accepted;
    ASSERT_EQ(s->frames.size(), 2u);
    // Exactly what the document spelled: not truncated, not re-encoded.
    EXPECT_EQ(s->frames[1].name, link.raw) << Echo(s->frames[1].name);
    EXPECT_EQ(s->frames[1].joint_name, joint.raw) << Echo(s->frames[1].joint_name);
    EXPECT_TRUE(CompilesToFiniteFk(*s));
  }
  EXPECT_GT(accepted, 20);
  EXPECT_GT(refused, 20);
}

TEST(TextHygieneTest, RawBytesXmlForbidsAreRefusedWithTheLine) {
  const std::string base = UrdfChain(2);
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(base + std::string(1, '\0')).status(),
                             {"line 7", "U+0000", "not allowed in XML"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("\n\n<robot name=\"\xFF\"/>").status(),
                             {"line 3", "0xFF", "UTF-8"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot name=\"a\x0B\"/>").status(), {"U+000B"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot name=\"&#xFFFE;\"/>").status(),
                             {"&#xFFFE;", "not an XML character"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot name=\"&#99999999999;\"/>").status(),
                             {"not an XML character"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot name=\"&ent;\"/>").status(),
                             {"undefined entity '&ent;'"}));
}

TEST(TextHygieneTest, RandomNamesInSkeletonStructsNameTheField) {
  std::mt19937_64 rng(99);
  const char* fields[] = {"name", "parent", "joint_name", "mimic.leader"};
  for (int trial = 0; trial < 400; ++trial) {
    Skeleton s = SmallSkeleton();
    const GeneratedName name = RandomName(rng);
    const int field = static_cast<int>(rng() % 4);
    FrameSpec& f = s.frames[3];  // c, the mimic
    switch (field) {
      case 0:  // rename c (nothing refers to it)
        f.name = name.raw;
        break;
      case 1:  // rename b and c's parent with it
        s.frames[2].name = name.raw;
        f.parent = name.raw;
        break;
      case 2: f.joint_name = name.raw; break;
      default:  // rename a's joint and the leader with it
        s.frames[1].joint_name = name.raw;
        f.mimic->leader = name.raw;
        break;
    }
    const absl::Status st = ValidateSkeleton(s);
    if (name.bad) {
      // The first offending field in frame order: b's name when b was renamed.
      const std::string where = field == 1   ? "skeleton.frames[2].name"
                                : field == 3 ? "skeleton.frames[1].joint_name"
                                             : absl::StrCat("skeleton.frames[3].", fields[field]);
      EXPECT_TRUE(RefusedCleanly(st, {where})) << Echo(name.raw);
    } else {
      KIN_ASSERT_OK(st);
      EXPECT_TRUE(CompilesToFiniteFk(s));
    }
  }
}

TEST(TextHygieneTest, RandomBvhJointNamesAreCleanOrRefusedWithTheLine) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 300; ++trial) {
    GeneratedName name = RandomName(rng);
    // BVH words are separated by white space: drop the pieces that would split the name.
    std::string raw;
    for (char c : name.raw) {
      if (c != ' ' && c != '\t' && c != '\n' && c != '\r') raw += c;
    }
    const std::string text =
        BvhHeader(raw, 1) + "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 4 5 6\n";
    absl::StatusOr<BvhClip> clip = ParseBvh(text);
    if (!CleanText(raw)) {
      EXPECT_TRUE(RefusedCleanly(clip.status(), {"bvh line 2", "joint name"})) << Echo(raw);
    } else {
      ASSERT_TRUE(clip.ok()) << clip.status();
      EXPECT_EQ(clip->skeleton.frames[3].name, raw);
      EXPECT_TRUE(CompilesToFiniteFk(clip->skeleton));
    }
  }
}

TEST(ErrorSizeTest, HugeNamesGiveShortMessagesWithTheByteCount) {
  const std::string huge(10485760, 'q');
  const std::string count = "10485760 bytes";
  // Struct source: as a name, as an unknown parent, as an unknown mimic leader.
  Skeleton s = SmallSkeleton();
  s.frames[3].name = huge;
  EXPECT_TRUE(RefusedCleanly(ValidateSkeleton(s), {"skeleton.frames[3].name", count}));
  s = SmallSkeleton();
  s.frames[3].mimic->leader = huge;
  EXPECT_TRUE(RefusedCleanly(ValidateSkeleton(s), {"mimic.leader", count}));
  s = SmallSkeleton();
  s.name = huge;
  EXPECT_TRUE(RefusedCleanly(ValidateSkeleton(s), {"skeleton.name", count}));
  // A long but allowed name in an unknown-parent message is cut too.
  s = SmallSkeleton();
  s.frames[3].parent = std::string(200, 'p');
  EXPECT_TRUE(RefusedCleanly(ValidateSkeleton(s), {"not a frame", "(200 bytes)"}));
  // URDF and BVH.
  EXPECT_TRUE(RefusedCleanly(
      SkeletonFromUrdf("<robot name=\"r\"><link name=\"" + huge + "\"/></robot>").status(),
      {"attribute 'name' of <link>", count}));
  EXPECT_TRUE(RefusedCleanly(ParseBvh(BvhHeader(huge, 0)).status(), {"joint name", count}));
  EXPECT_TRUE(RefusedCleanly(ParseBvh("HIERARCHY\nROOT a\n{\nOFFSET " + huge).status(),
                             {"OFFSET value", count}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<" + huge + "/>").status(), {"top-level"}));
}

// ---------------------------------------------------------------------------------------------
// Class 6: numeric closure.

TEST(NumericClosureTest, OverflowProneUrdfNumbersAreRefusedOrFinite) {
  absl::StatusOr<Skeleton> huge = SkeletonFromUrdf(UrdfChain(5, "", "1e300 1e300 0"));
  ASSERT_TRUE(huge.ok()) << huge.status();
  EXPECT_TRUE(RefusedCleanly(CompileSkeleton(*huge).status(), {"position[0] = 1e+300", "1e+09"}));
  // Each step within the bound, the chain beyond it.
  absl::StatusOr<Skeleton> long_reach = SkeletonFromUrdf(UrdfChain(20, "", "1e8 0 0"));
  ASSERT_TRUE(long_reach.ok()) << long_reach.status();
  EXPECT_TRUE(RefusedCleanly(CompileSkeleton(*long_reach).status(),
                             {"path from the root frame reach", "1e+09"}));
  absl::StatusOr<Skeleton> near = SkeletonFromUrdf(UrdfChain(9, "", "1e8 0 0"));
  ASSERT_TRUE(near.ok());
  EXPECT_TRUE(CompilesToFiniteFk(*near));
  const std::string mimic =
      "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>"
      "<joint name=\"ja\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>"
      "<joint name=\"jc\" type=\"revolute\"><parent link=\"b\"/><child link=\"c\"/>"
      "<mimic joint=\"ja\" multiplier=\"MULT\" offset=\"0\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint></robot>";
  const auto with = [&](const std::string& m) {
    std::string doc = mimic;
    doc.replace(doc.find("MULT"), 4, m);
    return doc;
  };
  absl::StatusOr<Skeleton> big = SkeletonFromUrdf(with("1e300"));
  ASSERT_TRUE(big.ok()) << big.status();
  EXPECT_TRUE(RefusedCleanly(CompileSkeleton(*big).status(), {"mimic.multiplier = 1e+300"}));
  absl::StatusOr<Skeleton> range = SkeletonFromUrdf(with("5e8"));
  ASSERT_TRUE(range.ok());
  EXPECT_TRUE(RefusedCleanly(CompileSkeleton(*range).status(), {"leader 'ja'", "1.5e+09"}));
  absl::StatusOr<Skeleton> fine = SkeletonFromUrdf(with("1e8"));
  ASSERT_TRUE(fine.ok());
  EXPECT_TRUE(CompilesToFiniteFk(*fine));
}

double OverflowProne(std::mt19937_64& rng) {
  if (rng() % 3 != 0) {
    const double tame[] = {0, 0.5, -1, 3.0, 1e-300, 4.9e-324, 1e-200, 1e8, -2.5, 1e-9};
    return tame[rng() % 10];
  }
  const double values[] = {0,        1,      -1,    0.5,    1e8,
                           -1e8,     5e8,    1e9,   -1e9,   1.0000001e9,
                           1e10,     1e150,  1e300, -1e300, 1e-300,
                           4.9e-324, 1e-200, 3.0,   -2.5,   std::numeric_limits<double>::max()};
  return values[rng() % (sizeof(values) / sizeof(values[0]))];
}

TEST(NumericClosureTest, RandomOverflowProneSkeletonsAreRefusedCleanlyOrGiveFiniteFk) {
  std::mt19937_64 rng(31337);
  int ok = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Skeleton s = SmallSkeleton();
    // Add a few frames, then scatter overflow-prone numbers.
    for (int k = 0; k < 4; ++k) {
      FrameSpec f;
      f.name = absl::StrCat("x", k);
      f.parent = s.frames[rng() % s.frames.size()].name;
      f.type = rng() % 2 ? JointType::kPrismatic : JointType::kRevolute;
      s.frames.push_back(f);
    }
    for (size_t i = 1; i < s.frames.size(); ++i) {
      FrameSpec& f = s.frames[i];
      if (rng() % 2) f.position = {OverflowProne(rng), OverflowProne(rng), OverflowProne(rng)};
      if (rng() % 3 == 0) f.axis = {OverflowProne(rng), OverflowProne(rng), OverflowProne(rng)};
      if (rng() % 2 && !f.mimic) {
        const double a = OverflowProne(rng), b = OverflowProne(rng);
        f.lower = {std::min(a, b)};
        f.upper = {std::max(a, b)};
      }
      if (f.mimic && rng() % 2) {
        f.mimic->multiplier = OverflowProne(rng);
        f.mimic->offset = OverflowProne(rng);
      }
    }
    absl::Status st = ValidateSkeleton(s);
    if (!st.ok()) {
      EXPECT_TRUE(RefusedCleanly(st));
      continue;
    }
    ++ok;
    EXPECT_TRUE(CompilesToFiniteFk(s, trial)) << trial;
  }
  EXPECT_GT(ok, 100);
}

TEST(NumericClosureTest, TinyAndHugeAxesAreAcceptedAndNormalized) {
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(0, 0, 1e-200), Eigen::Vector3d(4.9e-324, 0, 0),
        Eigen::Vector3d(1e-310, 1e-310, 0), Eigen::Vector3d(1e300, -1e300, 1e300)}) {
    Skeleton s = SmallSkeleton();
    s.frames[1].axis = axis;
    KIN_ASSERT_OK(ValidateSkeleton(s));
    absl::StatusOr<std::shared_ptr<const Model>> m = CompileSkeleton(s);
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_NEAR((*m)->axis[1].norm(), 1.0, 1e-15);
    const Eigen::Vector3d expected = (axis / axis.cwiseAbs().maxCoeff()).normalized();
    EXPECT_NEAR((*m)->axis[1].dot(expected), 1.0, 1e-15);
  }
  Skeleton zero = SmallSkeleton();
  zero.frames[1].axis = Eigen::Vector3d::Zero();
  EXPECT_TRUE(RefusedCleanly(ValidateSkeleton(zero),
                             {"axis = (0, 0, 0) is zero", "any finite non-zero length"}));
}

// ---------------------------------------------------------------------------------------------
// Documents: one <robot>, DOCTYPE, markup the scanner must read as XML does.

TEST(UrdfDocumentTest, TopLevelAndDoctype) {
  const std::string robot = UrdfChain(2).substr(std::string("<?xml version=\"1.0\"?>\n").size());
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(robot + "<robot name=\"second\"/>").status(),
                             {"a second top-level element <robot>", "exactly one"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<model/>").status(),
                             {"the top-level element is <model>, expected <robot>"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf(robot + "trailing").status(),
                             {"text outside the <robot> element"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("").status(), {"no <robot> element"}));
  for (const std::string& doctype :
       {std::string("<!DOCTYPE robot>"), std::string("<!DOCTYPE robot SYSTEM \"urdf.dtd\">"),
        std::string("<!DOCTYPE robot PUBLIC \"-//x//y\" 'urdf.dtd' >")}) {
    absl::StatusOr<Skeleton> s =
        SkeletonFromUrdf("<?xml version=\"1.0\"?>\n" + doctype + "\n" + robot);
    ASSERT_TRUE(s.ok()) << doctype << ": " << s.status();
    EXPECT_EQ(s->frames.size(), 2u);
  }
  EXPECT_TRUE(
      RefusedCleanly(SkeletonFromUrdf("<!DOCTYPE robot [ <!ENTITY e \"x\"> ]>\n" + robot).status(),
                     {"DOCTYPE with an internal subset (entities) is not supported"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<!ENTITY e \"x\">" + robot).status(),
                             {"unsupported markup"}));
}

TEST(UrdfDocumentTest, CommentsCdataInstructionsAndQuotedGreaterThan) {
  const std::string doc =
      "<?xml version=\"1.0\"?><!-- <robot name=\"x\"> > -->\n"
      "<robot name=\"r\"><?pi <robot> ?><link name=\"a\"><note name='v>w' x=\"1>0\">"
      "<![CDATA[ </link> <joint> ]]></note></link><link name=\"b\"/>"
      "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
      "<!-- </robot> --></robot><!-- after -->\n";
  absl::StatusOr<Skeleton> s = SkeletonFromUrdf(doc);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->frames.size(), 2u);
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot><link></robot>").status(),
                             {"</robot> does not match <link>"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot name=r/>").status(), {"must be quoted"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot name=\"a<b\"/>").status(), {"'<'"}));
  EXPECT_TRUE(RefusedCleanly(SkeletonFromUrdf("<robot><!-- open").status(), {"comment"}));
}

}  // namespace
}  // namespace kin
