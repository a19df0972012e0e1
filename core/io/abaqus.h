// SPDX-License-Identifier: Apache-2.0
// Abaqus input files (.inp), the mesh part: *NODE, *ELEMENT (quad types CPS4 / CPE4 / CAX4 / S4 / M3D4 /
// R3D4 / DC2D4 ... and hex types C3D8 / C3D8R / C3D8I / SC8R / DC3D8 ..., with any suffix letters; lines,
// trusses, beams and triangles as lower-dimensional cells), *ELSET and *NSET (lists, other sets by name,
// GENERATE), *SURFACE of TYPE=ELEMENT with face labels S1..S6, and the flat or single-part / single-instance
// *PART / *ASSEMBLY / *INSTANCE layout (a translation applied; a rotation, several parts or instances and
// *INCLUDE are refused). Keywords and set names are case-insensitive; ** starts a comment. Everything else
// (materials, steps, ...) is skipped.
//
// Blocks: an element's block is its *ELEMENT ELSET=; else the first *ELSET holding it that a *SECTION names;
// else the first other *ELSET holding it (sets a *SURFACE uses and names starting with '_' excepted);
// else 0. A set named blockN / sideset N / nodesetN (what the writer puts for unnamed ones) keeps id N;
// other names get the smallest free id, in file order, and are kept as names. Surfaces and the element sets
// of lower-dimensional elements share the side-set ids (CollectSets makes side sets of their boundary
// facets); *NSET gives node sets. An element set that does not end up as one block is reported in a warning.
#ifndef MESHADAPT_CORE_IO_ABAQUS_H_
#define MESHADAPT_CORE_IO_ABAQUS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/io/mesh_file.h"

namespace meshadapt::io {

// Whether `head` (the file's first bytes) starts like an Abaqus input file: its first non-blank line is a
// keyword (*HEADING, *NODE, *PART, ...) or a ** comment.
bool LooksLikeAbaqus(absl::string_view head);

absl::StatusOr<MeshFile> ParseAbaqus(absl::string_view bytes, absl::string_view name);

// Flat layout: *NODE (ids 1..n), one *ELEMENT, TYPE=CPS4 or C3D8 (ids 1..ncells, in mesh order), an *ELSET per
// block (its name, else blockN), lower-dimensional cells that are no set as T2D2 / T3D2 / S3 / S4 elements in
// an *ELSET per tag, an *NSET per node set and a *SURFACE, TYPE=ELEMENT per side set (names, else
// sidesetN / nodesetN). Lower points that are no node set cannot be held: counted in `warnings`.
absl::StatusOr<std::string> FormatAbaqus(const MeshFile& file, std::vector<std::string>* warnings);

}  // namespace meshadapt::io

#endif  // MESHADAPT_CORE_IO_ABAQUS_H_
