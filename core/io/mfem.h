// SPDX-License-Identifier: Apache-2.0
// MFEM mesh v1.0 (.mesh) and MFEM's INLINE form. Read: `dimension`, `elements` (attribute, geometry, vertex
// indices; geometry 3 = square, 5 = cube, in VTK order), `boundary` (likewise; its elements become
// lower-dimensional cells tagged with the boundary attribute, so boundary attributes are side sets through
// CollectSets) and `vertices` with coordinates. Element attributes are the block ids. A `nodes` section
// (curved or high-order meshes), other versions (v1.1 / v1.2 / NC) and geometries other than square / cube
// in the elements are refused by name.
// INLINE: `type = quad|hex`, `nx ny [nz]` cells, `sx sy [sz]` sizes (default 1): the grid of MFEM's
// Mesh::MakeCartesian2D/3D with attribute 1 and MFEM's boundary attributes (2D: 1 bottom y=0, 2 right,
// 3 top, 4 left; 3D: 1 bottom z=0, 2 front y=0, 3 right x=sx, 4 back, 5 left x=0, 6 top), at most
// kMaxInlineCells cells.
#ifndef MESHADAPT_CORE_IO_MFEM_H_
#define MESHADAPT_CORE_IO_MFEM_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

inline constexpr int64_t kMaxInlineCells = 20'000'000;

// Whether `head` (the file's first bytes, leading blanks and # comments allowed) starts "MFEM".
bool LooksLikeMfem(absl::string_view head);

absl::StatusOr<MeshFile> ParseMfem(absl::string_view bytes, absl::string_view name);

// MFEM mesh v1.0, space dimension 2 for a quad mesh with z = 0 everywhere (else 3). Blocks are the element
// attributes; side-set facets and the facet-dimension lower cells are boundary elements with the set id /
// tag as attribute. MFEM attributes are positive: an id <= 0 is written as (the largest id + 1), with a
// warning. Names, node sets and other lower cells cannot be held: counted in `warnings`.
absl::StatusOr<std::string> FormatMfem(const MeshFile& file, std::vector<std::string>* warnings);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_MFEM_H_
