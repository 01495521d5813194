// File: tests/reliability/rel_support.h
//
// Support for the reliability and security tests: a kinematics-server child process that can be
// started on a chosen loopback port (so a restarted server comes back on the same address),
// killed with any signal and inspected (/proc/PID/status memory, /proc/PID/stat CPU time, its
// stderr log); skeleton builders written here, independently of the server's converter; and a
// scratch directory.

#ifndef KINEMATICS_TESTS_RELIABILITY_REL_SUPPORT_H_
#define KINEMATICS_TESTS_RELIABILITY_REL_SUPPORT_H_

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/time/time.h"
#include "kinematics/v1/kinematics.grpc.pb.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::reliability {

namespace v1 = ::kinematics::v1;

// The server binary (compiled in by CMake; $KIN_SERVER_BINARY overrides).
std::string ServerBinary();
// The CLI binary (compiled in by CMake; $KIN_CLI_BINARY overrides).
std::string CliBinary();

// ServerOptions
struct ServerOptions {
  std::vector<std::string> flags;  // besides --listen / --port_file
  int port = 0;                    // 0: a free port
  // Channel credentials used to probe health; null: plaintext. The port file is written only
  // once the server is SERVING, so the probe is a second check.
  std::shared_ptr<grpc::ChannelCredentials> probe_credentials;
  bool probe_health = true;
  absl::Duration start_timeout = absl::Seconds(30);
};

// Options with just `flags`.
inline ServerOptions WithFlags(std::vector<std::string> flags) {
  ServerOptions o;
  o.flags = std::move(flags);
  return o;
}

// ServerProcess
//
// A kinematics-server child on 127.0.0.1. Its stderr goes to a log file (see log()).
class ServerProcess {
 public:
  explicit ServerProcess(ServerOptions options = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  bool ok() const { return port_ > 0; }
  int port() const { return port_; }
  std::string address() const;
  pid_t pid() const { return pid_; }
  // Sends `signal` without waiting.
  void Signal(int signal);
  // Waits for the process (at most `timeout`); returns the exit status, -signal when killed
  // by a signal, or -1000 on timeout (the process is then killed).
  int Wait(absl::Duration timeout = absl::Seconds(30));
  // True while the process has not exited.
  bool Alive();
  // The server's stderr so far.
  std::string log() const;
  // Resident set size and its peak, KiB, from /proc/PID/status; -1 when unavailable.
  long VmRssKb() const;
  long VmHwmKb() const;
  // User + system CPU time consumed so far, seconds (/proc/PID/stat).
  double CpuSeconds() const;

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string port_file_;
  std::string log_file_;
  bool exited_ = false;
  int status_ = 0;
};

// Skeleton builders (proto form).
// A root "base" and a chain of `n` revolute links about z, lengths `length`, names prefixed by
// `prefix`, the last frame followed by a fixed frame "tip".
v1::Skeleton ChainSkeleton(int n, double length = 0.3, const std::string& name = "chain");
// The lecture's 2-link arm (l1 = l2 = 1, frames base, link1, link2, tip).
v1::Skeleton PlanarTwoLink();
// Registers `skeleton` through the raw stub; its id, "" on failure.
std::string RegisterOrEmpty(v1::Kinematics::Stub& stub, const v1::Skeleton& skeleton);

// Scratch directory (created, removed on destruction).
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Writes `contents` to `path`; false on failure.
bool WriteFile(const std::string& path, const std::string& contents);
std::string ReadFileOrEmpty(const std::string& path);

// Runs a shell command line, stdout+stderr into `*output`; returns the exit status, or -signal
// when killed by a signal.
int RunCommand(const std::string& command, std::string* output);

// A grpc deadline `d` from now.
std::chrono::system_clock::time_point DeadlineIn(absl::Duration d);

}  // namespace kin::reliability

#endif  // KINEMATICS_TESTS_RELIABILITY_REL_SUPPORT_H_
