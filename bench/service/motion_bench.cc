// SPDX-License-Identifier: Apache-2.0
// File: bench/service/motion_bench.cc
//
// kin-bench-motion: FK over every frame of the 994-frame CMU clip (../shared/models/bvh/
// cmu_131_01.bvh) through the service's PlayMotion against the same work done frame by frame in
// the library, in the same run (Google Benchmark; items/s = motion frames per second).
//
//   library/fk_frame_by_frame           ForwardKinematics per frame (all skeleton frames
//                                       computed), poses of the asked frames copied out
//   library/parse_and_fk                ParseBvh of the text, then the same
//   service/play_motion_by_id           PlayMotion with skeleton_id + the frames as `motion`
//   service/play_motion_bvh             PlayMotion with the BVH text (parsed by the server,
//                                       skeleton found in the cache)
// each for 4 asked frames (Hips, LeftAnkle, Head, RThumb) and for every skeleton frame (/all).
// The server is build/bin/kinematics-server started on a loopback port by this binary.
//
//   build/bin/kin-bench-motion [--benchmark_min_time=0.5]

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "kinematics/bvh.h"
#include "kinematics/client.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/workspace.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace v1 = ::kinematics::v1;

struct Fixture {
  std::string text;
  BvhClip clip;
  std::shared_ptr<const Model> model;
  std::unique_ptr<testing::ServerProcess> server;
  std::unique_ptr<client::KinematicsClient> client;
  std::string skeleton_id;
  std::vector<std::string> four = {"Hips", "LeftAnkle", "Head", "RThumb"};
  bool ok = false;
};

Fixture* g_fixture = nullptr;

Fixture& Get() {
  static Fixture* f = [] {
    auto* f = new Fixture();
    const std::string dir = testing::ModelsDir();
    f->text = dir.empty() ? "" : testing::ReadFileOrEmpty(dir + "/bvh/cmu_131_01.bvh");
    if (f->text.empty()) return f;
    BvhOptions options;
    options.scale = 0.01;
    absl::StatusOr<BvhClip> clip = ParseBvh(f->text, options);
    if (!clip.ok()) return f;
    f->clip = *std::move(clip);
    absl::StatusOr<std::shared_ptr<const Model>> model = CompileSkeleton(f->clip.skeleton);
    if (!model.ok()) return f;
    f->model = *model;
    f->server =
        std::make_unique<testing::ServerProcess>(std::vector<std::string>{"--log_errors=false"});
    if (!f->server->ok()) return f;
    client::ClientOptions co;
    co.default_deadline = absl::Seconds(60);
    f->client = std::make_unique<client::KinematicsClient>(f->server->address(), co);
    v1::SkeletonSource source;
    source.set_bvh(f->text);
    source.set_bvh_scale(0.01);
    auto r = f->client->Register(source);
    if (!r.ok()) return f;
    f->skeleton_id = r->info().skeleton_id();
    f->ok = true;
    return f;
  }();
  g_fixture = f;
  return *f;
}

std::vector<int> FrameIndices(const Model& model, bool all, const std::vector<std::string>& four) {
  std::vector<int> out;
  if (all) {
    for (int i = 0; i < model.num_frames(); ++i) out.push_back(i);
  } else {
    for (const std::string& n : four) out.push_back(model.frame_by_name.at(n));
  }
  return out;
}

void FkAll(const Model& model, Workspace& ws, const Eigen::MatrixXd& frames,
           const std::vector<int>& wanted, std::vector<double>& out) {
  double* o = out.data();
  for (int k = 0; k < frames.cols(); ++k) {
    if (!ForwardKinematics(model, ws, frames.col(k)).ok()) std::abort();
    for (const int f : wanted) {
      const Pose& p = ws.world_T_frame[f];
      const Eigen::Quaterniond q(p.rotation);
      o[0] = p.translation.x();
      o[1] = p.translation.y();
      o[2] = p.translation.z();
      o[3] = q.w();
      o[4] = q.x();
      o[5] = q.y();
      o[6] = q.z();
      o += 7;
    }
  }
}

void BM_LibraryFkFrameByFrame(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.ok) return state.SkipWithError("BVH clip or server unavailable");
  const std::vector<int> wanted = FrameIndices(*f.model, state.range(0) != 0, f.four);
  Workspace ws(*f.model);
  std::vector<double> out(f.clip.frame_count * wanted.size() * 7);
  for (auto _ : state) {
    FkAll(*f.model, ws, f.clip.frames, wanted, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * f.clip.frame_count);
}

void BM_LibraryParseAndFk(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.ok) return state.SkipWithError("BVH clip or server unavailable");
  const std::vector<int> wanted = FrameIndices(*f.model, state.range(0) != 0, f.four);
  Workspace ws(*f.model);
  std::vector<double> out(f.clip.frame_count * wanted.size() * 7);
  BvhOptions options;
  options.scale = 0.01;
  for (auto _ : state) {
    absl::StatusOr<BvhClip> clip = ParseBvh(f.text, options);
    if (!clip.ok()) return state.SkipWithError("parse failed");
    FkAll(*f.model, ws, clip->frames, wanted, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * f.clip.frame_count);
}

void BM_ServicePlayMotionById(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.ok) return state.SkipWithError("BVH clip or server unavailable");
  v1::PlayMotionRequest req;
  req.set_skeleton_id(f.skeleton_id);
  req.mutable_motion()->Assign(f.clip.frames.data(), f.clip.frames.data() + f.clip.frames.size());
  if (state.range(0) == 0) {
    for (const std::string& n : f.four) req.add_frames(n);
  }
  for (auto _ : state) {
    auto r = f.client->PlayMotion(req);
    if (!r.ok()) return state.SkipWithError(std::string(r.status().message()).c_str());
    benchmark::DoNotOptimize(r->poses_size());
  }
  state.SetItemsProcessed(state.iterations() * f.clip.frame_count);
}

void BM_ServicePlayMotionBvh(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.ok) return state.SkipWithError("BVH clip or server unavailable");
  v1::PlayMotionRequest req;
  req.set_bvh(f.text);
  req.set_bvh_scale(0.01);
  if (state.range(0) == 0) {
    for (const std::string& n : f.four) req.add_frames(n);
  }
  for (auto _ : state) {
    auto r = f.client->PlayMotion(req);
    if (!r.ok()) return state.SkipWithError(std::string(r.status().message()).c_str());
    benchmark::DoNotOptimize(r->poses_size());
  }
  state.SetItemsProcessed(state.iterations() * f.clip.frame_count);
}

BENCHMARK(BM_LibraryFkFrameByFrame)
    ->Name("library/fk_frame_by_frame")
    ->ArgName("all")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LibraryParseAndFk)
    ->Name("library/parse_and_fk")
    ->ArgName("all")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ServicePlayMotionById)
    ->Name("service/play_motion_by_id")
    ->ArgName("all")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ServicePlayMotionBvh)
    ->Name("service/play_motion_bvh")
    ->ArgName("all")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

void StopServer() {
  if (g_fixture != nullptr && g_fixture->server != nullptr) {
    g_fixture->client.reset();
    g_fixture->server->Stop();
  }
}

}  // namespace kin

// The server is stopped before exit (a leaked child would keep the caller's pipes open).
int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  kin::StopServer();
  return 0;
}
