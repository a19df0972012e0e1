// SPDX-License-Identifier: Apache-2.0
#include "core/io/cgns.h"

#include <cgnslib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/io/assemble.h"
#include "core/io/io_util.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

using core::Id;

// libcgns keeps global state (open-file table, error message) and is not thread-safe.
std::mutex& CgnsMutex() {
  static std::mutex mu;
  return mu;
}

constexpr char kIdDescriptor[] = "meshadapt_id";
// Beyond this many entries a section or BC is taken as garbage rather than allocated.
constexpr int64_t kMaxEntries = int64_t{1} << 31;

class CgFile {
 public:
  CgFile() = default;
  CgFile(const CgFile&) = delete;
  CgFile& operator=(const CgFile&) = delete;
  ~CgFile() {
    if (fn_ >= 0) cg_close(fn_);
  }
  int* out() { return &fn_; }
  int fn() const { return fn_; }
  int Release() {
    const int fn = fn_;
    fn_ = -1;
    return fn;
  }

 private:
  int fn_ = -1;
};

absl::Status Check(int rc, const std::string& path, absl::string_view what) {
  if (rc == CG_OK) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(path, ": CGNS: cannot ", what, ": ", cg_get_error()));
}

// The `meshadapt_id` descriptor under the node cg_goto went to, if any.
std::optional<int32_t> ReadIdDescriptor() {
  int n = 0;
  if (cg_ndescriptors(&n) != CG_OK) return std::nullopt;
  for (int d = 1; d <= n; ++d) {
    char name[33] = {};
    char* text = nullptr;
    if (cg_descriptor_read(d, name, &text) != CG_OK) continue;
    int32_t id = 0;
    const bool ok = std::string(name) == kIdDescriptor && text && absl::SimpleAtoi(text, &id);
    if (text) cg_free(text);
    if (ok) return id;
  }
  return std::nullopt;
}

bool IsSecondOrderOrOther(CGNS_ENUMT(ElementType_t) type) {
  return type != CGNS_ENUMV(QUAD_4) && type != CGNS_ENUMV(HEXA_8) && type != CGNS_ENUMV(BAR_2) &&
         type != CGNS_ENUMV(NODE);
}

struct Section {
  cgsize_t start = 0, end = 0;
  ElementKind kind = ElementKind::kVertex;
  size_t first = 0;  // index of its first element in the FileCells
};

// HDF5's checksum (Bob Jenkins' lookup3 hashlittle, byte-wise, initial value 0).
uint32_t Lookup3(const unsigned char* k, size_t length) {
  auto rot = [](uint32_t x, int r) { return (x << r) | (x >> (32 - r)); };
  uint32_t a, b, c;
  a = b = c = 0xdeadbeef + static_cast<uint32_t>(length);
  while (length > 12) {
    a += k[0] + (uint32_t{k[1]} << 8) + (uint32_t{k[2]} << 16) + (uint32_t{k[3]} << 24);
    b += k[4] + (uint32_t{k[5]} << 8) + (uint32_t{k[6]} << 16) + (uint32_t{k[7]} << 24);
    c += k[8] + (uint32_t{k[9]} << 8) + (uint32_t{k[10]} << 16) + (uint32_t{k[11]} << 24);
    a -= c; a ^= rot(c, 4); c += b;
    b -= a; b ^= rot(a, 6); a += c;
    c -= b; c ^= rot(b, 8); b += a;
    a -= c; a ^= rot(c, 16); c += b;
    b -= a; b ^= rot(a, 19); a += c;
    c -= b; c ^= rot(b, 4); b += a;
    length -= 12;
    k += 12;
  }
  if (length == 0) return c;
  uint32_t tail[3] = {0, 0, 0};
  for (size_t i = 0; i < length; ++i) tail[i / 4] += uint32_t{k[i]} << (8 * (i % 4));
  a += tail[0];
  b += tail[1];
  c += tail[2];
  c ^= b; c -= rot(b, 14);
  a ^= c; a -= rot(c, 11);
  b ^= a; b -= rot(a, 25);
  c ^= b; c -= rot(b, 16);
  a ^= c; a -= rot(c, 4);
  b ^= a; b -= rot(a, 14);
  c ^= b; c -= rot(b, 24);
  return c;
}

