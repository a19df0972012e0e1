// SPDX-License-Identifier: Apache-2.0
// The PEM files both ends of a TLS connection are given (certificates, keys, CA bundles), read and checked
// with OpenSSL before gRPC sees them: gRPC's own errors for a bad file ("empty address list", "cannot
// listen on ...") name neither the file nor the problem.
#ifndef MESHADAPT_PROTO_TLS_PEM_FILES_H_
#define MESHADAPT_PROTO_TLS_PEM_FILES_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace meshadapt::tls {

// The file's text: INVALID_ARGUMENT "`what`: ..." for no path, a directory, an unreadable or empty file, or
// one without a PEM block. Never empty: gRPC treats empty roots as "use the public roots".
absl::StatusOr<std::string> ReadPemFile(const std::string& what, const std::string& path);

// INVALID_ARGUMENT naming `what` and `path` unless `pem` holds at least one certificate OpenSSL can read
// and nothing else it cannot.
absl::Status CheckCertificates(const std::string& what, const std::string& path, const std::string& pem);

// INVALID_ARGUMENT naming `what` and `path` unless `pem` holds a private key OpenSSL can read (unencrypted).
absl::Status CheckPrivateKey(const std::string& what, const std::string& path, const std::string& pem);

// INVALID_ARGUMENT "the private key in KEY_PATH does not match the certificate in CERT_PATH" unless the key
// belongs to the chain's first certificate. Both must have passed the checks above.
absl::Status CheckKeyMatchesCertificate(const std::string& cert_path, const std::string& cert_pem,
                                        const std::string& key_path, const std::string& key_pem);

}  // namespace meshadapt::tls

#endif  // MESHADAPT_PROTO_TLS_PEM_FILES_H_
