// SPDX-License-Identifier: Apache-2.0
#include "core/io/mfem.h"

#include <algorithm>
#include <cmath>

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

// MFEM geometry codes (mfem::Geometry::Type) 0..7.
constexpr ElementKind kGeometryKinds[] = {ElementKind::kVertex, ElementKind::kLine, ElementKind::kTriangle,
                                          ElementKind::kQuad,   ElementKind::kTet,  ElementKind::kHex,
                                          ElementKind::kWedge,  ElementKind::kPyramid};
constexpr int kSquare = 3, kCube = 5, kSegment = 1, kTriangle = 2;

absl::string_view SkipBlankAndComments(absl::string_view text) {
  size_t i = 0;
  while (i < text.size()) {
    if (absl::ascii_isspace(static_cast<unsigned char>(text[i]))) {
      ++i;
    } else if (text[i] == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else {
      break;
    }
  }
  return text.substr(i);
}

// One `elements` or `boundary` section into `cells`: n entries "attribute geometry v0 v1 ...".
absl::Status ReadElements(TextCursor& cur, int want_dim, bool boundary, FileCells* cells, std::vector<size_t>* starts) {
  const absl::string_view what = boundary ? "boundary element" : "element";
  int64_t n = 0;
  RETURN_IF_ERROR(cur.NextInt(&n, absl::StrCat("the number of ", what, "s")));
  RETURN_IF_ERROR(CheckCount(cur, n, 8, absl::StrCat(what, "s")));
  for (int64_t e = 0; e < n; ++e) {
    cur.AtEnd();  // past the blanks, so the line is the entry's own
    const size_t start = cur.pos();
    int64_t attr = 0, geom = 0;
    RETURN_IF_ERROR(cur.NextInt(&attr, absl::StrCat("the attribute of ", what, " ", e)));
    RETURN_IF_ERROR(cur.NextInt(&geom, absl::StrCat("the geometry of ", what, " ", e)));
    if (attr < INT32_MIN || attr > INT32_MAX) return cur.ErrorAt(start, absl::StrCat("attribute ", attr, " out of range"));
    if (geom < 0 || geom > 7) return cur.ErrorAt(start, absl::StrCat(what, " ", e, ": geometry ", geom, " is not 0..7"));
    const ElementKind kind = kGeometryKinds[geom];
    if (ElementKindDim(kind) != want_dim) {
      return cur.ErrorAt(start, absl::StrCat(what, " ", e, " is a ", ElementKindName(kind), " (geometry ", geom,
                                             ") in a mesh of dimension ", boundary ? want_dim + 1 : want_dim));
    }
    if (!boundary && geom != kSquare && geom != kCube) {
      return cur.ErrorAt(start, absl::StrCat("element ", e, " is a ", ElementKindName(kind), " (geometry ", geom,
                                             "), but meshadapt reads all-quadrilateral (3) or all-hexahedral (5) "
                                             "meshes only (mixed or unsupported cell types)"));
    }
    for (int i = 0; i < ElementKindVerts(kind); ++i) {
      int64_t v = 0;
      RETURN_IF_ERROR(cur.NextInt(&v, absl::StrCat("a vertex of ", what, " ", e)));
      if (v < 0 || v > core::kMaxId) return cur.ErrorAt(start, absl::StrCat(what, " ", e, ": vertex ", v, " out of range"));
      cells->verts.push_back(static_cast<core::Id>(v));
    }
    cells->kinds.push_back(kind);
    cells->tags.push_back(static_cast<int32_t>(attr));
    cells->ids.push_back(e);
    starts->push_back(start);
  }
  return absl::OkStatus();
}

absl::StatusOr<MeshFile> ParseMfemInline(TextCursor& cur, absl::string_view name) {
  std::string type;
  int64_t n[3] = {0, 0, 0};
  double s[3] = {1.0, 1.0, 1.0};
  bool have_n[3] = {false, false, false};
  while (!cur.AtEnd()) {
    const size_t at = cur.pos();
    const std::string key = absl::AsciiStrToLower(cur.NextToken());
    RETURN_IF_ERROR(cur.Expect("="));
    if (key == "type") {
      type = absl::AsciiStrToLower(cur.NextToken());
    } else if (key.size() == 2 && (key[0] == 'n' || key[0] == 's') && key[1] >= 'x' && key[1] <= 'z') {
      const int d = key[1] - 'x';
      if (key[0] == 'n') {
        RETURN_IF_ERROR(cur.NextInt(&n[d], key));
        have_n[d] = true;
      } else {
        RETURN_IF_ERROR(cur.NextDouble(&s[d], key));
        if (!std::isfinite(s[d]) || s[d] <= 0) return cur.ErrorAt(at, absl::StrCat(key, " must be positive"));
      }
    } else {
      return cur.ErrorAt(at, absl::StrCat("unknown INLINE mesh key '", key.substr(0, 40), "'"));
    }
  }
  const bool hex = type == "hex" || type == "hexahedron";
  if (!hex && type != "quad" && type != "quadrilateral") {
    return cur.Error(absl::StrCat("INLINE mesh type '", type.substr(0, 40),
                                  "': meshadapt reads 'quad' and 'hex' only (mixed or unsupported cell types)"));
  }
  const int dim = hex ? 3 : 2;
  int64_t ncells = 1;
  for (int d = 0; d < dim; ++d) {
    const absl::string_view key = absl::string_view("nxnynz").substr(2 * d, 2);
    if (!have_n[d]) return cur.Error(absl::StrCat("INLINE mesh: ", key, " missing"));
    if (n[d] < 1 || n[d] > kMaxInlineCells) {
      return cur.Error(absl::StrCat("INLINE mesh: ", key, " = ", n[d], " out of range"));
    }
    ncells *= n[d];
    if (ncells > kMaxInlineCells) {
      return cur.Error(absl::StrCat("INLINE mesh: more than ", kMaxInlineCells, " cells"));
    }
  }
  if (!hex) n[2] = 0;
  const int64_t nx = n[0], ny = n[1], nz = n[2];
  auto vid = [&](int64_t i, int64_t j, int64_t k) {
    return static_cast<core::Id>(i + (nx + 1) * (j + (ny + 1) * k));
  };
  std::vector<double> coords;
  coords.reserve(3 * static_cast<size_t>((nx + 1) * (ny + 1) * (nz + 1)));
  for (int64_t k = 0; k <= nz; ++k) {
    for (int64_t j = 0; j <= ny; ++j) {
      for (int64_t i = 0; i <= nx; ++i) {
        coords.push_back(s[0] * static_cast<double>(i) / static_cast<double>(nx));
        coords.push_back(s[1] * static_cast<double>(j) / static_cast<double>(ny));
        coords.push_back(hex ? s[2] * static_cast<double>(k) / static_cast<double>(nz) : 0.0);
      }
    }
  }
  FileCells cells;
  auto add = [&cells](ElementKind kind, std::initializer_list<core::Id> v, int32_t tag) {
    cells.kinds.push_back(kind);
    cells.verts.insert(cells.verts.end(), v);
    cells.tags.push_back(tag);
    cells.ids.push_back(static_cast<int64_t>(cells.ids.size()));
  };
  if (!hex) {
    for (int64_t j = 0; j < ny; ++j) {
      for (int64_t i = 0; i < nx; ++i) add(ElementKind::kQuad, {vid(i, j, 0), vid(i + 1, j, 0), vid(i + 1, j + 1, 0), vid(i, j + 1, 0)}, 1);
    }
    for (int64_t i = 0; i < nx; ++i) add(ElementKind::kLine, {vid(i, 0, 0), vid(i + 1, 0, 0)}, 1);
    for (int64_t j = 0; j < ny; ++j) add(ElementKind::kLine, {vid(nx, j, 0), vid(nx, j + 1, 0)}, 2);
    for (int64_t i = 0; i < nx; ++i) add(ElementKind::kLine, {vid(i + 1, ny, 0), vid(i, ny, 0)}, 3);
    for (int64_t j = 0; j < ny; ++j) add(ElementKind::kLine, {vid(0, j + 1, 0), vid(0, j, 0)}, 4);
  } else {
    for (int64_t k = 0; k < nz; ++k) {
      for (int64_t j = 0; j < ny; ++j) {
        for (int64_t i = 0; i < nx; ++i) {
          add(ElementKind::kHex,
              {vid(i, j, k), vid(i + 1, j, k), vid(i + 1, j + 1, k), vid(i, j + 1, k), vid(i, j, k + 1),
               vid(i + 1, j, k + 1), vid(i + 1, j + 1, k + 1), vid(i, j + 1, k + 1)},
              1);
        }
      }
    }
    for (int64_t j = 0; j < ny; ++j) {
      for (int64_t i = 0; i < nx; ++i) {
        add(ElementKind::kQuad, {vid(i, j, 0), vid(i, j + 1, 0), vid(i + 1, j + 1, 0), vid(i + 1, j, 0)}, 1);
        add(ElementKind::kQuad, {vid(i, j, nz), vid(i + 1, j, nz), vid(i + 1, j + 1, nz), vid(i, j + 1, nz)}, 6);
      }
    }
    for (int64_t k = 0; k < nz; ++k) {
      for (int64_t i = 0; i < nx; ++i) {
        add(ElementKind::kQuad, {vid(i, 0, k), vid(i + 1, 0, k), vid(i + 1, 0, k + 1), vid(i, 0, k + 1)}, 2);
        add(ElementKind::kQuad, {vid(i + 1, ny, k), vid(i, ny, k), vid(i, ny, k + 1), vid(i + 1, ny, k + 1)}, 4);
      }
      for (int64_t j = 0; j < ny; ++j) {
        add(ElementKind::kQuad, {vid(nx, j, k), vid(nx, j + 1, k), vid(nx, j + 1, k + 1), vid(nx, j, k + 1)}, 3);
        add(ElementKind::kQuad, {vid(0, j + 1, k), vid(0, j, k), vid(0, j, k + 1), vid(0, j + 1, k + 1)}, 5);
      }
    }
  }
  return AssembleMeshFile(name, std::move(coords), std::move(cells));
}

}  // namespace

