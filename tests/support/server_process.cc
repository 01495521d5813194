// SPDX-License-Identifier: Apache-2.0
// File: tests/support/server_process.cc

#include "tests/support/server_process.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <httplib.h>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/support/files.h"

namespace kin::testing {

std::string ServerBinary() {
  const char* env = std::getenv("KIN_SERVER_BINARY");
  return env != nullptr ? env : KIN_SERVER_BINARY;
}

std::string CliBinary() {
  const char* env = std::getenv("KIN_CLI_BINARY");
  return env != nullptr ? env : KIN_CLI_BINARY;
}

std::chrono::system_clock::time_point DeadlineIn(absl::Duration d) {
  return std::chrono::system_clock::now() + absl::ToChronoMicroseconds(d);
}

ServerProcess::ServerProcess(ServerOptions options) {
  static int counter = 0;
  const std::string stem = absl::StrCat("/tmp/kin-server-", getpid(), "-", ++counter);
  port_file_ = stem + ".port";
  http_port_file_ = stem + ".http_port";
  log_file_ = stem + ".log";
  ::unlink(port_file_.c_str());
  ::unlink(http_port_file_.c_str());
  std::vector<std::string> args = {ServerBinary(),
                                   absl::StrCat("--listen=127.0.0.1:", options.port),
                                   "--port_file=" + port_file_};
#if defined(KIN_UNDER_TSAN)
  // Under ThreadSanitizer sending an answer takes longer than the default 20 ms IK margin.
  args.push_back("--ik_deadline_margin_ms=300");
#endif
  if (options.http) {
    args.push_back("--http_listen=127.0.0.1:0");
    args.push_back("--http_port_file=" + http_port_file_);
  }
  args.insert(args.end(), options.flags.begin(), options.flags.end());
  pid_ = fork();
  if (pid_ == 0) {
    // Die with the test: a test process that crashes (or is halted by a sanitizer) must not
    // leave its server running, holding CTest's output pipe open until the timeout.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    const int fd = ::open(log_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 2);
      ::dup2(fd, 1);
      ::close(fd);
    }
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const absl::Time until = absl::Now() + options.start_timeout;
  int port = 0;
  while (port == 0 && absl::Now() < until) {
    std::ifstream in(port_file_);
    if (!(in >> port)) port = 0;
    if (port == 0) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        status_ = status;
        return;
      }
      absl::SleepFor(absl::Milliseconds(10));
    }
  }
  if (port == 0) return;
  if (options.probe_health) {
    grpc::ChannelArguments args;
    auto channel = grpc::CreateCustomChannel(
        absl::StrCat("127.0.0.1:", port),
        options.probe_credentials ? options.probe_credentials : grpc::InsecureChannelCredentials(),
        args);
    auto stub = grpc::health::v1::Health::NewStub(channel);
    bool serving = false;
    while (!serving && absl::Now() < until) {
      grpc::ClientContext ctx;
      ctx.set_deadline(DeadlineIn(absl::Seconds(2)));
      grpc::health::v1::HealthCheckRequest req;
      grpc::health::v1::HealthCheckResponse resp;
      if (stub->Check(&ctx, req, &resp).ok() &&
          resp.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
        serving = true;
      } else {
        absl::SleepFor(absl::Milliseconds(20));
      }
    }
    if (!serving) return;
  }
  if (options.http) {
    // The server writes the HTTP port file before the gRPC one; an empty read is a failure.
    std::ifstream in(http_port_file_);
    if (!(in >> http_port_)) return;
  }
  port_ = port;
}

ServerProcess::~ServerProcess() {
  // A sanitizer report inside the server (it halts on the first one) would otherwise show only
  // as a client-side "Socket closed"; name it, with the server's log, in whatever test ran it.
  const std::string text = log();
  for (const char* marker : {"WARNING: ThreadSanitizer", "ERROR: AddressSanitizer",
                             "ERROR: LeakSanitizer", "runtime error:"}) {
    if (text.find(marker) != std::string::npos) {
      ADD_FAILURE() << "the server reported \"" << marker << "\"; its log:\n" << text;
      break;
    }
  }
  if (::testing::Test::HasFailure() && !text.empty()) {
    constexpr size_t kTail = 8192;
    std::fprintf(stderr, "--- kinematics-server log%s (%s) ---\n%s\n--- end of log ---\n",
                 text.size() > kTail ? ", last 8 KiB" : "", address().c_str(),
                 text.substr(text.size() > kTail ? text.size() - kTail : 0).c_str());
  }
  if (pid_ > 0 && !exited_) {
    ::kill(pid_, SIGKILL);
    Wait();
  }
  ::unlink(port_file_.c_str());
  ::unlink(http_port_file_.c_str());
  ::unlink(log_file_.c_str());
}

