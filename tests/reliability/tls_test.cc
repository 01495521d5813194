// SPDX-License-Identifier: Apache-2.0
// File: tests/reliability/tls_test.cc
//
// Security: TLS and mutual TLS with certificates generated at test time by the openssl CLI —
// a CA, a server certificate for 127.0.0.1 / localhost (subjectAltName), a client certificate
// signed by the CA, and a second, unrelated CA with its own client certificate. Checked: a
// proper TLS / mTLS client works (client library and kinematics-cli's TLS flags); a plaintext
// client cannot talk to a TLS server; a client trusting another CA is refused; under mTLS a
// client without a certificate, or with one from another CA, is refused; the default listen
// address is loopback; a half-given TLS configuration does not silently fall back to plaintext.

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "kinematics/client.h"
#include "tests/reliability/rel_support.h"

namespace kin::reliability {
namespace {

using client::CallOptions;
using client::ClientOptions;
using client::KinematicsClient;
using client::TlsOptions;

// The certificates, made once for the whole test program.
class Pki {
 public:
  static Pki& Get() {
    static Pki* pki = new Pki();
    return *pki;
  }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  std::string File(const std::string& name) const { return dir_.File(name); }

 private:
  Pki() {
    const std::string d = dir_.path();
    const std::string ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    auto ca = [&](const std::string& name) {
      return absl::StrCat("openssl req -x509 ", ec, " -keyout ", d, "/", name, ".key -out ", d, "/",
                          name, ".pem -days 2 -subj '/CN=kin test ", name, "'",
                          " -addext basicConstraints=critical,CA:TRUE",
                          " -addext keyUsage=critical,keyCertSign,cRLSign");
    };
    auto leaf = [&](const std::string& name, const std::string& ca_name, const std::string& cn,
                    const std::string& ext) {
      return absl::StrCat("openssl req ", ec, " -keyout ", d, "/", name, ".key -out ", d, "/", name,
                          ".csr -subj '/CN=", cn, "' && printf '", ext, "' > ", d, "/", name,
                          ".ext", " && openssl x509 -req -in ", d, "/", name, ".csr -CA ", d, "/",
                          ca_name, ".pem -CAkey ", d, "/", ca_name, ".key -set_serial ",
                          name.size() * 7919 + cn.size(), " -days 2 -out ", d, "/", name,
                          ".pem -extfile ", d, "/", name, ".ext");
    };
    const std::string server_ext =
        "subjectAltName=IP:127.0.0.1,DNS:localhost\\nbasicConstraints=CA:FALSE\\n"
        "extendedKeyUsage=serverAuth\\n";
    const std::string client_ext = "basicConstraints=CA:FALSE\\nextendedKeyUsage=clientAuth\\n";
    const std::string commands[] = {
        ca("ca"),
        ca("other_ca"),
        leaf("server", "ca", "localhost", server_ext),
        leaf("client", "ca", "kin test client", client_ext),
        leaf("other_client", "other_ca", "kin intruder", client_ext),
    };
    for (const std::string& c : commands) {
      std::string out;
      if (RunCommand(c, &out) != 0) {
        error_ = absl::StrCat(c, "\n", out);
        return;
      }
    }
    ok_ = true;
  }

  TempDir dir_;
  bool ok_ = false;
  std::string error_;
};

std::shared_ptr<grpc::ChannelCredentials> Creds(const std::string& ca, const std::string& cert = "",
                                                const std::string& key = "") {
  auto c = client::MakeTlsCredentials(TlsOptions{ca, cert, key});
  return c.ok() ? *c : nullptr;
}

class Tls : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(Pki::Get().ok()) << "openssl failed: " << Pki::Get().error();
  }
  std::string F(const std::string& name) { return Pki::Get().File(name); }

  std::unique_ptr<ServerProcess> Start(bool mutual) {
    ServerOptions options;
    options.flags = {"--tls_cert=" + F("server.pem"), "--tls_key=" + F("server.key"),
                     "--log_errors=false"};
    if (mutual) options.flags.push_back("--tls_client_ca=" + F("ca.pem"));
    options.probe_credentials =
        mutual ? Creds(F("ca.pem"), F("client.pem"), F("client.key")) : Creds(F("ca.pem"));
    return std::make_unique<ServerProcess>(options);
  }

