// SPDX-License-Identifier: Apache-2.0
#include "proto/wire/mesh_wire.h"

#include <openssl/evp.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/ids.h"
#include "core/validate.h"

namespace meshadapt::wire {
namespace {

// Tag, length and offset fields of a MeshChunk inside its CoarsenRequest / CoarsenResponse, at their largest:
// wrapper tag + length (6), sequence (11), five offsets (55), five packed-field tags + lengths (30).
constexpr size_t kChunkFraming = 128;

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

MeshChunker::MeshChunker(const core::Mesh* mesh, size_t max_chunk_bytes, const Provenance* provenance)
    : mesh_(mesh), provenance_(provenance), payload_bytes_(std::max(max_chunk_bytes, kMinChunkBytes) - kChunkFraming) {}

namespace {

// The five arrays of a MeshChunk, in sending order.
enum Array { kCoords = 0, kConn, kBlocks, kOld2New, kNew2Old };

size_t ZigZagSize(int32_t v) { return VarintSize((static_cast<uint32_t>(v) << 1) ^ static_cast<uint32_t>(v >> 31)); }

}  // namespace

bool MeshChunker::Done() const {
  const size_t sizes[5] = {mesh_->coords.size(), mesh_->cell2verts.size(), mesh_->cell_blocks.size(),
                           provenance_ ? provenance_->old_verts2new_verts.size() : 0,
                           provenance_ ? provenance_->new_cells2old_cells.size() : 0};
  for (int a = 0; a < 5; ++a) {
    if (done_[a] != sizes[a]) return false;
  }
  return true;
}

void MeshChunker::Next(v1::MeshChunk* chunk) {
  chunk->Clear();
  chunk->set_sequence(sequence_++);
  size_t budget = payload_bytes_;
  // Values of a varint array up to the budget, from `begin`.
  auto take = [&budget](const auto& values, size_t begin, auto size_of) {
    size_t end = begin;
    while (end < values.size()) {
      const size_t size = size_of(values[end]);
      if (size > budget) break;
      budget -= size;
      ++end;
    }
    return end;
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
  if (provenance_ == nullptr) return;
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
    if (old2new < o2n.size()) return;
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
}

absl::Status MeshAssembler::Start(const v1::MeshHeader& header, int64_t provenance_nodes) {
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
  // Reserved, not resized: memory is committed as data arrives, and admission has already counted it.
  mesh_.coords.reserve(total_[kCoords]);
  mesh_.cell2verts.reserve(total_[kConn]);
  mesh_.cell_blocks.reserve(total_[kBlocks]);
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
    default:
      return provenance_.new_cells2old_cells.size();
  }
}

absl::Status MeshAssembler::Add(const v1::MeshChunk& chunk) {
  static constexpr const char* kNames[] = {"coordinates", "connectivity", "block_ids", "old_nodes_to_new_nodes",
                                           "new_cells_to_old_cells"};
  if (chunk.sequence() != next_sequence_) {
    return absl::InvalidArgumentError(absl::StrCat("chunk out of order: chunk ", chunk.sequence(),
                                                   " arrived where chunk ", next_sequence_, " was expected"));
  }
  const uint64_t seq = next_sequence_++;
  const size_t sizes[5] = {static_cast<size_t>(chunk.coordinates_size()),
                           static_cast<size_t>(chunk.connectivity_size()), static_cast<size_t>(chunk.block_ids_size()),
                           static_cast<size_t>(chunk.old_nodes_to_new_nodes_size()),
                           static_cast<size_t>(chunk.new_cells_to_old_cells_size())};
  const uint64_t offsets[5] = {chunk.coordinates_offset(), chunk.connectivity_offset(), chunk.block_ids_offset(),
                               chunk.old_nodes_to_new_nodes_offset(), chunk.new_cells_to_old_cells_offset()};
  size_t carried = 0;
  for (int a = 0; a < 5; ++a) {
    carried += sizes[a];
    if (sizes[a] == 0) continue;
    if (a >= kOld2New && !has_provenance_) {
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
  if (carried == 0) return absl::InvalidArgumentError(absl::StrCat("chunk ", seq, " carries no values"));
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
  return absl::OkStatus();
}

bool MeshAssembler::Complete() const {
  for (int a = 0; a < 5; ++a) {
    if (Size(a) != total_[a]) return false;
  }
  return true;
}

absl::StatusOr<core::Mesh> MeshAssembler::Take(Provenance* provenance) {
  static constexpr const char* kNames[] = {"coordinates", "connectivity", "block_ids", "old_nodes_to_new_nodes",
                                           "new_cells_to_old_cells"};
  for (int a = 0; a < 5; ++a) {
    if (Size(a) != total_[a]) {
      return absl::InvalidArgumentError(absl::StrCat("truncated stream: it ended after ", Size(a), " of ", total_[a],
                                                     " ", kNames[a], " values (", next_sequence_, " chunks received)"));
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
  for (const std::string& note : d.notes) out->add_notes(note);
  for (const core::StageTime& t : d.timing) {
    v1::StageTiming* timing = out->add_timing();
    timing->set_stage(t.stage);
    timing->set_ms(t.ms);
  }
  out->set_total_ms(d.total_ms);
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
  d.notes.assign(p.notes().begin(), p.notes().end());
  for (const v1::StageTiming& t : p.timing()) d.timing.push_back({t.stage(), t.ms()});
  d.total_ms = p.total_ms();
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
