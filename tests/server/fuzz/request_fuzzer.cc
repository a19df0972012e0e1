// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: request decoding (the Coarsen stream's state machine and mesh assembly) and mesh
// validation on whatever arrives. Input: a sequence of messages, each a little-endian u16 length and that
// many bytes of a serialized CoarsenRequest. deploy/run-fuzz.sh builds and runs it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "core/region.h"
#include "core/validate.h"
#include "google/protobuf/stubs/logging.h"
#include "meshadapt/v1/meshadapt.pb.h"
#include "proto/wire/mesh_wire.h"
#include "server/proto_convert.h"
#include "tests/testing/mesh_builders.h"

namespace {

using meshadapt::v1::CoarsenRequest;

// Seeds: valid streams for a small quad and hex mesh, written where MESHADAPT_FUZZ_SEEDS points.
void WriteSeeds(const std::string& dir) {
  int index = 0;
  for (const meshadapt::core::Mesh& mesh : {meshadapt::testing::QuadGrid(3, 2), meshadapt::testing::HexGrid(2, 2, 1)}) {
    std::string bytes;
    auto append = [&bytes](const CoarsenRequest& request) {
      const std::string message = request.SerializeAsString();
      bytes.push_back(static_cast<char>(message.size() & 0xff));
      bytes.push_back(static_cast<char>(message.size() >> 8));
      bytes += message;
    };
    CoarsenRequest header;
    *header.mutable_header()->mutable_mesh() = meshadapt::wire::MakeMeshHeader(mesh);
    header.mutable_header()->mutable_region()->mutable_blocks()->add_block_ids(1);
    append(header);
    meshadapt::wire::MeshChunker chunker(&mesh, 1024);
    while (!chunker.Done()) {
      CoarsenRequest chunk;
      chunker.Next(chunk.mutable_chunk());
      append(chunk);
    }
    std::ofstream(dir + "/seed" + std::to_string(index++), std::ios::binary) << bytes;
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  google::protobuf::SetLogHandler(nullptr);  // invalid UTF-8 in strings is expected input, not news
  if (const char* dir = std::getenv("MESHADAPT_FUZZ_SEEDS")) WriteSeeds(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  meshadapt::server::RequestAssembler assembler(size_t{4} << 20);
  size_t at = 0;
  CoarsenRequest request;
  while (at + 2 <= size) {
    const size_t length = data[at] | (static_cast<size_t>(data[at + 1]) << 8);
    at += 2;
    if (length > size - at) break;
    if (!request.ParseFromArray(data + at, static_cast<int>(length))) return 0;
    at += length;
    // Keep allocations bounded: the server admits by these counts before any data arrives.
    if (request.has_header() &&
        (request.header().mesh().node_count() > 100000 || request.header().mesh().cell_count() > 100000)) {
      return 0;
    }
    if (!assembler.Add(request).ok()) return 0;
  }
  absl::StatusOr<meshadapt::core::Mesh> mesh = assembler.Finish();
  if (!mesh.ok()) return 0;
  if (!meshadapt::core::Validate(&*mesh).ok()) return 0;
  if (assembler.spec().region.has_value()) {
    (void)meshadapt::core::SelectRegion(*mesh, *assembler.spec().region);
  }
  (void)meshadapt::wire::MeshSha256(*mesh);
  return 0;
}
