// SPDX-License-Identifier: Apache-2.0
// File: server/server_main.cc
//
// kinematics-server: the Kinematics gRPC service with the standard health service and server
// reflection. Options are absl flags (--help lists them). SIGTERM / SIGINT: stop accepting,
// let calls in flight finish within --grace_period_ms, exit 0. main reads top to bottom: options
// from the flags, credentials, build the server, preload, port file, serve until a signal, stop.

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/ext/channelz_service_plugin.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"
#include "kin_build_info.h"
#include "kinematics/file.h"
#include "kinematics/samples.h"
#include "kinematics/text.h"
#include "kinematics/version.h"
#include "proto/skeleton_file.h"
#include "server/call_interceptor.h"
#include "server/http_gateway.h"
#include "server/http_start.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/service.h"
#include "server/tls.h"

ABSL_FLAG(std::string, listen, "127.0.0.1:50051",
          "Address to listen on (host:port; port 0 picks a free port, see --port_file).");
ABSL_FLAG(std::string, port_file, "",
          "If set, the port actually bound is written to this file once the server serves.");
ABSL_FLAG(int, threads, 0, "CPU worker threads for heavy calls (0: the number of cores).");
ABSL_FLAG(int, max_skeletons, 1024, "Maximum number of cached skeletons (LRU beyond).");
ABSL_FLAG(int, max_cache_mb, 256, "Maximum approximate memory of the skeleton cache, MiB.");
ABSL_FLAG(int, max_dof, 512, "Maximum degrees of freedom of a skeleton (RESOURCE_EXHAUSTED).");
ABSL_FLAG(int, max_frames, 4096, "Maximum number of frames of a skeleton (INVALID_ARGUMENT).");
ABSL_FLAG(int, max_batch, 1 << 20,
          "Maximum configurations per ForwardKinematics call and problems per SolveIk call.");
ABSL_FLAG(int, max_message_mb, 64, "Maximum request and response size, MiB.");
ABSL_FLAG(double, max_ik_timeout_ms, 10000, "Maximum IK time budget a request may ask for, ms.");
ABSL_FLAG(double, ik_deadline_margin_ms, 20,
          "IK under a call deadline stops at least this long before it, more under load (a "
          "tenth of the time left, twice the recent scheduling delay / overshoot peak), at most "
          "half the time left, so that the answer arrives in time.");
ABSL_FLAG(double, default_ik_timeout_ms, 50, "IK time budget when a request gives none, ms.");
ABSL_FLAG(int, max_sessions, 1024, "Maximum concurrent IkSession streams.");
ABSL_FLAG(double, long_task_ms, 2,
          "A call still running on the CPU pool after this long is demoted: it frees its slot "
          "for short calls (and its thread's nice value becomes --long_task_nice); 0: never.");
ABSL_FLAG(int, long_task_nice, 0,
          "Nice value of demoted long calls (0..19). 10 halves the tail latency of short calls "
          "while long ones run, but lets other processes on the host starve the long calls "
          "past their deadlines: use it where the server has its CPUs (or cgroup) to itself.");
ABSL_FLAG(int, max_queue, 4096,
          "Maximum heavy calls waiting for a CPU thread; beyond, RESOURCE_EXHAUSTED (0: no "
          "limit).");
ABSL_FLAG(std::vector<std::string>, skeleton, {},
          "Comma-separated skeleton files to preload: .urdf (URDF), .bvh (BVH) or .json (a "
          "kinematics.v1.Skeleton in protobuf's JSON mapping).");
ABSL_FLAG(bool, preload_samples, true,
          "Preload the built-in samples: planar_2link (the lecture's 2-link arm), "
          "planar_3link, ur5 (DH) and iiwa14 (DH).");
ABSL_FLAG(int, grace_period_ms, 5000,
          "On SIGTERM / SIGINT, time given to calls in flight before they are cancelled; the "
          "process exits when it is over, whatever still runs (a second signal: at once).");
ABSL_FLAG(std::string, offload, "auto",
          "Where handlers run: auto (heavy calls on the CPU pool, cheap ones inline on gRPC's "
          "threads), always (all on the pool), never (all inline).");
