// SPDX-License-Identifier: Apache-2.0
// File: bench/service/load_generator.cc
//
// kin-loadgen: RPC load generator for the kinematics service. Its own process, gRPC's callback
// client API, closed loops: each of C concurrent streams issues its next call as soon as the
// previous one answers. For every scenario and concurrency it reports p50 / p99 latency and
// QPS, with grpc.health.v1.Health/Check — an RPC that does nothing — as the baseline measured in
// the same run against the same server.
//
// Scenarios (Panda from ../shared/models/urdf/panda.urdf, else the built-in Iiwa14Dh):
//   check      grpc.health.v1.Health/Check
//   fk         ForwardKinematics, one configuration, the tip frame
//   jacobian   ComputeJacobian of the tip
//   ik         SolveIk, one problem: position + orientation of FK(random q), mid-range seed
//   batch_fk   ForwardKinematics of --batch configurations, tip frame only (configs/s reported)
//   session    IkSession messages: a target moving on a 5 cm circle, warm-started solves
//   check_under_ik  (not in the default list) Health/Check latency on one stream while
//              `streams` other streams run SolveIk
//   check_under_long_ik, fk_under_long_ik, ik_under_long_ik  (not in the default list; issue 11,
//              fairness) one stream of Health/Check, FK or small (reachable) SolveIk while
//              `streams` other streams run long SolveIk calls (two conflicting targets, a
//              --long_ik_ms budget): short work must not wait behind long work. Compare with
//              --server_flags=--long_task_ms=0 (no demotion of long calls) in the same session.
//   ik_deadline  (not in the default list) `streams` streams of SolveIk with two conflicting
//              targets, a 10 s budget and a --deadline_ms call deadline: the answer must be
//              the best so far (OK) before the deadline; errors = answers that missed it.
//
// By default it starts build/bin/kinematics-server itself on a free loopback port (pass
// --server=HOST:PORT to use a running one; --server_flags to give the spawned server flags).
//
//   build/bin/kin-loadgen [--duration_s=2] [--streams=1,16] [--scenarios=...] [--json]

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "kinematics/configuration.h"
#include "kinematics/forward_kinematics.h"
#include "kinematics/model.h"
#include "kinematics/samples.h"
#include "kinematics/urdf.h"
#include "kinematics/v1/kinematics.grpc.pb.h"
#include "server/convert.h"

ABSL_FLAG(std::string, server, "", "Server address; empty: start kinematics-server here.");
ABSL_FLAG(std::string, server_binary, "", "Server binary (default: next to this one).");
ABSL_FLAG(std::string, server_flags, "", "Extra flags for the spawned server, space-separated.");
ABSL_FLAG(std::string, models_dir, "",
          "Shared models dir (default $KIN_MODELS_DIR or ../shared/models).");
ABSL_FLAG(double, duration_s, 2.0, "Measured seconds per scenario and concurrency.");
ABSL_FLAG(double, warmup_s, 0.3, "Warm-up seconds before each measurement.");
ABSL_FLAG(std::vector<std::string>, streams, std::vector<std::string>({"1", "16"}),
          "Concurrencies to measure.");
ABSL_FLAG(std::vector<std::string>, scenarios,
          std::vector<std::string>({"check", "fk", "jacobian", "ik", "batch_fk", "session"}),
          "Scenarios to run.");
ABSL_FLAG(int, batch, 4096, "Configurations per batch_fk call.");
ABSL_FLAG(bool, paired, true,
          "Also measure fk and jacobian interleaved call by call with Health/Check on the same "
          "streams (the ratio then holds under background load).");
ABSL_FLAG(double, long_ik_ms, 200,
          "Budget of the background calls of the *_under_long_ik scenarios.");
ABSL_FLAG(double, deadline_ms, 100, "Call deadline of the ik_deadline scenario.");
ABSL_FLAG(bool, json, false, "Also print one JSON object per line per measurement.");

