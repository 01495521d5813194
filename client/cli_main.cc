// SPDX-License-Identifier: Apache-2.0
// File: client/cli_main.cc
//
// kinematics-cli: command-line client of the kinematics service.
//
//   kinematics-cli [global flags] COMMAND [ARGS] [flags]
//   kinematics-cli --help | help [COMMAND] | COMMAND --help
//
// The commands, their flags and an example each are in the command table (cli_commands.cc) and
// printed by --help. Answers are JSON on stdout by default (protobuf's JSON mapping of
// kinematics.v1 messages, snake_case field names), or tables with --output=table. Exit status 0 on
// success; 2 when the command line cannot be understood (unknown command, a flag value outside its
// set); otherwise the status code of the error (the gRPC code, or 1), with "error: CODE: message"
// and a "hint:" line saying what to do next on stderr.

#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/reflection.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/cli_commands.h"
#include "client/cli_flags.h"
#include "client/cli_output.h"
#include "kinematics/client.h"
#include "kinematics/file.h"
#include "kinematics/version.h"

namespace {

using kin::cli::Command;
using kin::cli::Commands;

std::string CommandNames() {
  std::vector<std::string> names;
  for (const Command& c : Commands()) names.push_back(c.name);
  return absl::StrJoin(names, ", ");
}

// "  --name=DEFAULT  help (one of: a, b)" for one flag.
void PrintFlag(const char* name) {
  const absl::CommandLineFlag* flag = absl::FindCommandLineFlag(name);
  if (flag == nullptr) return;
  const std::string value = flag->DefaultValue();
  std::string line = absl::StrCat("  --", name, "=", value.empty() ? "\"\"" : value);
  if (line.size() < 30) line.resize(30, ' ');
  absl::StrAppend(&line, " ", flag->Help());
  if (std::vector<std::string> values = kin::cli::AcceptedValues(name); !values.empty()) {
    absl::StrAppend(&line, " One of: ", absl::StrJoin(values, ", "), ".");
  }
  std::cout << line << "\n";
}

void PrintGlobalFlags() {
  std::cout << "\nGlobal flags (every command):\n";
  for (const char* f : kin::cli::GlobalFlags()) PrintFlag(f);
}

int PrintMainHelp() {
  std::cout << "kinematics-cli: command-line client of the kinematics service (kinematics.v1).\n\n"
               "Usage: kinematics-cli [global flags] COMMAND [ARGS] [flags]\n"
               "       kinematics-cli help COMMAND   (or COMMAND --help): its flags and an "
               "example\n\nCommands:\n";
  for (const Command& c : Commands()) {
    std::cout << absl::StrCat("  ", c.name, std::string(16 - std::strlen(c.name), ' '), c.summary,
                              "\n", std::string(18, ' '), "e.g. ", c.example, "\n");
  }
  PrintGlobalFlags();
  std::cout << "\nAnswers are JSON (the default, for scripts) or tables with --output=table.\n"
               "Exit status: 0 ok, 2 a command line that cannot be understood, else the gRPC "
               "code of the error.\nAll flags, absl's form: kinematics-cli --helpfull\n";
  return 0;
}

int PrintCommandHelp(const Command& c) {
  std::cout << "kinematics-cli " << c.name << ": " << c.summary << "\n\n"
            << "Usage: kinematics-cli [global flags] " << c.usage << "\n";
  if (!c.flags.empty()) std::cout << "\nFlags:\n";
  for (const char* f : c.flags) PrintFlag(f);
  PrintGlobalFlags();
  std::cout << "\nOutput: JSON" << (c.has_table ? ", or a table with --output=table" : " only")
            << "\n\nExample:\n  " << c.example << "\n";
  return 0;
}

int UnknownCommand(const std::string& name) {
  return kin::cli::FailUsage(absl::InvalidArgumentError(
      absl::StrCat("unknown command '", name, "'; the commands are: ", CommandNames())));
}

// Removes -h / --help / -help (before a "--") from argv; true when one was there.
bool TakeHelpFlag(std::vector<char*>* argv) {
  bool help = false;
  for (size_t i = 1; i < argv->size();) {
    const std::string a = (*argv)[i];
    if (a == "--") break;
    if (a == "-h" || a == "--help" || a == "-help") {
      help = true;
      argv->erase(argv->begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
    }
  }
  return help;
}

// The client of the global flags (address, deadline, TLS, service config).
absl::StatusOr<std::unique_ptr<kin::client::KinematicsClient>> MakeClient() {
  kin::client::ClientOptions options;
  options.default_deadline = absl::Milliseconds(absl::GetFlag(FLAGS_deadline_ms));
  if (!absl::GetFlag(FLAGS_tls_ca).empty() || absl::GetFlag(FLAGS_tls) ||
      !absl::GetFlag(FLAGS_tls_cert).empty()) {
    kin::client::TlsOptions tls{absl::GetFlag(FLAGS_tls_ca), absl::GetFlag(FLAGS_tls_cert),
                                absl::GetFlag(FLAGS_tls_key)};
    absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> creds =
        kin::client::MakeTlsCredentials(tls);
    if (!creds.ok()) return creds.status();
    options.credentials = *creds;
  }
  const std::string flag = absl::GetFlag(FLAGS_service_config);
  std::string service_config = flag;
  if (absl::StartsWith(flag, "@")) {
    absl::StatusOr<std::string> text = kin::ReadFile(flag.substr(1));
    if (!text.ok()) return text.status();
    service_config = *std::move(text);
  }
  if (absl::Status s = kin::client::ValidateServiceConfig(service_config); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--service_config=", flag, ": ", s.message()));
  }
  options.service_config_json = service_config;
  return std::make_unique<kin::client::KinematicsClient>(absl::GetFlag(FLAGS_server), options);
}

// Runs the command named by the positional arguments `args` (args[0] is the program).
int Dispatch(const std::vector<char*>& args, bool help) {
  if (args.size() < 2) {
    if (help) return PrintMainHelp();
    return kin::cli::FailUsage(absl::InvalidArgumentError(
        absl::StrCat("missing command; the commands are: ", CommandNames())));
  }
  std::string name = args[1];
  if (name == "help") {
    if (args.size() < 3) return PrintMainHelp();
    name = args[2];
    help = true;
  }
  const Command* command = kin::cli::FindCommand(name);
  if (command == nullptr) return UnknownCommand(name);
  if (help) return PrintCommandHelp(*command);
  kin::cli::SetErrorContext(command->name);
  if (absl::Status s = kin::cli::ValidateEnumFlags(); !s.ok()) return kin::cli::FailUsage(s);
  if (kin::cli::Output() == kin::cli::OutputFormat::kTable && !command->has_table) {
    return kin::cli::FailUsage(absl::InvalidArgumentError(
        absl::StrCat("--output=table: `", command->name, "` prints JSON only; drop --output")));
  }
  absl::StatusOr<std::unique_ptr<kin::client::KinematicsClient>> client = MakeClient();
  if (!client.ok()) return kin::cli::Fail(client.status());
  kin::cli::CommandContext context{**client, {args.begin() + 2, args.end()}};
  return command->run(context);
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "kinematics-cli [global flags] COMMAND [ARGS] [flags]; kinematics-cli --help lists the "
      "commands");
  absl::FlagsUsageConfig usage;
  usage.version_string = [] { return absl::StrCat("kinematics-cli ", kin::kVersion, "\n"); };
  absl::SetFlagsUsageConfig(usage);
  std::vector<char*> argv_left(argv, argv + argc);
  const bool help = TakeHelpFlag(&argv_left);
  std::vector<char*> args =
      absl::ParseCommandLine(static_cast<int>(argv_left.size()), argv_left.data());
  return Dispatch(args, help);
}