ABSL_FLAG(bool, plaintext, false,
          "Serve without TLS on a non-loopback --listen address. Required there (the server "
          "refuses to start otherwise), so that plaintext on a network is always a choice.");
ABSL_FLAG(std::string, tls_cert, "", "PEM server certificate chain; with --tls_key enables TLS.");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert.");
ABSL_FLAG(std::string, tls_client_ca, "",
          "PEM CA bundle; when set, clients must present a certificate it signed (mutual TLS).");
ABSL_FLAG(bool, log_errors, true, "Log one line per failed call (text format).");
ABSL_FLAG(std::string, log_format, "text",
          "text (one line per event) or json (one JSON object per line, and an access-log line "
          "per call: rpc, code, latency_ms, peer, request_id, trace_id).");
ABSL_FLAG(std::string, http_port_file, "", "Write the HTTP port bound to this file.");
ABSL_FLAG(bool, channelz, false,
          "Serve grpc.channelz.v1.Channelz (connection and call statistics) on the gRPC port.");
ABSL_FLAG(int, testing_stall_register_ms, 0,
          "Tests only (fault injection): every registration sleeps this long before parsing, "
          "ignoring deadlines, cancellation and shutdown. Never set it in production.");
ABSL_FLAG(bool, reuse_port, false,
          "Let several servers listen on one port (SO_REUSEPORT; calls then land on any of "
          "them). Off: a second server on a port in use fails to start.");
ABSL_FLAG(int, keepalive_time_ms, 30000, "Server keepalive ping interval on idle connections.");
ABSL_FLAG(int, max_connection_age_ms, 0,
          "Close each client connection (HTTP/2 GOAWAY) after this long, ms, so that clients "
          "re-resolve and spread over new replicas; 0: never.");
ABSL_FLAG(int, max_connection_age_grace_ms, 10000,
          "After --max_connection_age_ms, how long calls in flight on the old connection may "
          "still run, ms.");