namespace {

namespace v1 = ::kinematics::v1;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// Measurement
// ---------------------------------------------------------------------------------------------

struct Stats {
  std::string scenario;
  int streams = 0;
  int64_t calls = 0;
  int64_t errors = 0;
  double seconds = 0;
  double p50_us = 0;
  double p99_us = 0;
  double qps() const { return calls / seconds; }
};

// Phase shared by all streams of one measurement.
struct Phase {
  std::atomic<int> value{0};  // 0 warm-up, 1 measuring, 2 stopping
  std::mutex mu;
  std::condition_variable cv;
  int finished = 0;
  void Finished() {
    std::lock_guard<std::mutex> lock(mu);
    ++finished;
    cv.notify_all();
  }
};

struct Recorder {
  std::vector<double> latencies_us;
  int64_t errors = 0;
  std::string first_error;
  Recorder() { latencies_us.reserve(1 << 20); }
  void Record(Clock::time_point t0, const grpc::Status& s, int phase) {
    if (phase != 1) return;
    if (!s.ok()) {
      if (errors++ == 0) first_error = s.error_message();
      return;
    }
    latencies_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
};

// A closed loop of unary calls. `issue(stream, ctx, done)` starts one call.
using Issue = std::function<void(int stream, uint64_t iteration, grpc::ClientContext* ctx,
                                 std::function<void(grpc::Status)> done)>;

class UnaryLoop {
 public:
  // With `baseline` set, every other call is a Health/Check recorded into `baseline_recorder`:
  // the scenario and its baseline then share the same moments of machine load.
  UnaryLoop(int stream, Issue* issue, Phase* phase, Recorder* recorder, Issue* baseline = nullptr,
            Recorder* baseline_recorder = nullptr)
      : stream_(stream),
        issue_(issue),
        phase_(phase),
        recorder_(recorder),
        baseline_(baseline),
        baseline_recorder_(baseline_recorder) {}
  void set_deadline(std::chrono::microseconds d) { deadline_ = d; }
  void Kick() {
    ctx_ = std::make_unique<grpc::ClientContext>();
    ctx_->set_deadline(std::chrono::system_clock::now() + deadline_);
    const bool is_baseline = baseline_ != nullptr && (turn_++ % 2 == 1);
    Recorder* recorder = is_baseline ? baseline_recorder_ : recorder_;
    Issue* issue = is_baseline ? baseline_ : issue_;
    t0_ = Clock::now();
    (*issue)(stream_, is_baseline ? 0 : iteration_++, ctx_.get(), [this, recorder](grpc::Status s) {
      const int phase = phase_->value.load();
      recorder->Record(t0_, s, phase);
      if (phase == 2) {
        phase_->Finished();
        return;
      }
      Kick();
    });
  }

