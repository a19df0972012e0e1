// SPDX-License-Identifier: Apache-2.0
#include "proto/wire/mesh_wire.h"

#include <openssl/evp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>
#include <set>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/ids.h"
#include "core/validate.h"

namespace meshadapt::wire {
namespace {

// Tag, length and offset fields of a MeshChunk inside its CoarsenRequest / CoarsenResponse, at their largest:
// wrapper tag + length (6), sequence (11), six offsets (66), six packed-field tags + lengths (36).
constexpr size_t kChunkFraming = 160;
// A FieldSlice's tag, length, field index, offset and packed-array header, at most.
constexpr size_t kSliceFraming = 32;

size_t VarintSize(uint64_t v) {
  size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

// Protobuf encodes a negative int32 as a 10-byte varint.
size_t Int32VarintSize(int32_t v) { return v < 0 ? 10 : VarintSize(static_cast<uint64_t>(v)); }

}  // namespace

v1::CellType CellTypeToProto(core::CellType type) {
  switch (type) {
    case core::CellType::kQuad4:
      return v1::CELL_TYPE_QUAD4;
    case core::CellType::kHex8:
      return v1::CELL_TYPE_HEX8;
  }
  return v1::CELL_TYPE_UNSPECIFIED;
}

absl::StatusOr<core::CellType> CellTypeFromProto(int value) {
  switch (value) {
    case v1::CELL_TYPE_QUAD4:
      return core::CellType::kQuad4;
    case v1::CELL_TYPE_HEX8:
      return core::CellType::kHex8;
    case v1::CELL_TYPE_UNSPECIFIED:
      return absl::InvalidArgumentError("header.mesh.cell_type is not set (CELL_TYPE_UNSPECIFIED)");
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("header.mesh.cell_type ", value, " is not a known cell type (1 QUAD4, 2 HEX8)"));
  }
}

v1::MeshHeader MakeMeshHeader(const core::Mesh& mesh) {
  v1::MeshHeader header;
  header.set_cell_type(CellTypeToProto(mesh.cell_type));
  header.set_node_count(static_cast<uint64_t>(mesh.nverts()));
  header.set_cell_count(static_cast<uint64_t>(mesh.ncells()));
  return header;
}

MeshChunker::MeshChunker(const core::Mesh* mesh, size_t max_chunk_bytes, const Provenance* provenance,
                         const std::vector<double>* target_sizes, const std::vector<core::Field>* fields)
    : mesh_(mesh),
      provenance_(provenance),
      target_sizes_(target_sizes),
      fields_(fields != nullptr && !fields->empty() ? fields : nullptr),
      field_done_(fields_ != nullptr ? fields_->size() : 0, 0),
      payload_bytes_(std::max(max_chunk_bytes, kMinChunkBytes) - kChunkFraming) {}

namespace {

// The six arrays of a MeshChunk; sent in the order coordinates, connectivity, block ids, target sizes,
// provenance maps.
enum Array { kCoords = 0, kConn, kBlocks, kOld2New, kNew2Old, kSizes };
constexpr int kArrays = 6;
constexpr const char* kArrayNames[kArrays] = {"coordinates",            "connectivity",           "block_ids",
                                              "old_nodes_to_new_nodes", "new_cells_to_old_cells", "target_sizes"};

// The end of the values from `begin` whose varints fit in *budget (which they use up).
template <typename Values, typename SizeOf>
size_t TakeVarints(const Values& values, size_t begin, SizeOf size_of, size_t* budget) {
  size_t end = begin;
  while (end < values.size()) {
    const size_t size = size_of(values[end]);
    if (size > *budget) break;
    *budget -= size;
    ++end;
  }
  return end;
}

size_t ZigZagSize(int32_t v) { return VarintSize((static_cast<uint32_t>(v) << 1) ^ static_cast<uint32_t>(v >> 31)); }

}  // namespace

bool MeshChunker::Done() const {
  const size_t sizes[kArrays] = {mesh_->coords.size(),
                                 mesh_->cell2verts.size(),
                                 mesh_->cell_blocks.size(),
                                 provenance_ ? provenance_->old_verts2new_verts.size() : 0,
                                 provenance_ ? provenance_->new_cells2old_cells.size() : 0,
                                 target_sizes_ ? target_sizes_->size() : 0};
  for (int a = 0; a < kArrays; ++a) {
    if (done_[a] != sizes[a]) return false;
  }
  for (size_t f = 0; fields_ != nullptr && f < fields_->size(); ++f) {
    if (field_done_[f] != (*fields_)[f].values.size()) return false;
  }
  return true;
}

void MeshChunker::Next(v1::MeshChunk* chunk) {
  chunk->Clear();
  chunk->set_sequence(sequence_++);
  size_t budget = payload_bytes_;
  auto take = [&budget](const auto& values, size_t begin, auto size_of) {
    return TakeVarints(values, begin, size_of, &budget);
  };
  size_t& coords = done_[kCoords];
  if (coords < mesh_->coords.size()) {
    const size_t n = std::min(mesh_->coords.size() - coords, budget / sizeof(double));
    chunk->set_coordinates_offset(coords);
    chunk->mutable_coordinates()->Add(mesh_->coords.begin() + static_cast<std::ptrdiff_t>(coords),
                                      mesh_->coords.begin() + static_cast<std::ptrdiff_t>(coords + n));
    coords += n;
    budget -= n * sizeof(double);
    if (coords < mesh_->coords.size()) return;
  }
  size_t& conn = done_[kConn];
  if (conn < mesh_->cell2verts.size()) {
    const size_t end = take(mesh_->cell2verts, conn, [](core::Id v) { return VarintSize(static_cast<uint32_t>(v)); });
    if (end > conn) {
      chunk->set_connectivity_offset(conn);
      auto* out = chunk->mutable_connectivity();
      out->Reserve(static_cast<int>(end - conn));
      for (size_t i = conn; i < end; ++i) out->AddAlreadyReserved(static_cast<uint32_t>(mesh_->cell2verts[i]));
      conn = end;
    }
    if (conn < mesh_->cell2verts.size()) return;
  }
  size_t& blocks = done_[kBlocks];
  if (blocks < mesh_->cell_blocks.size()) {
    const size_t end = take(mesh_->cell_blocks, blocks, Int32VarintSize);
    if (end > blocks) {
      chunk->set_block_ids_offset(blocks);
      chunk->mutable_block_ids()->Add(mesh_->cell_blocks.begin() + static_cast<std::ptrdiff_t>(blocks),
                                      mesh_->cell_blocks.begin() + static_cast<std::ptrdiff_t>(end));
      blocks = end;
    }
    if (blocks < mesh_->cell_blocks.size()) return;
  }
  if (target_sizes_ != nullptr) {
    size_t& sizes = done_[kSizes];
    if (sizes < target_sizes_->size()) {
      const size_t n = std::min(target_sizes_->size() - sizes, budget / sizeof(double));
      chunk->set_target_sizes_offset(sizes);
      chunk->mutable_target_sizes()->Add(target_sizes_->begin() + static_cast<std::ptrdiff_t>(sizes),
                                         target_sizes_->begin() + static_cast<std::ptrdiff_t>(sizes + n));
      sizes += n;
      budget -= n * sizeof(double);
      if (sizes < target_sizes_->size()) return;
    }
  }
  if (provenance_ != nullptr && !NextProvenance(chunk, budget)) return;
  if (fields_ == nullptr) return;
  for (size_t f = 0; f < fields_->size(); ++f) {
    const std::vector<double>& values = (*fields_)[f].values;
    size_t& done = field_done_[f];
    if (done >= values.size()) continue;
    if (budget < kSliceFraming + sizeof(double)) return;
    budget -= kSliceFraming;
    const size_t n = std::min(values.size() - done, budget / sizeof(double));
    v1::FieldSlice* slice = chunk->add_field_values();
    slice->set_field(static_cast<uint32_t>(f));
    slice->set_offset(done);
    slice->mutable_values()->Add(values.begin() + static_cast<std::ptrdiff_t>(done),
                                 values.begin() + static_cast<std::ptrdiff_t>(done + n));
    done += n;
    budget -= n * sizeof(double);
    if (done < values.size()) return;
  }
}

bool MeshChunker::NextProvenance(v1::MeshChunk* chunk, size_t& budget) {
  auto take = [&budget](const auto& values, size_t begin, auto size_of) {
    return TakeVarints(values, begin, size_of, &budget);
  };
  size_t& old2new = done_[kOld2New];
  const std::vector<core::Id>& o2n = provenance_->old_verts2new_verts;
  if (old2new < o2n.size()) {
    const size_t end = take(o2n, old2new, ZigZagSize);
    if (end > old2new) {
      chunk->set_old_nodes_to_new_nodes_offset(old2new);
      chunk->mutable_old_nodes_to_new_nodes()->Add(o2n.begin() + static_cast<std::ptrdiff_t>(old2new),
                                                   o2n.begin() + static_cast<std::ptrdiff_t>(end));
      old2new = end;
    }
    if (old2new < o2n.size()) return false;
  }
  size_t& new2old = done_[kNew2Old];
  const std::vector<core::Id>& n2o = provenance_->new_cells2old_cells;
  if (new2old < n2o.size()) {
    const size_t end = take(n2o, new2old, ZigZagSize);
    if (end > new2old) {
      chunk->set_new_cells_to_old_cells_offset(new2old);
      chunk->mutable_new_cells_to_old_cells()->Add(n2o.begin() + static_cast<std::ptrdiff_t>(new2old),
                                                   n2o.begin() + static_cast<std::ptrdiff_t>(end));
      new2old = end;
    }
  }
  return new2old == n2o.size();
}

void FieldsToHeader(const std::vector<core::Field>& fields, v1::MeshHeader* header) {
  header->clear_fields();
  for (const core::Field& f : fields) {
    v1::FieldHeader* h = header->add_fields();
    h->set_name(f.name);
    h->set_association(f.association == core::FieldAssociation::kPoint ? v1::FIELD_ASSOCIATION_POINT
                                                                          : v1::FIELD_ASSOCIATION_CELL);
    h->set_components(static_cast<uint32_t>(f.components));
    h->set_kind(f.kind == core::CellFieldKind::kCategorical ? v1::FIELD_KIND_CATEGORICAL : v1::FIELD_KIND_UNSPECIFIED);
  }
}

absl::StatusOr<std::vector<core::Field>> FieldsFromHeader(const v1::MeshHeader& header) {
  std::vector<core::Field> fields;
  std::set<std::string> names;
  for (int i = 0; i < header.fields_size(); ++i) {
    const v1::FieldHeader& h = header.fields(i);
    const std::string where = absl::StrCat("header.mesh.fields[", i, "]");
    if (h.name().empty()) return absl::InvalidArgumentError(absl::StrCat(where, ".name is empty"));
    if (!names.insert(h.name()).second) {
      return absl::InvalidArgumentError(absl::StrCat(where, ".name '", h.name(), "' is given twice"));
    }
    core::Field f;
    f.name = h.name();
    switch (h.association()) {
      case v1::FIELD_ASSOCIATION_POINT:
        f.association = core::FieldAssociation::kPoint;
        break;
      case v1::FIELD_ASSOCIATION_CELL:
        f.association = core::FieldAssociation::kCell;
        break;
      default:
        return absl::InvalidArgumentError(
            absl::StrCat(where, ".association is ", h.association(), " ('", h.name(), "'): give POINT or CELL"));
    }
    if (h.components() > 9) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ".components is ", h.components(), " ('", h.name(), "'); at most 9"));
    }
    f.components = h.components() == 0 ? 1 : static_cast<int>(h.components());
    switch (h.kind()) {
      case v1::FIELD_KIND_UNSPECIFIED:
        break;
      case v1::FIELD_KIND_CATEGORICAL:
        if (f.association != core::FieldAssociation::kCell || f.components != 1) {
          return absl::InvalidArgumentError(
              absl::StrCat(where, ".kind CATEGORICAL ('", h.name(), "') is for cell fields of one component"));
        }
        f.kind = core::CellFieldKind::kCategorical;
        break;
      default:
        return absl::InvalidArgumentError(absl::StrCat(where, ".kind is ", h.kind(), " ('", h.name(), "')"));
    }
    fields.push_back(std::move(f));
  }
  return fields;
}

