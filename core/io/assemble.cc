// SPDX-License-Identifier: Apache-2.0
#include "core/io/assemble.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace meshadapt::io {

int ElementKindDim(ElementKind kind) {
  switch (kind) {
    case ElementKind::kVertex:
      return 0;
    case ElementKind::kLine:
      return 1;
    case ElementKind::kTriangle:
    case ElementKind::kQuad:
      return 2;
    case ElementKind::kTet:
    case ElementKind::kHex:
    case ElementKind::kWedge:
    case ElementKind::kPyramid:
      return 3;
  }
  return 0;
}

int ElementKindVerts(ElementKind kind) {
  switch (kind) {
    case ElementKind::kVertex:
      return 1;
    case ElementKind::kLine:
      return 2;
    case ElementKind::kTriangle:
      return 3;
    case ElementKind::kQuad:
      return 4;
    case ElementKind::kTet:
      return 4;
    case ElementKind::kHex:
      return 8;
    case ElementKind::kWedge:
      return 6;
    case ElementKind::kPyramid:
      return 5;
  }
  return 0;
}

absl::string_view ElementKindName(ElementKind kind) {
  switch (kind) {
    case ElementKind::kVertex:
      return "vertex";
    case ElementKind::kLine:
      return "line";
    case ElementKind::kTriangle:
      return "triangle";
    case ElementKind::kQuad:
      return "quadrilateral";
    case ElementKind::kTet:
      return "tetrahedron";
    case ElementKind::kHex:
      return "hexahedron";
    case ElementKind::kWedge:
      return "wedge";
    case ElementKind::kPyramid:
      return "pyramid";
  }
  return "?";
}

void FileCells::Reserve(size_t ncells, size_t nverts) {
  kinds.reserve(ncells);
  tags.reserve(ncells);
  ids.reserve(ncells);
  verts.reserve(nverts);
}