  // Health status of `server` through a client with `credentials` (null: plaintext).
  static absl::Status Probe(const ServerProcess& server,
                            std::shared_ptr<grpc::ChannelCredentials> credentials) {
    ClientOptions options;
    options.credentials = std::move(credentials);
    KinematicsClient client(server.address(), options);
    auto s = client.Health("", CallOptions{absl::Seconds(5)});
    return s.status();
  }

  // Runs kinematics-cli health against `server` with extra `flags`; the exit status.
  int CliHealth(const ServerProcess& server, const std::string& flags, std::string* out) {
    return RunCommand(absl::StrCat(CliBinary(), " --server=", server.address(),
                                   " --deadline_ms=5000 ", flags, " health"),
                      out);
  }
};

TEST_F(Tls, TlsServerAcceptsTlsClientsAndRefusesPlaintextAndOtherCas) {
  auto server = Start(/*mutual=*/false);
  ASSERT_TRUE(server->ok()) << server->log();
  EXPECT_TRUE(absl::StrContains(server->log(), "(TLS,")) << server->log();
  // Proper TLS client: works, including a real call.
  {
    ClientOptions options;
    options.credentials = Creds(F("ca.pem"));
    KinematicsClient client(server->address(), options);
    auto r = client.RegisterSkeleton(ChainSkeleton(2, 0.5, "tls_arm"));
    ASSERT_TRUE(r.ok()) << r.status();
    auto fk = client.ForwardKinematics(r->info().skeleton_id(), {0.0, 0.0}, {"tip"});
    ASSERT_TRUE(fk.ok()) << fk.status();
    EXPECT_NEAR(fk->poses(0), 1.0, 1e-12);
  }
  // Plaintext client: cannot talk to it.
  absl::Status plain = Probe(*server, nullptr);
  EXPECT_EQ(plain.code(), absl::StatusCode::kUnavailable) << plain;
  // A client that trusts another CA: refused (server certificate not verified).
  absl::Status other = Probe(*server, Creds(F("other_ca.pem")));
  EXPECT_EQ(other.code(), absl::StatusCode::kUnavailable) << other;
  // A client trusting the system roots only: refused as well.
  absl::Status system_roots = Probe(*server, Creds(""));
  EXPECT_EQ(system_roots.code(), absl::StatusCode::kUnavailable) << system_roots;

  // The CLI's TLS flags.
  std::string out;
  EXPECT_EQ(CliHealth(*server, "--tls_ca=" + F("ca.pem"), &out), 0) << out;
  EXPECT_TRUE(absl::StrContains(out, "SERVING")) << out;
  EXPECT_EQ(CliHealth(*server, "", &out), 14) << out;  // plaintext: UNAVAILABLE
  EXPECT_EQ(CliHealth(*server, "--tls_ca=" + F("other_ca.pem"), &out), 14) << out;
}