 private:
  int stream_;
  Issue* issue_;
  Phase* phase_;
  Recorder* recorder_;
  Issue* baseline_;
  Recorder* baseline_recorder_;
  uint64_t iteration_ = 0;
  uint64_t turn_ = 0;
  std::chrono::microseconds deadline_ = std::chrono::seconds(30);
  std::unique_ptr<grpc::ClientContext> ctx_;
  Clock::time_point t0_;
};

Stats Summarize(const std::string& scenario, int streams, std::vector<Recorder>& recorders,
                double seconds) {
  Stats stats;
  stats.scenario = scenario;
  stats.streams = streams;
  stats.seconds = seconds;
  std::vector<double> all;
  for (Recorder& r : recorders) {
    all.insert(all.end(), r.latencies_us.begin(), r.latencies_us.end());
    stats.errors += r.errors;
    if (r.errors > 0)
      std::fprintf(stderr, "%s: error: %s\n", scenario.c_str(), r.first_error.c_str());
  }
  stats.calls = static_cast<int64_t>(all.size());
  if (!all.empty()) {
    auto pct = [&](double p) {
      size_t k = std::min(all.size() - 1, static_cast<size_t>(p * all.size()));
      std::nth_element(all.begin(), all.begin() + k, all.end());
      return all[k];
    };
    stats.p50_us = pct(0.50);
    stats.p99_us = pct(0.99);
  }
  return stats;
}

// Warm-up, then the measured phase, then stop: waits until `loops` loops have finished and
// returns the measured seconds.
double RunPhases(Phase& phase, int loops) {
  std::this_thread::sleep_for(std::chrono::duration<double>(absl::GetFlag(FLAGS_warmup_s)));
  const Clock::time_point begin = Clock::now();
  phase.value.store(1);
  std::this_thread::sleep_for(std::chrono::duration<double>(absl::GetFlag(FLAGS_duration_s)));
  phase.value.store(2);
  const double seconds = std::chrono::duration<double>(Clock::now() - begin).count();
  std::unique_lock<std::mutex> lock(phase.mu);
  phase.cv.wait(lock, [&] { return phase.finished == loops; });
  return seconds;
}

// Runs warm-up + measurement with `start(stream, phase, recorder)` launching each stream.
template <typename Start>
Stats Measure(const std::string& scenario, int streams, Start start) {
  Phase phase;
  std::vector<Recorder> recorders(streams);
  for (int s = 0; s < streams; ++s) start(s, &phase, &recorders[s]);
  const double seconds = RunPhases(phase, streams);
  return Summarize(scenario, streams, recorders, seconds);
}

Stats MeasureUnary(const std::string& scenario, int streams, Issue issue) {
  std::vector<std::unique_ptr<UnaryLoop>> loops;
  return Measure(scenario, streams, [&](int s, Phase* phase, Recorder* recorder) {
    loops.push_back(std::make_unique<UnaryLoop>(s, &issue, phase, recorder));
    loops.back()->Kick();
  });
}

// The scenario interleaved call by call with Health/Check on the same streams; returns
// {scenario stats, paired Check stats}.
std::pair<Stats, Stats> MeasureInterleaved(const std::string& scenario, int streams, Issue issue,
                                           Issue check) {
  std::vector<std::unique_ptr<UnaryLoop>> loops;
  std::vector<Recorder> baseline(streams);
  Stats main = Measure(scenario, streams, [&](int s, Phase* phase, Recorder* recorder) {
    loops.push_back(std::make_unique<UnaryLoop>(s, &issue, phase, recorder, &check, &baseline[s]));
    loops.back()->Kick();
  });
  Stats paired = Summarize("check(paired)", streams, baseline, main.seconds);
  return {main, paired};
}

// Two position targets 10 cm apart on the same frame: no configuration reaches both, so the
// solver runs until its budget or the call's deadline stops it.
void AddConflictingTargets(const v1::IkTarget& reachable, v1::IkProblem* problem) {
  for (double dx : {0.0, 0.1}) {
    v1::IkTarget* t = problem->add_targets();
    t->set_frame(reachable.frame());
    *t->mutable_position() = reachable.position();
    t->mutable_position()->set_x(reachable.position().x() + dx);
  }
}

// One stream of `foreground` calls while `streams` other streams run `background` calls;
// returns the foreground's stats (streams 1..N use buffers 1..N, the foreground buffer 0).
Stats MeasureUnder(const std::string& scenario, int streams, Issue* foreground, Issue* background) {
  std::vector<std::unique_ptr<UnaryLoop>> loops;
  std::vector<Recorder> background_recorders(streams + 1);
  Phase phase;
  std::vector<Recorder> one(1);
  for (int s = 1; s <= streams; ++s) {
    loops.push_back(std::make_unique<UnaryLoop>(s, background, &phase, &background_recorders[s]));
    loops.back()->Kick();
  }
  loops.push_back(std::make_unique<UnaryLoop>(0, foreground, &phase, &one[0]));
  loops.back()->Kick();
  const double seconds = RunPhases(phase, streams + 1);
  return Summarize(scenario, streams, one, seconds);
}

// One IkSession stream: open, then one target per response, closed loop.
class SessionLoop : public grpc::ClientBidiReactor<v1::IkSessionRequest, v1::IkSessionResponse> {
 public:
  SessionLoop(v1::Kinematics::Stub* stub, const v1::IkSessionOpen& open,
              const std::vector<v1::IkTarget>* path, Phase* phase, Recorder* recorder)
      : path_(path), phase_(phase), recorder_(recorder) {
    stub->async()->IkSession(&ctx_, this);
    *request_.mutable_open() = open;
    write_pending_ = true;
    StartWrite(&request_);
    StartRead(&response_);
    StartCall();
  }
  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    write_pending_ = false;
    if (close_after_write_) {
      close_after_write_ = false;
      StartWritesDone();
      return;
    }
    if (ok && next_ready_) {
      next_ready_ = false;
      SendNextLocked();
    }
  }
  void OnReadDone(bool ok) override {
    if (!ok) return;  // OnDone follows
    std::lock_guard<std::mutex> lock(mu_);
    const int phase = phase_->value.load();
    if (!opened_) {
      opened_ = true;
    } else {
      recorder_->Record(t0_, grpc::Status::OK, phase);
    }
    if (phase == 2) {
      if (write_pending_) {
        close_after_write_ = true;
      } else {
        StartWritesDone();
      }
      return;
    }
    StartRead(&response_);
    if (write_pending_) {
      next_ready_ = true;
    } else {
      SendNextLocked();
    }
  }
  void OnDone(const grpc::Status& s) override {
    if (!s.ok()) recorder_->Record(t0_, s, 1);
    phase_->Finished();
  }