// HDF5 (as libcgns drives it) stamps each version-2 object header with its access / modification / change
// / birth times, and libcgns leaves stray memory in its string attributes, so the same mesh would give other
// bytes each run. Zero both and redo the checksums; a chunk whose checksum does not verify as found is left
// alone.
void ClearHdf5Times(std::string* bytes) {
  unsigned char* d = reinterpret_cast<unsigned char*>(bytes->data());
  const size_t n = bytes->size();
  auto le = [&](size_t at, size_t width) {
    uint64_t v = 0;
    for (size_t i = 0; i < width; ++i) v |= uint64_t{d[at + i]} << (8 * i);
    return v;
  };
  auto verified = [&](size_t from, size_t end) {  // the checksum at `end` covers [from, end)
    return end + 4 <= n && Lookup3(d + from, end - from) == static_cast<uint32_t>(le(end, 4));
  };
  auto resum = [&](size_t from, size_t end) {
    const uint32_t sum = Lookup3(d + from, end - from);
    for (int i = 0; i < 4; ++i) d[end + i] = static_cast<unsigned char>(sum >> (8 * i));
  };
  // The messages in [begin, end): libcgns writes its fixed 33-byte name / label / type strings with whatever
  // followed the terminator in memory, so zero that in their attribute messages (type 0x0C, version 3);
  // continuation chunks (type 0x10: address, length) are collected.
  std::vector<std::pair<uint64_t, uint64_t>> continuations;
  auto clean = [&](size_t begin, size_t end, size_t head) {
    for (size_t m = begin; m + head <= end;) {
      const unsigned type = d[m];
      const size_t size = static_cast<size_t>(le(m + 1, 2));
      const size_t body = m + head;
      if (body + size > end) break;
      if (type == 0x10 && size == 16) continuations.emplace_back(le(body, 8), le(body + 8, 8));
      if (type == 0x0C && size >= 9 && d[body] == 3) {
        const size_t name_size = static_cast<size_t>(le(body + 2, 2));
        const size_t data = body + 9 + name_size + static_cast<size_t>(le(body + 4, 2) + le(body + 6, 2));
        const std::string name(reinterpret_cast<const char*>(d + body + 9), name_size > 0 ? name_size - 1 : 0);
        if (data <= body + size && (name == "name" || name == "label" || name == "type")) {
          unsigned char* nul = static_cast<unsigned char*>(std::memchr(d + data, 0, body + size - data));
          if (nul) std::memset(nul, 0, static_cast<size_t>(d + body + size - nul));
        }
      }
      m = body + size;
    }
  };
  for (size_t at = bytes->find("OHDR"); at != std::string::npos; at = bytes->find("OHDR", at + 4)) {
    if (at + 6 > n || d[at + 4] != 2) continue;
    const unsigned flags = d[at + 5];
    size_t p = at + 6 + ((flags & 0x20) ? 16 : 0) + ((flags & 0x10) ? 4 : 0);
    const size_t width = size_t{1} << (flags & 3);
    if (p + width > n) continue;
    const uint64_t chunk = le(p, width);
    p += width;
    if (chunk > n || p + chunk + 4 > n || !verified(at, p + chunk)) continue;
    if (flags & 0x20) std::memset(d + at + 6, 0, 16);
    const size_t head = (flags & 0x04) ? 6 : 4;  // type, size, flags [, creation order]
    continuations.clear();
    clean(p, p + chunk, head);
    resum(at, p + chunk);
    // A continuation chunk may name further ones: a worklist, at most one visit per chunk of the file.
    for (size_t k = 0; k < continuations.size() && k < n / 8; ++k) {
      const auto [address, length] = continuations[k];
      if (address + 8 > n || length < 8 || length > n - address) continue;
      const size_t end = static_cast<size_t>(address + length - 4);
      if (std::memcmp(d + address, "OCHK", 4) != 0 || !verified(address, end)) continue;
      clean(static_cast<size_t>(address) + 4, end, head);
      resum(address, end);
    }
  }
}

}  // namespace

bool LooksLikeAdf(absl::string_view head) { return absl::StrContains(head.substr(0, 64), "ADF Database Version"); }

bool IsCgnsFile(const std::string& path) {
  std::lock_guard<std::mutex> lock(CgnsMutex());
  int type = 0;
  return cg_is_cgns(path.c_str(), &type) == CG_OK;
}