TEST_F(Tls, MutualTlsRequiresAClientCertificateFromTheConfiguredCa) {
  auto server = Start(/*mutual=*/true);
  ASSERT_TRUE(server->ok()) << server->log();
  EXPECT_TRUE(absl::StrContains(server->log(), "(mutual TLS,")) << server->log();
  // Proper mTLS client: works, including an IkSession.
  {
    ClientOptions options;
    options.credentials = Creds(F("ca.pem"), F("client.pem"), F("client.key"));
    KinematicsClient client(server->address(), options);
    auto r = client.RegisterSkeleton(ChainSkeleton(2, 0.5, "mtls_arm"));
    ASSERT_TRUE(r.ok()) << r.status();
    v1::IkSessionOpen open;
    open.set_skeleton_id(r->info().skeleton_id());
    auto session = client.OpenIkSession(open, absl::Seconds(30));
    ASSERT_TRUE(session.ok()) << session.status();
    v1::IkTarget t;
    t.set_frame("tip");
    t.mutable_position()->set_x(0.6);
    t.mutable_position()->set_y(0.4);
    auto step = (*session)->Solve(t);
    ASSERT_TRUE(step.ok()) << step.status();
    EXPECT_TRUE(step->converged());
    EXPECT_TRUE((*session)->Close().ok());
  }
  // No client certificate: refused.
  absl::Status no_cert = Probe(*server, Creds(F("ca.pem")));
  EXPECT_EQ(no_cert.code(), absl::StatusCode::kUnavailable) << no_cert;
  // A certificate signed by another CA: refused.
  absl::Status intruder =
      Probe(*server, Creds(F("ca.pem"), F("other_client.pem"), F("other_client.key")));
  EXPECT_EQ(intruder.code(), absl::StatusCode::kUnavailable) << intruder;
  // A good certificate, but the client trusts another CA for the server: refused.
  absl::Status other_ca =
      Probe(*server, Creds(F("other_ca.pem"), F("client.pem"), F("client.key")));
  EXPECT_EQ(other_ca.code(), absl::StatusCode::kUnavailable) << other_ca;
  // Plaintext: refused.
  absl::Status plain = Probe(*server, nullptr);
  EXPECT_EQ(plain.code(), absl::StatusCode::kUnavailable) << plain;

  // The CLI with and without its client certificate.
  std::string out;
  const std::string good = absl::StrCat("--tls_ca=", F("ca.pem"), " --tls_cert=", F("client.pem"),
                                        " --tls_key=", F("client.key"));
  EXPECT_EQ(CliHealth(*server, good, &out), 0) << out;
  EXPECT_EQ(CliHealth(*server, "--tls_ca=" + F("ca.pem"), &out), 14) << out;
  EXPECT_TRUE(absl::StrContains(out, "error: UNAVAILABLE")) << out;
  EXPECT_EQ(CliHealth(*server,
                      absl::StrCat("--tls_ca=", F("ca.pem"), " --tls_cert=", F("other_client.pem"),
                                   " --tls_key=", F("other_client.key")),
                      &out),
            14)
      << out;
  // A missing key file is a clean CLI error, not a crash.
  EXPECT_EQ(CliHealth(*server,
                      absl::StrCat("--tls_ca=", F("ca.pem"), " --tls_cert=", F("client.pem"),
                                   " --tls_key=", F("nope.key")),
                      &out),
            5)
      << out;  // NOT_FOUND
}

TEST_F(Tls, DefaultListenAddressIsLoopback) {
  std::string out;
  RunCommand(ServerBinary() + " --helpfull", &out);
  EXPECT_TRUE(absl::StrContains(out, "default: \"127.0.0.1:50051\"")) << out;
}

TEST_F(Tls, CertificateWithoutKeyIsRefusedAtStartup) {
  ServerOptions options;
  options.flags = {"--tls_cert=" + F("server.pem")};
  options.start_timeout = absl::Seconds(10);
  ServerProcess server(options);
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.Wait(), 1);
  EXPECT_TRUE(absl::StrContains(server.log(), "--tls_cert / --tls_key")) << server.log();
}

// A certificate with another certificate's key (issue 11): refused at startup naming both files
// and saying they do not match — not "cannot listen".
TEST_F(Tls, MismatchedCertificateAndKeyAreNamedAtStartup) {
  ServerOptions options;
  options.flags = {"--tls_cert=" + F("server.pem"), "--tls_key=" + F("client.key")};
  options.start_timeout = absl::Seconds(10);
  ServerProcess server(options);
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.Wait(), 2);
  EXPECT_TRUE(absl::StrContains(server.log(), "is not the private key of the certificate"))
      << server.log();
  EXPECT_FALSE(absl::StrContains(server.log(), "cannot listen")) << server.log();
}