namespace {

using kin::server::LogLine;
namespace v1 = ::kinematics::v1;

// ExitCode: 2 for a usage error (a flag or a file that is wrong), 1 for a failure to start.
int ExitCode(const absl::Status& status) {
  return status.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

// Fail: logs "error: <message>" and returns the exit code of `status`.
int Fail(const absl::Status& status) {
  LogLine(absl::StrCat("error: ", status.message()));
  return ExitCode(status);
}

// BlockStopSignals
//
// Blocks SIGTERM and SIGINT in this thread and so in every thread started after it (threads
// inherit the mask); main waits for them with sigwait. Returns the set.
sigset_t BlockStopSignals() {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  return stop_signals;
}

// Options: what the flags configure.
struct Options {
  kin::server::ServiceOptions service;
  kin::server::CacheOptions cache;
  kin::server::CpuPoolOptions pool;
  std::string offload;  // the flag as given, for the ready line
  int max_connection_age_ms = 0;
  int max_connection_age_grace_ms = 0;
};

// ParseOptions: the options from the flags; kInvalidArgument naming a flag out of range.
absl::StatusOr<Options> ParseOptions() {
  Options o;
  kin::server::ServiceOptions& options = o.service;
  options.max_dof = absl::GetFlag(FLAGS_max_dof);
  options.max_frames = absl::GetFlag(FLAGS_max_frames);
  options.max_batch = absl::GetFlag(FLAGS_max_batch);
  options.max_message_bytes = static_cast<size_t>(absl::GetFlag(FLAGS_max_message_mb)) << 20;
  options.max_sessions = absl::GetFlag(FLAGS_max_sessions);
  options.ik.max_timeout_ms = absl::GetFlag(FLAGS_max_ik_timeout_ms);
  if (!(absl::GetFlag(FLAGS_ik_deadline_margin_ms) >= 0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--ik_deadline_margin_ms=", absl::GetFlag(FLAGS_ik_deadline_margin_ms), " is not >= 0"));
  }
  options.ik_deadline_margin = absl::Milliseconds(absl::GetFlag(FLAGS_ik_deadline_margin_ms));
  options.ik.default_timeout_ms =
      std::min(absl::GetFlag(FLAGS_default_ik_timeout_ms), options.ik.max_timeout_ms);
  // In JSON, the call interceptor logs every call (failures with their message).
  options.log_errors = absl::GetFlag(FLAGS_log_errors) &&
                       kin::server::GetLogFormat() == kin::server::LogFormat::kText;
  options.annotate_skeleton_id = kin::server::GetLogFormat() == kin::server::LogFormat::kJson;
  options.testing_register_stall =
      absl::Milliseconds(std::max(0, absl::GetFlag(FLAGS_testing_stall_register_ms)));
  o.offload = absl::GetFlag(FLAGS_offload);
  if (o.offload == "auto") {
    options.offload = kin::server::Offload::kAuto;
  } else if (o.offload == "always") {
    options.offload = kin::server::Offload::kAlways;
  } else if (o.offload == "never") {
    options.offload = kin::server::Offload::kNever;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("--offload=", o.offload, " is not auto, always or never"));
  }
  o.max_connection_age_ms = absl::GetFlag(FLAGS_max_connection_age_ms);
  o.max_connection_age_grace_ms = absl::GetFlag(FLAGS_max_connection_age_grace_ms);
  if (o.max_connection_age_ms < 0 || o.max_connection_age_grace_ms < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--max_connection_age_ms=", o.max_connection_age_ms, " and --max_connection_age_grace_ms=",
        o.max_connection_age_grace_ms, " must both be >= 0"));
  }
  int threads = absl::GetFlag(FLAGS_threads);
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());

  o.cache.max_entries = std::max(1, absl::GetFlag(FLAGS_max_skeletons));
  o.cache.max_bytes = static_cast<size_t>(std::max(1, absl::GetFlag(FLAGS_max_cache_mb))) << 20;
  o.cache.max_idle_scratch = static_cast<size_t>(threads) * 2;

  o.pool.threads = threads;
  o.pool.max_queue = static_cast<size_t>(std::max(0, absl::GetFlag(FLAGS_max_queue)));
  const double long_task_ms = absl::GetFlag(FLAGS_long_task_ms);
  const int long_task_nice = absl::GetFlag(FLAGS_long_task_nice);
  if (!(long_task_ms >= 0 && long_task_ms <= 3.6e6) || long_task_nice < 0 || long_task_nice > 19) {
    return absl::InvalidArgumentError(absl::StrCat("--long_task_ms=", long_task_ms,
                                                   " must be in [0, 3600000] and "
                                                   "--long_task_nice=",
                                                   long_task_nice, " in [0, 19]"));
  }
  o.pool.long_after = std::chrono::microseconds(static_cast<int64_t>(long_task_ms * 1000));
  o.pool.long_nice = long_task_nice;
  // For GetServerInfo.
  options.reported.max_skeletons = static_cast<int>(o.cache.max_entries);
  options.reported.max_cache_bytes = static_cast<int64_t>(o.cache.max_bytes);
  options.reported.cpu_threads = threads;
  options.reported.max_queue = static_cast<int>(o.pool.max_queue);
  return o;
}

// Credentials: how the server listens, and how the ready line names it.
struct Credentials {
  std::shared_ptr<grpc::ServerCredentials> credentials;
  const char* kind = "plaintext";  // "plaintext", "TLS" or "mutual TLS"
};

