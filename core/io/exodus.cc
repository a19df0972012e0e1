// SPDX-License-Identifier: Apache-2.0
#include "core/io/exodus.h"

#include <exodusII.h>

#include <algorithm>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/adjacency.h"
#include "core/status_macros.h"

namespace meshadapt::io {
namespace {

// libexodusii keeps global state (options, open-file tables) and is not thread-safe.
std::mutex& ExodusMutex() {
  static std::mutex mu;
  return mu;
}

class ExoFile {
 public:
  ExoFile() = default;
  ExoFile(const ExoFile&) = delete;
  ExoFile& operator=(const ExoFile&) = delete;
  ~ExoFile() {
    if (id_ >= 0) ex_close(id_);
  }
  int id() const { return id_; }
  void set(int id) { id_ = id; }
  int Release() {
    const int id = id_;
    id_ = -1;
    return id;
  }

 private:
  int id_ = -1;
};

absl::Status Check(int rc, const std::string& path, absl::string_view what) {
  if (rc >= 0) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(path, ": Exodus: cannot ", what, " (error ", rc, ")"));
}

// Names of `count` entities of `type`, "" where the file has none.
std::vector<std::string> GetNames(int exo, ex_entity_type type, int64_t count, int name_len) {
  std::vector<std::string> out(count);
  if (count == 0) return out;
  std::vector<std::vector<char>> buf(count, std::vector<char>(name_len + 1, '\0'));
  std::vector<char*> ptr(count);
  for (int64_t i = 0; i < count; ++i) ptr[i] = buf[i].data();
  if (ex_get_names(exo, type, ptr.data()) < 0) return out;
  for (int64_t i = 0; i < count; ++i) out[i] = std::string(buf[i].data());
  return out;
}

absl::Status PutNames(int exo, ex_entity_type type, const std::vector<std::string>& names, const std::string& path) {
  if (names.empty()) return absl::OkStatus();
  bool any = false;
  for (const std::string& n : names) any |= !n.empty();
  if (!any) return absl::OkStatus();
  std::vector<std::string> copy = names;
  std::vector<char*> ptr(copy.size());
  for (size_t i = 0; i < copy.size(); ++i) ptr[i] = copy[i].data();
  return Check(ex_put_names(exo, type, ptr.data()), path, "write names");
}

// Every facet of `mesh` (cell * facets-per-cell + local facet) by its sorted nodes; a key with two entries
// is an interior facet.
std::vector<std::pair<core::FacetKey, core::Id>> SortedFacets(const core::Mesh& mesh) {
  const int nfacets = core::FacetsPerCell(mesh.cell_type);
  const int per = mesh.cell_type == core::CellType::kHex8 ? 4 : 2;
  std::vector<std::pair<core::FacetKey, core::Id>> facets;
  facets.reserve(static_cast<size_t>(mesh.ncells()) * nfacets);
  core::Id fv[4];
  for (core::Id f = 0; f < mesh.ncells() * nfacets; ++f) {
    core::FacetVerts(mesh, f, fv);
    facets.emplace_back(core::SortedKey(fv, per), f);
  }
  std::sort(facets.begin(), facets.end());
  return facets;
}

// The facets with the key `key` (one on the boundary, two inside).
std::vector<core::Id> FacetsWithKey(const std::vector<std::pair<core::FacetKey, core::Id>>& facets,
                                    const core::FacetKey& key) {
  std::vector<core::Id> out;
  auto it = std::lower_bound(facets.begin(), facets.end(), std::make_pair(key, core::Id{-1}));
  for (; it != facets.end() && it->first == key; ++it) out.push_back(it->second);
  return out;
}

// The names of the `type` variables (EX_NODAL, EX_ELEM_BLOCK).
std::vector<std::string> VariableNames(int exo, ex_entity_type type, int name_len) {
  int nvars = 0;
  if (ex_get_variable_param(exo, type, &nvars) < 0 || nvars <= 0) return {};
  std::vector<std::vector<char>> buf(nvars, std::vector<char>(name_len + 1, '\0'));
  std::vector<char*> ptr(nvars);
  for (int i = 0; i < nvars; ++i) ptr[i] = buf[i].data();
  std::vector<std::string> out(nvars);
  if (ex_get_variable_names(exo, type, nvars, ptr.data()) >= 0) {
    for (int i = 0; i < nvars; ++i) out[i] = buf[i].data();
  }
  return out;
}

// The kept variables (and, with `provenance`, input_node / input_cell into `file`) at time step `step`.
absl::Status ReadStep(int exo, const std::string& path, int step, const std::vector<std::string>& nodal,
                      const std::vector<std::string>& elem, const std::vector<int>& block_ids,
                      const ReadOptions& options, bool provenance_too, MeshFile* file,
                      std::map<std::string, std::vector<double>>* point_data,
                      std::map<std::string, std::vector<double>>* cell_data) {
  const core::Mesh& mesh = file->mesh;
  const int64_t nnodes = mesh.nverts();
  for (size_t i = 0; i < nodal.size(); ++i) {
    const bool provenance = provenance_too && nodal[i] == "input_node";
    if (!provenance && !options.Keeps(nodal[i])) continue;
    std::vector<double> vals(nnodes);
    RETURN_IF_ERROR(Check(ex_get_var(exo, step, EX_NODAL, static_cast<int>(i) + 1, 1, nnodes, vals.data()), path,
                          absl::StrCat("read nodal variable ", nodal[i])));
    if (provenance) {
      for (double v : vals) file->input_node.push_back(static_cast<core::Id>(v));
    }
    if (options.Keeps(nodal[i])) (*point_data)[nodal[i]] = std::move(vals);
  }
  for (size_t i = 0; i < elem.size(); ++i) {
    const bool provenance = provenance_too && elem[i] == "input_cell";
    if (!provenance && !options.Keeps(elem[i])) continue;
    std::vector<double> all;
    all.reserve(mesh.ncells());
    for (const int id : block_ids) {
      char type[MAX_STR_LENGTH + 1] = {};
      int n = 0, per = 0, nedges = 0, nfaces = 0, nattr = 0;
      if (ex_get_block(exo, EX_ELEM_BLOCK, id, type, &n, &per, &nedges, &nfaces, &nattr) < 0 || n == 0) continue;
      std::vector<double> vals(n, std::numeric_limits<double>::quiet_NaN());
      if (ex_get_var(exo, step, EX_ELEM_BLOCK, static_cast<int>(i) + 1, id, n, vals.data()) < 0) {
        std::fill(vals.begin(), vals.end(), std::numeric_limits<double>::quiet_NaN());
      }
      all.insert(all.end(), vals.begin(), vals.end());
    }
    if (all.size() != static_cast<size_t>(mesh.ncells())) continue;
    if (provenance) {
      for (double v : all) file->input_cell.push_back(v >= 0 ? static_cast<core::Id>(v) : -1);
    }
    if (options.Keeps(elem[i])) (*cell_data)[elem[i]] = std::move(all);
  }
  return absl::OkStatus();
}

// Nodal and element variables at one time step (the last, or options.time_step): the provenance arrays and
// the ones `options` keeps (a block the variable is not defined on gives NaN); with options.all_time_steps,
// every step's into file->time_steps. The names of all of them go to *_array_names.
absl::Status ReadVariables(int exo, const std::string& path, int name_len, const std::vector<int>& block_ids,
                           const ReadOptions& options, MeshFile* file) {
  const int steps = static_cast<int>(ex_inquire_int(exo, EX_INQ_TIME));
  const std::vector<std::string> nodal = VariableNames(exo, EX_NODAL, name_len);
  const std::vector<std::string> elem = VariableNames(exo, EX_ELEM_BLOCK, name_len);
  file->point_array_names.assign(nodal.begin(), nodal.end());
  file->cell_array_names.assign(elem.begin(), elem.end());
  std::sort(file->point_array_names.begin(), file->point_array_names.end());
  std::sort(file->cell_array_names.begin(), file->cell_array_names.end());
  if (nodal.empty() && elem.empty()) return absl::OkStatus();
  int step = steps;
  if (options.time_step >= 0) {
    if (options.time_step < 1 || options.time_step > steps) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": time step ", options.time_step,
                                                     " does not exist; the file has time steps 1..", steps));
    }
    step = options.time_step;
  }
  if (step < 1) return absl::OkStatus();
  RETURN_IF_ERROR(ReadStep(exo, path, step, nodal, elem, block_ids, options, true, file, &file->point_data,
                           &file->cell_data));
  if (options.all_time_steps && options.time_step < 0 && steps > 1) {
    for (int k = 1; k <= steps; ++k) {
      MeshFile::TimeStep t;
      RETURN_IF_ERROR(Check(ex_get_time(exo, k, &t.time), path, absl::StrCat("read time step ", k)));
      RETURN_IF_ERROR(ReadStep(exo, path, k, nodal, elem, block_ids, options, false, file, &t.point_data,
                               &t.cell_data));
      file->time_steps.push_back(std::move(t));
    }
  }
  return absl::OkStatus();
}

}  // namespace

