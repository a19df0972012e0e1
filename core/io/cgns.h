// SPDX-License-Identifier: Apache-2.0
// CGNS through Debian's libcgns (3.4, HDF5 backend; ADF files read too): one unstructured zone of the first
// base, with QUAD_4 (cell dimension 2) or HEXA_8 (3) sections as blocks (section name = block name),
// BAR_2 / QUAD_4 boundary sections and the zone's BCs: element lists / ranges of boundary elements become
// side sets, vertex point lists / ranges node sets. Block and set ids travel in a `meshadapt_id`
// descriptor; a file without one numbers them by section / BC index. Flow solutions are not read.
#ifndef MESHADAPT_CORE_IO_CGNS_H_
#define MESHADAPT_CORE_IO_CGNS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Whether bytes start like an ADF-backed CGNS file (HDF5 ones start like netCDF-4: IsCgnsFile tells).
bool LooksLikeAdf(absl::string_view head);

// Whether libcgns opens `path` as CGNS (an HDF5 or ADF file with a CGNS tree).
bool IsCgnsFile(const std::string& path);

// Reads a CGNS file. Errors: NOT_FOUND if it cannot be opened; INVALID_ARGUMENT naming the zone, section
// or BC: several zones, a structured zone, a section of another type (MIXED, NGON_n / NFACE_n,
// second-order, triangles ...), node or element numbers out of range.
absl::StatusOr<MeshFile> ReadCgns(const std::string& path);

// Writes `file` as CGNS (HDF5): one base, one unstructured zone, one section per block (in order of first
// appearance, as the Exodus writer), one boundary section and BC per side set (PointList of its elements,
// GridLocation EdgeCenter / FaceCenter), one vertex BC per node set, the other facet lower cells as a
// section (and BC, when tagged) per tag. Lower cells of no such kind are counted in `dropped`.
absl::Status WriteCgns(const std::string& path, const MeshFile& file, int64_t* dropped = nullptr);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_CGNS_H_
