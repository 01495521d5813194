// SPDX-License-Identifier: Apache-2.0
// File: tests/support/server_process.h
//
// Test support shared by every suite that talks to the real server: a kinematics-server child
// process on 127.0.0.1 (a free port, or a chosen one so a restarted server comes back on the
// same address; the bound port read from --port_file), its stderr and stdout in a log file,
// stopped by any signal and inspected (/proc/PID/status memory, /proc/PID/stat CPU time).
//
// Whatever test owns one fails, with the server's log, when the server printed a sanitizer
// report; and a failing test gets the server's log on its output.

#ifndef KINEMATICS_TESTS_SUPPORT_SERVER_PROCESS_H_
#define KINEMATICS_TESTS_SUPPORT_SERVER_PROCESS_H_

#include <signal.h>
#include <sys/types.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/time/time.h"

namespace kin::testing {

// The server binary (compiled in by CMake; $KIN_SERVER_BINARY overrides).
std::string ServerBinary();
// The CLI binary (compiled in by CMake; $KIN_CLI_BINARY overrides).
std::string CliBinary();

// A grpc deadline `d` from now.
std::chrono::system_clock::time_point DeadlineIn(absl::Duration d);

// ServerOptions
struct ServerOptions {
  std::vector<std::string> flags;  // besides --listen / --port_file
  int port = 0;                    // 0: a free port
  // Channel credentials used to probe health; null: plaintext. The port file is written only
  // once the server is SERVING, so the probe is a second check.
  std::shared_ptr<grpc::ChannelCredentials> probe_credentials;
  bool probe_health = true;
  // Also open the HTTP port (--http_listen on a free loopback port); read with http_port().
  bool http = false;
  absl::Duration start_timeout = absl::Seconds(30);
};

// Options with just `flags`.
inline ServerOptions WithFlags(std::vector<std::string> flags) {
  ServerOptions o;
  o.flags = std::move(flags);
  return o;
}

// ServerProcess
class ServerProcess {
 public:
  explicit ServerProcess(ServerOptions options = {});
  // A server with `flags`, otherwise the default options.
  explicit ServerProcess(std::vector<std::string> flags) : ServerProcess(WithFlags(flags)) {}
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // True once the server is listening (and SERVING, when probed).
  bool ok() const { return port_ > 0; }
  int port() const { return port_; }
  std::string address() const;
  // The HTTP port (ServerOptions::http), 0 when off or not yet written.
  int http_port() const { return http_port_; }
  pid_t pid() const { return pid_; }
  // Sends `signal` without waiting.
  void Signal(int signal);
  // Waits for the process (at most `timeout`); returns the exit status, -signal when killed
  // by a signal, or -1000 on timeout (the process is then killed).
  int Wait(absl::Duration timeout = absl::Seconds(30));
  // Signal, then Wait: 0 for a clean exit.
  int Stop(int signal = SIGTERM, absl::Duration timeout = absl::Seconds(30));
  // True while the process has not exited.
  bool Alive();
  // The server's stderr and stdout so far.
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
  std::string http_port_file_;
  int http_port_ = 0;
  std::string log_file_;
  bool exited_ = false;
  int status_ = 0;
};

// StartSharedServer / StopSharedServer: the server a whole test suite shares, for its
// SetUpTestSuite / TearDownTestSuite. Start adds a test failure when the server does not start
// (the suite's tests then fail on a null server); Stop expects a clean exit and resets it.
ServerProcess* StartSharedServer(std::vector<std::string> flags);
void StopSharedServer(ServerProcess*& server);

// The body of GET `path` on 127.0.0.1:`port` (HTTP/1.1), empty unless the answer is 200.
std::string HttpGetOrEmpty(int port, const std::string& path);

// The value of the sample `name{labels}` (written exactly as the exposition writes it) in a
// Prometheus text exposition; -1 when absent.
double PrometheusSample(const std::string& text, const std::string& name_and_labels);

}  // namespace kin::testing

#endif  // KINEMATICS_TESTS_SUPPORT_SERVER_PROCESS_H_