bool LooksLikeMfem(absl::string_view head) { return absl::StartsWith(SkipBlankAndComments(head), "MFEM"); }

absl::StatusOr<MeshFile> ParseMfem(absl::string_view bytes, absl::string_view name) {
  std::string storage;
  const absl::string_view text = BlankComments(bytes, '#', &storage);
  TextCursor cur(text, name);
  cur.AtEnd();
  const absl::string_view header = absl::StripTrailingAsciiWhitespace(cur.RestOfLine());
  if (header == "MFEM INLINE mesh v1.0") {
    // Keys and values may touch the '=': give them room.
    std::string spaced;
    spaced.reserve(text.size());
    for (char c : text.substr(cur.pos())) {
      if (c == '=') {
        spaced += " = ";
      } else {
        spaced += c;
      }
    }
    // Line numbers of the spaced copy start after the header line.
    TextCursor body(spaced, name);
    return ParseMfemInline(body, name);
  }
  if (header != "MFEM mesh v1.0") {
    return cur.ErrorAt(0, absl::StrCat("'", header.substr(0, 60),
                                       "': meshadapt reads 'MFEM mesh v1.0' and 'MFEM INLINE mesh v1.0' only"));
  }
  int64_t dim = 0;
  FileCells cells;
  std::vector<size_t> starts;  // byte offset of each cell's entry, for messages
  std::vector<double> coords;
  bool have_vertices = false, have_elements = false;
  while (!cur.AtEnd()) {
    const size_t at = cur.pos();
    const absl::string_view keyword = cur.NextToken();
    if (keyword == "mfem_mesh_end") break;
    if (keyword == "dimension") {
      RETURN_IF_ERROR(cur.NextInt(&dim, "the dimension"));
      if (dim != 2 && dim != 3) {
        return cur.ErrorAt(at, absl::StrCat("dimension ", dim, ": meshadapt reads 2D quadrilateral and 3D hexahedral meshes"));
      }
    } else if (keyword == "elements" || keyword == "boundary") {
      if (dim == 0) return cur.ErrorAt(at, absl::StrCat("'", keyword, "' before 'dimension'"));
      const bool boundary = keyword == "boundary";
      have_elements |= !boundary;
      RETURN_IF_ERROR(ReadElements(cur, boundary ? static_cast<int>(dim) - 1 : static_cast<int>(dim), boundary, &cells, &starts));
    } else if (keyword == "vertices") {
      if (have_vertices) return cur.ErrorAt(at, "a second 'vertices' section");
      have_vertices = true;
      int64_t n = 0;
      RETURN_IF_ERROR(cur.NextInt(&n, "the number of vertices"));
      if (cur.PeekToken() == "nodes") {
        return cur.Error("a 'nodes' section (a curved or high-order mesh): meshadapt reads first-order meshes only");
      }
      int64_t sdim = 0;
      RETURN_IF_ERROR(cur.NextInt(&sdim, "the space dimension of the vertices"));
      if (sdim < 1 || sdim > 3) return cur.Error(absl::StrCat("vertex space dimension ", sdim, "; expected 1 to 3"));
      RETURN_IF_ERROR(CheckCount(cur, n, 2 * sdim, "vertices"));
      coords.assign(3 * static_cast<size_t>(n), 0.0);
      for (int64_t v = 0; v < n; ++v) {
        for (int64_t d = 0; d < sdim; ++d) RETURN_IF_ERROR(cur.NextDouble(&coords[3 * v + d], "a vertex coordinate"));
      }
    } else {
      return cur.ErrorAt(at, absl::StrCat("MFEM section '", keyword.substr(0, 40), "' is not one meshadapt reads"));
    }
  }
  if (!have_elements) return cur.Error("the file has no 'elements' section");
  if (!have_vertices) return cur.Error("the file has no 'vertices' section");
  const int64_t nverts = static_cast<int64_t>(coords.size() / 3);
  size_t at = 0;
  for (size_t c = 0; c < cells.kinds.size(); ++c) {
    const int k = ElementKindVerts(cells.kinds[c]);
    for (int i = 0; i < k; ++i) {
      if (cells.verts[at + i] >= nverts) {
        return absl::InvalidArgumentError(absl::StrCat(name, ":", cur.LineAt(starts[c]), ": ", ElementKindName(cells.kinds[c]), " ",
                                                       cells.ids[c], " references vertex ", cells.verts[at + i],
                                                       "; the file has ", nverts, " (0-based)"));
      }
    }
    at += k;
  }
  ASSIGN_OR_RETURN(MeshFile file, AssembleMeshFile(name, std::move(coords), std::move(cells)));
  if (file.mesh.cell_type == core::CellType::kQuad4 && !PlanarZ0(file.mesh)) {
    file.warnings.push_back(absl::StrCat(name, ": quadrilaterals with z != 0 read as a planar quad mesh"));
  }
  return file;
}

