// Inputs the fuzzers found crashing or leaking, replayed as ordinary tests.

#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinematics/model.h"
#include "kinematics/urdf.h"

namespace kin {
namespace {

using ::testing::HasSubstr;

// fuzz_skeleton: a mimic set on the root frame passed validation (which skipped the root) and
// CompileSkeleton then threw std::out_of_range looking its leader up.
TEST(FuzzRegressionTest, MimicOnTheRootIsInvalidNotACrash) {
  Skeleton s;
  FrameSpec root;
  root.name = "root";
  root.mimic = Mimic{"j", 1.0, 0.0};
  s.frames.push_back(root);
  FrameSpec child;
  child.name = "child";
  child.parent = "root";
  child.joint_name = "j";
  child.type = JointType::kRevolute;
  s.frames.push_back(child);
  auto model = CompileSkeleton(s);
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(model.status().message()), HasSubstr("frame 'root': mimic"));
  root.mimic.reset();
  root.lower = {0.0};
  root.upper = {1.0};
  s.frames[0] = root;
  EXPECT_EQ(CompileSkeleton(s).status().code(), absl::StatusCode::kInvalidArgument);
}

// fuzz_urdf: a joint whose parent and child are the same link. urdfdom rejected it but leaked
// the links it had tied together; the importer now refuses it before urdfdom sees it (there is
// no LSan suppression any more, so under ASan this test also checks the leak is gone).
TEST(FuzzRegressionTest, UrdfLinkThatIsItsOwnChild) {
  std::ifstream in(std::string(KIN_FUZZ_CORPUS_DIR) + "/urdf/regression-self-parent.urdf");
  ASSERT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  auto skeleton = SkeletonFromUrdf(text.str());
  ASSERT_FALSE(skeleton.ok());
  EXPECT_EQ(skeleton.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(skeleton.status().message()),
              HasSubstr("link 'l1' is the child of two joints, 'j1' and 'j2'"));
}

}  // namespace
}  // namespace kin