bool LooksLikeNetcdf(absl::string_view head) {
  return absl::StartsWith(head, absl::string_view("CDF\x01", 4)) || absl::StartsWith(head, absl::string_view("CDF\x02", 4)) ||
         absl::StartsWith(head, absl::string_view("CDF\x05", 4)) || absl::StartsWith(head, "\x89HDF\r\n\x1a\n");
}

absl::StatusOr<MeshFile> ReadExodus(const std::string& path, const ReadOptions& options) {
  std::lock_guard<std::mutex> lock(ExodusMutex());
  ex_opts(EX_DEFAULT);  // errors come back as codes; we word them
  int comp_ws = 8, io_ws = 0;
  float version = 0;
  ExoFile exo;
  exo.set(ex_open(path.c_str(), EX_READ, &comp_ws, &io_ws, &version));
  if (exo.id() < 0) return absl::NotFoundError(absl::StrCat(path, ": cannot open as an Exodus II file"));
  const int name_len = std::max<int>(32, static_cast<int>(ex_inquire_int(exo.id(), EX_INQ_DB_MAX_USED_NAME_LENGTH)));
  ex_set_max_name_length(exo.id(), name_len);
  char title[MAX_LINE_LENGTH + 1] = {};
  int ndim = 0, nnodes = 0, nelems = 0, nblocks = 0, nnode_sets = 0, nside_sets = 0;
  RETURN_IF_ERROR(Check(ex_get_init(exo.id(), title, &ndim, &nnodes, &nelems, &nblocks, &nnode_sets, &nside_sets),
                        path, "read the header"));
  if (ndim != 2 && ndim != 3) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": Exodus: ", ndim, " dimensions; expected 2 or 3"));
  }
  MeshFile file;
  core::Mesh& mesh = file.mesh;
  {
    std::vector<double> x(nnodes), y(nnodes), z(nnodes, 0.0);
    RETURN_IF_ERROR(Check(ex_get_coord(exo.id(), x.data(), y.data(), ndim == 3 ? z.data() : nullptr), path,
                          "read the coordinates"));
    mesh.coords.resize(3 * static_cast<size_t>(nnodes));
    for (int v = 0; v < nnodes; ++v) {
      mesh.coords[3 * v] = x[v];
      mesh.coords[3 * v + 1] = y[v];
      mesh.coords[3 * v + 2] = z[v];
    }
  }
  std::vector<int> block_ids(nblocks);
  if (nblocks > 0) RETURN_IF_ERROR(Check(ex_get_ids(exo.id(), EX_ELEM_BLOCK, block_ids.data()), path, "read block ids"));
  const std::vector<std::string> block_names = GetNames(exo.id(), EX_ELEM_BLOCK, nblocks, name_len);
  bool have_type = false;
  for (int b = 0; b < nblocks; ++b) {
    char type[MAX_STR_LENGTH + 1] = {};
    int n = 0, per = 0, nedges = 0, nfaces = 0, nattr = 0;
    RETURN_IF_ERROR(Check(ex_get_block(exo.id(), EX_ELEM_BLOCK, block_ids[b], type, &n, &per, &nedges, &nfaces, &nattr),
                          path, absl::StrCat("read element block ", block_ids[b])));
    if (!block_names[b].empty()) file.sets.block_names[block_ids[b]] = block_names[b];
    if (n == 0) continue;
    const std::string t = absl::AsciiStrToUpper(type);
    core::CellType ct;
    if ((absl::StartsWith(t, "QUAD") || absl::StartsWith(t, "SHELL")) && per == 4) {
      ct = core::CellType::kQuad4;
    } else if (absl::StartsWith(t, "HEX") && per == 8) {
      ct = core::CellType::kHex8;
    } else {
      return absl::InvalidArgumentError(absl::StrCat(path, ": element block ", block_ids[b], " holds ", n, " '", type,
                                                     "' elements with ", per,
                                                     " nodes; meshadapt reads QUAD4 / SHELL4 and HEX8 blocks"));
    }
    if (have_type && ct != mesh.cell_type) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": element block ", block_ids[b], " is ", type, " but an earlier block is ",
                       core::CellTypeName(mesh.cell_type), "; one cell type per mesh"));
    }
    have_type = true;
    mesh.cell_type = ct;
    std::vector<int> conn(static_cast<size_t>(n) * per);
    RETURN_IF_ERROR(Check(ex_get_conn(exo.id(), EX_ELEM_BLOCK, block_ids[b], conn.data(), nullptr, nullptr), path,
                          absl::StrCat("read the connectivity of element block ", block_ids[b])));
    for (size_t i = 0; i < conn.size(); ++i) {
      if (conn[i] < 1 || conn[i] > nnodes) {
        return absl::InvalidArgumentError(absl::StrCat(path, ": element block ", block_ids[b], " element ", i / per + 1,
                                                       ": node ", conn[i], " out of range 1..", nnodes));
      }
      mesh.cell2verts.push_back(conn[i] - 1);
    }
    mesh.cell_blocks.insert(mesh.cell_blocks.end(), n, block_ids[b]);
  }
  if (mesh.ncells() == 0) return absl::InvalidArgumentError(absl::StrCat(path, ": the Exodus file has no elements"));
  if (mesh.cell_type == core::CellType::kQuad4 && ndim == 3) {
    file.warnings.push_back(absl::StrCat(path, ": 3D quads (shells) read as a planar quad mesh; z must be constant"));
  }
  const int nfacets = core::FacetsPerCell(mesh.cell_type);
  std::array<int, 7> side2facet;
  side2facet.fill(-1);
  for (int lf = 0; lf < nfacets; ++lf) {
    const int side = mesh.cell_type == core::CellType::kHex8 ? kHexFacet2ExoSide[lf] : kQuadFacet2ExoSide[lf];
    side2facet[side] = lf;
  }

  const bool hex_facets = mesh.cell_type == core::CellType::kHex8;
  std::vector<std::pair<core::FacetKey, core::Id>> facets;  // built at the first side set entry
  std::vector<int> ids(nside_sets);
  if (nside_sets > 0) RETURN_IF_ERROR(Check(ex_get_ids(exo.id(), EX_SIDE_SET, ids.data()), path, "read side set ids"));
  std::vector<std::string> names = GetNames(exo.id(), EX_SIDE_SET, nside_sets, name_len);
  for (int s = 0; s < nside_sets; ++s) {
    int n = 0, ndf = 0;
    RETURN_IF_ERROR(Check(ex_get_set_param(exo.id(), EX_SIDE_SET, ids[s], &n, &ndf), path,
                          absl::StrCat("read side set ", ids[s])));
    std::vector<int> elems(n), sides(n);
    if (n > 0) {
      RETURN_IF_ERROR(Check(ex_get_set(exo.id(), EX_SIDE_SET, ids[s], elems.data(), sides.data()), path,
                            absl::StrCat("read side set ", ids[s])));
    }
    core::SideSet set;
    set.id = ids[s];
    set.name = names[s];
    std::set<core::FacetKey> interior_seen;
    for (int k = 0; k < n; ++k) {
      if (elems[k] < 1 || elems[k] > mesh.ncells() || sides[k] < 1 || sides[k] > nfacets) {
        return absl::InvalidArgumentError(absl::StrCat(path, ": side set ", ids[s], " entry ", k + 1, ": element ",
                                                       elems[k], " side ", sides[k], " out of range"));
      }
      const core::Id cell = elems[k] - 1;
      const int lf = side2facet[sides[k]];
      // An interior facet (an interface line or face, written with both sides) is a lower-dimensional
      // cell tagged with the set id, as Gmsh has it: side sets hold boundary facets only.
      if (facets.empty()) facets = SortedFacets(mesh);
      core::Id fv[4];
      core::FacetVerts(mesh, cell * nfacets + lf, fv);
      const core::FacetKey key = core::SortedKey(fv, hex_facets ? 4 : 2);
      if (FacetsWithKey(facets, key).size() > 1) {
        if (interior_seen.insert(key).second) {
          file.lower.Add(hex_facets ? core::LowerCellType::kQuad : core::LowerCellType::kLine, fv, ids[s]);
          if (!names[s].empty()) file.physical_names[{hex_facets ? 2 : 1, ids[s]}] = names[s];
        }
        continue;
      }
      set.cells.push_back(cell);
      set.local_facets.push_back(static_cast<int8_t>(lf));
    }
    if (set.size() > 0 || interior_seen.empty()) file.sets.side_sets.push_back(std::move(set));
  }
  ids.assign(nnode_sets, 0);
  if (nnode_sets > 0) RETURN_IF_ERROR(Check(ex_get_ids(exo.id(), EX_NODE_SET, ids.data()), path, "read node set ids"));
  names = GetNames(exo.id(), EX_NODE_SET, nnode_sets, name_len);
  for (int s = 0; s < nnode_sets; ++s) {
    int n = 0, ndf = 0;
    RETURN_IF_ERROR(Check(ex_get_set_param(exo.id(), EX_NODE_SET, ids[s], &n, &ndf), path,
                          absl::StrCat("read node set ", ids[s])));
    std::vector<int> nodes(n);
    if (n > 0) {
      RETURN_IF_ERROR(Check(ex_get_set(exo.id(), EX_NODE_SET, ids[s], nodes.data(), nullptr), path,
                            absl::StrCat("read node set ", ids[s])));
    }
    core::NodeSet set;
    set.id = ids[s];
    set.name = names[s];
    for (int k = 0; k < n; ++k) {
      if (nodes[k] < 1 || nodes[k] > nnodes) {
        return absl::InvalidArgumentError(
            absl::StrCat(path, ": node set ", ids[s], " entry ", k + 1, ": node ", nodes[k], " out of range"));
      }
      set.nodes.push_back(nodes[k] - 1);
    }
    file.sets.node_sets.push_back(std::move(set));
  }

  RETURN_IF_ERROR(ReadVariables(exo.id(), path, name_len, block_ids, options, &file));
  return file;
}

