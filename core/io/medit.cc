// SPDX-License-Identifier: Apache-2.0
#include "core/io/medit.h"

#include <algorithm>
#include <map>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/io/text_mesh.h"
#include "core/io/vtk_common.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

struct CellSection {
  absl::string_view keyword;
  ElementKind kind;
};
constexpr CellSection kCellSections[] = {
    {"Edges", ElementKind::kLine},        {"Triangles", ElementKind::kTriangle}, {"Quadrilaterals", ElementKind::kQuad},
    {"Tetrahedra", ElementKind::kTet},    {"Prisms", ElementKind::kWedge},       {"Pyramids", ElementKind::kPyramid},
    {"Hexahedra", ElementKind::kHex},
};

// Sections meshadapt skips: the keyword and the integers / reals per entry (0 reals: `ints` integers;
// reals < 0: the dimension's count of reals).
struct SkippedSection {
  absl::string_view keyword;
  int ints;
  int reals;
};
constexpr SkippedSection kSkipped[] = {
    {"Corners", 1, 0},
    {"Ridges", 1, 0},
    {"RequiredVertices", 1, 0},
    {"RequiredEdges", 1, 0},
    {"RequiredTriangles", 1, 0},
    {"RequiredQuadrilaterals", 1, 0},
    {"RequiredTetrahedra", 1, 0},
    {"RequiredHexahedra", 1, 0},
    {"Normals", 0, -1},
    {"Tangents", 0, -1},
    {"NormalAtVertices", 2, 0},
    {"TangentAtVertices", 2, 0},
    {"NormalAtTriangleVertices", 3, 0},
    {"NormalAtQuadrilateralVertices", 3, 0},
    {"TangentAtEdges", 3, 0},
};

bool KeywordIs(absl::string_view token, absl::string_view keyword) { return absl::EqualsIgnoreCase(token, keyword); }

absl::Status NextId(TextCursor& cur, int64_t* out, absl::string_view what) {
  RETURN_IF_ERROR(cur.NextInt(out, what));
  if (*out < -core::kMaxId || *out > core::kMaxId) return cur.Error(absl::StrCat(what, " ", *out, " out of range"));
  return absl::OkStatus();
}

}  // namespace

bool LooksLikeMedit(absl::string_view head) {
  size_t i = 0;
  while (i < head.size()) {
    if (absl::ascii_isspace(static_cast<unsigned char>(head[i]))) {
      ++i;
    } else if (head[i] == '#') {
      while (i < head.size() && head[i] != '\n') ++i;
    } else {
      break;
    }
  }
  return absl::StartsWithIgnoreCase(head.substr(i), "MeshVersionFormatted");
}

