// SPDX-License-Identifier: Apache-2.0
#include "core/io/text_mesh.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "core/reference_cell.h"

namespace meshadapt::io {

absl::string_view BlankComments(absl::string_view text, char mark, std::string* storage) {
  if (text.find(mark) == absl::string_view::npos) return text;
  storage->assign(text.data(), text.size());
  size_t pos = 0;
  while ((pos = storage->find(mark, pos)) != std::string::npos) {
    while (pos < storage->size() && (*storage)[pos] != '\n') (*storage)[pos++] = ' ';
  }
  return *storage;
}

absl::Status CheckCount(TextCursor& cursor, int64_t count, size_t min_bytes, absl::string_view what) {
  const size_t left = cursor.text().size() - std::min(cursor.pos(), cursor.text().size());
  if (count < 0 || count > core::kMaxId) {
    return cursor.Error(absl::StrCat("number of ", what, " ", count, " out of range"));
  }
  if (static_cast<uint64_t>(count) > left / std::max<size_t>(min_bytes, 1)) {
    return cursor.Error(absl::StrCat(count, " ", what, " announced, but only ", left,
                                     " bytes are left in the file (the file is truncated or the count is wrong)"));
  }
  return absl::OkStatus();
}

absl::Status CheckCellKinds(absl::string_view name, const FileCells& cells, absl::FunctionRef<int(size_t)> line_of) {
  int top = 0;
  for (ElementKind k : cells.kinds) top = std::max(top, ElementKindDim(k));
  if (top < 2) return absl::OkStatus();  // AssembleMeshFile words "no cells" / "only points and lines"
  const ElementKind want = top == 3 ? ElementKind::kHex : ElementKind::kQuad;
  for (size_t c = 0; c < cells.kinds.size(); ++c) {
    if (ElementKindDim(cells.kinds[c]) != top || cells.kinds[c] == want) continue;
    return absl::InvalidArgumentError(absl::StrCat(
        name, ":", line_of(c), ": cell ", cells.ids[c], " is a ", ElementKindName(cells.kinds[c]),
        ", but meshadapt handles all-quadrilateral or all-hexahedral meshes only (mixed or unsupported cell types)"));
  }
  return absl::OkStatus();
}

WritableSets SetsToWrite(const MeshFile& file) {
  WritableSets out;
  out.sets = CollectSets(file, &out.rest);
  return out;
}

void FacetNodes(const core::Mesh& mesh, core::Id cell, int local_facet, core::Id out[4], int* n) {
  const core::Id* v = mesh.cell(cell);
  if (mesh.cell_type == core::CellType::kHex8) {
    for (int i = 0; i < 4; ++i) out[i] = v[core::Hex8::kFacet2Verts[local_facet][i]];
    *n = 4;
  } else {
    for (int i = 0; i < 2; ++i) out[i] = v[core::Quad4::kFacet2Verts[local_facet][i]];
    *n = 2;
  }
}

bool PlanarZ0(const core::Mesh& mesh) {
  for (size_t i = 2; i < mesh.coords.size(); i += 3) {
    if (mesh.coords[i] != 0.0) return false;
  }
  return true;
}

void WarnDropped(std::vector<std::string>* warnings, absl::string_view format, int64_t count, absl::string_view what) {
  if (warnings == nullptr || count <= 0) return;
  warnings->push_back(absl::StrCat(format, " cannot hold ", what, ": ", count, " not written"));
}

}  // namespace meshadapt::io
