// SPDX-License-Identifier: Apache-2.0
// File: tests/support/files.h
//
// Test support shared by every suite: a scratch directory, whole-file read and write, a shell
// command with its output, and where the test inputs live (the shared robot models).

#ifndef KINEMATICS_TESTS_SUPPORT_FILES_H_
#define KINEMATICS_TESTS_SUPPORT_FILES_H_

#include <string>

namespace kin::testing {

// TempDir: a fresh directory under /tmp, removed (with its contents) on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Writes `contents` to `path`; false on failure.
bool WriteFile(const std::string& path, const std::string& contents);
// The contents of `path`, "" when unreadable.
std::string ReadFileOrEmpty(const std::string& path);

// Which of a command's output streams RunCommand captures.
enum class Capture { kStdoutAndStderr, kStdout };

// Runs a shell command line, its output into `*output`; returns the exit status, -signal when
// it was killed by a signal, -1000 when it could not be started.
int RunCommand(const std::string& command, std::string* output,
               Capture capture = Capture::kStdoutAndStderr);

// A command's exit status (as RunCommand's) and its stdout alone.
struct CommandResult {
  int status;
  std::string output;
};
CommandResult RunStdout(const std::string& command);
// A command's exit status (as RunCommand's) and its stdout and stderr together.
CommandResult RunAll(const std::string& command);

// The shared models directory ($KIN_MODELS_DIR, else the one next to the checkout); "" when it
// is absent (tests that need it skip, saying so).
std::string ModelsDir();

}  // namespace kin::testing

#endif  // KINEMATICS_TESTS_SUPPORT_FILES_H_