absl::StatusOr<MeshFile> ParseMedit(absl::string_view bytes, absl::string_view name) {
  std::string storage;
  TextCursor cur(BlankComments(bytes, '#', &storage), name);
  if (!KeywordIs(cur.PeekToken(), "MeshVersionFormatted")) {
    return cur.Error("expected 'MeshVersionFormatted' (a MEDIT .mesh file; the binary .meshb form is not read)");
  }
  cur.NextToken();
  int64_t version = 0, dim = 0;
  RETURN_IF_ERROR(cur.NextInt(&version, "the MEDIT version"));
  if (version < 1 || version > 4) return cur.Error(absl::StrCat("MEDIT version ", version, " not known (1 to 4)"));
  std::vector<double> coords;
  std::vector<int64_t> node_refs;
  FileCells cells;
  std::vector<size_t> starts;  // byte offset of each cell's entry, for messages
  std::vector<std::string> warnings;
  bool have_vertices = false;
  int64_t next_id = 1;
  while (!cur.AtEnd()) {
    const size_t at = cur.pos();
    const absl::string_view keyword = cur.NextToken();
    if (KeywordIs(keyword, "End")) break;
    if (KeywordIs(keyword, "Dimension")) {
      RETURN_IF_ERROR(cur.NextInt(&dim, "the dimension"));
      if (dim != 2 && dim != 3) return cur.ErrorAt(at, absl::StrCat("Dimension ", dim, "; expected 2 or 3"));
      continue;
    }
    if (KeywordIs(keyword, "Vertices")) {
      if (dim == 0) return cur.ErrorAt(at, "Vertices before Dimension");
      if (have_vertices) return cur.ErrorAt(at, "a second Vertices section");
      have_vertices = true;
      int64_t n = 0;
      RETURN_IF_ERROR(cur.NextInt(&n, "the number of vertices"));
      RETURN_IF_ERROR(CheckCount(cur, n, 2 * (dim + 1), "vertices"));
      coords.assign(3 * static_cast<size_t>(n), 0.0);
      node_refs.resize(n);
      for (int64_t v = 0; v < n; ++v) {
        for (int d = 0; d < dim; ++d) RETURN_IF_ERROR(cur.NextDouble(&coords[3 * v + d], "a vertex coordinate"));
        RETURN_IF_ERROR(NextId(cur, &node_refs[v], "a vertex reference"));
      }
      continue;
    }
    const CellSection* section = nullptr;
    for (const CellSection& s : kCellSections) {
      if (KeywordIs(keyword, s.keyword)) section = &s;
    }
    if (section != nullptr) {
      const int k = ElementKindVerts(section->kind);
      int64_t n = 0;
      RETURN_IF_ERROR(cur.NextInt(&n, absl::StrCat("the number of ", section->keyword)));
      RETURN_IF_ERROR(CheckCount(cur, n, 2 * (k + 1), section->keyword));
      cells.Reserve(cells.kinds.size() + n, cells.verts.size() + n * k);
      for (int64_t c = 0; c < n; ++c) {
        cur.AtEnd();  // past the blanks, so the line is the entry's own
        const size_t start = cur.pos();
        for (int i = 0; i < k; ++i) {
          int64_t v = 0;
          RETURN_IF_ERROR(NextId(cur, &v, absl::StrCat("a vertex of ", section->keyword, " ", c + 1)));
          cells.verts.push_back(static_cast<core::Id>(v - 1));
        }
        int64_t ref = 0;
        RETURN_IF_ERROR(NextId(cur, &ref, absl::StrCat("the reference of ", section->keyword, " ", c + 1)));
        if (ref < INT32_MIN || ref > INT32_MAX) return cur.Error(absl::StrCat("reference ", ref, " out of range"));
        cells.kinds.push_back(section->kind);
        cells.tags.push_back(static_cast<int32_t>(ref));
        cells.ids.push_back(next_id++);
        starts.push_back(start);
      }
      continue;
    }
    const SkippedSection* skipped = nullptr;
    for (const SkippedSection& s : kSkipped) {
      if (KeywordIs(keyword, s.keyword)) skipped = &s;
    }
    if (skipped != nullptr) {
      if (dim == 0) return cur.ErrorAt(at, absl::StrCat(keyword, " before Dimension"));
      const int64_t reals = skipped->reals < 0 ? dim : skipped->reals;
      int64_t n = 0;
      RETURN_IF_ERROR(cur.NextInt(&n, absl::StrCat("the number of ", skipped->keyword)));
      RETURN_IF_ERROR(CheckCount(cur, n, 2 * (skipped->ints + reals), skipped->keyword));
      for (int64_t e = 0; e < n; ++e) {
        for (int i = 0; i < skipped->ints; ++i) {
          int64_t ignored = 0;
          RETURN_IF_ERROR(cur.NextInt(&ignored, skipped->keyword));
        }
        for (int64_t i = 0; i < reals; ++i) {
          double ignored = 0;
          RETURN_IF_ERROR(cur.NextDouble(&ignored, skipped->keyword));
        }
      }
      warnings.push_back(absl::StrCat(name, ": MEDIT section ", skipped->keyword, " (", n, " entries) ignored"));
      continue;
    }
    const bool second_order = absl::StrContains(keyword, "P2") || absl::StrContains(keyword, "Q2") ||
                              absl::StrContains(keyword, "P3") || absl::StrContains(keyword, "Q3");
    return cur.ErrorAt(at, absl::StrCat("MEDIT section '", keyword.substr(0, 40), "' ",
                                        second_order ? "holds second- or higher-order cells, which meshadapt does not read"
                                                     : "is not one meshadapt reads"));
  }
  if (!have_vertices) return cur.Error("the file has no Vertices section");
  RETURN_IF_ERROR(CheckCellKinds(name, cells, [&](size_t c) { return cur.LineAt(starts[c]); }));
  const int64_t nverts = static_cast<int64_t>(node_refs.size());
  {
    size_t at = 0;
    for (size_t c = 0; c < cells.kinds.size(); ++c) {
      const int k = ElementKindVerts(cells.kinds[c]);
      for (int i = 0; i < k; ++i) {
        const core::Id v = cells.verts[at + i];
        if (v < 0 || v >= nverts) {
          return absl::InvalidArgumentError(absl::StrCat(name, ":", cur.LineAt(starts[c]), ": cell ", cells.ids[c], " (",
                                                         ElementKindName(cells.kinds[c]), ") references vertex ", v + 1,
                                                         "; the file has ", nverts));
        }
      }
      at += k;
    }
  }
  // Vertex references as node sets, unless they say nothing (all equal, as writers that have none put 1).
  const bool refs_vary = std::adjacent_find(node_refs.begin(), node_refs.end(), std::not_equal_to<>()) != node_refs.end();
  if (refs_vary) {
    for (int64_t v = 0; v < nverts; ++v) {
      if (node_refs[v] == 0 || node_refs[v] < INT32_MIN || node_refs[v] > INT32_MAX) continue;
      cells.kinds.push_back(ElementKind::kVertex);
      cells.verts.push_back(static_cast<core::Id>(v));
      cells.tags.push_back(static_cast<int32_t>(node_refs[v]));
      cells.ids.push_back(next_id++);
    }
  }
  ASSIGN_OR_RETURN(MeshFile file, AssembleMeshFile(name, std::move(coords), std::move(cells)));
  file.warnings.insert(file.warnings.begin(), warnings.begin(), warnings.end());
  if (file.mesh.cell_type == core::CellType::kQuad4 && !PlanarZ0(file.mesh)) {
    file.warnings.push_back(absl::StrCat(name, ": quadrilaterals with z != 0 read as a planar quad mesh"));
  }
  return file;
}