absl::Status WriteExodus(const std::string& path, const MeshFile& file, int64_t* dropped) {
  const core::Mesh& mesh = file.mesh;
  core::LowerDimCells rest;
  core::MeshSets sets = CollectSets(file, &rest);
  const bool hex = mesh.cell_type == core::CellType::kHex8;
  // The other lower cells that are facets of the mesh (interface lines / faces) with a tag join the side
  // set of their tag, with every side (Exodus readers take a side set as element sides; ReadExodus turns an
  // interior facet back into one lower cell). The rest has no Exodus form: counted in `dropped`.
  {
    int64_t lost = 0;
    const core::LowerCellType facet_type = hex ? core::LowerCellType::kQuad : core::LowerCellType::kLine;
    std::vector<std::pair<core::FacetKey, core::Id>> facets;
    std::map<int32_t, size_t> set_of_id;
    for (size_t i = 0; i < sets.side_sets.size(); ++i) set_of_id.emplace(sets.side_sets[i].id, i);
    const int nfacets = core::FacetsPerCell(mesh.cell_type);
    for (core::Id c = 0; c < rest.ncells(); ++c) {
      const int32_t tag = rest.tags[c];
      const int n = rest.offsets[c + 1] - rest.offsets[c];
      if (rest.types[c] != facet_type || tag == 0 || n != (hex ? 4 : 2)) {
        ++lost;
        continue;
      }
      if (facets.empty()) facets = SortedFacets(mesh);
      const std::vector<core::Id> sides =
          FacetsWithKey(facets, core::SortedKey(rest.verts.data() + rest.offsets[c], n));
      if (sides.empty()) {
        ++lost;
        continue;
      }
      auto [it, inserted] = set_of_id.try_emplace(tag, sets.side_sets.size());
      if (inserted) {
        core::SideSet set;
        set.id = tag;
        const auto name = file.physical_names.find({hex ? 2 : 1, tag});
        if (name != file.physical_names.end()) set.name = name->second;
        sets.side_sets.push_back(std::move(set));
      }
      core::SideSet& set = sets.side_sets[it->second];
      for (const core::Id f : sides) {
        set.cells.push_back(f / nfacets);
        set.local_facets.push_back(static_cast<int8_t>(f % nfacets));
      }
    }
    if (dropped) *dropped = lost;
  }
  const int ndim = hex ? 3 : 2;
  const int per = mesh.verts_per_cell();
  // Blocks in order of first appearance; the file's element order groups cells by block.
  std::vector<int32_t> blocks;
  std::map<int32_t, std::vector<core::Id>> block_cells;
  for (core::Id c = 0; c < mesh.ncells(); ++c) {
    auto [it, inserted] = block_cells.try_emplace(mesh.cell_blocks[c]);
    if (inserted) blocks.push_back(mesh.cell_blocks[c]);
    it->second.push_back(c);
  }
  std::vector<int> cell2elem(mesh.ncells());
  {
    int e = 1;
    for (int32_t b : blocks) {
      for (core::Id c : block_cells[b]) cell2elem[c] = e++;
    }
  }
  const bool provenance_cells = file.input_cell.size() == static_cast<size_t>(mesh.ncells()) && mesh.ncells() > 0;
  const bool provenance_nodes = file.input_node.size() == static_cast<size_t>(mesh.nverts()) && mesh.nverts() > 0;

  std::lock_guard<std::mutex> lock(ExodusMutex());
  ex_opts(EX_DEFAULT);
  int comp_ws = 8, io_ws = 8;
  ExoFile exo;
  exo.set(ex_create(path.c_str(), EX_CLOBBER, &comp_ws, &io_ws));
  if (exo.id() < 0) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot create the Exodus file"));
  size_t longest = 32;
  for (const auto& [id, name] : sets.block_names) longest = std::max(longest, name.size());
  for (const core::SideSet& s : sets.side_sets) longest = std::max(longest, s.name.size());
  for (const auto* data : {&file.point_data, &file.cell_data}) {
    for (const auto& [name, values] : *data) longest = std::max(longest, name.size() + 3);  // + a component suffix
  }
  for (const core::NodeSet& s : sets.node_sets) longest = std::max(longest, s.name.size());
  ex_set_max_name_length(exo.id(), static_cast<int>(longest));
  RETURN_IF_ERROR(Check(ex_put_init(exo.id(), "meshadapt", ndim, mesh.nverts(), mesh.ncells(),
                                    static_cast<int64_t>(blocks.size()), static_cast<int64_t>(sets.node_sets.size()),
                                    static_cast<int64_t>(sets.side_sets.size())),
                        path, "write the header"));
  {
    std::vector<double> x(mesh.nverts()), y(mesh.nverts()), z(mesh.nverts());
    for (core::Id v = 0; v < mesh.nverts(); ++v) {
      x[v] = mesh.coords[3 * static_cast<size_t>(v)];
      y[v] = mesh.coords[3 * static_cast<size_t>(v) + 1];
      z[v] = mesh.coords[3 * static_cast<size_t>(v) + 2];
    }
    RETURN_IF_ERROR(Check(ex_put_coord(exo.id(), x.data(), y.data(), hex ? z.data() : nullptr), path,
                          "write the coordinates"));
    char cx[] = "x", cy[] = "y", cz[] = "z";
    char* coord_names[] = {cx, cy, cz};
    RETURN_IF_ERROR(Check(ex_put_coord_names(exo.id(), coord_names), path, "write the coordinate names"));
  }
  std::vector<std::string> names;
  for (int32_t b : blocks) {
    const std::vector<core::Id>& cells = block_cells[b];
    RETURN_IF_ERROR(Check(ex_put_block(exo.id(), EX_ELEM_BLOCK, b, hex ? "HEX8" : "QUAD4",
                                       static_cast<int64_t>(cells.size()), per, 0, 0, 0),
                          path, absl::StrCat("write element block ", b)));
    std::vector<int> conn;
    conn.reserve(cells.size() * per);
    for (core::Id c : cells) {
      for (int i = 0; i < per; ++i) conn.push_back(mesh.cell(c)[i] + 1);
    }
    RETURN_IF_ERROR(Check(ex_put_conn(exo.id(), EX_ELEM_BLOCK, b, conn.data(), nullptr, nullptr), path,
                          absl::StrCat("write the connectivity of element block ", b)));
    const auto it = sets.block_names.find(b);
    names.push_back(it == sets.block_names.end() ? "" : it->second);
  }
  RETURN_IF_ERROR(PutNames(exo.id(), EX_ELEM_BLOCK, names, path));
  names.clear();
  for (const core::SideSet& s : sets.side_sets) {
    RETURN_IF_ERROR(Check(ex_put_set_param(exo.id(), EX_SIDE_SET, s.id, s.size(), 0), path,
                          absl::StrCat("write side set ", s.id)));
    std::vector<int> elems(s.size()), sides(s.size());
    for (core::Id k = 0; k < s.size(); ++k) {
      elems[k] = cell2elem[s.cells[k]];
      sides[k] = hex ? kHexFacet2ExoSide[s.local_facets[k]] : kQuadFacet2ExoSide[s.local_facets[k]];
    }
    if (s.size() > 0) {
      RETURN_IF_ERROR(Check(ex_put_set(exo.id(), EX_SIDE_SET, s.id, elems.data(), sides.data()), path,
                            absl::StrCat("write side set ", s.id)));
    }
    names.push_back(s.name);
  }
  RETURN_IF_ERROR(PutNames(exo.id(), EX_SIDE_SET, names, path));
  names.clear();
  for (const core::NodeSet& s : sets.node_sets) {
    RETURN_IF_ERROR(Check(ex_put_set_param(exo.id(), EX_NODE_SET, s.id, s.size(), 0), path,
                          absl::StrCat("write node set ", s.id)));
    std::vector<int> nodes(s.nodes.begin(), s.nodes.end());
    for (int& v : nodes) ++v;
    if (s.size() > 0) {
      RETURN_IF_ERROR(Check(ex_put_set(exo.id(), EX_NODE_SET, s.id, nodes.data(), nullptr), path,
                            absl::StrCat("write node set ", s.id)));
    }
    names.push_back(s.name);
  }
  RETURN_IF_ERROR(PutNames(exo.id(), EX_NODE_SET, names, path));
  // Nodal and element variables: the provenance arrays, then the named data arrays (MeshFile::point_data /
  // cell_data), an array of several components as one scalar variable per component, named as ParaView's
  // Exodus reader groups them back into a vector or tensor (disp_x, disp_y, disp_z; stress_xx .. stress_zz).
  struct Var {
    std::string name;             // the Exodus variable
    std::string array;            // the data array it comes from (empty: `own`)
    int component = 0, components = 1;
    std::vector<double> own;
  };
  const auto suffix = [](int j, int n) -> std::string {
    static constexpr const char* kAxes[] = {"x", "y", "z"};
    if (n <= 3) return kAxes[j];
    if (n == 9) return absl::StrCat(kAxes[j / 3], kAxes[j % 3]);
    return absl::StrCat(j + 1);
  };
  std::vector<Var> nodal, element;
  if (provenance_nodes) nodal.push_back({"input_node", "", 0, 1, {file.input_node.begin(), file.input_node.end()}});
  if (provenance_cells) element.push_back({"input_cell", "", 0, 1, {file.input_cell.begin(), file.input_cell.end()}});
  for (const bool points : {true, false}) {
    for (const auto& [name, values] : points ? file.point_data : file.cell_data) {
      const int nc = file.Components(points, name);
      for (int j = 0; j < nc; ++j) {
        (points ? nodal : element).push_back({nc == 1 ? name : absl::StrCat(name, "_", suffix(j, nc)), name, j, nc, {}});
      }
    }
  }
  if (!nodal.empty() || !element.empty()) {
    auto define = [&](ex_entity_type type, const std::vector<Var>& vars, const char* what) -> absl::Status {
      if (vars.empty()) return absl::OkStatus();
      std::vector<std::vector<char>> buf;
      std::vector<char*> ptr;
      for (const Var& var : vars) buf.emplace_back(var.name.begin(), var.name.end()).push_back('\0');
      for (auto& b : buf) ptr.push_back(b.data());
      const int n = static_cast<int>(vars.size());
      RETURN_IF_ERROR(
          Check(ex_put_variable_param(exo.id(), type, n), path, absl::StrCat("define ", what, " variables")));
      return Check(ex_put_variable_names(exo.id(), type, n, ptr.data()), path,
                   absl::StrCat("name ", what, " variables"));
    };
    RETURN_IF_ERROR(define(EX_NODAL, nodal, "nodal"));
    RETURN_IF_ERROR(define(EX_ELEM_BLOCK, element, "element"));
    // One step, or every one of file.time_steps (an array a step lacks: point_data / cell_data's).
    const size_t nsteps = std::max<size_t>(1, file.time_steps.size());
    for (size_t k = 0; k < nsteps; ++k) {
      const int step = static_cast<int>(k) + 1;
      const MeshFile::TimeStep* t = file.time_steps.empty() ? nullptr : &file.time_steps[k];
      // The variable's values at this step (an array a step lacks: point_data / cell_data's).
      std::vector<double> component;
      auto values = [&](const std::map<std::string, std::vector<double>>* data, const std::map<std::string, std::vector<double>>& all,
                        const Var& var) -> const std::vector<double>& {
        if (var.array.empty()) return var.own;
        const std::vector<double>* v = &all.at(var.array);
        if (data != nullptr) {
          if (const auto it = data->find(var.array); it != data->end()) v = &it->second;
        }
        if (var.components == 1) return *v;
        component.resize(v->size() / var.components);
        for (size_t i = 0; i < component.size(); ++i) component[i] = (*v)[i * var.components + var.component];
        return component;
      };
      const double time = t != nullptr ? t->time : 0.0;
      RETURN_IF_ERROR(Check(ex_put_time(exo.id(), step, &time), path, "write the time step"));
      for (size_t i = 0; i < nodal.size(); ++i) {
        const std::vector<double>& v = values(t != nullptr ? &t->point_data : nullptr, file.point_data, nodal[i]);
        RETURN_IF_ERROR(Check(ex_put_var(exo.id(), step, EX_NODAL, static_cast<int>(i) + 1, 1, mesh.nverts(), v.data()),
                              path, absl::StrCat("write ", nodal[i].name)));
      }
      for (size_t i = 0; i < element.size(); ++i) {
        const std::vector<double>& v = values(t != nullptr ? &t->cell_data : nullptr, file.cell_data, element[i]);
        for (int32_t b : blocks) {
          std::vector<double> vals;
          for (core::Id c : block_cells[b]) vals.push_back(v[c]);
          RETURN_IF_ERROR(Check(ex_put_var(exo.id(), step, EX_ELEM_BLOCK, static_cast<int>(i) + 1, b,
                                           static_cast<int64_t>(vals.size()), vals.data()),
                                path, absl::StrCat("write ", element[i].name)));
        }
      }
    }
  }
  const int id = exo.Release();
  return Check(ex_close(id), path, "close the file");
}

}  // namespace meshadapt::io