std::string ServerProcess::address() const { return absl::StrCat("127.0.0.1:", port_); }

void ServerProcess::Signal(int signal) {
  if (pid_ > 0 && !exited_) ::kill(pid_, signal);
}

bool ServerProcess::Alive() {
  if (pid_ <= 0 || exited_) return false;
  int status;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    exited_ = true;
    status_ = status;
    return false;
  }
  return true;
}

int ServerProcess::Wait(absl::Duration timeout) {
  const absl::Time until = absl::Now() + timeout;
  while (!exited_) {
    if (!Alive()) break;
    if (absl::Now() >= until) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
      exited_ = true;
      return -1000;
    }
    absl::SleepFor(absl::Milliseconds(5));
  }
  if (WIFEXITED(status_)) return WEXITSTATUS(status_);
  if (WIFSIGNALED(status_)) return -WTERMSIG(status_);
  return -1;
}

int ServerProcess::Stop(int signal, absl::Duration timeout) {
  Signal(signal);
  return Wait(timeout);
}

std::string ServerProcess::log() const { return ReadFileOrEmpty(log_file_); }

namespace {

long StatusFieldKb(pid_t pid, const char* field) {
  std::ifstream in(absl::StrCat("/proc/", pid, "/status"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field, 0) == 0) {
      std::vector<std::string> parts = absl::StrSplit(line.substr(std::string(field).size()),
                                                      absl::ByAnyChar(" \t"), absl::SkipEmpty());
      long kb = -1;
      if (!parts.empty() && absl::SimpleAtoi(parts[0], &kb)) return kb;
    }
  }
  return -1;
}

}  // namespace

long ServerProcess::VmRssKb() const { return StatusFieldKb(pid_, "VmRSS:"); }
long ServerProcess::VmHwmKb() const { return StatusFieldKb(pid_, "VmHWM:"); }

double ServerProcess::CpuSeconds() const {
  const std::string stat = ReadFileOrEmpty(absl::StrCat("/proc/", pid_, "/stat"));
  // Fields after the ")" that closes the command name: state is field 3; utime 14, stime 15.
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return -1;
  std::vector<std::string> f = absl::StrSplit(stat.substr(close + 2), ' ');
  if (f.size() < 13) return -1;
  double utime = 0, stime = 0;
  if (!absl::SimpleAtod(f[11], &utime) || !absl::SimpleAtod(f[12], &stime)) return -1;
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

ServerProcess* StartSharedServer(std::vector<std::string> flags) {
  auto* server = new ServerProcess(std::move(flags));
  if (!server->ok()) {
    ADD_FAILURE() << "kinematics-server did not start: " << server->log();
    delete server;
    return nullptr;
  }
  return server;
}

void StopSharedServer(ServerProcess*& server) {
  if (server == nullptr) return;
  EXPECT_EQ(server->Stop(), 0) << server->log();
  delete server;
  server = nullptr;
}

std::string HttpGetOrEmpty(int port, const std::string& path) {
  httplib::Client http("127.0.0.1", port);
  http.set_connection_timeout(5);
  http.set_read_timeout(10);
  httplib::Result r = http.Get(path);
  return r && r->status == 200 ? r->body : std::string();
}

double PrometheusSample(const std::string& text, const std::string& name_and_labels) {
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (absl::StartsWith(line, name_and_labels + " ")) {
      double v = -1;
      if (!absl::SimpleAtod(line.substr(name_and_labels.size() + 1), &v)) return -1;
      return v;
    }
  }
  return -1;
}

}  // namespace kin::testing