// MakeCredentials
//
// TLS from --tls_cert / --tls_key (mutual with --tls_client_ca), or plaintext: on a loopback
// `listen` address, or anywhere with --plaintext. kInvalidArgument for contradicting flags,
// plaintext on a reachable address without --plaintext, or a certificate / key / CA that does
// not fit; kNotFound for a file that cannot be read.
absl::StatusOr<Credentials> MakeCredentials(const std::string& listen) {
  const std::string tls_cert = absl::GetFlag(FLAGS_tls_cert);
  const std::string tls_key = absl::GetFlag(FLAGS_tls_key);
  const std::string tls_client_ca = absl::GetFlag(FLAGS_tls_client_ca);
  if (!tls_client_ca.empty() && (tls_cert.empty() || tls_key.empty())) {
    // Never fall back to plaintext when the operator asked for client certificates.
    return absl::InvalidArgumentError(
        "--tls_client_ca needs --tls_cert and --tls_key (mutual TLS is TLS first)");
  }
  const bool tls = !tls_cert.empty() || !tls_key.empty();
  if (tls && absl::GetFlag(FLAGS_plaintext)) {
    return absl::InvalidArgumentError(
        "--plaintext and --tls_cert / --tls_key contradict each other; give one");
  }
  if (!tls && !absl::GetFlag(FLAGS_plaintext) && !kin::server::IsLoopbackAddress(listen)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--listen=", listen,
        " is reachable from other machines and no --tls_cert / --tls_key "
        "is given: pass --plaintext to serve it without TLS on purpose, or give a certificate"));
  }
  if (!tls) return Credentials{grpc::InsecureServerCredentials(), "plaintext"};

  absl::StatusOr<std::string> cert = kin::ReadFile(tls_cert);
  absl::StatusOr<std::string> key = kin::ReadFile(tls_key);
  if (!cert.ok() || !key.ok()) {
    const absl::Status& failed = !cert.ok() ? cert.status() : key.status();
    return absl::Status(failed.code(), absl::StrCat("--tls_cert / --tls_key: ", failed.message()));
  }
  // gRPC reports a bad pair only as a failure to listen; say what is wrong instead.
  if (absl::Status pair = kin::server::CheckTlsKeyPair(*cert, *key, tls_cert, tls_key);
      !pair.ok()) {
    return pair;
  }
  grpc::SslServerCredentialsOptions ssl(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  ssl.pem_key_cert_pairs.push_back({*key, *cert});
  if (!tls_client_ca.empty()) {
    absl::StatusOr<std::string> ca = kin::ReadFile(tls_client_ca);
    if (!ca.ok()) {
      return absl::Status(ca.status().code(),
                          absl::StrCat("--tls_client_ca: ", ca.status().message()));
    }
    if (absl::Status bundle =
            kin::server::CheckPemCertificates(*ca, "--tls_client_ca", tls_client_ca);
        !bundle.ok()) {
      return bundle;
    }
    ssl.pem_root_certs = *ca;
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return Credentials{grpc::SslServerCredentials(ssl), tls_client_ca.empty() ? "TLS" : "mutual TLS"};
}

// BuildServer
//
// The started server with `service`, the health service and reflection, listening on `listen`;
// `*port` receives the port bound. kUnavailable when it cannot listen.
absl::StatusOr<std::unique_ptr<grpc::Server>> BuildServer(const Options& options,
                                                          const std::string& listen,
                                                          const Credentials& credentials,
                                                          grpc::Service* service, int* port,
                                                          kin::server::ServiceMetrics* metrics) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  if (absl::GetFlag(FLAGS_channelz)) grpc::channelz::experimental::InitChannelzService();
  grpc::ServerBuilder builder;
  // One interceptor sees every call: per-RPC metrics, request ids, JSON access logs.
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> observers;
  observers.push_back(std::make_unique<kin::server::CallObserverFactory>(
      metrics,
      kin::server::CallLogOptions{kin::server::GetLogFormat() == kin::server::LogFormat::kJson}));
  builder.experimental().SetInterceptorCreators(std::move(observers));
  builder.AddListeningPort(listen, credentials.credentials, port);
  builder.RegisterService(service);
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.service.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options.service.max_message_bytes));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, absl::GetFlag(FLAGS_keepalive_time_ms));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // Accept client keepalive pings as often as every 10 s without data.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 2);
  if (options.max_connection_age_ms > 0) {
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, options.max_connection_age_ms);
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                               options.max_connection_age_grace_ms);
  }
  // gRPC sets SO_REUSEPORT by default: two servers started on one port would both listen and
  // share its calls (intermittent NOT_FOUND for skeletons registered on the other one).
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, absl::GetFlag(FLAGS_reuse_port) ? 1 : 0);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || *port == 0) {
    return absl::UnavailableError(absl::StrCat(
        "cannot listen on ", listen,
        " (address already in use: another kinematics-server? --reuse_port=true lets servers "
        "share a port; or the address is not local)"));
  }
  return server;
}

