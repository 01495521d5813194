// SPDX-License-Identifier: Apache-2.0
// File: tests/support/files.cc

#include "tests/support/files.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace kin::testing {

TempDir::TempDir() {
  char tmpl[] = "/tmp/kin-test-XXXXXX";
  const char* p = ::mkdtemp(tmpl);
  path_ = p != nullptr ? p : "";
}

TempDir::~TempDir() {
  if (path_.empty()) return;
  std::string out;
  RunCommand("rm -rf '" + path_ + "'", &out);
}

bool WriteFile(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary);
  out << contents;
  return static_cast<bool>(out);
}

std::string ReadFileOrEmpty(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int RunCommand(const std::string& command, std::string* output, Capture capture) {
  output->clear();
  const std::string line =
      capture == Capture::kStdoutAndStderr ? "(" + command + ") 2>&1" : command;
  FILE* pipe = ::popen(line.c_str(), "r");
  if (pipe == nullptr) return -1000;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
  const int status = ::pclose(pipe);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return -WTERMSIG(status);
  return -1;
}

CommandResult RunAll(const std::string& command) {
  CommandResult r;
  r.status = RunCommand(command, &r.output);
  return r;
}

CommandResult RunStdout(const std::string& command) {
  CommandResult result;
  result.status = RunCommand(command, &result.output, Capture::kStdout);
  return result;
}

std::string ModelsDir() {
  const char* env = std::getenv("KIN_MODELS_DIR");
  std::string dir = env != nullptr ? env : KIN_DEFAULT_MODELS_DIR;
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return "";
  return dir;
}

}  // namespace kin::testing
