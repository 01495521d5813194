// File: tests/integration/server_process.h
//
// Test support: starts the real kinematics-server binary on a free loopback port (it binds
// 127.0.0.1:0 and reports the port through --port_file), waits until it answers health checks,
// and stops it with SIGTERM. Also a proto form of the library's skeletons (written here,
// independently of the server's converter) and the models directory lookup.

#ifndef KINEMATICS_TESTS_INTEGRATION_SERVER_PROCESS_H_
#define KINEMATICS_TESTS_INTEGRATION_SERVER_PROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

#include "kinematics/skeleton.h"
#include "kinematics/v1/kinematics.pb.h"

namespace kin::testing {

class ServerProcess {
 public:
  // Starts the server with `flags` (besides --listen / --port_file). Check ok() afterwards.
  // With `probe_health` (plaintext servers) it also waits for SERVING.
  explicit ServerProcess(std::vector<std::string> flags = {}, bool probe_health = true);
  ~ServerProcess();

  bool ok() const { return port_ > 0; }
  std::string address() const;
  pid_t pid() const { return pid_; }
  // Sends SIGTERM and waits; returns the exit status (or -1 when killed by a signal).
  int Stop();
  // Sends `signal` without waiting.
  void Signal(int signal);
  // Waits for the process; returns the exit status (-1 for a signal).
  int Wait();

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string port_file_;
  bool exited_ = false;
  int status_ = 0;
};

// Proto form of a library skeleton (every field set).
::kinematics::v1::Skeleton ToProto(const Skeleton& skeleton);

// The shared models directory ($KIN_MODELS_DIR, else KIN_DEFAULT_MODELS_DIR); "" when absent.
std::string ModelsDir();
// Contents of a file, "" when unreadable.
std::string ReadFileOrEmpty(const std::string& path);

}  // namespace kin::testing

#endif  // KINEMATICS_TESTS_INTEGRATION_SERVER_PROCESS_H_
