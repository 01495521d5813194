// File: tests/integration/server_process.cc

#include "tests/integration/server_process.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "client/kinematics_client.h"

namespace kin::testing {

namespace v1 = ::kinematics::v1;

ServerProcess::ServerProcess(std::vector<std::string> flags, bool probe_health) {
  static int counter = 0;
  port_file_ = "/tmp/kin-itest-" + std::to_string(getpid()) + "-" + std::to_string(++counter) +
               ".port";
  ::unlink(port_file_.c_str());
  std::vector<std::string> args = {KIN_SERVER_BINARY, "--listen=127.0.0.1:0",
                                   "--port_file=" + port_file_};
#if defined(KIN_UNDER_TSAN)
  // Under ThreadSanitizer sending an answer takes longer than the default 20 ms IK margin.
  args.push_back("--ik_deadline_margin_ms=300");
#endif
  args.insert(args.end(), flags.begin(), flags.end());
  pid_ = fork();
  if (pid_ == 0) {
    // Die with the test: a test process that crashes (or is halted by a sanitizer) must not
    // leave its server running, holding CTest's output pipe open until the timeout.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  // Wait for the port file (up to 20 s), then for SERVING.
  for (int i = 0; i < 2000 && port_ == 0; ++i) {
    std::ifstream in(port_file_);
    int port = 0;
    if (in >> port) port_ = port;
    if (port_ == 0) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        status_ = status;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  if (port_ == 0 || !probe_health) return;
  kin::client::KinematicsClient client(address());
  for (int i = 0; i < 200; ++i) {
    auto status = client.Health();
    if (status.ok() && *status == grpc::health::v1::HealthCheckResponse::SERVING) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  port_ = 0;
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0 && !exited_) {
    ::kill(pid_, SIGKILL);
    Wait();
  }
  ::unlink(port_file_.c_str());
}

std::string ServerProcess::address() const { return "127.0.0.1:" + std::to_string(port_); }

void ServerProcess::Signal(int signal) {
  if (pid_ > 0 && !exited_) ::kill(pid_, signal);
}

int ServerProcess::Wait() {
  if (!exited_) {
    waitpid(pid_, &status_, 0);
    exited_ = true;
  }
  return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
}

int ServerProcess::Stop() {
  Signal(SIGTERM);
  return Wait();
}

v1::Skeleton ToProto(const Skeleton& skeleton) {
  v1::Skeleton out;
  out.set_name(skeleton.name);
  for (const FrameSpec& f : skeleton.frames) {
    v1::Frame* p = out.add_frames();
    p->set_name(f.name);
    p->set_parent(f.parent);
    p->set_joint_name(f.joint_name);
    switch (f.type) {
      case JointType::kFixed: p->set_type(v1::JOINT_TYPE_FIXED); break;
      case JointType::kRevolute: p->set_type(v1::JOINT_TYPE_REVOLUTE); break;
      case JointType::kPrismatic: p->set_type(v1::JOINT_TYPE_PRISMATIC); break;
      case JointType::kBall: p->set_type(v1::JOINT_TYPE_BALL); break;
      case JointType::kFree: p->set_type(v1::JOINT_TYPE_FREE); break;
    }
    p->mutable_position()->set_x(f.position.x());
    p->mutable_position()->set_y(f.position.y());
    p->mutable_position()->set_z(f.position.z());
    p->mutable_orientation()->set_w(f.orientation.w());
    p->mutable_orientation()->set_x(f.orientation.x());
    p->mutable_orientation()->set_y(f.orientation.y());
    p->mutable_orientation()->set_z(f.orientation.z());
    p->mutable_axis()->set_x(f.axis.x());
    p->mutable_axis()->set_y(f.axis.y());
    p->mutable_axis()->set_z(f.axis.z());
    for (double v : f.lower) p->add_lower(v);
    for (double v : f.upper) p->add_upper(v);
    if (f.mimic) {
      p->mutable_mimic()->set_leader(f.mimic->leader);
      p->mutable_mimic()->set_multiplier(f.mimic->multiplier);
      p->mutable_mimic()->set_offset(f.mimic->offset);
    }
  }
  return out;
}

std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  std::string dir = env != nullptr ? env : KIN_DEFAULT_MODELS_DIR;
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return "";
  return dir;
}

std::string ReadFileOrEmpty(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace kin::testing
