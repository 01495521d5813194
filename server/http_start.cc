// SPDX-License-Identifier: Apache-2.0
// File: server/http_start.cc

#include "server/http_start.h"

#include <unistd.h>

#include <string>
#include <utility>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "kinematics/text.h"
#include "server/log.h"
#include "server/tls.h"

ABSL_FLAG(std::string, http_listen, "",
          "The HTTP port (metrics, JSON API, viewer): PORT (on 127.0.0.1) or HOST:PORT; empty: "
          "off. A reachable address needs --plaintext (no TLS on this port).");
ABSL_FLAG(std::string, http_static_dir, "auto",
          "Static files served at / on the HTTP port (the viewer): a directory; auto: the "
          "viewer installed with the server (PREFIX/share/kinematics/viewer, or the source "
          "tree's web/viewer/dist for a build-tree binary) when present; none: no files.");
namespace kin::server {
namespace {

// StaticDir: the directory --http_static_dir names ("" for none). `auto` looks for the viewer
// beside the binary: installed (BIN/../share/kinematics/viewer), then in the source tree the
// binary was built from (KIN_SOURCE_VIEWER_DIR), and is "" when neither holds an index.html.
// kInvalidArgument for a named directory without an index.html.
absl::StatusOr<std::string> StaticDir() {
  const std::string flag = absl::GetFlag(FLAGS_http_static_dir);
  const auto has_index = [](const std::string& dir) {
    return ::access((dir + "/index.html").c_str(), R_OK) == 0;
  };
  if (flag == "none" || flag.empty()) return std::string();
  if (flag != "auto") {
    if (!has_index(flag)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--http_static_dir=", Echo(flag), " has no readable index.html"));
    }
    return flag;
  }
  std::vector<std::string> candidates;
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    std::string bin(exe, static_cast<size_t>(n));
    bin.resize(bin.rfind('/'));
    candidates.push_back(bin + "/../share/kinematics/viewer");
  }
  candidates.push_back(KIN_SOURCE_VIEWER_DIR);
  for (const std::string& dir : candidates) {
    if (has_index(dir)) return dir;
  }
  return std::string();
}

}  // namespace

absl::StatusOr<HttpPort> StartHttpPort(grpc::Server& server, size_t max_message_bytes,
                                       bool plaintext, ServiceMetrics* metrics,
                                       std::function<bool()> serving) {
  std::string listen = absl::GetFlag(FLAGS_http_listen);
  if (listen.empty()) return HttpPort{};
  if (listen.find(':') == std::string::npos) listen = absl::StrCat("127.0.0.1:", listen);
  const size_t colon = listen.rfind(':');
  HttpGatewayOptions http;
  http.host = listen.substr(0, colon);
  if (!absl::SimpleAtoi(listen.substr(colon + 1), &http.port) || http.port < 0 ||
      http.port > 65535 || http.host.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--http_listen=", Echo(absl::GetFlag(FLAGS_http_listen)), " is not PORT or HOST:PORT"));
  }
  if (!IsLoopbackAddress(listen) && !plaintext) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--http_listen=", listen,
        " is reachable from other machines and the HTTP port has no TLS: pass --plaintext to "
        "serve it anyway (behind a TLS-terminating proxy), or listen on 127.0.0.1"));
  }
  absl::StatusOr<std::string> static_dir = StaticDir();
  if (!static_dir.ok()) return static_dir.status();
  http.static_dir = *std::move(static_dir);
  http.max_body_bytes = max_message_bytes;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(static_cast<int>(max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(max_message_bytes));
  auto gateway = std::make_unique<HttpGateway>(server.InProcessChannel(args), metrics,
                                               std::move(serving), http);
  absl::StatusOr<int> port = gateway->Start();
  if (!port.ok()) return port.status();
  LogLine(absl::StrCat("HTTP on ", http.host, ":", *port, ": /metrics, /healthz, POST /v1/<Method>",
                       http.static_dir.empty() ? "" : ", the viewer at / (from ", http.static_dir,
                       ")"));
  return HttpPort{std::move(gateway), *port};
}

}  // namespace kin::server
