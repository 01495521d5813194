// SPDX-License-Identifier: Apache-2.0
// File: client/cli_commands.h
//
// The command table of kinematics-cli: one entry per subcommand with its one-line summary, usage,
// the flags it reads, an example and its handler. main() (cli_main.cc) parses the flags, finds the
// command here and runs it; the help is printed from the same table, so the two cannot drift apart.

#ifndef KINEMATICS_CLIENT_CLI_COMMANDS_H_
#define KINEMATICS_CLIENT_CLI_COMMANDS_H_

#include <string>
#include <vector>

#include "absl/strings/string_view.h"
#include "kinematics/client.h"

namespace kin::cli {

// CommandContext: what a handler works with.
struct CommandContext {
  client::KinematicsClient& client;
  std::vector<std::string> args;  // positional arguments after the command name
};

// Command: one subcommand.
struct Command {
  const char* name;
  const char* summary;             // one line
  const char* usage;               // after "kinematics-cli [global flags] "
  std::vector<const char*> flags;  // the flags it reads, without "--" (besides the global ones)
  const char* example;
  bool has_table;                       // --output=table is available
  int (*run)(CommandContext& context);  // returns the exit status
};

// AddMotionCommands: the motion tools' commands (cli_motion.cc).
void AddMotionCommands(std::vector<Command>* commands);

// Commands: every subcommand, in the order the help lists them.
const std::vector<Command>& Commands();

// FindCommand: the command called `name`, or null.
const Command* FindCommand(absl::string_view name);

// GlobalFlags: the flags every command reads (connection and output), without "--".
const std::vector<const char*>& GlobalFlags();

}  // namespace kin::cli

#endif  // KINEMATICS_CLIENT_CLI_COMMANDS_H_
