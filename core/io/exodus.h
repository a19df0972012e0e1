// SPDX-License-Identifier: Apache-2.0
// Exodus II (netCDF) through Debian's libexodusii: element blocks (QUAD4 / SHELL4 as quads, HEX8 as hexes)
// with their names, coordinates (2D or 3D), side sets and node sets with their names, and the provenance
// arrays as one element and one nodal variable at time step 1. Distribution factors, attributes, maps and
// other variables are not read.
#ifndef MESHADAPT_CORE_IO_EXODUS_H_
#define MESHADAPT_CORE_IO_EXODUS_H_

#include <array>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Exodus side numbers (1-based) of our local facets (reference_cell.h) and back.
inline constexpr std::array<int, 4> kQuadFacet2ExoSide = {1, 2, 3, 4};
inline constexpr std::array<int, 6> kHexFacet2ExoSide = {5, 6, 1, 2, 3, 4};

// Whether bytes start like a netCDF file (classic, 64-bit offset, or HDF5-based netCDF-4).
bool LooksLikeNetcdf(absl::string_view head);

// Reads an Exodus file. Cells come block by block in the file's block order; block ids are the element
// block ids. Side-set entries on interior facets become lower cells tagged with the set id (once per facet);
// the provenance variables and the nodal / element variables `options` keeps are read at its time step. Errors: NOT_FOUND if it cannot be opened; INVALID_ARGUMENT naming the block, set or entry.
absl::StatusOr<MeshFile> ReadExodus(const std::string& path, const ReadOptions& options = {});

// Writes `file` as Exodus II (classic netCDF, double coordinates, 2D for QUAD4, 3D for HEX8). Cells are
// grouped into one block per block id, blocks in order of first appearance, cells in order inside a block
// (so a file read with ReadExodus is written back in the same order). Lower-dimensional cells that are no
// set but facets of the mesh with a non-zero tag (interface lines / faces) join the side set of their tag
// with both sides (ReadExodus gives them back as lower cells); the others (tag 0, not a facet, lines of a
// hex mesh) are not written: `dropped`, if given, counts them.
absl::Status WriteExodus(const std::string& path, const MeshFile& file, int64_t* dropped = nullptr);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_EXODUS_H_
