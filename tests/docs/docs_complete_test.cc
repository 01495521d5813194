// SPDX-License-Identifier: Apache-2.0
// File: tests/docs/docs_complete_test.cc
//
// Keeps the reference pages complete: every flag kinematics-cli defines (absl's --helpfull, the
// flags from client/cli_*.cc) appears as `--NAME` in docs/cli.md, and every message, field, enum
// and enum value of kinematics/v1/kinematics.proto (walked from the generated descriptor) appears
// in docs/api.md — a field under its own message's heading. Adding a flag or a proto field
// without documenting it fails here.

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "kinematics/v1/kinematics.pb.h"
#include "tests/support/files.h"
#include "tests/support/server_process.h"

namespace kin {
namespace {

namespace pb = ::google::protobuf;

std::string ReadDoc(const std::string& name) {
  std::ifstream in(std::string(KIN_DOCS_DIR) + "/" + name);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The flags absl lists under "Flags from .../client/cli_*.cc" in `--helpfull`.
std::set<std::string> CliFlags() {
  const testing::CommandResult r = testing::RunStdout(testing::CliBinary() + " --helpfull");
  std::set<std::string> flags;
  bool ours = false;
  for (absl::string_view line : absl::StrSplit(r.output, '\n')) {
    if (absl::StartsWith(line, "  Flags from ")) {
      ours = absl::StrContains(line, "client/cli_");
      continue;
    }
    if (!ours) continue;
    absl::string_view rest = line;
    if (!absl::ConsumePrefix(&rest, "    --")) continue;
    flags.insert(std::string(rest.substr(0, rest.find_first_of(" ("))));
  }
  return flags;
}

TEST(DocsComplete, EveryCliFlagIsInCliMd) {
  const std::string doc = ReadDoc("cli.md");
  ASSERT_FALSE(doc.empty()) << "docs/cli.md missing";
  const std::set<std::string> flags = CliFlags();
  // The CLI defines ~70 flags; far fewer means --helpfull's format changed under the parser.
  ASSERT_GT(flags.size(), 50u) << "could not read the flags from kinematics-cli --helpfull";
  for (const std::string& f : flags) {
    EXPECT_TRUE(absl::StrContains(doc, "`--" + f + "`") || absl::StrContains(doc, "`--" + f + "="))
        << "--" << f << " is not documented in docs/cli.md (write it as `--" << f << "`)";
  }
}

// The section of `doc` under the heading that names `title` in backticks (up to the next
// heading of the same or a higher level); empty when there is no such heading.
std::string Section(const std::string& doc, const std::string& title) {
  std::vector<std::string> lines = absl::StrSplit(doc, '\n');
  std::string out;
  int level = 0;
  for (const std::string& line : lines) {
    const size_t hashes = line.find_first_not_of('#');
    const bool heading = hashes > 0 && hashes != std::string::npos && line[hashes] == ' ';
    if (level > 0 && heading && static_cast<int>(hashes) <= level) break;
    if (level > 0) {
      out += line + "\n";
      continue;
    }
    if (heading && absl::StrContains(line, "`" + title + "`")) level = static_cast<int>(hashes);
  }
  return out;
}

void CheckEnum(const std::string& doc, const pb::EnumDescriptor* e, const std::string& title) {
  const std::string section = Section(doc, title);
  EXPECT_FALSE(section.empty()) << "docs/api.md: no heading naming `" << title << "`";
  for (int i = 0; i < e->value_count(); ++i) {
    EXPECT_TRUE(absl::StrContains(section, "`" + e->value(i)->name() + "`"))
        << "docs/api.md: enum value " << e->value(i)->name() << " of " << title;
  }
}

void CheckMessage(const std::string& doc, const pb::Descriptor* m, const std::string& title) {
  const std::string section = Section(doc, title);
  EXPECT_FALSE(section.empty()) << "docs/api.md: no heading naming `" << title << "`";
  for (int i = 0; i < m->field_count(); ++i) {
    EXPECT_TRUE(absl::StrContains(section, "`" + m->field(i)->name() + "`"))
        << "docs/api.md: field " << m->field(i)->name() << " of " << title
        << " is not in its section";
  }
  for (int i = 0; i < m->nested_type_count(); ++i) {
    CheckMessage(doc, m->nested_type(i), title + "." + m->nested_type(i)->name());
  }
  for (int i = 0; i < m->enum_type_count(); ++i) {
    CheckEnum(doc, m->enum_type(i), title + "." + m->enum_type(i)->name());
  }
}

TEST(DocsComplete, EveryProtoFieldIsInApiMd) {
  const std::string doc = ReadDoc("api.md");
  ASSERT_FALSE(doc.empty()) << "docs/api.md missing";
  const pb::FileDescriptor* file = ::kinematics::v1::SkeletonInfo::descriptor()->file();
  ASSERT_GT(file->message_type_count(), 20);
  for (int i = 0; i < file->message_type_count(); ++i) {
    CheckMessage(doc, file->message_type(i), file->message_type(i)->name());
  }
  for (int i = 0; i < file->enum_type_count(); ++i) {
    CheckEnum(doc, file->enum_type(i), file->enum_type(i)->name());
  }
  for (int s = 0; s < file->service_count(); ++s) {
    for (int i = 0; i < file->service(s)->method_count(); ++i) {
      EXPECT_FALSE(Section(doc, file->service(s)->method(i)->name()).empty())
          << "docs/api.md: no heading naming the RPC `" << file->service(s)->method(i)->name()
          << "`";
    }
  }
}

}  // namespace
}  // namespace kin
