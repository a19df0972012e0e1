// SPDX-License-Identifier: Apache-2.0
#include "core/io/gmsh.h"

namespace meshadapt::io {
absl::StatusOr<MeshFile> ParseGmsh(absl::string_view, absl::string_view name) {
  return absl::UnimplementedError(std::string(name) + ": not implemented yet");
}
}  // namespace meshadapt::io