 private:
  void SendNextLocked() {
    request_.Clear();
    v1::IkSessionTargets* t = request_.mutable_targets();
    *t->add_targets() = (*path_)[step_++ % path_->size()];
    t->set_sequence(step_);
    write_pending_ = true;
    t0_ = Clock::now();
    StartWrite(&request_);
  }

  grpc::ClientContext ctx_;
  const std::vector<v1::IkTarget>* path_;
  Phase* phase_;
  Recorder* recorder_;
  std::mutex mu_;
  v1::IkSessionRequest request_;
  v1::IkSessionResponse response_;
  bool opened_ = false;
  bool write_pending_ = false;
  bool next_ready_ = false;
  bool close_after_write_ = false;
  uint64_t step_ = 0;
  Clock::time_point t0_;
};

// ---------------------------------------------------------------------------------------------
// Server process
// ---------------------------------------------------------------------------------------------

struct SpawnedServer {
  pid_t pid = -1;
  std::string address;
  ~SpawnedServer() {
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      int status;
      waitpid(pid, &status, 0);
    }
  }
};

std::string SelfDir() {
  char buf[4096];
  ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, n);
  return path.substr(0, path.rfind('/'));
}

bool Spawn(SpawnedServer* server) {
  std::string binary = absl::GetFlag(FLAGS_server_binary);
  if (binary.empty()) binary = SelfDir() + "/kinematics-server";
  const std::string port_file = absl::StrCat("/tmp/kin-loadgen-", getpid(), ".port");
  ::unlink(port_file.c_str());
  std::vector<std::string> args = {binary, "--listen=127.0.0.1:0", "--port_file=" + port_file,
                                   "--log_errors=false"};
  for (absl::string_view f :
       absl::StrSplit(absl::GetFlag(FLAGS_server_flags), ' ', absl::SkipWhitespace())) {
    args.emplace_back(f);
  }
  server->pid = fork();
  if (server->pid == 0) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  for (int i = 0; i < 2000; ++i) {
    std::ifstream in(port_file);
    int port = 0;
    if (in >> port && port > 0) {
      server->address = absl::StrCat("127.0.0.1:", port);
      ::unlink(port_file.c_str());
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void AddVector(const Eigen::Vector3d& p, v1::Vector3* out) {
  out->set_x(p.x());
  out->set_y(p.y());
  out->set_z(p.z());
}

v1::IkTarget PoseTarget(const std::string& frame, const kin::Pose& pose) {
  v1::IkTarget t;
  t.set_frame(frame);
  AddVector(pose.translation, t.mutable_position());
  const Eigen::Quaterniond q(pose.rotation);
  t.mutable_orientation()->set_w(q.w());
  t.mutable_orientation()->set_x(q.x());
  t.mutable_orientation()->set_y(q.y());
  t.mutable_orientation()->set_z(q.z());
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  absl::ParseCommandLine(argc, argv);

  // The robot.
  std::string models = absl::GetFlag(FLAGS_models_dir);
  if (models.empty()) {
    const char* env = std::getenv("KIN_MODELS_DIR");
    models = env != nullptr ? env : KIN_DEFAULT_MODELS_DIR;
  }
  v1::SkeletonSource source;
  std::string robot, tip;
  kin::Skeleton skeleton;
  if (absl::StatusOr<kin::Skeleton> panda = kin::LoadUrdfFile(models + "/urdf/panda.urdf");
      panda.ok()) {
    skeleton = *panda;
    robot = "panda (URDF)";
    tip = "panda_link8";
  } else {
    std::fprintf(stderr, "panda.urdf not found under %s (%s): using the built-in Iiwa14Dh\n",
                 models.c_str(), std::string(panda.status().message()).c_str());
    skeleton = kin::samples::Iiwa14Dh();
    robot = "iiwa14 (built-in DH)";
    tip = "flange";
  }
  kin::server::SkeletonToProto(skeleton, source.mutable_skeleton());
  absl::StatusOr<std::shared_ptr<const kin::Model>> model = kin::CompileSkeleton(skeleton);
  if (!model.ok()) {
    std::fprintf(stderr, "compile: %s\n", std::string(model.status().message()).c_str());
    return 1;
  }
  const kin::Model& m = **model;
  kin::Workspace ws(m);
  const kin::FrameIndex tip_frame = *m.FindFrame(tip);

  SpawnedServer spawned;
  std::string address = absl::GetFlag(FLAGS_server);
  if (address.empty()) {
    if (!Spawn(&spawned)) {
      std::fprintf(stderr, "could not start kinematics-server\n");
      return 1;
    }
    address = spawned.address;
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(256 << 20);
  // One channel per stream would spread connections; one shared channel is what a typical
  // client does. Use a few so 16 streams are not serialized on one HTTP/2 connection's locks.
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int i = 0; i < 4; ++i) {
    grpc::ChannelArguments a = args;
    a.SetInt("kin.loadgen.channel", i);  // distinct args: distinct subchannels / connections
    channels.push_back(grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), a));
  }
  std::vector<std::unique_ptr<v1::Kinematics::Stub>> stubs;
  std::vector<std::unique_ptr<grpc::health::v1::Health::Stub>> health;
  for (auto& c : channels) {
    if (!c->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(20))) {
      std::fprintf(stderr, "cannot connect to %s\n", address.c_str());
      return 1;
    }
    stubs.push_back(v1::Kinematics::NewStub(c));
    health.push_back(grpc::health::v1::Health::NewStub(c));
  }
  // Register.
  std::string id;
  {
    grpc::ClientContext ctx;
    v1::RegisterSkeletonRequest req;
    *req.mutable_source() = source;
    v1::RegisterSkeletonResponse resp;
    grpc::Status s = stubs[0]->RegisterSkeleton(&ctx, req, &resp);
    if (!s.ok()) {
      std::fprintf(stderr, "register: %s\n", s.error_message().c_str());
      return 1;
    }
    id = resp.info().skeleton_id();
  }

  // Inputs, generated up front (fixed seed).
  kin::Rng rng(12345);
  const int kInputs = 1024;
  std::vector<Eigen::VectorXd> configs;
  std::vector<v1::IkTarget> ik_targets;
  for (int i = 0; i < kInputs; ++i) {
    configs.push_back(kin::RandomConfiguration(m, rng));
    auto pose = kin::ComputeFramePose(m, ws, configs.back(), tip_frame);
    ik_targets.push_back(PoseTarget(tip, *pose));
  }
  // Session path: a 5 cm circle around the tip at a mid-range pose, 1000 steps per turn.
  Eigen::VectorXd q_mid = kin::MidRangeConfiguration(m);
  q_mid[1] += 0.4;
  q_mid[3] = std::clamp(-1.2, m.lower[3], m.upper[3]);
  const kin::Pose centre = *kin::ComputeFramePose(m, ws, q_mid, tip_frame);
  std::vector<v1::IkTarget> path;
  for (int i = 0; i < 1000; ++i) {
    kin::Pose p = centre;
    const double a = 2 * M_PI * i / 1000.0;
    p.translation += 0.05 * Eigen::Vector3d(std::cos(a) - 1.0, std::sin(a), 0.0);
    path.push_back(PoseTarget(tip, p));
  }
  const int batch = absl::GetFlag(FLAGS_batch);

  std::vector<Stats> results;
  std::vector<int> concurrencies;
  for (const std::string& s : absl::GetFlag(FLAGS_streams)) concurrencies.push_back(std::stoi(s));
  for (const std::string& scenario : absl::GetFlag(FLAGS_scenarios)) {
    for (int streams : concurrencies) {
      // Per-stream request / response buffers.
      struct Buffers {
        grpc::health::v1::HealthCheckRequest hreq;
        grpc::health::v1::HealthCheckResponse hresp;
        v1::ForwardKinematicsRequest fk;
        v1::ForwardKinematicsResponse fk_resp;
        v1::ComputeJacobianRequest jac;
        v1::ComputeJacobianResponse jac_resp;
        v1::SolveIkRequest ik;
        v1::SolveIkResponse ik_resp;
      };
      std::vector<Buffers> buffers(streams);
      for (Buffers& b : buffers) {
        b.fk.set_skeleton_id(id);
        b.fk.add_frames(tip);
        b.jac.set_skeleton_id(id);
        b.jac.set_frame(tip);
        b.ik.set_skeleton_id(id);
        b.ik.add_problems();
      }
      auto stub = [&](int s) { return stubs[s % stubs.size()].get(); };
      Stats stats;
      Issue check = [&](int s, uint64_t, grpc::ClientContext* ctx,
                        std::function<void(grpc::Status)> done) {
        health[s % health.size()]->async()->Check(ctx, &buffers[s].hreq, &buffers[s].hresp,
                                                  std::move(done));
      };
      Issue fk = [&](int s, uint64_t it, grpc::ClientContext* ctx,
                     std::function<void(grpc::Status)> done) {
        const Eigen::VectorXd& q = configs[(it * 7 + s) % kInputs];
        buffers[s].fk.mutable_configurations()->Assign(q.data(), q.data() + q.size());
        stub(s)->async()->ForwardKinematics(ctx, &buffers[s].fk, &buffers[s].fk_resp,
                                            std::move(done));
      };
      Issue jacobian = [&](int s, uint64_t it, grpc::ClientContext* ctx,
                           std::function<void(grpc::Status)> done) {
        const Eigen::VectorXd& q = configs[(it * 7 + s) % kInputs];
        buffers[s].jac.mutable_configuration()->Assign(q.data(), q.data() + q.size());
        stub(s)->async()->ComputeJacobian(ctx, &buffers[s].jac, &buffers[s].jac_resp,
                                          std::move(done));
      };
      if (scenario == "check") {
        stats = MeasureUnary(scenario, streams, check);
      } else if (scenario == "fk" || scenario == "jacobian") {
        Issue& issue = scenario == "fk" ? fk : jacobian;
        stats = MeasureUnary(scenario, streams, issue);
        if (absl::GetFlag(FLAGS_paired)) {
          auto [paired, paired_check] =
              MeasureInterleaved(scenario + "(paired)", streams, issue, check);
          paired_check.scenario = "check(paired with " + scenario + ")";
          results.push_back(stats);
          results.push_back(paired_check);
          stats = paired;
        }
      } else if (scenario == "ik") {
        stats = MeasureUnary(scenario, streams,
                             [&](int s, uint64_t it, grpc::ClientContext* ctx,
                                 std::function<void(grpc::Status)> done) {
                               v1::IkProblem* p = buffers[s].ik.mutable_problems(0);
                               p->clear_targets();
                               *p->add_targets() = ik_targets[(it * 7 + s) % kInputs];
                               stub(s)->async()->SolveIk(ctx, &buffers[s].ik, &buffers[s].ik_resp,
                                                         std::move(done));
                             });
      } else if (scenario == "check_under_ik") {
        // One stream of Health/Check while `streams` other streams run SolveIk: shows whether
        // IK work delays the transport (it should not with IK on the CPU pool).
        Issue ik = [&](int s, uint64_t it, grpc::ClientContext* ctx,
                       std::function<void(grpc::Status)> done) {
          v1::IkProblem* p = buffers[s].ik.mutable_problems(0);
          p->clear_targets();
          *p->add_targets() = ik_targets[(it * 7 + s) % kInputs];
          stub(s)->async()->SolveIk(ctx, &buffers[s].ik, &buffers[s].ik_resp, std::move(done));
        };
        buffers.resize(streams + 1);
        for (Buffers& b : buffers) {
          b.ik.set_skeleton_id(id);
          if (b.ik.problems().empty()) b.ik.add_problems();
        }
        stats = MeasureUnder(scenario, streams, &check, &ik);
      } else if (absl::EndsWith(scenario, "_under_long_ik")) {
        // Background: `streams` streams of SolveIk that run their whole --long_ik_ms budget (two
        // conflicting targets). Foreground, one stream: Check, FK or a reachable SolveIk.
        buffers.resize(streams + 1);
        for (Buffers& b : buffers) {
          b.fk.set_skeleton_id(id);
          if (b.fk.frames().empty()) b.fk.add_frames(tip);
          b.ik.set_skeleton_id(id);
          if (b.ik.problems().empty()) b.ik.add_problems();
        }
        std::vector<v1::SolveIkRequest> long_ik(streams + 1);
        for (v1::SolveIkRequest& r : long_ik) {
          r.set_skeleton_id(id);
          r.mutable_options()->set_timeout_ms(absl::GetFlag(FLAGS_long_ik_ms));
          r.mutable_options()->set_max_iterations(2000000000);
          r.mutable_options()->set_max_restarts(1000000000);
          AddConflictingTargets(ik_targets[0], r.add_problems());
        }
        Issue background = [&](int s, uint64_t, grpc::ClientContext* ctx,
                               std::function<void(grpc::Status)> done) {
          stub(s)->async()->SolveIk(ctx, &long_ik[s], &buffers[s].ik_resp, std::move(done));
        };
        Issue small_ik = [&](int s, uint64_t it, grpc::ClientContext* ctx,
                             std::function<void(grpc::Status)> done) {
          v1::IkProblem* p = buffers[s].ik.mutable_problems(0);
          p->clear_targets();
          *p->add_targets() = ik_targets[(it * 7 + s) % kInputs];
          stub(s)->async()->SolveIk(ctx, &buffers[s].ik, &buffers[s].ik_resp, std::move(done));
        };
        Issue* foreground = absl::StartsWith(scenario, "check") ? &check
                            : absl::StartsWith(scenario, "fk")  ? &fk
                                                                : &small_ik;
        stats = MeasureUnder(scenario, streams, foreground, &background);
      } else if (scenario == "ik_deadline") {
        // Lateness under load: every answer should be OK (best so far, stop reason DEADLINE)
        // before the call deadline; DEADLINE_EXCEEDED counts as an error.
        const auto deadline = std::chrono::microseconds(
            static_cast<int64_t>(absl::GetFlag(FLAGS_deadline_ms) * 1000));
        std::vector<v1::SolveIkRequest> reqs(streams);
        for (v1::SolveIkRequest& r : reqs) {
          r.set_skeleton_id(id);
          r.mutable_options()->set_timeout_ms(10000);
          r.mutable_options()->set_max_iterations(2000000000);
          r.mutable_options()->set_max_restarts(1000000000);
          AddConflictingTargets(ik_targets[0], r.add_problems());
        }
        Issue issue = [&](int s, uint64_t, grpc::ClientContext* ctx,
                          std::function<void(grpc::Status)> done) {
          stub(s)->async()->SolveIk(ctx, &reqs[s], &buffers[s].ik_resp, std::move(done));
        };
        std::vector<std::unique_ptr<UnaryLoop>> loops;
        stats = Measure(scenario, streams, [&](int s, Phase* phase, Recorder* recorder) {
          loops.push_back(std::make_unique<UnaryLoop>(s, &issue, phase, recorder));
          loops.back()->set_deadline(deadline);
          loops.back()->Kick();
        });
      } else if (scenario == "batch_fk") {
        for (Buffers& b : buffers) {
          auto* c = b.fk.mutable_configurations();
          c->Clear();
          c->Reserve(batch * m.nq);
          for (int k = 0; k < batch; ++k) {
            const Eigen::VectorXd& q = configs[k % kInputs];
            for (int j = 0; j < m.nq; ++j) c->Add(q[j]);
          }
        }
        stats = MeasureUnary(
            scenario, streams,
            [&](int s, uint64_t, grpc::ClientContext* ctx, std::function<void(grpc::Status)> done) {
              stub(s)->async()->ForwardKinematics(ctx, &buffers[s].fk, &buffers[s].fk_resp,
                                                  std::move(done));
            });
      } else if (scenario == "session") {
        v1::IkSessionOpen open;
        open.set_skeleton_id(id);
        open.mutable_seed()->Assign(q_mid.data(), q_mid.data() + q_mid.size());
        std::vector<std::unique_ptr<SessionLoop>> loops;
        stats = Measure(scenario, streams, [&](int s, Phase* phase, Recorder* recorder) {
          loops.push_back(std::make_unique<SessionLoop>(stub(s), open, &path, phase, recorder));
        });
      } else {
        std::fprintf(stderr, "unknown scenario %s\n", scenario.c_str());
        return 2;
      }
      results.push_back(stats);
      std::fprintf(stderr,
                   "%-9s streams=%-3d calls=%-8lld p50=%.1fus p99=%.1fus qps=%.0f errors=%lld\n",
                   scenario.c_str(), streams, static_cast<long long>(stats.calls), stats.p50_us,
                   stats.p99_us, stats.qps(), static_cast<long long>(stats.errors));
    }
  }

  // Table.
  auto baseline = [&](int streams) -> const Stats* {
    for (const Stats& s : results) {
      if (s.scenario == "check" && s.streams == streams) return &s;
    }
    return nullptr;
  };
  std::printf("\nRobot: %s, tip %s, nq %d; batch_fk %d configurations per call.\n", robot.c_str(),
              tip.c_str(), m.nq, batch);
  std::printf(
      "| scenario | streams | p50 (us) | p99 (us) | QPS | p50 / Check p50 | configs/s | errors "
      "|\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (size_t i = 0; i < results.size(); ++i) {
    const Stats& s = results[i];
    const Stats* b = baseline(s.streams);
    if (absl::EndsWith(s.scenario, "(paired)") && i > 0) b = &results[i - 1];
    const std::string ratio = b != nullptr && b->p50_us > 0
                                  ? absl::StrFormat("%.2f", s.p50_us / b->p50_us)
                                  : std::string("-");
    const std::string configs_per_s =
        s.scenario == "batch_fk"             ? absl::StrFormat("%.0f", s.qps() * batch)
        : absl::StartsWith(s.scenario, "fk") ? absl::StrFormat("%.0f", s.qps())
                                             : std::string("-");
    std::printf("| %s | %d | %.1f | %.1f | %.0f | %s | %s | %lld |\n", s.scenario.c_str(),
                s.streams, s.p50_us, s.p99_us, s.qps(), ratio.c_str(), configs_per_s.c_str(),
                static_cast<long long>(s.errors));
  }
  if (absl::GetFlag(FLAGS_json)) {
    for (const Stats& s : results) {
      std::printf(
          "{\"scenario\":\"%s\",\"streams\":%d,\"calls\":%lld,\"errors\":%lld,\"p50_us\":%.2f,"
          "\"p99_us\":%.2f,\"qps\":%.1f%s}\n",
          s.scenario.c_str(), s.streams, static_cast<long long>(s.calls),
          static_cast<long long>(s.errors), s.p50_us, s.p99_us, s.qps(),
          s.scenario == "batch_fk"
              ? absl::StrFormat(",\"configs_per_s\":%.0f", s.qps() * batch).c_str()
              : "");
    }
  }
  return 0;
}
