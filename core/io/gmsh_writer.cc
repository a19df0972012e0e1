// SPDX-License-Identifier: Apache-2.0
#include "core/io/gmsh.h"

namespace meshadapt::io {
absl::StatusOr<std::string> FormatGmsh(const MeshFile&, const WriteOptions&) {
  return absl::UnimplementedError("not implemented yet");
}
}  // namespace meshadapt::io