// The health status, for the HTTP port's /healthz (SetServing sets it with gRPC's).
std::atomic<bool> g_serving{false};

// SetLogFormatFromFlag: --log_format; kInvalidArgument for another value.
absl::Status SetLogFormatFromFlag() {
  const std::string format = absl::GetFlag(FLAGS_log_format);
  if (format == "json") {
    kin::server::SetLogFormat(kin::server::LogFormat::kJson);
  } else if (format != "text") {
    return absl::InvalidArgumentError(
        absl::StrCat("--log_format=", kin::Echo(format), " is not text or json"));
  }
  return absl::OkStatus();
}

// SetServing: the health status of "" and of kinematics.v1.Kinematics (and of /healthz).
void SetServing(grpc::Server& server, bool serving) {
  g_serving.store(serving);
  grpc::HealthCheckServiceInterface* health = server.GetHealthCheckService();
  health->SetServingStatus(serving);
  health->SetServingStatus("kinematics.v1.Kinematics", serving);
}

// Preloaded: the first skeleton preloaded, for the example in the ready line.
struct Preloaded {
  std::string demo_id;  // empty: none
  int demo_nq = 0;
};

// PreloadItem: a built-in sample ("sample ur5") or a --skeleton file (its path).
struct PreloadItem {
  std::string name;
  std::optional<kin::Skeleton> sample;  // unset: `name` is a file
};

// Preload
//
// Registers the built-in samples (--preload_samples) and the --skeleton files, logging one
// line each. kFailedPrecondition naming the first that fails.
absl::StatusOr<Preloaded> Preload(kin::server::KinematicsCore& core) {
  std::vector<PreloadItem> items;
  if (absl::GetFlag(FLAGS_preload_samples)) {
    items.push_back({"sample planar_2link", kin::samples::PlanarTwoLink()});
    items.push_back({"sample planar_3link", kin::samples::PlanarThreeLink()});
    items.push_back({"sample ur5", kin::samples::Ur5Dh()});
    items.push_back({"sample iiwa14", kin::samples::Iiwa14Dh()});
    items.push_back({"sample puma560", kin::samples::Puma560Dh()});
  }
  for (const std::string& path : absl::GetFlag(FLAGS_skeleton)) items.push_back({path, {}});

  Preloaded preloaded;
  for (const PreloadItem& item : items) {
    bool already = false;
    absl::StatusOr<kin::server::EntryPtr> entry;
    if (item.sample.has_value()) {
      entry = core.RegisterSkeleton(*item.sample, item.name, &already);
    } else if (absl::StatusOr<v1::SkeletonSource> source = kin::SkeletonSourceFromFile(item.name);
               source.ok()) {
      entry = core.Register(*source, absl::StrCat("--skeleton=", item.name), &already);
    } else {
      entry = source.status();
    }
    if (!entry.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat("preloading ", item.name, ": ", entry.status().message()));
    }
    const kin::Model& model = (*entry)->model();
    if (preloaded.demo_id.empty()) {
      preloaded.demo_id = (*entry)->id();
      preloaded.demo_nq = model.nq;
    }
    LogLine(absl::StrCat("preloaded ", item.name, " '", model.skeleton.name, "' nq=", model.nq,
                         " id ", (*entry)->id()));
  }
  return preloaded;
}

// WritePortFile: the port bound, into `port_file` (--port_file, --http_port_file) when set
// (written aside, then renamed: a reader never sees a partial file).
void WritePortFile(const std::string& port_file, int port) {
  if (port_file.empty()) return;
  const std::string tmp = port_file + ".tmp";
  { std::ofstream(tmp) << port << "\n"; }
  std::rename(tmp.c_str(), port_file.c_str());
}

// LogReady: the "serving ..." line, with a command to try (FK of the first preloaded skeleton,
// or registering one when none is) and where the CLI lists its commands.
// CliPath: kinematics-cli in the folder of argv[0] (as typed), so the ready line's command can
// be pasted from where the server was started.
std::string g_argv0;
std::string CliPath() {
  const size_t slash = g_argv0.rfind('/');
  return slash == std::string::npos ? "kinematics-cli"
                                    : absl::StrCat(g_argv0.substr(0, slash + 1), "kinematics-cli");
}