void FieldReportsToProto(const std::vector<core::Field>& fields, const std::vector<core::FieldTransferReport>& reports,
                         v1::CoarsenDiagnostics* out) {
  out->clear_field_transfers();
  for (size_t i = 0; i < fields.size() && i < reports.size(); ++i) {
    v1::FieldTransferReport* r = out->add_field_transfers();
    r->set_name(fields[i].name);
    r->set_integral_before(reports[i].integral_before);
    r->set_integral_after(reports[i].integral_after);
    r->set_max_change_unmoved(reports[i].max_change_unmoved);
    r->set_extrapolated(reports[i].extrapolated);
    r->set_volume_before(reports[i].volume_before);
    r->set_volume_after(reports[i].volume_after);
  }
}

absl::Status MeshAssembler::Start(const v1::MeshHeader& header, int64_t provenance_nodes, uint64_t target_sizes) {
  absl::StatusOr<core::CellType> type = CellTypeFromProto(header.cell_type());
  if (!type.ok()) return type.status();
  if (header.node_count() == 0) return absl::InvalidArgumentError("header.mesh.node_count is 0: the mesh is empty");
  if (header.cell_count() == 0) return absl::InvalidArgumentError("header.mesh.cell_count is 0: the mesh is empty");
  if (header.node_count() > static_cast<uint64_t>(core::kMaxId) ||
      header.cell_count() > static_cast<uint64_t>(core::kMaxId)) {
    return absl::InvalidArgumentError(absl::StrCat("header.mesh announces ", header.node_count(), " nodes and ",
                                                   header.cell_count(), " cells; at most ", core::kMaxId,
                                                   " fit in int32 ids"));
  }
  absl::Status counts =
      core::CheckCounts(*type, static_cast<int64_t>(header.node_count()), static_cast<int64_t>(header.cell_count()));
  if (!counts.ok()) return absl::InvalidArgumentError(absl::StrCat("header.mesh: ", counts.message()));
  if (header.provenance() && provenance_nodes < 0) {
    return absl::InvalidArgumentError("header.mesh.provenance is for responses only");
  }
  mesh_ = core::Mesh{};
  provenance_ = Provenance{};
  target_sizes_.clear();
  mesh_.cell_type = *type;
  nodes_ = header.node_count();
  cells_ = header.cell_count();
  has_provenance_ = header.provenance();
  provenance_nodes_ = provenance_nodes;
  total_[kCoords] = 3 * nodes_;
  total_[kConn] = static_cast<size_t>(core::VertsPerCell(*type)) * cells_;
  total_[kBlocks] = cells_;
  total_[kOld2New] = has_provenance_ ? static_cast<size_t>(provenance_nodes) : 0;
  total_[kNew2Old] = has_provenance_ ? cells_ : 0;
  total_[kSizes] = provenance_nodes < 0 ? target_sizes : 0;
  // Reserved, not resized: memory is committed as data arrives, and admission has already counted it.
  mesh_.coords.reserve(total_[kCoords]);
  mesh_.cell2verts.reserve(total_[kConn]);
  mesh_.cell_blocks.reserve(total_[kBlocks]);
  target_sizes_.reserve(total_[kSizes]);
  absl::StatusOr<std::vector<core::Field>> fields = FieldsFromHeader(header);
  if (!fields.ok()) return fields.status();
  fields_ = *std::move(fields);
  field_totals_.clear();
  for (core::Field& f : fields_) {
    field_totals_.push_back(static_cast<size_t>(f.components) *
                            (f.association == core::FieldAssociation::kPoint ? nodes_ : cells_));
    f.values.reserve(field_totals_.back());
  }
  next_sequence_ = 0;
  return absl::OkStatus();
}

