// SPDX-License-Identifier: Apache-2.0
// Gmsh MSH 2.2 and 4.1, ASCII and binary. Block ids are physical tags (in MSH 4.1 those of the
// element's entity; no physical tag gives 0). The writer puts one entity per block, tagged with the block id.
#ifndef MESHADAPT_CORE_IO_GMSH_H_
#define MESHADAPT_CORE_IO_GMSH_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Parses a whole file; `name` prefixes error messages. INVALID_ARGUMENT for malformed input.
absl::StatusOr<MeshFile> ParseGmsh(absl::string_view bytes, absl::string_view name,
                                   const ReadOptions& options = {});

// Serialises `file`; INVALID_ARGUMENT for options the format does not have.
absl::StatusOr<std::string> FormatGmsh(const MeshFile& file, const WriteOptions& options);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_GMSH_H_