void LogReady(const Options& options, const std::string& listen, int port,
              const Credentials& credentials, const Preloaded& preloaded) {
  const std::string host = listen.substr(0, listen.rfind(':'));
  // The CLI beside this binary, named as this binary was (build/bin/kinematics-server run from
  // the repository root suggests build/bin/kinematics-cli; one found on PATH, kinematics-cli).
  std::string cli = absl::StrCat(CliPath(), " --server=", host, ":", port);
  if (std::string(credentials.kind) != "plaintext") absl::StrAppend(&cli, " --tls_ca=CA.pem");
  if (std::string(credentials.kind) == "mutual TLS") {
    absl::StrAppend(&cli, " --tls_cert=CLIENT.pem --tls_key=CLIENT.key");
  }
  const std::string example =
      preloaded.demo_id.empty()
          ? absl::StrCat(cli, " register samples/planar_2link.urdf")
          : absl::StrCat(cli, " fk --skeleton_id=", preloaded.demo_id, " --q='[",
                         absl::StrJoin(std::vector<std::string>(preloaded.demo_nq, "0.5"), ","),
                         "]' --output=table");
  LogLine(absl::StrCat(
      "kinematics-server ", kin::kVersion, " serving kinematics.v1.Kinematics on ", host, ":", port,
      " (", credentials.kind, ", ", options.pool.threads, " CPU threads, offload=", options.offload,
      ", ", options.cache.max_entries, " skeletons / ", options.cache.max_bytes >> 20,
      " MiB cache); try: ", example, " (kinematics-cli --help lists the commands)"));
}

// StartHardStop
//
// Hard stop: when the grace period is over (or on a second signal) the process exits,
// whatever is still running — a parse or a solve that ignores cancellation cannot keep it.
void StartHardStop(const sigset_t& stop_signals, int grace_ms) {
  std::thread([stop_signals, grace_ms] {
    const int64_t ms = std::max(0, grace_ms);
    timespec timeout{static_cast<time_t>(ms / 1000), static_cast<long>((ms % 1000) * 1000000)};
    const int again = sigtimedwait(&stop_signals, nullptr, &timeout);
    LogLine(again > 0 ? absl::StrCat("second signal ", again, ": exiting now")
                      : absl::StrCat("grace period of ", grace_ms,
                                     " ms over and still not stopped: exiting now"));
    std::fflush(nullptr);
    _exit(0);
  }).detach();
}