size_t MeshAssembler::Size(int array) const {
  switch (array) {
    case kCoords:
      return mesh_.coords.size();
    case kConn:
      return mesh_.cell2verts.size();
    case kBlocks:
      return mesh_.cell_blocks.size();
    case kOld2New:
      return provenance_.old_verts2new_verts.size();
    case kNew2Old:
      return provenance_.new_cells2old_cells.size();
    default:
      return target_sizes_.size();
  }
}

absl::Status MeshAssembler::Add(const v1::MeshChunk& chunk) {
  const auto& kNames = kArrayNames;
  if (chunk.sequence() != next_sequence_) {
    return absl::InvalidArgumentError(absl::StrCat("chunk out of order: chunk ", chunk.sequence(),
                                                   " arrived where chunk ", next_sequence_, " was expected"));
  }
  const uint64_t seq = next_sequence_++;
  const size_t sizes[kArrays] = {static_cast<size_t>(chunk.coordinates_size()),
                                 static_cast<size_t>(chunk.connectivity_size()),
                                 static_cast<size_t>(chunk.block_ids_size()),
                                 static_cast<size_t>(chunk.old_nodes_to_new_nodes_size()),
                                 static_cast<size_t>(chunk.new_cells_to_old_cells_size()),
                                 static_cast<size_t>(chunk.target_sizes_size())};
  const uint64_t offsets[kArrays] = {chunk.coordinates_offset(),
                                     chunk.connectivity_offset(),
                                     chunk.block_ids_offset(),
                                     chunk.old_nodes_to_new_nodes_offset(),
                                     chunk.new_cells_to_old_cells_offset(),
                                     chunk.target_sizes_offset()};
  size_t carried = 0;
  for (int a = 0; a < kArrays; ++a) {
    carried += sizes[a];
    if (sizes[a] == 0) continue;
    if (a == kSizes && total_[kSizes] == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "chunk ", seq, " carries target_sizes, ",
          provenance_nodes_ >= 0 ? "which only requests may carry"
                                 : "but header.size_field is neither node_values nor cell_values"));
    }
    if ((a == kOld2New || a == kNew2Old) && !has_provenance_) {
      return absl::InvalidArgumentError(
          absl::StrCat("chunk ", seq, " carries ", kNames[a],
                       provenance_nodes_ < 0 ? ", which only responses may carry" : " but the header announced none"));
    }
    const size_t have = Size(a);
    if (offsets[a] != have) {
      return absl::InvalidArgumentError(absl::StrCat("chunk out of order: chunk ", seq, " has ", kNames[a],
                                                     " at offset ", offsets[a], " but ", have, " values have arrived"));
    }
    if (sizes[a] > total_[a] - have) {
      return absl::InvalidArgumentError(absl::StrCat("counts do not match the header: chunk ", seq, " brings ",
                                                     kNames[a], " to ", have + sizes[a],
                                                     " values; the header announces ", total_[a]));
    }
  }
  for (const v1::FieldSlice& slice : chunk.field_values()) {
    if (slice.field() >= fields_.size()) {
      return absl::InvalidArgumentError(absl::StrCat("chunk ", seq, " carries values of field ", slice.field(),
                                                     "; the header announces ", fields_.size(), " fields"));
    }
    const core::Field& f = fields_[slice.field()];
    const size_t have = f.values.size(), total = field_totals_[slice.field()];
    if (slice.offset() != have) {
      return absl::InvalidArgumentError(absl::StrCat("chunk out of order: chunk ", seq, " has field '", f.name,
                                                     "' at offset ", slice.offset(), " but ", have,
                                                     " values have arrived"));
    }
    if (static_cast<size_t>(slice.values_size()) > total - have) {
      return absl::InvalidArgumentError(absl::StrCat("counts do not match the header: chunk ", seq,
                                                     " brings field '", f.name, "' to ", have + slice.values_size(),
                                                     " values; the header announces ", total));
    }
    carried += static_cast<size_t>(slice.values_size());
  }
  if (carried == 0) return absl::InvalidArgumentError(absl::StrCat("chunk ", seq, " carries no values"));
  for (const v1::FieldSlice& slice : chunk.field_values()) {
    std::vector<double>& values = fields_[slice.field()].values;
    values.insert(values.end(), slice.values().begin(), slice.values().end());
  }
  mesh_.coords.insert(mesh_.coords.end(), chunk.coordinates().begin(), chunk.coordinates().end());
  const int k = core::VertsPerCell(mesh_.cell_type);
  for (int i = 0; i < chunk.connectivity_size(); ++i) {
    const uint32_t v = chunk.connectivity(i);
    if (v > static_cast<uint32_t>(core::kMaxId)) {
      const size_t index = mesh_.cell2verts.size();
      return absl::InvalidArgumentError(absl::StrCat("cell ", index / static_cast<size_t>(k), " references node ", v,
                                                     ", out of range: the header announces ", nodes_, " nodes"));
    }
    mesh_.cell2verts.push_back(static_cast<core::Id>(v));
  }
  mesh_.cell_blocks.insert(mesh_.cell_blocks.end(), chunk.block_ids().begin(), chunk.block_ids().end());
  provenance_.old_verts2new_verts.insert(provenance_.old_verts2new_verts.end(), chunk.old_nodes_to_new_nodes().begin(),
                                         chunk.old_nodes_to_new_nodes().end());
  provenance_.new_cells2old_cells.insert(provenance_.new_cells2old_cells.end(), chunk.new_cells_to_old_cells().begin(),
                                         chunk.new_cells_to_old_cells().end());
  target_sizes_.insert(target_sizes_.end(), chunk.target_sizes().begin(), chunk.target_sizes().end());
  return absl::OkStatus();
}