// A file that holds no certificate given as --tls_cert or --tls_client_ca: named at startup.
TEST_F(Tls, FilesWithoutCertificatesAreNamedAtStartup) {
  ServerOptions options;
  options.flags = {"--tls_cert=" + F("server.key"), "--tls_key=" + F("server.key")};
  options.start_timeout = absl::Seconds(10);
  ServerProcess server(options);
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.Wait(), 2);
  EXPECT_TRUE(absl::StrContains(server.log(), "no PEM certificate")) << server.log();

  ServerOptions mtls;
  mtls.flags = {"--tls_cert=" + F("server.pem"), "--tls_key=" + F("server.key"),
                "--tls_client_ca=" + F("client.key")};
  mtls.start_timeout = absl::Seconds(10);
  ServerProcess server2(mtls);
  EXPECT_FALSE(server2.ok());
  EXPECT_EQ(server2.Wait(), 2);
  EXPECT_TRUE(absl::StrContains(server2.log(), "--tls_client_ca")) << server2.log();
}

// --tls_client_ca given without --tls_cert / --tls_key: the operator asked for mutual TLS, so
// the server must not start in plaintext (it should refuse to start, naming the flags).
TEST_F(Tls, ClientCaWithoutServerCertificateDoesNotFallBackToPlaintext) {
  ServerOptions options;
  options.flags = {"--tls_client_ca=" + F("ca.pem")};
  options.start_timeout = absl::Seconds(10);
  ServerProcess server(options);
  const bool serving_plaintext = server.ok() && Probe(server, nullptr).ok();
  EXPECT_FALSE(serving_plaintext)
      << "kinematics-server --tls_client_ca=... (no --tls_cert/--tls_key) serves PLAINTEXT:\n"
      << server.log();
}

// Plaintext only when chosen: on an address other machines can reach, a server without a
// certificate refuses to start unless --plaintext is given; with it, it serves.
TEST_F(Tls, PlaintextOnANonLoopbackAddressNeedsThePlaintextFlag) {
  ServerOptions refused;
  refused.flags = {"--listen=0.0.0.0:0"};  // after ServerProcess's own --listen: this one wins
  refused.start_timeout = absl::Seconds(10);
  ServerProcess server(refused);
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.Wait(), 2);
  EXPECT_TRUE(absl::StrContains(server.log(),
                                "--listen=0.0.0.0:0 is reachable from other "
                                "machines"))
      << server.log();
  EXPECT_TRUE(absl::StrContains(server.log(), "--plaintext")) << server.log();

  ServerProcess chosen(WithFlags({"--listen=0.0.0.0:0", "--plaintext"}));
  ASSERT_TRUE(chosen.ok()) << chosen.log();
  EXPECT_TRUE(Probe(chosen, nullptr).ok());
  EXPECT_TRUE(absl::StrContains(chosen.log(), "plaintext")) << chosen.log();
}

TEST_F(Tls, PlaintextOnLoopbackNeedsNoFlag) {
  for (const char* listen : {"--listen=127.0.0.1:0", "--listen=localhost:0", "--listen=[::1]:0"}) {
    ServerOptions options;
    options.flags = {listen};
    options.probe_health = false;  // the probe dials 127.0.0.1; the port file means SERVING
    options.start_timeout = absl::Seconds(10);
    ServerProcess server(options);
    if (std::string(listen).find("::1") != std::string::npos && !server.ok() &&
        absl::StrContains(server.log(), "cannot listen")) {
      continue;  // no IPv6 loopback on this machine
    }
    EXPECT_TRUE(server.ok()) << listen << "\n" << server.log();
  }
}

TEST_F(Tls, PlaintextFlagTogetherWithACertificateIsRefused) {
  ServerOptions options;
  options.flags = {"--plaintext", "--tls_cert=" + F("server.pem"), "--tls_key=" + F("server.key")};
  options.start_timeout = absl::Seconds(10);
  ServerProcess server(options);
  EXPECT_FALSE(server.ok());
  EXPECT_EQ(server.Wait(), 2);
  EXPECT_TRUE(absl::StrContains(server.log(), "--plaintext and --tls_cert")) << server.log();
}

}  // namespace
}  // namespace kin::reliability
