// SPDX-License-Identifier: Apache-2.0
// Gmsh element type codes shared by the MSH reader and writer (first-order cells only).
#ifndef MESHADAPT_CORE_IO_GMSH_TYPES_H_
#define MESHADAPT_CORE_IO_GMSH_TYPES_H_

#include <cstdint>
#include <optional>

#include "absl/strings/string_view.h"
#include "core/io/assemble.h"
#include "core/mesh.h"

namespace meshadapt::io::gmsh {

inline constexpr int kLine = 1;
inline constexpr int kTriangle = 2;
inline constexpr int kQuad = 3;
inline constexpr int kTet = 4;
inline constexpr int kHex = 5;
inline constexpr int kPrism = 6;
inline constexpr int kPyramid = 7;
inline constexpr int kPoint = 15;

// The element kind of a Gmsh type code; nullopt for codes meshadapt does not read (higher order, polygons).
inline std::optional<ElementKind> KindOfType(int64_t type) {
  switch (type) {
    case kPoint:
      return ElementKind::kVertex;
    case kLine:
      return ElementKind::kLine;
    case kTriangle:
      return ElementKind::kTriangle;
    case kQuad:
      return ElementKind::kQuad;
    case kTet:
      return ElementKind::kTet;
    case kHex:
      return ElementKind::kHex;
    case kPrism:
      return ElementKind::kWedge;
    case kPyramid:
      return ElementKind::kPyramid;
    default:
      return std::nullopt;
  }
}

// A readable name for the common codes meshadapt rejects, so the message says what the file holds.
inline absl::string_view UnsupportedTypeName(int64_t type) {
  switch (type) {
    case 8:
      return "3-node second-order line";
    case 9:
      return "6-node second-order triangle";
    case 10:
      return "9-node second-order quadrangle";
    case 11:
      return "10-node second-order tetrahedron";
    case 12:
      return "27-node second-order hexahedron";
    case 13:
      return "18-node second-order prism";
    case 14:
      return "14-node second-order pyramid";
    case 16:
      return "8-node second-order quadrangle";
    case 17:
      return "20-node second-order hexahedron";
    case 18:
      return "15-node second-order prism";
    case 19:
      return "13-node second-order pyramid";
    default:
      return "an element type meshadapt does not read";
  }
}

inline int TypeOfCell(core::CellType type) { return type == core::CellType::kHex8 ? kHex : kQuad; }

inline int TypeOfLower(core::LowerCellType type) {
  switch (type) {
    case core::LowerCellType::kVertex:
      return kPoint;
    case core::LowerCellType::kLine:
      return kLine;
    case core::LowerCellType::kTriangle:
      return kTriangle;
    case core::LowerCellType::kQuad:
      return kQuad;
  }
  return 0;
}

}  // namespace meshadapt::io::gmsh

#endif  // MESHADAPT_CORE_IO_GMSH_TYPES_H_