bool MeshAssembler::Complete() const {
  for (int a = 0; a < kArrays; ++a) {
    if (Size(a) != total_[a]) return false;
  }
  for (size_t f = 0; f < fields_.size(); ++f) {
    if (fields_[f].values.size() != field_totals_[f]) return false;
  }
  return true;
}

absl::StatusOr<core::Mesh> MeshAssembler::Take(Provenance* provenance) {
  const auto& kNames = kArrayNames;
  for (int a = 0; a < kArrays; ++a) {
    if (Size(a) != total_[a]) {
      return absl::InvalidArgumentError(absl::StrCat("truncated stream: it ended after ", Size(a), " of ", total_[a],
                                                     " ", kNames[a], " values (", next_sequence_, " chunks received)"));
    }
  }
  for (size_t f = 0; f < fields_.size(); ++f) {
    if (fields_[f].values.size() != field_totals_[f]) {
      return absl::InvalidArgumentError(absl::StrCat("truncated stream: it ended after ", fields_[f].values.size(),
                                                     " of ", field_totals_[f], " values of field '", fields_[f].name,
                                                     "' (", next_sequence_, " chunks received)"));
    }
  }
  if (provenance != nullptr) {
    if (has_provenance_) {
      *provenance = std::move(provenance_);
    } else {
      provenance->old_verts2new_verts.resize(static_cast<size_t>(std::max<int64_t>(provenance_nodes_, 0)));
      std::iota(provenance->old_verts2new_verts.begin(), provenance->old_verts2new_verts.end(), 0);
      provenance->new_cells2old_cells.resize(cells_);
      std::iota(provenance->new_cells2old_cells.begin(), provenance->new_cells2old_cells.end(), 0);
    }
  }
  return std::move(mesh_);
}

void RegionToProto(const core::Region& region, v1::Region* out) {
  out->Clear();
  auto vec = [](const std::array<double, 3>& p, v1::Vector3* v) {
    v->set_x(p[0]);
    v->set_y(p[1]);
    v->set_z(p[2]);
  };
  switch (region.kind) {
    case core::Region::Kind::kBox:
      vec(region.lo, out->mutable_box()->mutable_min());
      vec(region.hi, out->mutable_box()->mutable_max());
      break;
    case core::Region::Kind::kSphere:
      vec(region.centre, out->mutable_sphere()->mutable_center());
      out->mutable_sphere()->set_radius(region.radius);
      break;
    case core::Region::Kind::kCells: {
      v1::CellList* list = out->mutable_cells();
      for (size_t i = 0; i < region.cells.size();) {
        size_t j = i + 1;
        while (j < region.cells.size() && region.cells[j] == region.cells[j - 1] + 1) ++j;
        v1::CellRange* range = list->add_ranges();
        range->set_first(static_cast<uint32_t>(region.cells[i]));
        range->set_last(static_cast<uint32_t>(region.cells[j - 1]));
        i = j;
      }
      break;
    }
    case core::Region::Kind::kBlocks:
      out->mutable_blocks()->mutable_block_ids()->Add(region.blocks.begin(), region.blocks.end());
      break;
  }
}

absl::StatusOr<core::Region> RegionFromProto(const v1::Region& region, uint64_t cell_count) {
  core::Region r;
  auto vec = [](const v1::Vector3& v) { return std::array<double, 3>{v.x(), v.y(), v.z()}; };
  switch (region.kind_case()) {
    case v1::Region::kBox:
      r.kind = core::Region::Kind::kBox;
      r.lo = vec(region.box().min());
      r.hi = vec(region.box().max());
      break;
    case v1::Region::kSphere:
      r.kind = core::Region::Kind::kSphere;
      r.centre = vec(region.sphere().center());
      r.radius = region.sphere().radius();
      break;
    case v1::Region::kCells: {
      r.kind = core::Region::Kind::kCells;
      const uint64_t cap = 4 * cell_count + 1024;
      auto push = [&](uint64_t id) {
        if (r.cells.size() >= cap) return false;
        r.cells.push_back(static_cast<core::Id>(std::min<uint64_t>(id, static_cast<uint64_t>(core::kMaxId))));
        return true;
      };
      bool fits = true;
      for (uint32_t id : region.cells().ids()) fits = fits && push(id);
      for (const v1::CellRange& range : region.cells().ranges()) {
        if (range.first() > range.last()) {
          return absl::InvalidArgumentError(
              absl::StrCat("region.cells: range ", range.first(), "-", range.last(), " runs backwards"));
        }
        for (uint64_t id = range.first(); fits && id <= range.last(); ++id) {
          fits = push(id);
          if (id >= cell_count) break;
        }
      }
      if (!fits) {
        return absl::InvalidArgumentError(
            absl::StrCat("region.cells expands to more than ", cap, " ids for a mesh of ", cell_count, " cells"));
      }
      break;
    }
    case v1::Region::kBlocks:
      r.kind = core::Region::Kind::kBlocks;
      r.blocks.assign(region.blocks().block_ids().begin(), region.blocks().block_ids().end());
      break;
    case v1::Region::KIND_NOT_SET:
      return absl::InvalidArgumentError("header.region: no region given (set box, sphere, cells or blocks)");
  }
  return r;
}