absl::StatusOr<MeshFile> AssembleMeshFile(absl::string_view name, std::vector<double> coords, FileCells cells,
                                          FileData data) {
  const size_t ncells = cells.kinds.size();
  if (cells.tags.size() != ncells || cells.ids.size() != ncells) {
    return absl::InternalError(absl::StrCat(name, ": reader produced inconsistent cell arrays"));
  }
  if (ncells == 0) return absl::InvalidArgumentError(absl::StrCat(name, ": the file has no cells"));
  const int64_t nverts = static_cast<int64_t>(coords.size() / 3);
  for (size_t i = 0; i < cells.verts.size(); ++i) {
    if (cells.verts[i] < 0 || cells.verts[i] >= nverts) {
      // Locate the cell for the message; rare path.
      size_t c = 0, at = 0;
      while (c < ncells && at + ElementKindVerts(cells.kinds[c]) <= i) at += ElementKindVerts(cells.kinds[c++]);
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": cell ", cells.ids[std::min(c, ncells - 1)], " references a node that does not exist"));
    }
  }
  int top_dim = 0;
  for (ElementKind k : cells.kinds) top_dim = std::max(top_dim, ElementKindDim(k));
  if (top_dim < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": the file has only points and lines; meshadapt needs quadrilaterals or hexahedra"));
  }
  const ElementKind want = top_dim == 3 ? ElementKind::kHex : ElementKind::kQuad;
  size_t nmesh = 0;
  for (size_t c = 0; c < ncells; ++c) {
    if (ElementKindDim(cells.kinds[c]) != top_dim) continue;
    if (cells.kinds[c] != want) {
      return absl::InvalidArgumentError(absl::StrCat(
          name, ": cell ", cells.ids[c], " is a ", ElementKindName(cells.kinds[c]), ", but meshadapt handles ",
          top_dim == 3 ? "all-hexahedral" : "all-quadrilateral", " meshes only (mixed or unsupported cell types)"));
    }
    ++nmesh;
  }

  MeshFile file;
  core::Mesh& mesh = file.mesh;
  mesh.cell_type = top_dim == 3 ? core::CellType::kHex8 : core::CellType::kQuad4;
  mesh.coords = std::move(coords);
  const int k = core::VertsPerCell(mesh.cell_type);
  file.point_array_names.assign(data.point_names.begin(), data.point_names.end());
  file.cell_array_names.assign(data.cell_names.begin(), data.cell_names.end());
  const auto components = [](const std::map<std::string, int>& m, const std::string& array) {
    const auto it = m.find(array);
    return it == m.end() ? size_t{1} : static_cast<size_t>(it->second);
  };
  // Point and cell arrays of the right length (else a warning, and the array is dropped), cell arrays
  // reduced to the mesh cells.
  const auto take = [&](std::map<std::string, std::vector<double>>& from, bool points, bool warn,
                        std::map<std::string, std::vector<double>>* to) {
    for (auto& [array, values] : from) {
      const size_t nc = components(points ? data.point_components : data.cell_components, array);
      const size_t n = points ? static_cast<size_t>(nverts) : ncells;
      if (values.size() != n * nc) {
        if (warn) {
          file.warnings.push_back(absl::StrCat(points ? "point data " : "cell data ", array, " has ", values.size(),
                                               " values for ", n, points ? " points" : " cells", "; ignored"));
        }
        continue;
      }
      if (!points && nmesh != ncells) {
        size_t kept = 0;
        for (size_t c = 0; c < ncells; ++c) {
          if (cells.kinds[c] != want) continue;
          for (size_t j = 0; j < nc; ++j) values[kept * nc + j] = values[c * nc + j];
          ++kept;
        }
        values.resize(kept * nc);
      }
      (*to)[array] = std::move(values);
    }
  };
  take(data.point, true, true, &file.point_data);
  take(data.cell, false, true, &file.cell_data);
  for (const bool points : {true, false}) {
    for (const auto& [array, nc] : points ? data.point_components : data.cell_components) {
      if (nc != 1 && (points ? file.point_data : file.cell_data).count(array)) {
        (points ? file.point_components : file.cell_components)[array] = nc;
      }
    }
  }
  if (data.steps.size() > 1) {
    for (auto& [index, step] : data.steps) {
      MeshFile::TimeStep& t = file.time_steps.emplace_back();
      t.time = step.time;
      take(step.point, true, false, &t.point_data);
      take(step.cell, false, false, &t.cell_data);
    }
  }
  if (nmesh == ncells) {
    // The common case: nothing aside, so the arrays move straight in.
    mesh.cell2verts = std::move(cells.verts);
    mesh.cell_blocks = std::move(cells.tags);
    return file;
  }
  mesh.cell2verts.reserve(nmesh * k);
  mesh.cell_blocks.reserve(nmesh);
  size_t at = 0;
  for (size_t c = 0; c < ncells; ++c) {
    const ElementKind kind = cells.kinds[c];
    const core::Id* v = cells.verts.data() + at;
    at += ElementKindVerts(kind);
    if (kind == want) {
      mesh.cell2verts.insert(mesh.cell2verts.end(), v, v + k);
      mesh.cell_blocks.push_back(cells.tags[c]);
      continue;
    }
    core::LowerCellType lower;
    switch (kind) {
      case ElementKind::kVertex:
        lower = core::LowerCellType::kVertex;
        break;
      case ElementKind::kLine:
        lower = core::LowerCellType::kLine;
        break;
      case ElementKind::kTriangle:
        lower = core::LowerCellType::kTriangle;
        break;
      case ElementKind::kQuad:
        lower = core::LowerCellType::kQuad;
        break;
      default:
        return absl::InternalError(absl::StrCat(name, ": unexpected lower-dimensional cell ", cells.ids[c]));
    }
    file.lower.Add(lower, v, cells.tags[c]);
  }
  return file;
}

}  // namespace meshadapt::io
