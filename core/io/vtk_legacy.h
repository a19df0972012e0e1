// SPDX-License-Identifier: Apache-2.0
// VTK legacy unstructured grid (.vtk), ASCII and BINARY (big-endian), the classic CELLS list and the
// 5.1 OFFSETS/CONNECTIVITY form. Block ids from cell data gmsh:physical, MaterialIds, CellEntityIds or
// block_id (the first present, in that order).
#ifndef MESHADAPT_CORE_IO_VTK_LEGACY_H_
#define MESHADAPT_CORE_IO_VTK_LEGACY_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Parses a whole file; `name` prefixes error messages. INVALID_ARGUMENT for malformed input.
absl::StatusOr<MeshFile> ParseVtkLegacy(absl::string_view bytes, absl::string_view name,
                                        const ReadOptions& options = {});

// Serialises `file`; INVALID_ARGUMENT for options the format does not have.
absl::StatusOr<std::string> FormatVtkLegacy(const MeshFile& file, const WriteOptions& options);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_VTK_LEGACY_H_