absl::StatusOr<std::string> FormatMfem(const MeshFile& file, std::vector<std::string>* warnings) {
  const core::Mesh& mesh = file.mesh;
  const bool hex = mesh.cell_type == core::CellType::kHex8;
  const WritableSets w = SetsToWrite(file);
  // Attributes must be positive: ids <= 0 become one past the largest.
  int32_t max_block = 0, max_tag = 0;
  for (int32_t b : mesh.cell_blocks) max_block = std::max(max_block, b);
  for (const core::SideSet& s : w.sets.side_sets) max_tag = std::max(max_tag, s.id);
  for (int32_t t : w.rest.tags) max_tag = std::max(max_tag, t);
  int64_t renamed = 0;
  auto attribute = [&renamed](int32_t id, int32_t max) {
    if (id > 0) return id;
    ++renamed;
    return max + 1;
  };
  std::string out = absl::StrCat("MFEM mesh v1.0\n\n# written by meshadapt\n\ndimension\n", hex ? 3 : 2, "\n\nelements\n",
                                 mesh.ncells(), "\n");
  auto append = [](std::string* dst, int32_t attr, int geom, const core::Id* v, int n) {
    vtk::AppendInt(dst, attr);
    *dst += ' ';
    vtk::AppendInt(dst, geom);
    for (int i = 0; i < n; ++i) {
      *dst += ' ';
      vtk::AppendInt(dst, v[i]);
    }
    *dst += '\n';
  };
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    append(&out, attribute(mesh.cell_blocks[c], max_block), hex ? kCube : kSquare, mesh.cell(c), mesh.verts_per_cell());
  }
  std::string boundary;
  int64_t nboundary = 0, dropped = 0;
  for (const core::SideSet& s : w.sets.side_sets) {
    for (core::Id k = 0; k < s.size(); ++k) {
      core::Id v[4];
      int n = 0;
      FacetNodes(mesh, s.cells[k], s.local_facets[k], v, &n);
      append(&boundary, attribute(s.id, max_tag), hex ? kSquare : kSegment, v, n);
      ++nboundary;
    }
  }
  for (core::Id c = 0; c < w.rest.ncells(); ++c) {
    const core::LowerCellType t = w.rest.types[c];
    if (core::LowerCellDim(t) != (hex ? 2 : 1)) {
      ++dropped;
      continue;
    }
    append(&boundary, attribute(w.rest.tags[c], max_tag),
           t == core::LowerCellType::kQuad ? kSquare : t == core::LowerCellType::kTriangle ? kTriangle : kSegment,
           w.rest.verts.data() + w.rest.offsets[c], core::VertsPerLowerCell(t));
    ++nboundary;
  }
  absl::StrAppend(&out, "\nboundary\n", nboundary, "\n", boundary);
  const int sdim = hex || !PlanarZ0(mesh) ? 3 : 2;
  absl::StrAppend(&out, "\nvertices\n", mesh.nverts(), "\n", sdim, "\n");
  for (core::Id v = 0; v < mesh.nverts(); ++v) {
    for (int d = 0; d < sdim; ++d) {
      if (d > 0) out += ' ';
      vtk::AppendDouble(&out, mesh.coords[3 * static_cast<size_t>(v) + d]);
    }
    out += '\n';
  }
  int64_t names = static_cast<int64_t>(w.sets.block_names.size()), node_sets = 0;
  for (const core::SideSet& s : w.sets.side_sets) names += !s.name.empty();
  for (const core::NodeSet& s : w.sets.node_sets) node_sets += s.size() > 0;
  WarnDropped(warnings, "MFEM", names, "block or set names");
  WarnDropped(warnings, "MFEM", node_sets, "node sets");
  WarnDropped(warnings, "MFEM", dropped, "lower-dimensional cells below the boundary dimension");
  if (warnings != nullptr && renamed > 0) {
    warnings->push_back(absl::StrCat("MFEM attributes are positive: ", renamed,
                                     " cells / boundary elements with id <= 0 written with the largest id + 1"));
  }
  return out;
}

}  // namespace meshadapt::io