absl::StatusOr<MeshFile> ReadCgns(const std::string& path) {
  std::lock_guard<std::mutex> lock(CgnsMutex());
  CgFile f;
  if (cg_open(path.c_str(), CG_MODE_READ, f.out()) != CG_OK) {
    return absl::NotFoundError(absl::StrCat(path, ": cannot open as a CGNS file: ", cg_get_error()));
  }
  const int fn = f.fn();
  int nbases = 0;
  RETURN_IF_ERROR(Check(cg_nbases(fn, &nbases), path, "count the bases"));
  if (nbases < 1) return absl::InvalidArgumentError(absl::StrCat(path, ": the CGNS file has no base"));
  char base_name[33] = {};
  int cell_dim = 0, phys_dim = 0;
  RETURN_IF_ERROR(Check(cg_base_read(fn, 1, base_name, &cell_dim, &phys_dim), path, "read base 1"));
  if (cell_dim != 2 && cell_dim != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": base '", base_name, "' has cell dimension ", cell_dim, "; expected 2 or 3"));
  }
  if (phys_dim < cell_dim || phys_dim > 3) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": base '", base_name, "' has physical dimension ", phys_dim));
  }
  int nzones = 0;
  RETURN_IF_ERROR(Check(cg_nzones(fn, 1, &nzones), path, "count the zones"));
  if (nzones != 1) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": base '", base_name, "' has ", nzones,
                                                   " zones; meshadapt reads one unstructured zone"));
  }
  constexpr int B = 1, Z = 1;
  CGNS_ENUMT(ZoneType_t) zone_type;
  RETURN_IF_ERROR(Check(cg_zone_type(fn, B, Z, &zone_type), path, "read the zone type"));
  char zone_name[33] = {};
  cgsize_t size[9] = {};
  RETURN_IF_ERROR(Check(cg_zone_read(fn, B, Z, zone_name, size), path, "read the zone"));
  if (zone_type != CGNS_ENUMV(Unstructured)) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": zone '", zone_name, "' is ", cg_ZoneTypeName(zone_type),
                                                   "; meshadapt reads unstructured zones"));
  }
  const cgsize_t nverts = size[0];
  if (nverts < 1 || nverts > core::kMaxId) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": zone '", zone_name, "' has ", nverts, " vertices"));
  }
  std::vector<double> coords(3 * static_cast<size_t>(nverts), 0.0);
  {
    const char* names[3] = {"CoordinateX", "CoordinateY", "CoordinateZ"};
    std::vector<double> c(nverts);
    const cgsize_t lo = 1, hi = nverts;
    for (int k = 0; k < phys_dim; ++k) {
      RETURN_IF_ERROR(Check(cg_coord_read(fn, B, Z, names[k], CGNS_ENUMV(RealDouble), &lo, &hi, c.data()), path,
                            absl::StrCat("read ", names[k], " of zone '", zone_name, "'")));
      for (cgsize_t v = 0; v < nverts; ++v) coords[3 * v + k] = c[v];
    }
  }

  // Sections: cells (blocks) and boundary elements, numbered by CGNS element number.
  int nsections = 0;
  RETURN_IF_ERROR(Check(cg_nsections(fn, B, Z, &nsections), path, "count the sections"));
  const CGNS_ENUMT(ElementType_t) cell_type = cell_dim == 3 ? CGNS_ENUMV(HEXA_8) : CGNS_ENUMV(QUAD_4);
  const CGNS_ENUMT(ElementType_t) facet_type = cell_dim == 3 ? CGNS_ENUMV(QUAD_4) : CGNS_ENUMV(BAR_2);
  FileCells cells;
  std::vector<Section> sections;
  MeshFile named;  // block names gathered here, moved into the result
  for (int s = 1; s <= nsections; ++s) {
    char name[33] = {};
    CGNS_ENUMT(ElementType_t) type;
    cgsize_t start = 0, end = 0;
    int nbndry = 0, parent_flag = 0;
    RETURN_IF_ERROR(Check(cg_section_read(fn, B, Z, s, name, &type, &start, &end, &nbndry, &parent_flag), path,
                          absl::StrCat("read section ", s)));
    const std::string where = absl::StrCat(path, ": section '", name, "' (elements ", start, "-", end, ")");
    if (type != cell_type && type != facet_type && type != CGNS_ENUMV(NODE)) {
      const char* tname = cg_ElementTypeName(type);
      return absl::InvalidArgumentError(absl::StrCat(
          where, " holds ", tname ? tname : "unknown", " elements",
          IsSecondOrderOrOther(type) && type != CGNS_ENUMV(MIXED) ? "" : " (mixed element types)", "; meshadapt reads ",
          cell_dim == 3 ? "HEXA_8 cells with QUAD_4" : "QUAD_4 cells with BAR_2", " boundary elements (cell dimension ",
          cell_dim, ")"));
    }
    if (start < 1 || end < start || end - start + 1 > core::kMaxId) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": bad element range"));
    }
    int npe = 0;
    RETURN_IF_ERROR(Check(cg_npe(type, &npe), path, "size an element"));
    const int64_t count = static_cast<int64_t>(end) - start + 1;
    cgsize_t data_size = 0;
    RETURN_IF_ERROR(Check(cg_ElementDataSize(fn, B, Z, s, &data_size), path, absl::StrCat("size section ", s)));
    if (data_size != count * npe || count * npe > kMaxEntries) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": ", data_size, " connectivity entries for ", count, " elements of ", npe, " nodes"));
    }
    std::vector<cgsize_t> conn(static_cast<size_t>(count) * npe);
    std::vector<cgsize_t> parents(parent_flag ? static_cast<size_t>(count) * 4 : 0);
    RETURN_IF_ERROR(Check(cg_elements_read(fn, B, Z, s, conn.data(), parent_flag ? parents.data() : nullptr), path,
                          absl::StrCat("read section '", name, "'")));
    Section sec;
    sec.start = start;
    sec.end = end;
    sec.first = cells.kinds.size();
    sec.kind = type == CGNS_ENUMV(NODE)  ? ElementKind::kVertex
               : type == cell_type       ? (cell_dim == 3 ? ElementKind::kHex : ElementKind::kQuad)
               : cell_dim == 3           ? ElementKind::kQuad
                                         : ElementKind::kLine;
    int32_t tag = 0;  // boundary elements: set by the BCs
    if (type == cell_type) {
      tag = s;
      if (cg_goto(fn, B, "Zone_t", Z, "Elements_t", s, "end") == CG_OK) {
        if (const std::optional<int32_t> id = ReadIdDescriptor()) tag = *id;
      }
      if (std::string(name) != absl::StrCat("block_", tag)) named.sets.block_names[tag] = name;
    }
    for (int64_t e = 0; e < count; ++e) {
      for (int j = 0; j < npe; ++j) {
        const cgsize_t v = conn[e * npe + j];
        if (v < 1 || v > nverts) {
          return absl::InvalidArgumentError(absl::StrCat(where, ": element ", start + e, " references node ", v,
                                                         ", out of range 1..", nverts));
        }
        cells.verts.push_back(static_cast<Id>(v - 1));
      }
      cells.kinds.push_back(sec.kind);
      cells.tags.push_back(tag);
      cells.ids.push_back(start + e);
    }
    sections.push_back(sec);
  }
  // Element number -> index in `cells` (sections may come in any order and leave gaps).
  auto find_element = [&](cgsize_t number) -> int64_t {
    for (const Section& sec : sections) {
      if (number >= sec.start && number <= sec.end) return static_cast<int64_t>(sec.first + (number - sec.start));
    }
    return -1;
  };

  // BCs: element sets tag their boundary elements; vertex sets become points.
  core::PhysicalNames names;
  std::vector<std::string> warnings;
  std::vector<bool> tagged(cells.kinds.size(), false);
  std::vector<size_t> offsets;  // of each element's nodes in cells.verts, built when first needed
  int nbocos = 0;
  if (cg_nbocos(fn, B, Z, &nbocos) != CG_OK) nbocos = 0;
  for (int bc = 1; bc <= nbocos; ++bc) {
    char name[33] = {};
    CGNS_ENUMT(BCType_t) bctype;
    CGNS_ENUMT(PointSetType_t) ptset;
    cgsize_t npnts = 0, normal_size = 0;
    int normal_index = 0, ndataset = 0;
    CGNS_ENUMT(DataType_t) normal_type;
    RETURN_IF_ERROR(Check(cg_boco_info(fn, B, Z, bc, name, &bctype, &ptset, &npnts, &normal_index, &normal_size,
                                       &normal_type, &ndataset),
                          path, absl::StrCat("read BC ", bc)));
    const std::string where = absl::StrCat(path, ": BC '", name, "'");
    CGNS_ENUMT(GridLocation_t) location = CGNS_ENUMV(Vertex);
    if (cg_boco_gridlocation_read(fn, B, Z, bc, &location) != CG_OK) location = CGNS_ENUMV(Vertex);
    const bool range = ptset == CGNS_ENUMV(PointRange) || ptset == CGNS_ENUMV(ElementRange);
    const bool list = ptset == CGNS_ENUMV(PointList) || ptset == CGNS_ENUMV(ElementList);
    if (!range && !list) {
      warnings.push_back(absl::StrCat(where, ": point set type ", cg_PointSetTypeName(ptset), " not read"));
      continue;
    }
    if (npnts < 0 || static_cast<int64_t>(npnts) > kMaxEntries || (range && npnts != 2)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": ", npnts, " points"));
    }
    std::vector<cgsize_t> pnts(static_cast<size_t>(npnts));
    std::vector<double> normals(static_cast<size_t>(std::max<cgsize_t>(normal_size, 0)) + 3);
    if (npnts > 0) {
      RETURN_IF_ERROR(Check(cg_boco_read(fn, B, Z, bc, pnts.data(), normals.data()), path, absl::StrCat("read BC '", name, "'")));
    }
    std::vector<cgsize_t> numbers;
    if (range) {
      if (pnts[1] < pnts[0] || static_cast<int64_t>(pnts[1]) - pnts[0] >= kMaxEntries) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": bad range ", pnts[0], "-", pnts[1]));
      }
      for (cgsize_t p = pnts[0]; p <= pnts[1]; ++p) numbers.push_back(p);
    } else {
      numbers = std::move(pnts);
    }
    int32_t id = bc;
    if (cg_goto(fn, B, "Zone_t", Z, "ZoneBC_t", 1, "BC_t", bc, "end") == CG_OK) {
      if (const std::optional<int32_t> given = ReadIdDescriptor()) id = *given;
    }
    const bool on_elements = ptset == CGNS_ENUMV(ElementRange) || ptset == CGNS_ENUMV(ElementList) ||
                             location != CGNS_ENUMV(Vertex);
    if (!on_elements) {
      for (const cgsize_t v : numbers) {
        if (v < 1 || v > nverts) {
          return absl::InvalidArgumentError(absl::StrCat(where, ": vertex ", v, " out of range 1..", nverts));
        }
        cells.kinds.push_back(ElementKind::kVertex);
        cells.verts.push_back(static_cast<Id>(v - 1));
        cells.tags.push_back(id);
        cells.ids.push_back(-v);
      }
      names.emplace(std::make_pair(0, id), name);  // a set split over several BCs keeps its first name
      continue;
    }
    int64_t skipped = 0;
    for (const cgsize_t e : numbers) {
      const int64_t index = find_element(e);
      if (index < 0) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": element ", e, " is in no section"));
      }
      if (ElementKindDim(cells.kinds[index]) != cell_dim - 1) {
        ++skipped;
        continue;
      }
      if (!tagged[index]) {
        cells.tags[index] = id;
        tagged[index] = true;
      } else {  // in a second BC: a copy under this tag
        const int nv = ElementKindVerts(cells.kinds[index]);
        if (offsets.size() != cells.kinds.size() + 1) {
          offsets.assign(1, 0);
          for (const ElementKind k : cells.kinds) offsets.push_back(offsets.back() + ElementKindVerts(k));
        }
        const size_t offset = offsets[index];
        for (int j = 0; j < nv; ++j) cells.verts.push_back(cells.verts[offset + j]);
        cells.kinds.push_back(cells.kinds[index]);
        cells.tags.push_back(id);
        cells.ids.push_back(e);
      }
    }
    if (skipped > 0) {
      warnings.push_back(absl::StrCat(where, ": ", skipped, " entries are not boundary elements; not read"));
    }
    names.emplace(std::make_pair(cell_dim - 1, id), name);
  }
  f.Release();
  cg_close(fn);

  ASSIGN_OR_RETURN(MeshFile file, AssembleMeshFile(path, std::move(coords), std::move(cells)));
  file.sets.block_names = std::move(named.sets.block_names);
  for (const auto& [key, name] : names) file.physical_names[key] = name;
  file.warnings.insert(file.warnings.end(), warnings.begin(), warnings.end());
  return file;
}

