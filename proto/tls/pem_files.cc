// SPDX-License-Identifier: Apache-2.0
#include "proto/tls/pem_files.h"

#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace meshadapt::tls {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;

Bio MemoryBio(const std::string& pem) { return Bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size()))); }

// OpenSSL's reason for the last failure, and the error queue cleared (it is per thread and gRPC reads it).
std::string LastError() {
  const unsigned long code = ERR_peek_last_error();
  std::string reason = code == 0 ? "" : ERR_reason_error_string(code) != nullptr ? ERR_reason_error_string(code) : "";
  ERR_clear_error();
  return reason.empty() ? "" : absl::StrCat(" (OpenSSL: ", reason, ")");
}

// Passphrase callback refusing to prompt: an encrypted key is reported, not asked about on the terminal.
int NoPassphrase(char*, int, int, void*) { return -1; }

}  // namespace

absl::StatusOr<std::string> ReadPemFile(const std::string& what, const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError(absl::StrCat(what, ": no file given"));
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": ", path, " is a directory, not a PEM file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat(what, ": cannot read ", path));
  std::ostringstream content;
  content << in.rdbuf();
  if (content.str().find("-----BEGIN ") == std::string::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": ", path, content.str().empty() ? " is empty" : " holds no PEM block (-----BEGIN ...)"));
  }
  return content.str();
}

absl::Status CheckCertificates(const std::string& what, const std::string& path, const std::string& pem) {
  Bio bio = MemoryBio(pem);
  int count = 0;
  while (true) {
    Cert cert(PEM_read_bio_X509(bio.get(), nullptr, NoPassphrase, nullptr));
    if (cert == nullptr) break;
    ++count;
  }
  // The loop ends at the end of the text (PEM_R_NO_START_LINE) or at a block it cannot read.
  const unsigned long code = ERR_peek_last_error();
  const bool at_end = ERR_GET_LIB(code) == ERR_LIB_PEM && ERR_GET_REASON(code) == PEM_R_NO_START_LINE;
  if (count == 0 || !at_end) {
    const std::string reason = at_end ? (ERR_clear_error(), std::string()) : LastError();
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": ", path,
        count == 0 ? " holds no certificate OpenSSL can read" : " holds a PEM block that is not a readable certificate",
        reason));
  }
  ERR_clear_error();
  return absl::OkStatus();
}

absl::Status CheckPrivateKey(const std::string& what, const std::string& path, const std::string& pem) {
  Bio bio = MemoryBio(pem);
  Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, NoPassphrase, nullptr));
  if (key == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": ", path, " holds no private key OpenSSL can read (an unencrypted PEM key)", LastError()));
  }
  ERR_clear_error();
  return absl::OkStatus();
}

absl::Status CheckKeyMatchesCertificate(const std::string& cert_path, const std::string& cert_pem,
                                        const std::string& key_path, const std::string& key_pem) {
  Bio cert_bio = MemoryBio(cert_pem);
  Bio key_bio = MemoryBio(key_pem);
  Cert cert(PEM_read_bio_X509(cert_bio.get(), nullptr, NoPassphrase, nullptr));
  Key key(PEM_read_bio_PrivateKey(key_bio.get(), nullptr, NoPassphrase, nullptr));
  const bool match = cert != nullptr && key != nullptr && X509_check_private_key(cert.get(), key.get()) == 1;
  ERR_clear_error();
  if (!match) {
    return absl::InvalidArgumentError(
        absl::StrCat("the private key in ", key_path, " does not match the certificate in ", cert_path));
  }
  return absl::OkStatus();
}

}  // namespace meshadapt::tls