namespace {

void VecToProto(const std::array<double, 3>& p, v1::Vector3* v) {
  v->set_x(p[0]);
  v->set_y(p[1]);
  v->set_z(p[2]);
}

std::array<double, 3> VecFromProto(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

absl::Status CheckPositive(absl::string_view field, double v) {
  if (std::isfinite(v) && v > 0) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("header.size_field.", field, " is ", v, "; it must be finite and positive"));
}

absl::Status CheckFiniteVec(absl::string_view field, const v1::Vector3& v) {
  if (std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z())) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("header.size_field.", field, " is not finite"));
}

// min <= max on the axes the cell type uses.
absl::Status CheckBoxBounds(absl::string_view field, const v1::Vector3& lo, const v1::Vector3& hi, int dim) {
  if (absl::Status s = CheckFiniteVec(absl::StrCat(field, ".min"), lo); !s.ok()) return s;
  if (absl::Status s = CheckFiniteVec(absl::StrCat(field, ".max"), hi); !s.ok()) return s;
  const double l[3] = {lo.x(), lo.y(), lo.z()}, h[3] = {hi.x(), hi.y(), hi.z()};
  for (int k = 0; k < dim; ++k) {
    if (l[k] > h[k]) {
      const absl::string_view axis = absl::string_view("xyz").substr(k, 1);
      return absl::InvalidArgumentError(absl::StrCat("header.size_field.", field, ".min.", axis, " (", l[k],
                                                     ") is above max.", axis, " (", h[k], ")"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckTransition(absl::string_view kind, double v_in, double v_out, double thickness) {
  if (absl::Status s = CheckPositive(absl::StrCat(kind, ".v_in"), v_in); !s.ok()) return s;
  if (absl::Status s = CheckPositive(absl::StrCat(kind, ".v_out"), v_out); !s.ok()) return s;
  if (!std::isfinite(thickness) || thickness < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.size_field.", kind, ".thickness is ", thickness, "; it must be finite and >= 0"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status SizeFieldToProto(const core::SizeField& field, v1::SizeField* out) {
  out->Clear();
  out->set_hgrad(field.hgrad);
  switch (field.kind) {
    case core::SizeField::Kind::kNodeValues:
      out->mutable_node_values();
      return absl::OkStatus();
    case core::SizeField::Kind::kCellValues:
      out->mutable_cell_values();
      return absl::OkStatus();
    case core::SizeField::Kind::kBox: {
      v1::SizeBox* b = out->mutable_box();
      VecToProto(field.lo, b->mutable_min());
      VecToProto(field.hi, b->mutable_max());
      b->set_v_in(field.v_in);
      b->set_v_out(field.v_out);
      b->set_thickness(field.thickness);
      return absl::OkStatus();
    }
    case core::SizeField::Kind::kBall: {
      v1::SizeBall* b = out->mutable_ball();
      VecToProto(field.centre, b->mutable_center());
      b->set_radius(field.radius);
      b->set_v_in(field.v_in);
      b->set_v_out(field.v_out);
      b->set_thickness(field.thickness);
      return absl::OkStatus();
    }
    case core::SizeField::Kind::kThreshold: {
      const core::ThresholdField& t = field.threshold;
      v1::SizeThreshold* p = out->mutable_threshold();
      p->set_dist_min(t.dist_min);
      p->set_dist_max(t.dist_max);
      p->set_size_min(t.size_min);
      p->set_size_max(t.size_max);
      p->set_sigmoid(t.sigmoid);
      switch (t.source) {
        case core::ThresholdField::Source::kPoints:
          p->mutable_points();  // set even when empty, so the server names the empty list
          for (size_t i = 0; i + 2 < t.points.size(); i += 3) {
            VecToProto({t.points[i], t.points[i + 1], t.points[i + 2]}, p->mutable_points()->add_points());
          }
          break;
        case core::ThresholdField::Source::kBox:
          VecToProto(t.lo, p->mutable_box()->mutable_min());
          VecToProto(t.hi, p->mutable_box()->mutable_max());
          break;
        case core::ThresholdField::Source::kFacets:
          if (!t.side_set_id.has_value()) {
            return absl::InvalidArgumentError(
                "size field: a threshold to facets goes over the API as a side set (side_set_id) only");
          }
          p->set_side_set_id(*t.side_set_id);
          break;
      }
      return absl::OkStatus();
    }
  }
  return absl::InvalidArgumentError("size field: unknown kind");
}

namespace {

absl::StatusOr<core::SizeField> SizeFieldKindFromProto(const v1::SizeField& p, core::CellType cell_type) {
  const int dim = cell_type == core::CellType::kHex8 ? 3 : 2;
  core::SizeField f;
  switch (p.kind_case()) {
    case v1::SizeField::kNodeValues:
      f.kind = core::SizeField::Kind::kNodeValues;
      return f;
    case v1::SizeField::kCellValues:
      f.kind = core::SizeField::Kind::kCellValues;
      return f;
    case v1::SizeField::kBox: {
      const v1::SizeBox& b = p.box();
      if (absl::Status s = CheckBoxBounds("box", b.min(), b.max(), dim); !s.ok()) return s;
      if (absl::Status s = CheckTransition("box", b.v_in(), b.v_out(), b.thickness()); !s.ok()) return s;
      f.kind = core::SizeField::Kind::kBox;
      f.lo = VecFromProto(b.min());
      f.hi = VecFromProto(b.max());
      f.v_in = b.v_in();
      f.v_out = b.v_out();
      f.thickness = b.thickness();
      return f;
    }
    case v1::SizeField::kBall: {
      const v1::SizeBall& b = p.ball();
      if (absl::Status s = CheckFiniteVec("ball.center", b.center()); !s.ok()) return s;
      if (absl::Status s = CheckPositive("ball.radius", b.radius()); !s.ok()) return s;
      if (absl::Status s = CheckTransition("ball", b.v_in(), b.v_out(), b.thickness()); !s.ok()) return s;
      f.kind = core::SizeField::Kind::kBall;
      f.centre = VecFromProto(b.center());
      f.radius = b.radius();
      f.v_in = b.v_in();
      f.v_out = b.v_out();
      f.thickness = b.thickness();
      return f;
    }
    case v1::SizeField::kThreshold: {
      const v1::SizeThreshold& t = p.threshold();
      if (absl::Status s = CheckPositive("threshold.size_min", t.size_min()); !s.ok()) return s;
      if (absl::Status s = CheckPositive("threshold.size_max", t.size_max()); !s.ok()) return s;
      if (!std::isfinite(t.dist_min()) || !std::isfinite(t.dist_max()) || t.dist_min() < 0 ||
          t.dist_min() > t.dist_max()) {
        return absl::InvalidArgumentError(absl::StrCat("header.size_field.threshold: dist_min ", t.dist_min(),
                                                       " and dist_max ", t.dist_max(),
                                                       " must be finite with 0 <= dist_min <= dist_max"));
      }
      f.kind = core::SizeField::Kind::kThreshold;
      core::ThresholdField& c = f.threshold;
      c.dist_min = t.dist_min();
      c.dist_max = t.dist_max();
      c.size_min = t.size_min();
      c.size_max = t.size_max();
      c.sigmoid = t.sigmoid();
      switch (t.source_case()) {
        case v1::SizeThreshold::kPoints:
          if (t.points().points_size() == 0) {
            return absl::InvalidArgumentError("header.size_field.threshold.points has no points");
          }
          c.source = core::ThresholdField::Source::kPoints;
          for (int i = 0; i < t.points().points_size(); ++i) {
            const v1::Vector3& v = t.points().points(i);
            if (absl::Status s = CheckFiniteVec(absl::StrCat("threshold.points.points[", i, "]"), v); !s.ok()) return s;
            c.points.insert(c.points.end(), {v.x(), v.y(), v.z()});
          }
          break;
        case v1::SizeThreshold::kBox:
          if (absl::Status s = CheckBoxBounds("threshold.box", t.box().min(), t.box().max(), dim); !s.ok()) return s;
          c.source = core::ThresholdField::Source::kBox;
          c.lo = VecFromProto(t.box().min());
          c.hi = VecFromProto(t.box().max());
          break;
        case v1::SizeThreshold::kSideSetId:
          c.source = core::ThresholdField::Source::kFacets;
          c.side_set_id = t.side_set_id();
          break;
        case v1::SizeThreshold::SOURCE_NOT_SET:
          return absl::InvalidArgumentError(
              "header.size_field.threshold: no source given (set points, box or side_set_id)");
      }
      return f;
    }
    case v1::SizeField::KIND_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      "header.size_field: no kind given (set box, ball, threshold, node_values or cell_values)");
}

}  // namespace

absl::StatusOr<core::SizeField> SizeFieldFromProto(const v1::SizeField& p, core::CellType cell_type) {
  absl::StatusOr<core::SizeField> f = SizeFieldKindFromProto(p, cell_type);
  if (!f.ok() || !p.has_hgrad()) return f;
  if (p.hgrad() != 0 && !(std::isfinite(p.hgrad()) && p.hgrad() > 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.size_field.hgrad is ", p.hgrad(), "; it must be 0 (no gradation) or finite and > 1"));
  }
  f->hgrad = p.hgrad();
  return f;
}

uint64_t TargetSizeCount(const v1::SizeField& field, uint64_t node_count, uint64_t cell_count) {
  if (field.has_node_values()) return node_count;
  if (field.has_cell_values()) return cell_count;
  return 0;
}

absl::Status CheckTargetSizes(const std::vector<double>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]) || values[i] <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("target_sizes[", i, "] is ", values[i], "; every target size must be finite and positive"));
    }
  }
  return absl::OkStatus();
}

namespace {

void SizeFitCountsToProto(const core::SizeFitCounts& c, v1::SizeFitCounts* out) {
  out->mutable_histogram()->Add(c.histogram.begin(), c.histogram.end());
  out->set_count(c.count);
  out->set_within_07_14(c.within_07_14);
  out->set_within_factor_2(c.within_factor_2);
}

core::SizeFitCounts SizeFitCountsFromProto(const v1::SizeFitCounts& p) {
  core::SizeFitCounts c;
  for (int b = 0; b < core::SizeFitCounts::kBins && b < p.histogram_size(); ++b) c.histogram[b] = p.histogram(b);
  c.count = p.count();
  c.within_07_14 = p.within_07_14();
  c.within_factor_2 = p.within_factor_2();
  return c;
}

}  // namespace

void DiagnosticsToProto(const core::CoarsenDiagnostics& d, v1::CoarsenDiagnostics* out) {
  out->Clear();
  out->set_input_cells(static_cast<uint64_t>(d.input_cells));
  out->set_input_nodes(static_cast<uint64_t>(d.input_nodes));
  out->set_output_cells(static_cast<uint64_t>(d.output_cells));
  out->set_output_nodes(static_cast<uint64_t>(d.output_nodes));
  out->set_region_cells_before(static_cast<uint64_t>(d.region_cells_before));
  out->set_region_cells_after(static_cast<uint64_t>(d.region_cells_after));
  out->set_levels_run(d.levels_run);
  out->set_passes_run(d.passes_run);
  out->set_passes_skipped(d.passes_skipped);
  out->set_chords_considered(d.chords_considered);
  out->set_chords_paired(d.chords_paired);
  out->set_chords_extracted(d.chords_extracted);
  for (const auto& [reason, n] : d.chords_rejected) (*out->mutable_chords_rejected())[reason] = n;
  out->set_operations_backed_out(d.operations_backed_out);
  for (const auto& [reason, n] : d.backed_out) (*out->mutable_backed_out())[reason] = n;
  out->set_doublets_removed(d.doublets_removed);
  out->set_min_scaled_jacobian_before(d.min_scaled_jacobian_before);
  out->set_mean_scaled_jacobian_before(d.mean_scaled_jacobian_before);
  out->set_min_scaled_jacobian_after(d.min_scaled_jacobian_after);
  out->set_mean_scaled_jacobian_after(d.mean_scaled_jacobian_after);
  out->set_inverted_cells_after(static_cast<uint64_t>(d.inverted_cells_after));
  out->set_conforming_after(d.conforming_after);
  for (const auto& [valence, n] : d.transition_valence) (*out->mutable_transition_valence())[valence] = n;
  for (const std::string& m : d.level_methods) out->add_level_methods(m);
  for (const std::string& note : d.notes) out->add_notes(note);
  for (const core::StageTime& t : d.timing) {
    v1::StageTiming* timing = out->add_timing();
    timing->set_stage(t.stage);
    timing->set_ms(t.ms);
  }
  out->set_total_ms(d.total_ms);
  auto counts = [](const std::vector<core::CoarsenDiagnostics::Count>& from,
                   google::protobuf::RepeatedPtrField<v1::EntityCount>* to) {
    for (const auto& c : from) {
      v1::EntityCount* e = to->Add();
      e->set_id(c.id);
      e->set_name(c.name);
      e->set_before(c.before);
      e->set_after(c.after);
    }
  };
  counts(d.blocks, out->mutable_blocks());
  counts(d.side_sets, out->mutable_side_sets());
  counts(d.node_sets, out->mutable_node_sets());
  out->set_set_guard_backouts(d.set_guard_backouts);
  {
    const core::CoarsenDiagnostics::Boundary& b = d.boundary;
    v1::BoundaryDiagnostics* p = out->mutable_boundary();
    p->set_max_deviation(b.max_deviation);
    p->set_max_deviation_ratio(b.max_deviation_ratio);
    p->set_measure_before(b.measure_before);
    p->set_measure_after(b.measure_after);
    p->set_corners(b.corners);
    p->set_corners_kept(b.corners_kept);
    p->set_feature_nodes(b.feature_nodes);
    p->set_feature_nodes_kept(b.feature_nodes_kept);
    p->set_smooth_parts(b.smooth_parts);
    p->set_feature_curves(b.feature_curves);
  }
  if (d.size_fit) SizeFitToProto(*d.size_fit, out->mutable_size_fit());
}

void SizeFitToProto(const core::SizeFit& f, v1::SizeFit* p) {
  p->Clear();
  p->mutable_histogram()->Add(f.histogram.begin(), f.histogram.end());
  p->set_cells(f.cells);
  p->set_within_factor_2(f.within_factor_2);
  p->mutable_coarsened_histogram()->Add(f.coarsened_histogram.begin(), f.coarsened_histogram.end());
  p->set_coarsened_cells(f.coarsened_cells);
  p->set_coarsened_within_factor_2(f.coarsened_within_factor_2);
  p->mutable_level_region_cells()->Add(f.level_region_cells.begin(), f.level_region_cells.end());
  SizeFitCountsToProto(f.cell_fit, p->mutable_cell_fit());
  SizeFitCountsToProto(f.edge_fit, p->mutable_edge_fit());
  SizeFitCountsToProto(f.asked_cell_fit, p->mutable_asked_cell_fit());
  SizeFitCountsToProto(f.asked_edge_fit, p->mutable_asked_edge_fit());
  p->set_asked_input_cells(f.asked_input_cells);
  v1::SizeGradation* g = p->mutable_gradation();
  g->set_hgrad(f.gradation.hgrad);
  g->set_cells_lowered(f.gradation.cells_lowered);
  g->set_max_ratio(f.gradation.max_ratio);
  g->set_max_ratio_small_cell(f.gradation.max_ratio_cells[0]);
  g->set_max_ratio_large_cell(f.gradation.max_ratio_cells[1]);
  for (const core::SizeLevelGain& l : f.levels) {
    v1::SizeFitLevel* q = p->add_levels();
    q->set_level(l.level);
    q->set_region_cells(l.region_cells);
    q->set_cells_before(l.cells_before);
    q->set_cells_after(l.cells_after);
    q->set_within_factor_2_before(l.before.within_2x);
    q->set_within_factor_2_after(l.after.within_2x);
    q->set_within_07_14_before(l.before.within_band);
    q->set_within_07_14_after(l.after.within_band);
    q->set_kept(l.kept);
  }
}

core::SizeFit SizeFitFromProto(const v1::SizeFit& q) {
  core::SizeFit f;
  for (int b = 0; b < core::SizeFit::kBins && b < q.histogram_size(); ++b) f.histogram[b] = q.histogram(b);
  f.cells = q.cells();
  f.within_factor_2 = q.within_factor_2();
  for (int b = 0; b < core::SizeFit::kBins && b < q.coarsened_histogram_size(); ++b) {
    f.coarsened_histogram[b] = q.coarsened_histogram(b);
  }
  f.coarsened_cells = q.coarsened_cells();
  f.coarsened_within_factor_2 = q.coarsened_within_factor_2();
  f.level_region_cells.assign(q.level_region_cells().begin(), q.level_region_cells().end());
  f.cell_fit = SizeFitCountsFromProto(q.cell_fit());
  f.edge_fit = SizeFitCountsFromProto(q.edge_fit());
  f.asked_cell_fit = SizeFitCountsFromProto(q.asked_cell_fit());
  f.asked_edge_fit = SizeFitCountsFromProto(q.asked_edge_fit());
  f.asked_input_cells = q.asked_input_cells();
  const v1::SizeGradation& g = q.gradation();
  f.gradation.hgrad = g.hgrad();
  f.gradation.cells_lowered = g.cells_lowered();
  f.gradation.max_ratio = q.has_gradation() ? g.max_ratio() : 1;
  f.gradation.max_ratio_cells = {q.has_gradation() ? static_cast<core::Id>(g.max_ratio_small_cell()) : core::kNone,
                                 q.has_gradation() ? static_cast<core::Id>(g.max_ratio_large_cell()) : core::kNone};
  for (const v1::SizeFitLevel& l : q.levels()) {
    core::SizeLevelGain& gain = f.levels.emplace_back();
    gain.level = l.level();
    gain.region_cells = l.region_cells();
    gain.cells_before = l.cells_before();
    gain.cells_after = l.cells_after();
    gain.before = {l.within_factor_2_before(), l.within_07_14_before()};
    gain.after = {l.within_factor_2_after(), l.within_07_14_after()};
    gain.kept = l.kept();
  }
  return f;
}

void SetsToProto(const core::MeshSets& sets, v1::MeshSets* out) {
  out->Clear();
  for (const core::SideSet& s : sets.side_sets) {
    v1::SideSet* p = out->add_side_sets();
    p->set_id(s.id);
    p->set_name(s.name);
    p->mutable_cells()->Add(s.cells.begin(), s.cells.end());
    p->mutable_local_facets()->Add(s.local_facets.begin(), s.local_facets.end());
  }
  for (const core::NodeSet& s : sets.node_sets) {
    v1::NodeSet* p = out->add_node_sets();
    p->set_id(s.id);
    p->set_name(s.name);
    p->mutable_nodes()->Add(s.nodes.begin(), s.nodes.end());
  }
  for (const auto& [id, name] : sets.block_names) (*out->mutable_block_names())[id] = name;
}

absl::StatusOr<core::MeshSets> SetsFromProto(const v1::MeshSets& p) {
  core::MeshSets sets;
  constexpr uint32_t kMax = static_cast<uint32_t>(core::kMaxId);
  for (int i = 0; i < p.side_sets_size(); ++i) {
    const v1::SideSet& s = p.side_sets(i);
    if (s.cells_size() != s.local_facets_size()) {
      return absl::InvalidArgumentError(absl::StrCat("sets.side_sets[", i, "]: ", s.cells_size(), " cells but ",
                                                     s.local_facets_size(), " local_facets"));
    }
    core::SideSet set;
    set.id = s.id();
    set.name = s.name();
    for (int k = 0; k < s.cells_size(); ++k) {
      if (s.cells(k) > kMax || s.local_facets(k) > 5) {
        return absl::InvalidArgumentError(absl::StrCat("sets.side_sets[", i, "] entry ", k, " is out of range"));
      }
      set.cells.push_back(static_cast<core::Id>(s.cells(k)));
      set.local_facets.push_back(static_cast<int8_t>(s.local_facets(k)));
    }
    sets.side_sets.push_back(std::move(set));
  }
  for (int i = 0; i < p.node_sets_size(); ++i) {
    const v1::NodeSet& s = p.node_sets(i);
    core::NodeSet set;
    set.id = s.id();
    set.name = s.name();
    for (uint32_t v : s.nodes()) {
      if (v > kMax) return absl::InvalidArgumentError(absl::StrCat("sets.node_sets[", i, "]: node ", v, " out of range"));
      set.nodes.push_back(static_cast<core::Id>(v));
    }
    sets.node_sets.push_back(std::move(set));
  }
  for (const auto& [id, name] : p.block_names()) sets.block_names[id] = name;
  return sets;
}

core::CoarsenDiagnostics DiagnosticsFromProto(const v1::CoarsenDiagnostics& p) {
  core::CoarsenDiagnostics d;
  d.input_cells = static_cast<core::Id>(p.input_cells());
  d.input_nodes = static_cast<core::Id>(p.input_nodes());
  d.output_cells = static_cast<core::Id>(p.output_cells());
  d.output_nodes = static_cast<core::Id>(p.output_nodes());
  d.region_cells_before = static_cast<core::Id>(p.region_cells_before());
  d.region_cells_after = static_cast<core::Id>(p.region_cells_after());
  d.levels_run = p.levels_run();
  d.passes_run = p.passes_run();
  d.passes_skipped = p.passes_skipped();
  d.chords_considered = p.chords_considered();
  d.chords_paired = p.chords_paired();
  d.chords_extracted = p.chords_extracted();
  d.chords_rejected.insert(p.chords_rejected().begin(), p.chords_rejected().end());
  d.operations_backed_out = p.operations_backed_out();
  d.backed_out.insert(p.backed_out().begin(), p.backed_out().end());
  d.doublets_removed = p.doublets_removed();
  d.min_scaled_jacobian_before = p.min_scaled_jacobian_before();
  d.mean_scaled_jacobian_before = p.mean_scaled_jacobian_before();
  d.min_scaled_jacobian_after = p.min_scaled_jacobian_after();
  d.mean_scaled_jacobian_after = p.mean_scaled_jacobian_after();
  d.inverted_cells_after = static_cast<core::Id>(p.inverted_cells_after());
  d.conforming_after = p.conforming_after();
  d.transition_valence.insert(p.transition_valence().begin(), p.transition_valence().end());
  d.level_methods.assign(p.level_methods().begin(), p.level_methods().end());
  d.notes.assign(p.notes().begin(), p.notes().end());
  for (const v1::StageTiming& t : p.timing()) d.timing.push_back({t.stage(), t.ms()});
  d.total_ms = p.total_ms();
  auto counts = [](const google::protobuf::RepeatedPtrField<v1::EntityCount>& from,
                   std::vector<core::CoarsenDiagnostics::Count>* to) {
    for (const v1::EntityCount& e : from) to->push_back({e.id(), e.name(), e.before(), e.after()});
  };
  counts(p.blocks(), &d.blocks);
  counts(p.side_sets(), &d.side_sets);
  counts(p.node_sets(), &d.node_sets);
  d.set_guard_backouts = p.set_guard_backouts();
  {
    const v1::BoundaryDiagnostics& q = p.boundary();
    d.boundary = {q.max_deviation(), q.max_deviation_ratio(), q.measure_before(), q.measure_after(),
                  q.corners(),       q.corners_kept(),        q.feature_nodes(),  q.feature_nodes_kept(),
                  q.smooth_parts(),  q.feature_curves()};
  }
  if (p.has_size_fit()) d.size_fit = SizeFitFromProto(p.size_fit());
  return d;
}

uint64_t MeshArrayBytes(core::CellType type, uint64_t nodes, uint64_t cells) {
  return nodes * 3 * sizeof(double) + cells * (static_cast<uint64_t>(core::VertsPerCell(type)) + 1) * sizeof(int32_t);
}

namespace {

template <typename T>
void HashArray(EVP_MD_CTX* ctx, const T* data, size_t n) {
  if constexpr (std::endian::native == std::endian::little) {
    EVP_DigestUpdate(ctx, data, n * sizeof(T));
  } else {
    unsigned char buffer[4096];
    size_t used = 0;
    for (size_t i = 0; i < n; ++i) {
      unsigned char bytes[sizeof(T)];
      std::memcpy(bytes, &data[i], sizeof(T));
      for (size_t b = 0; b < sizeof(T); ++b) buffer[used++] = bytes[sizeof(T) - 1 - b];
      if (used + sizeof(T) > sizeof(buffer)) {
        EVP_DigestUpdate(ctx, buffer, used);
        used = 0;
      }
    }
    EVP_DigestUpdate(ctx, buffer, used);
  }
}

}  // namespace

std::array<uint8_t, 32> MeshSha256(const core::Mesh& mesh) {
  std::array<uint8_t, 32> digest{};
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  const uint8_t type = static_cast<uint8_t>(CellTypeToProto(mesh.cell_type));
  const uint64_t counts[2] = {static_cast<uint64_t>(mesh.nverts()), static_cast<uint64_t>(mesh.ncells())};
  HashArray(ctx, &type, 1);
  HashArray(ctx, counts, 2);
  HashArray(ctx, mesh.coords.data(), mesh.coords.size());
  HashArray(ctx, mesh.cell2verts.data(), mesh.cell2verts.size());
  HashArray(ctx, mesh.cell_blocks.data(), mesh.cell_blocks.size());
  unsigned int size = 0;
  EVP_DigestFinal_ex(ctx, digest.data(), &size);
  EVP_MD_CTX_free(ctx);
  return digest;
}

std::string ToHex(const std::string& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * bytes.size());
  for (unsigned char c : bytes) {
    hex.push_back(kDigits[c >> 4]);
    hex.push_back(kDigits[c & 15]);
  }
  return hex;
}

}  // namespace meshadapt::wire