// Stop
//
// After a stop signal: NOT_SERVING, draining, Shutdown once the calls in flight are done or
// the grace period (less a reserve) is over, then the CPU pool; logs the cache's counters.
void Stop(int signal_number, const sigset_t& stop_signals, grpc::Server& server,
          kin::server::KinematicsService& service, kin::server::CpuPool& pool,
          const kin::server::SkeletonCache& cache) {
  const int grace_ms = absl::GetFlag(FLAGS_grace_period_ms);
  LogLine(absl::StrCat("stopping on signal ", signal_number, " (grace period ", grace_ms, " ms)"));
  const absl::Time start = absl::Now();
  StartHardStop(stop_signals, grace_ms);
  SetServing(server, false);
  // New calls are refused (UNAVAILABLE) while those in flight finish, for at most the grace
  // period; then gRPC shuts down, cancelling whatever is left.
  service.StartDraining();
  // Calls in flight get the grace period less a fifth (at most 500 ms) kept for cancelling
  // what is left and stopping the threads.
  const absl::Duration grace = absl::Milliseconds(std::max(0, grace_ms));
  const absl::Duration reserve = std::min(grace / 5, absl::Milliseconds(500));
  const bool idle = service.WaitIdle(grace - reserve);
  if (!idle) {
    LogLine(absl::StrCat("grace period over: cancelling ", service.in_flight(),
                         " calls still in flight"));
  }
  server.Shutdown(std::chrono::system_clock::now() +
                  (idle ? std::chrono::milliseconds(0) : absl::ToChronoMilliseconds(reserve / 2)));
  pool.Shutdown();
  server.Wait();
  const kin::server::CacheStats stats = cache.stats();
  LogLine(absl::StrCat("stopped after ", absl::FormatDuration(absl::Now() - start),
                       "; cache: ", stats.entries, " skeletons, ", stats.compiles, " compiled, ",
                       stats.evictions, " evicted, ", stats.hits, " hits, ", stats.misses,
                       " misses"));
}

}  // namespace

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "kinematics-server: FK, Jacobian and IK over gRPC (package kinematics.v1).");
  absl::FlagsUsageConfig usage;
  usage.version_string = [] {
    return absl::StrCat("kinematics-server ", kin::kVersion, " (", KIN_BUILD_TYPE, ", ",
                        KIN_BUILD_COMPILER, ", gRPC ", grpc::Version(), ")\n");
  };
  absl::SetFlagsUsageConfig(usage);
  absl::ParseCommandLine(argc, argv);
  if (absl::Status format = SetLogFormatFromFlag(); !format.ok()) return Fail(format);
  g_argv0 = argc > 0 ? argv[0] : "";
  // A peer that closes its socket while an answer is written is an error on that connection
  // (EPIPE), never a reason for the process to die.
  std::signal(SIGPIPE, SIG_IGN);
  const sigset_t stop_signals = BlockStopSignals();

  absl::StatusOr<Options> options = ParseOptions();
  if (!options.ok()) return Fail(options.status());
  const std::string listen = absl::GetFlag(FLAGS_listen);
  absl::StatusOr<Credentials> credentials = MakeCredentials(listen);
  if (!credentials.ok()) return Fail(credentials.status());
  options->service.reported.tls = std::string(credentials->kind) != "plaintext";

  kin::server::SkeletonCache cache(options->cache);
  kin::server::CpuPool pool(options->pool);
  kin::server::KinematicsService service(&cache, &pool, options->service);
  kin::server::ServiceMetrics metrics(kin::kVersion, [&service, &pool, &cache] {
    kin::server::ServerState s;
    s.calls_in_flight = service.in_flight();
    const kin::server::CpuPoolStats p = pool.stats();
    s.cpu_queue_depth = p.queued;
    s.cpu_workers = p.workers;
    s.ik_sessions_open = service.active_sessions();
    const kin::server::CacheStats c = cache.stats();
    s.cache_entries = c.entries;
    s.cache_bytes = c.bytes;
    s.cache_hits = c.hits;
    s.cache_misses = c.misses;
    s.cache_compiles = c.compiles;
    s.cache_builds = c.builds;
    s.cache_shared_builds = c.shared_builds;
    s.cache_evictions = c.evictions;
    return s;
  });
  service.core().set_ik_stop_observer([&metrics](kinematics::v1::StopReason reason) {
    metrics.IkStopped(absl::StripPrefix(kinematics::v1::StopReason_Name(reason), "STOP_REASON_"));
  });
  int port = 0;
  absl::StatusOr<std::unique_ptr<grpc::Server>> server =
      BuildServer(*options, listen, *credentials, &service, &port, &metrics);
  if (!server.ok()) return Fail(server.status());
  absl::StatusOr<kin::server::HttpPort> http = kin::server::StartHttpPort(
      **server, options->service.max_message_bytes, absl::GetFlag(FLAGS_plaintext), &metrics,
      [] { return g_serving.load(); });
  if (!http.ok()) return Fail(http.status());
  // Before the gRPC port file: whoever waits for that one may read this one at once.
  WritePortFile(absl::GetFlag(FLAGS_http_port_file), http->port);

  SetServing(**server, false);  // until the skeletons are preloaded
  absl::StatusOr<Preloaded> preloaded = Preload(service.core());
  if (!preloaded.ok()) return Fail(preloaded.status());
  SetServing(**server, true);
  WritePortFile(absl::GetFlag(FLAGS_port_file), port);
  LogReady(*options, listen, port, *credentials, *preloaded);

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  Stop(signal_number, stop_signals, **server, service, pool, cache);
  if (http->gateway != nullptr) http->gateway->Stop();
  return 0;
}
