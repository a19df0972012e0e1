// SPDX-License-Identifier: Apache-2.0
// TLS and mutual TLS from PEM files, with a throwaway CA made by the openssl tool (skipped without it).
#include <sys/wait.h>

#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "clients/coarsen_client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/test_util.h"
#include "tests/testing/mesh_builders.h"

namespace meshadapt::testing {
namespace {

// CA, server certificate (localhost, 127.0.0.1) and client certificate, EC P-256, valid one day.
bool MakeCertificates(const std::string& dir) {
  const std::string d = dir + "/";
  const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
  const std::string script =
      "cd " + dir + " && openssl req -x509" + key + " -keyout ca.key -out ca.pem -days 1 -subj /CN=meshadapt-test-ca" +
      " && openssl req" + key + " -keyout server.key -out server.csr -subj /CN=localhost" +
      " && printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' > san.ext" +
      " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 1" +
      " -extfile san.ext && openssl req" + key + " -keyout client.key -out client.csr -subj /CN=client" +
      " && openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 1";
  const int status = RunCommand("(" + script + ") > " + d + "openssl.log 2>&1");
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

absl::Status Call(const std::string& address, const client::ClientOptions& base) {
  client::ClientOptions options = base;
  options.target = address;
  options.timeout_s = 10;
  absl::StatusOr<std::unique_ptr<client::CoarsenClient>> client = client::CoarsenClient::Create(options);
  if (!client.ok()) return client.status();
  core::CoarsenOptions coarsen;
  coarsen.region = Box(2, 2, 8, 8);
  return (*client)->Coarsen(QuadGrid(10, 10), coarsen).status();
}

class TlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (RunCommand("openssl version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no openssl tool";
    dir_ = TempDir("tls");
    ASSERT_TRUE(MakeCertificates(dir_)) << ReadFileOrEmpty(dir_ + "/openssl.log");
  }
  std::string dir_;
};

TEST_F(TlsTest, ServerTls) {
  server::ServerOptions options = TestOptions();
  options.tls.cert_file = dir_ + "/server.pem";
  options.tls.key_file = dir_ + "/server.key";
  TestServer server(options);
  client::ClientOptions tls;
  tls.tls_ca_file = dir_ + "/ca.pem";
  tls.tls_server_name = "localhost";
  EXPECT_TRUE(Call(server.address(), tls).ok()) << Call(server.address(), tls);
  EXPECT_EQ(Call(server.address(), client::ClientOptions{}).code(), absl::StatusCode::kUnavailable);
}

TEST_F(TlsTest, MutualTlsRequiresAClientCertificate) {
  server::ServerOptions options = TestOptions();
  options.tls.cert_file = dir_ + "/server.pem";
  options.tls.key_file = dir_ + "/server.key";
  options.tls.client_ca_file = dir_ + "/ca.pem";
  TestServer server(options);
  client::ClientOptions no_cert;
  no_cert.tls_ca_file = dir_ + "/ca.pem";
  no_cert.tls_server_name = "localhost";
  EXPECT_FALSE(Call(server.address(), no_cert).ok());
  client::ClientOptions with_cert = no_cert;
  with_cert.tls_cert_file = dir_ + "/client.pem";
  with_cert.tls_key_file = dir_ + "/client.key";
  EXPECT_TRUE(Call(server.address(), with_cert).ok()) << Call(server.address(), with_cert);
}

TEST_F(TlsTest, AnEmptyOrMissingCaIsRefusedNotReplacedByThePublicRoots) {
  server::ServerOptions options = TestOptions();
  options.tls.cert_file = dir_ + "/server.pem";
  options.tls.key_file = dir_ + "/server.key";
  TestServer server(options);
  { std::ofstream empty(dir_ + "/empty.pem"); }
  {
    std::ofstream junk(dir_ + "/junk.pem");
    junk << "not a certificate\n";
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {dir_ + "/empty.pem", "is empty"}, {dir_ + "/junk.pem", "holds no PEM block"}, {dir_, "is a directory"}};
  for (const auto& [ca, message] : cases) {
    SCOPED_TRACE(ca);
    client::ClientOptions tls;
    tls.tls_ca_file = ca;
    tls.tls_server_name = "localhost";
    const absl::Status status = Call(server.address(), tls);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(std::string(status.message()), ::testing::AllOf(::testing::HasSubstr(ca), ::testing::HasSubstr(message)));
  }
  client::ClientOptions cert_without_key;
  cert_without_key.tls_ca_file = dir_ + "/ca.pem";
  cert_without_key.tls_cert_file = dir_ + "/client.pem";
  EXPECT_THAT(std::string(Call(server.address(), cert_without_key).message()),
              ::testing::HasSubstr("--tls-cert (TLS client certificate) needs --tls-key"));
  client::ClientOptions key_without_cert;
  key_without_cert.tls_ca_file = dir_ + "/ca.pem";
  key_without_cert.tls_key_file = dir_ + "/client.key";
  EXPECT_THAT(std::string(Call(server.address(), key_without_cert).message()),
              ::testing::HasSubstr("--tls-key (TLS client key) needs --tls-cert"));
}

// PEM armour around what is not a certificate (a truncated or edited file): gRPC itself said
// "empty address list", naming nothing.
void WriteJunkPem(const std::string& path, const std::string& label) {
  std::ofstream out(path);
  out << "-----BEGIN " << label << "-----\nbm90IGEgY2VydGlmaWNhdGU=\n-----END " << label << "-----\n";
}

TEST_F(TlsTest, AJunkCaOrClientCertificateIsRefusedNamingTheFile) {
  server::ServerOptions options = TestOptions();
  options.tls.cert_file = dir_ + "/server.pem";
  options.tls.key_file = dir_ + "/server.key";
  options.tls.client_ca_file = dir_ + "/ca.pem";
  TestServer server(options);
  WriteJunkPem(dir_ + "/junk_ca.pem", "CERTIFICATE");
  WriteJunkPem(dir_ + "/junk.key", "PRIVATE KEY");
  client::ClientOptions tls;
  tls.tls_ca_file = dir_ + "/junk_ca.pem";
  tls.tls_server_name = "localhost";
  tls.tls_cert_file = dir_ + "/client.pem";
  tls.tls_key_file = dir_ + "/client.key";
  absl::Status status = Call(server.address(), tls);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  EXPECT_THAT(std::string(status.message()),
              ::testing::HasSubstr("--tls-ca (TLS CA): " + dir_ + "/junk_ca.pem holds no certificate OpenSSL can read"));
  tls.tls_ca_file = dir_ + "/ca.pem";
  tls.tls_key_file = dir_ + "/junk.key";
  status = Call(server.address(), tls);
  EXPECT_THAT(std::string(status.message()),
              ::testing::HasSubstr(dir_ + "/junk.key holds no private key OpenSSL can read"));
  // The client's key with the server's certificate.
  tls.tls_cert_file = dir_ + "/server.pem";
  tls.tls_key_file = dir_ + "/client.key";
  status = Call(server.address(), tls);
  EXPECT_THAT(std::string(status.message()),
              ::testing::HasSubstr("the private key in " + dir_ + "/client.key does not match the certificate in " +
                                   dir_ + "/server.pem"));
  // The real pair still works.
  tls.tls_cert_file = dir_ + "/client.pem";
  EXPECT_TRUE(Call(server.address(), tls).ok()) << Call(server.address(), tls);
}

TEST_F(TlsTest, AServerKeyThatDoesNotMatchItsCertificateIsNamed) {
  WriteJunkPem(dir_ + "/junk.pem", "CERTIFICATE");
  struct Case {
    std::string cert, key, client_ca, message;
  };
  for (const Case& c : {
           Case{"server.pem", "client.key", "", "the private key in " + dir_ + "/client.key does not match the " +
                                                     "certificate in " + dir_ + "/server.pem"},
           Case{"junk.pem", "server.key", "", "--tls-cert: " + dir_ + "/junk.pem holds no certificate OpenSSL can read"},
           Case{"server.pem", "server.pem", "", "--tls-key: " + dir_ + "/server.pem holds no private key"},
           Case{"server.pem", "", "", "--tls-cert needs --tls-key"},
           Case{"server.pem", "server.key", "junk.pem", "--tls-client-ca: " + dir_ + "/junk.pem holds no certificate"},
       }) {
    SCOPED_TRACE(c.message);
    server::ServerOptions options = TestOptions();
    options.tls.cert_file = dir_ + "/" + c.cert;
    options.tls.key_file = c.key.empty() ? "" : dir_ + "/" + c.key;
    options.tls.client_ca_file = c.client_ca.empty() ? "" : dir_ + "/" + c.client_ca;
    const absl::StatusOr<std::unique_ptr<server::MeshAdaptServer>> server = server::MeshAdaptServer::Start(options);
    EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument) << server.status();
    EXPECT_THAT(std::string(server.status().message()), ::testing::HasSubstr(c.message));
  }
}

TEST_F(TlsTest, BadTlsFilesFailAtStart) {
  server::ServerOptions options = TestOptions();
  options.tls.cert_file = dir_ + "/missing.pem";
  options.tls.key_file = dir_ + "/server.key";
  const absl::StatusOr<std::unique_ptr<server::MeshAdaptServer>> server = server::MeshAdaptServer::Start(options);
  EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace meshadapt::testing