absl::Status WriteCgns(const std::string& path, const MeshFile& file, int64_t* dropped) {
  const core::Mesh& mesh = file.mesh;
  core::LowerDimCells rest;
  const core::MeshSets sets = CollectSets(file, &rest);
  const bool hex = mesh.cell_type == core::CellType::kHex8;
  const int cell_dim = hex ? 3 : 2;
  const int per = mesh.verts_per_cell();
  const int facet_per = hex ? 4 : 2;
  const CGNS_ENUMT(ElementType_t) cell_type = hex ? CGNS_ENUMV(HEXA_8) : CGNS_ENUMV(QUAD_4);
  const CGNS_ENUMT(ElementType_t) facet_type = hex ? CGNS_ENUMV(QUAD_4) : CGNS_ENUMV(BAR_2);
  const CGNS_ENUMT(GridLocation_t) facet_location = hex ? CGNS_ENUMV(FaceCenter) : CGNS_ENUMV(EdgeCenter);
  const core::LowerCellType lower_facet = hex ? core::LowerCellType::kQuad : core::LowerCellType::kLine;

  std::vector<int32_t> blocks;
  std::map<int32_t, std::vector<Id>> block_cells;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    auto [it, inserted] = block_cells.try_emplace(mesh.cell_blocks[c]);
    if (inserted) blocks.push_back(mesh.cell_blocks[c]);
    it->second.push_back(c);
  }
  // The other lower cells that are facets, by tag; the rest is dropped.
  std::map<int32_t, std::vector<cgsize_t>> rest_by_tag;
  int64_t lost = 0;
  for (Id c = 0; c < rest.ncells(); ++c) {
    if (rest.types[c] != lower_facet || rest.offsets[c + 1] - rest.offsets[c] != facet_per) {
      ++lost;
      continue;
    }
    std::vector<cgsize_t>& conn = rest_by_tag[rest.tags[c]];
    for (Id k = rest.offsets[c]; k < rest.offsets[c + 1]; ++k) conn.push_back(rest.verts[k] + 1);
  }
  if (dropped) *dropped = lost;

  // CGNS names: at most 32 characters, unique among siblings (sections, BCs).
  std::set<std::string> section_names, bc_names;
  auto unique_name = [](std::set<std::string>* used, std::string want, const std::string& fallback) {
    if (want.empty()) want = fallback;
    want = want.substr(0, 32);
    std::string name = want;
    for (int k = 2; used->count(name); ++k) {
      const std::string suffix = absl::StrCat("_", k);
      name = want.substr(0, 32 - suffix.size()) + suffix;
    }
    used->insert(name);
    return name;
  };

  std::lock_guard<std::mutex> lock(CgnsMutex());
  CgFile f;
  if (cg_open(path.c_str(), CG_MODE_WRITE, f.out()) != CG_OK) {
    return absl::PermissionDeniedError(absl::StrCat(path, ": cannot create the CGNS file: ", cg_get_error()));
  }
  const int fn = f.fn();
  int B = 0, Z = 0, C = 0, S = 0, BC = 0;
  RETURN_IF_ERROR(Check(cg_base_write(fn, "Base", cell_dim, 3, &B), path, "write the base"));
  cgsize_t size[3] = {static_cast<cgsize_t>(mesh.nverts()), static_cast<cgsize_t>(mesh.ncells()), 0};
  RETURN_IF_ERROR(Check(cg_zone_write(fn, B, "Zone", size, CGNS_ENUMV(Unstructured), &Z), path, "write the zone"));
  {
    std::vector<double> c(mesh.nverts());
    const char* names[3] = {"CoordinateX", "CoordinateY", "CoordinateZ"};
    for (int k = 0; k < 3; ++k) {
      for (Id v = 0; v < mesh.nverts(); ++v) c[v] = mesh.coords[3 * static_cast<size_t>(v) + k];
      RETURN_IF_ERROR(Check(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), names[k], c.data(), &C), path,
                            absl::StrCat("write ", names[k])));
    }
  }
  auto put_id = [&](int32_t id, const std::string& what, auto&&... where) -> absl::Status {
    RETURN_IF_ERROR(Check(cg_goto(fn, B, "Zone_t", Z, where..., "end"), path, absl::StrCat("go to ", what)));
    return Check(cg_descriptor_write(kIdDescriptor, absl::StrCat(id).c_str()), path, absl::StrCat("write the id of ", what));
  };
  cgsize_t next = 1;
  for (const int32_t b : blocks) {
    const std::vector<Id>& cells = block_cells[b];
    std::vector<cgsize_t> conn;
    conn.reserve(cells.size() * per);
    for (const Id c : cells) {
      for (int i = 0; i < per; ++i) conn.push_back(mesh.cell(c)[i] + 1);
    }
    const auto it = sets.block_names.find(b);
    const std::string name =
        unique_name(&section_names, it == sets.block_names.end() ? "" : it->second, absl::StrCat("block_", b));
    const cgsize_t end = next + static_cast<cgsize_t>(cells.size()) - 1;
    RETURN_IF_ERROR(Check(cg_section_write(fn, B, Z, name.c_str(), cell_type, next, end, 0, conn.data(), &S), path,
                          absl::StrCat("write block ", b)));
    RETURN_IF_ERROR(put_id(b, absl::StrCat("block ", b), "Elements_t", S));
    next = end + 1;
  }
  // A boundary section plus a BC listing its elements.
  auto facet_bc = [&](int32_t id, const std::string& set_name, const std::string& fallback,
                      const std::vector<cgsize_t>& conn, bool with_bc) -> absl::Status {
    const cgsize_t n = static_cast<cgsize_t>(conn.size() / facet_per);
    if (n == 0) return absl::OkStatus();
    const std::string name = unique_name(&section_names, set_name, fallback);
    const cgsize_t end = next + n - 1;
    RETURN_IF_ERROR(Check(cg_section_write(fn, B, Z, name.c_str(), facet_type, next, end, 0, conn.data(), &S), path,
                          absl::StrCat("write section ", name)));
    const cgsize_t range[2] = {next, end};  // the section's elements, contiguous
    next = end + 1;
    if (!with_bc) return absl::OkStatus();
    const std::string bc_name = unique_name(&bc_names, set_name, fallback);
    RETURN_IF_ERROR(Check(cg_boco_write(fn, B, Z, bc_name.c_str(), CGNS_ENUMV(BCGeneral), CGNS_ENUMV(PointRange), 2,
                                        range, &BC),
                          path, absl::StrCat("write BC ", bc_name)));
    RETURN_IF_ERROR(Check(cg_boco_gridlocation_write(fn, B, Z, BC, facet_location), path,
                          absl::StrCat("write the location of BC ", bc_name)));
    return put_id(id, absl::StrCat("BC ", bc_name), "ZoneBC_t", 1, "BC_t", BC);
  };
  const int nfacets = core::FacetsPerCell(mesh.cell_type);
  for (const core::SideSet& s : sets.side_sets) {
    std::vector<cgsize_t> conn;
    Id fv[4];
    for (Id k = 0; k < s.size(); ++k) {
      core::FacetVerts(mesh, s.cells[k] * nfacets + s.local_facets[k], fv);
      for (int j = 0; j < facet_per; ++j) conn.push_back(fv[j] + 1);
    }
    RETURN_IF_ERROR(facet_bc(s.id, s.name, absl::StrCat("sideset_", s.id), conn, true));
  }
  for (const auto& [tag, conn] : rest_by_tag) {
    const auto name = file.physical_names.find({cell_dim - 1, tag});
    RETURN_IF_ERROR(facet_bc(tag, name == file.physical_names.end() ? "" : name->second,
                             absl::StrCat("lower_", tag), conn, tag != 0));
  }
  for (const core::NodeSet& s : sets.node_sets) {
    if (s.size() == 0) continue;
    std::vector<cgsize_t> nodes(s.nodes.begin(), s.nodes.end());
    for (cgsize_t& v : nodes) ++v;
    const std::string bc_name = unique_name(&bc_names, s.name, absl::StrCat("nodeset_", s.id));
    RETURN_IF_ERROR(Check(cg_boco_write(fn, B, Z, bc_name.c_str(), CGNS_ENUMV(BCGeneral), CGNS_ENUMV(PointList),
                                        static_cast<cgsize_t>(nodes.size()), nodes.data(), &BC),
                          path, absl::StrCat("write BC ", bc_name)));
    RETURN_IF_ERROR(put_id(s.id, absl::StrCat("BC ", bc_name), "ZoneBC_t", 1, "BC_t", BC));
  }
  RETURN_IF_ERROR(Check(cg_close(f.Release()), path, "close the file"));
  // Same mesh, same bytes: HDF5's object timestamps out.
  ASSIGN_OR_RETURN(std::string bytes, ReadFileBytes(path));
  ClearHdf5Times(&bytes);
  return WriteFileBytes(path, bytes);
}

}  // namespace meshadapt::io
