// SPDX-License-Identifier: Apache-2.0
#include "core/io/vtu.h"

namespace meshadapt::io {
absl::StatusOr<MeshFile> ParseVtu(absl::string_view, absl::string_view name) {
  return absl::UnimplementedError(std::string(name) + ": not implemented yet");
}
absl::StatusOr<std::string> FormatVtu(const MeshFile&, const WriteOptions&) {
  return absl::UnimplementedError("not implemented yet");
}
}  // namespace meshadapt::io