absl::StatusOr<std::string> FormatMedit(const MeshFile& file, std::vector<std::string>* warnings) {
  const core::Mesh& mesh = file.mesh;
  const bool hex = mesh.cell_type == core::CellType::kHex8;
  const WritableSets w = SetsToWrite(file);
  const int dim = hex || !PlanarZ0(mesh) ? 3 : 2;
  std::vector<int32_t> node_ref(mesh.nverts(), 0);
  int64_t extra_memberships = 0, names = 0;
  for (const core::NodeSet& s : w.sets.node_sets) {
    names += !s.name.empty();
    for (core::Id v : s.nodes) {
      if (node_ref[v] == 0) {
        node_ref[v] = s.id;
      } else if (node_ref[v] != s.id) {
        ++extra_memberships;
      }
    }
  }
  for (const core::SideSet& s : w.sets.side_sets) names += !s.name.empty();
  names += static_cast<int64_t>(w.sets.block_names.size());
  std::string out = absl::StrCat("MeshVersionFormatted 2\n\nDimension ", dim, "\n\nVertices\n", mesh.nverts(), "\n");
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    for (int d = 0; d < dim; ++d) {
      if (d > 0) out += ' ';
      vtk::AppendDouble(&out, mesh.coords[3 * static_cast<size_t>(v) + d]);
    }
    out += ' ';
    vtk::AppendInt(&out, node_ref[v]);
    out += '\n';
  }
  // The facets of the side sets, then the lower cells of each type, per MEDIT section.
  struct Entry {
    core::Id verts[4];
    int n;
    int32_t ref;
  };
  std::map<int, std::vector<Entry>> by_count;  // 2: Edges, 3: Triangles, 4: Quadrilaterals
  for (const core::SideSet& s : w.sets.side_sets) {
    for (core::Id k = 0; k < s.size(); ++k) {
      Entry e{};
      FacetNodes(mesh, s.cells[k], s.local_facets[k], e.verts, &e.n);
      e.ref = s.id;
      by_count[e.n].push_back(e);
    }
  }
  int64_t dropped = 0;
  for (core::Id c = 0; c < w.rest.ncells(); ++c) {
    const core::LowerCellType t = w.rest.types[c];
    const int n = core::VertsPerLowerCell(t);
    if (t == core::LowerCellType::kVertex || (!hex && n > 2)) {
      ++dropped;
      continue;
    }
    Entry e{};
    e.n = n;
    std::copy_n(w.rest.verts.data() + w.rest.offsets[c], n, e.verts);
    e.ref = w.rest.tags[c];
    by_count[n].push_back(e);
  }
  auto section = [&out](absl::string_view keyword, int64_t count) { absl::StrAppend(&out, "\n", keyword, "\n", count, "\n"); };
  auto append_cell = [&out](const core::Id* v, int n, int32_t ref) {
    for (int i = 0; i < n; ++i) {
      vtk::AppendInt(&out, v[i] + 1);
      out += ' ';
    }
    vtk::AppendInt(&out, ref);
    out += '\n';
  };
  const absl::string_view lower_names[] = {"", "", "Edges", "Triangles", "Quadrilaterals"};
  for (const auto& [n, entries] : by_count) {
    if (!hex && n == 4) continue;  // cannot happen: quads of a quad mesh are its cells
    section(lower_names[n], static_cast<int64_t>(entries.size()));
    for (const Entry& e : entries) append_cell(e.verts, e.n, e.ref);
  }
  section(hex ? "Hexahedra" : "Quadrilaterals", mesh.ncells());
  for (core::Id c = 0; c < mesh.ncells(); ++c) append_cell(mesh.cell(c), mesh.verts_per_cell(), mesh.cell_blocks[c]);
  out += "\nEnd\n";
  WarnDropped(warnings, "MEDIT", names, "block or set names");
  WarnDropped(warnings, "MEDIT", extra_memberships, "a node's membership in more than one node set");
  WarnDropped(warnings, "MEDIT", dropped, "lower-dimensional points that are no node set");
  return out;
}

}  // namespace meshadapt::io
