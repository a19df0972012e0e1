// SPDX-License-Identifier: Apache-2.0
// VTK XML unstructured grid (.vtu): ascii, inline base64 and raw appended data, UInt32 or UInt64
// headers, optionally zlib-compressed, as ParaView and meshio write them. Block ids as for VTK legacy.
#ifndef MESHADAPT_CORE_IO_VTU_H_
#define MESHADAPT_CORE_IO_VTU_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Parses a whole file; `name` prefixes error messages. INVALID_ARGUMENT for malformed input.
absl::StatusOr<MeshFile> ParseVtu(absl::string_view bytes, absl::string_view name,
                                  const ReadOptions& options = {});

// Serialises `file`; INVALID_ARGUMENT for options the format does not have.
absl::StatusOr<std::string> FormatVtu(const MeshFile& file, const WriteOptions& options);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_VTU_H_
