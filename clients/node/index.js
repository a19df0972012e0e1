// SPDX-License-Identifier: Apache-2.0
// Node.js client of meshadapt.v1: flat typed arrays in, the coarsened mesh and its diagnostics out.
//
// The wire rules (chunk sizes, array order, offsets, the checksum) are those of proto/wire/mesh_wire.cc,
// so a request from here is cut into the same messages as one from the C++ client. The .proto is loaded at
// run time (@grpc/proto-loader), from the repository (or $MESHADAPT_PROTO).
'use strict';

const crypto = require('node:crypto');
const path = require('node:path');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');
const vtu = require('./vtu');

const PROTO =
  process.env.MESHADAPT_PROTO || path.join(__dirname, '..', '..', 'proto', 'meshadapt', 'v1', 'meshadapt.proto');
const definition = protoLoader.loadSync(PROTO, {
  keepCase: true,
  longs: Number,
  enums: String,
  bytes: Buffer,
  defaults: true,
  oneofs: true,
});
const v1 = grpc.loadPackageDefinition(definition).meshadapt.v1;

const DEFAULT_CHUNK_BYTES = 1 << 20;
const MIN_CHUNK_BYTES = 1024;
// Tag, length and offset fields of a chunk inside its CoarsenRequest at their largest (mesh_wire.cc).
const CHUNK_FRAMING = 128;
// A FieldSlice's tag, length, field index, offset and packed-array header, at most (mesh_wire.cc).
const SLICE_FRAMING = 32;
const VERTS_PER_CELL = { QUAD4: 4, HEX8: 8 };
const CELL_TYPE_NUMBER = { QUAD4: 1, HEX8: 2 };
const STAGES = {
  STAGE_QUEUED: 'queued',
  STAGE_VALIDATING: 'validating',
  STAGE_COARSENING: 'coarsening',
  STAGE_SENDING: 'sending',
};

// A failed call: `code` is the gRPC status name ('INVALID_ARGUMENT', ...; 'DATA_LOSS' for a bad reply).
class MeshAdaptError extends Error {
  constructor(code, details) {
    super(`${code}: ${details}`);
    this.name = 'MeshAdaptError';
    this.code = code;
    this.details = details;
  }
}

const STATUS_NAMES = Object.fromEntries(Object.entries(grpc.status).map(([name, n]) => [n, name]));

function fromGrpcError(err) {
  return new MeshAdaptError(STATUS_NAMES[err.code] || 'UNKNOWN', err.details || err.message);
}

// The mesh's canonical little-endian bytes, the layout meshadapt.proto's checksum covers: u8 cell type,
// u64 node count, u64 cell count, f64 coordinates (x y z per node), u32 connectivity, i32 block ids.
function canonicalBytes(mesh) {
  const head = Buffer.alloc(17);
  head.writeUInt8(CELL_TYPE_NUMBER[mesh.cellType], 0);
  head.writeBigUInt64LE(BigInt(mesh.coords.length / 3), 1);
  head.writeBigUInt64LE(BigInt(mesh.blockIds.length), 9);
  const le = (typed) => {
    const bytes = Buffer.from(typed.buffer, typed.byteOffset, typed.byteLength);
    if (require('node:os').endianness() === 'LE') return bytes;
    const copy = Buffer.from(bytes);
    if (typed.BYTES_PER_ELEMENT === 8) copy.swap64();
    else copy.swap32();
    return copy;
  };
  return Buffer.concat([
    head,
    le(Float64Array.from(mesh.coords)),
    le(Uint32Array.from(mesh.cells)),
    le(Int32Array.from(mesh.blockIds)),
  ]);
}

function varintSize(v) {
  let n = 1;
  while (v >= 0x80) {
    v = Math.floor(v / 128);
    n++;
  }
  return n;
}

// Protobuf encodes a negative int32 as a 10-byte varint.
const int32VarintSize = (v) => (v < 0 ? 10 : varintSize(v));

// mesh_wire.cc's MeshChunker: coordinates, connectivity, block ids, then the target sizes of a per-node /
// per-cell size field (Float64Array, optional), in order, several arrays per chunk where one ends, each
// chunk's CoarsenRequest at most maxChunkBytes. Each chunk carries `valuesDone`, the values cut so far
// (a non-enumerable property, not sent).
function* chunks(mesh, maxChunkBytes, targetSizes, fieldValues = []) {
  const payload = Math.max(maxChunkBytes, MIN_CHUNK_BYTES) - CHUNK_FRAMING;
  const arrays = [mesh.coords, mesh.cells, mesh.blockIds, targetSizes || new Float64Array(0)];
  const sizeOf = [null, varintSize, int32VarintSize, null];
  const fields = ['coordinates', 'connectivity', 'block_ids', 'target_sizes'];
  const done = [0, 0, 0, 0];
  let sequence = 0;
  const fieldDone = fieldValues.map(() => 0);
  const fieldsLeft = () => fieldDone.some((d, f) => d < fieldValues[f].length);
  while (done.some((d, a) => d < arrays[a].length) || fieldsLeft()) {
    const chunk = { sequence: sequence++ };
    let budget = payload;
    let full = false;
    for (let a = 0; a < 4; a++) {
      const values = arrays[a];
      if (done[a] >= values.length) continue;
      let end = done[a];
      if (a === 0 || a === 3) {
        end += Math.min(values.length - done[a], Math.floor(budget / 8));
        budget -= 8 * (end - done[a]);
      } else {
        while (end < values.length) {
          const size = sizeOf[a](values[end]);
          if (size > budget) break;
          budget -= size;
          end++;
        }
      }
      if (end > done[a]) {
        chunk[`${fields[a]}_offset`] = done[a];
        chunk[fields[a]] = Array.from(values.subarray(done[a], end));
        done[a] = end;
      }
      if (done[a] < values.length) {
        full = true;
        break;
      }
    }
    // Field values (MeshHeader.fields order) last, one FieldSlice per field per chunk.
    for (let f = 0; !full && f < fieldValues.length; f++) {
      const values = fieldValues[f];
      if (fieldDone[f] >= values.length) continue;
      if (budget < SLICE_FRAMING + 8) break;
      budget -= SLICE_FRAMING;
      const n = Math.min(values.length - fieldDone[f], Math.floor(budget / 8));
      if (!chunk.field_values) chunk.field_values = [];
      chunk.field_values.push({ field: f, offset: fieldDone[f], values: Array.from(values.subarray(fieldDone[f], fieldDone[f] + n)) });
      fieldDone[f] += n;
      budget -= 8 * n;
      if (fieldDone[f] < values.length) break;
    }
    Object.defineProperty(chunk, 'valuesDone', {
      value: done.reduce((x, y) => x + y, 0) + fieldDone.reduce((x, y) => x + y, 0),
    });
    yield chunk;
  }
}

// A TLS file's PEM text, as the C++ client reads it: gRPC takes an empty root set for "the public roots",
// so an empty, unreadable or non-PEM tlsCa would silently trust every public CA. A Buffer is taken as is.
function readPem(what, file) {
  const fs = require('node:fs');
  if (Buffer.isBuffer(file)) {
    if (!file.includes('-----BEGIN ')) throw new TypeError(`${what}: the Buffer holds no PEM block (-----BEGIN ...)`);
    return file;
  }
  if (!file) throw new TypeError(`${what}: no file given`);
  let content;
  try {
    if (fs.statSync(file).isDirectory()) throw new TypeError(`${what}: ${file} is a directory, not a PEM file`);
    content = fs.readFileSync(file);
  } catch (e) {
    if (e instanceof TypeError) throw e;
    throw new TypeError(`${what}: cannot read ${file}`);
  }
  if (!content.includes('-----BEGIN ')) {
    throw new TypeError(`${what}: ${file} ${content.length === 0 ? 'is empty' : 'holds no PEM block (-----BEGIN ...)'}`);
  }
  return content;
}

function need(params, key, what) {
  if (params[key] === undefined) throw new TypeError(`${what}: missing ${key}`);
  return Number(params[key]);
}

function corners(box, what) {
  if (!box || (box.length !== 4 && box.length !== 6)) {
    throw new TypeError(`${what} takes [x0, y0, x1, y1] or [x0, y0, z0, x1, y1, z1]`);
  }
  const d = box.length / 2;
  return { min: vec(box.slice(0, d)), max: vec(box.slice(d)) };
}

// sizeField: {box: {box, vIn, vOut, thickness}} | {ball: {center, radius, vIn, vOut, thickness}} |
// {threshold: {distMin, distMax, sizeMin, sizeMax, sigmoid, and one of points | box | sideSetId}}: Gmsh's
// fields, as `meshadapt coarsen --size-box / --size-ball / --size-threshold` (docs/coarsening.md,
// "Size fields").
function sizeFieldProto(field) {
  const kinds = Object.keys(field || {});
  if (kinds.length !== 1 || !['box', 'ball', 'threshold'].includes(kinds[0])) {
    throw new TypeError('sizeField takes one of {box: {...}}, {ball: {...}}, {threshold: {...}}');
  }
  const kind = kinds[0];
  const p = field[kind];
  const what = `sizeField.${kind}`;
  if (kind === 'box') {
    return { box: { ...corners(p.box, `${what}.box`), v_in: need(p, 'vIn', what), v_out: need(p, 'vOut', what),
      thickness: Number(p.thickness || 0) } };
  }
  if (kind === 'ball') {
    if (!p.center) throw new TypeError(`${what}: missing center`);
    return { ball: { center: vec(p.center), radius: need(p, 'radius', what), v_in: need(p, 'vIn', what),
      v_out: need(p, 'vOut', what), thickness: Number(p.thickness || 0) } };
  }
  const t = { dist_min: need(p, 'distMin', what), dist_max: need(p, 'distMax', what),
    size_min: need(p, 'sizeMin', what), size_max: need(p, 'sizeMax', what), sigmoid: !!p.sigmoid };
  const sources = ['points', 'box', 'sideSetId'].filter((k) => p[k] !== undefined);
  if (sources.length !== 1) throw new TypeError(`${what}: give exactly one of points, box, sideSetId`);
  if (p.points) t.points = { points: p.points.map(vec) };
  else if (p.box) t.box = corners(p.box, `${what}.box`);
  else t.side_set_id = Number(p.sideSetId);
  return { threshold: t };
}

// pointData / cellData: {name: flat array of n * k values (k components per node or cell, 1 to 9)}; the names
// in `categorical` are cell fields moved by majority (material ids). Fills header.fields; returns the values
// in that order (Float64Array) for the chunker.
function fieldsToHeader({ pointData, cellData, categorical }, mesh, header) {
  const nodes = mesh.coords.length / 3;
  const ncells = mesh.blockIds.length;
  const cat = new Set(categorical || []);
  const values = [];
  header.fields = [];
  for (const [data, association, count, what] of [[pointData, 'FIELD_ASSOCIATION_POINT', nodes, 'node'],
    [cellData, 'FIELD_ASSOCIATION_CELL', ncells, 'cell']]) {
    for (const [name, array] of Object.entries(data || {})) {
      const v = Float64Array.from(array);
      const components = v.length / count;
      if (!Number.isInteger(components) || components < 1 || components > 9) {
        throw new TypeError(`field '${name}': ${v.length} values for ${count} ${what}s; give 1 to 9 per ${what}`);
      }
      if (header.fields.some((f) => f.name === name)) throw new TypeError(`field '${name}' is given twice`);
      if (cat.has(name) && association !== 'FIELD_ASSOCIATION_CELL') {
        throw new TypeError(`field '${name}': categorical is for cellData`);
      }
      header.fields.push({ name, association, components,
        kind: cat.has(name) ? 'FIELD_KIND_CATEGORICAL' : 'FIELD_KIND_UNSPECIFIED' });
      values.push(v);
    }
  }
  for (const name of cat) {
    if (!header.fields.some((f) => f.name === name)) throw new TypeError(`categorical names no field: ${name}`);
  }
  return values;
}

// sets: {sideSets: [{id, name, cells, localFacets}], nodeSets: [{id, name, nodes}], blockNames: {id: name}}.
function setsProto(sets) {
  const out = { side_sets: [], node_sets: [], block_names: {} };
  for (const s of sets.sideSets || []) {
    if (s.cells.length !== s.localFacets.length) {
      throw new TypeError(`side set ${s.id}: cells and localFacets must have the same length`);
    }
    out.side_sets.push({ id: s.id, name: s.name || '', cells: Array.from(s.cells), local_facets: Array.from(s.localFacets) });
  }
  for (const s of sets.nodeSets || []) out.node_sets.push({ id: s.id, name: s.name || '', nodes: Array.from(s.nodes) });
  for (const [id, name] of Object.entries(sets.blockNames || {})) out.block_names[id] = String(name);
  return out;
}

function setsFromProto(sets) {
  return {
    sideSets: sets.side_sets.map((s) => ({ id: s.id, name: s.name, cells: Uint32Array.from(s.cells),
      localFacets: Uint32Array.from(s.local_facets) })),
    nodeSets: sets.node_sets.map((s) => ({ id: s.id, name: s.name, nodes: Uint32Array.from(s.nodes) })),
    blockNames: Object.fromEntries(Object.entries(sets.block_names).map(([id, name]) => [Number(id), name])),
  };
}

// Accepts nested ([[n0, n1, n2, n3], ...]) or flat arrays; returns flat typed arrays and the cell type.
function meshArrays(cells, coords, blockIds, cellType) {
  const nested = cells.length > 0 && typeof cells[0] !== 'number';
  let k = nested ? cells[0].length : VERTS_PER_CELL[cellType];
  if (!nested && !k) throw new TypeError("flat cells need cellType: 'QUAD4' or 'HEX8'");
  if (k !== 4 && k !== 8) throw new TypeError('cells must have 4 (QUAD4) or 8 (HEX8) node ids each');
  const flatCells = nested ? Uint32Array.from(cells.flat()) : Uint32Array.from(cells);
  if (flatCells.length % k !== 0) throw new TypeError(`cells: ${flatCells.length} ids is not a multiple of ${k}`);
  let flatCoords;
  if (coords.length > 0 && typeof coords[0] !== 'number') {
    flatCoords = new Float64Array(coords.length * 3);
    coords.forEach((p, i) => {
      flatCoords[3 * i] = p[0];
      flatCoords[3 * i + 1] = p[1];
      flatCoords[3 * i + 2] = p.length > 2 ? p[2] : 0;
    });
  } else {
    flatCoords = Float64Array.from(coords);
    if (flatCoords.length % 3 !== 0) throw new TypeError('flat coords need 3 values (x y z) per node');
  }
  const ncells = flatCells.length / k;
  const blocks = blockIds ? Int32Array.from(blockIds) : new Int32Array(ncells);
  if (blocks.length !== ncells) throw new TypeError('blockIds must hold one id per cell');
  return { cellType: k === 4 ? 'QUAD4' : 'HEX8', cells: flatCells, coords: flatCoords, blockIds: blocks };
}

function vec(p) {
  return { x: p[0], y: p[1], z: p.length > 2 ? p[2] : 0 };
}

function region({ box, sphere, cellIds, blocks }) {
  const given = [box, sphere, cellIds, blocks].filter((r) => r !== undefined && r !== null);
  if (given.length !== 1) throw new TypeError('give exactly one region: box, sphere, cellIds or blocks');
  if (box) {
    if (box.length !== 4 && box.length !== 6) throw new TypeError('box takes [x0, y0, x1, y1] or [x0, y0, z0, x1, y1, z1]');
    const d = box.length / 2;
    return { box: { min: vec(box.slice(0, d)), max: vec(box.slice(d)) } };
  }
  if (sphere) {
    if (sphere.length !== 3 && sphere.length !== 4) throw new TypeError('sphere takes [cx, cy, r] or [cx, cy, cz, r]');
    return { sphere: { center: vec(sphere.slice(0, -1)), radius: sphere[sphere.length - 1] } };
  }
  if (cellIds) {
    // Consecutive ids as ranges, in the list's order, as the C++ client sends them.
    const ranges = [];
    for (let i = 0; i < cellIds.length; ) {
      let j = i + 1;
      while (j < cellIds.length && cellIds[j] === cellIds[j - 1] + 1) j++;
      ranges.push({ first: cellIds[i], last: cellIds[j - 1] });
      i = j;
    }
    return { cells: { ids: [], ranges } };
  }
  return { blocks: { block_ids: Array.from(blocks) } };
}

const NAMES = ['coordinates', 'connectivity', 'block_ids', 'old_nodes_to_new_nodes', 'new_cells_to_old_cells'];

// mesh_wire.cc's MeshAssembler for the reply: sequence numbers without gaps, each array's offset equal to
// what has arrived, no array longer than the header announces.
class Assembler {
  constructor(header, inputNodes) {
    const type = header.cell_type.replace('CELL_TYPE_', '');
    if (!VERTS_PER_CELL[type]) throw new Error(`output_mesh has cell type ${header.cell_type}`);
    this.cellType = type;
    this.provenance = header.provenance;
    this.inputNodes = inputNodes;
    this.cellCount = header.cell_count;
    const p = header.provenance ? 1 : 0;
    this.total = [3 * header.node_count, VERTS_PER_CELL[type] * header.cell_count, header.cell_count, p * inputNodes,
      p * header.cell_count];
    const types = [Float64Array, Uint32Array, Int32Array, Int32Array, Int32Array];
    this.arrays = this.total.map((n, a) => new types[a](n));
    this.size = [0, 0, 0, 0, 0];
    this.nextSequence = 0;
    // Fields: name, association, components; values as they arrive.
    this.fields = (header.fields || []).map((f) => {
      const components = Math.max(1, f.components || 0);
      const count = f.association === 'FIELD_ASSOCIATION_POINT' ? header.node_count : header.cell_count;
      return { name: f.name, association: f.association, components, values: new Float64Array(components * count), size: 0 };
    });
  }

  add(chunk) {
    if (chunk.sequence !== this.nextSequence) {
      throw new Error(`chunk ${chunk.sequence} arrived where chunk ${this.nextSequence} was expected`);
    }
    const seq = this.nextSequence++;
    let carried = 0;
    NAMES.forEach((name, a) => {
      const values = chunk[name];
      carried += values.length;
      if (values.length === 0) return;
      if (a >= 3 && !this.provenance) throw new Error(`chunk ${seq} carries ${name} but the header announced none`);
      const offset = chunk[`${name}_offset`];
      if (offset !== this.size[a]) {
        throw new Error(`chunk ${seq} has ${name} at offset ${offset} but ${this.size[a]} values have arrived`);
      }
      if (values.length > this.total[a] - this.size[a]) {
        throw new Error(`chunk ${seq} brings ${name} past the ${this.total[a]} values the header announces`);
      }
      this.arrays[a].set(values, this.size[a]);
      this.size[a] += values.length;
    });
    for (const s of chunk.field_values || []) {
      const f = this.fields[s.field];
      if (!f) throw new Error(`chunk ${seq} carries values of field ${s.field}; the header announces ${this.fields.length}`);
      if (s.offset !== f.size) {
        throw new Error(`chunk ${seq} has field '${f.name}' at offset ${s.offset} but ${f.size} values have arrived`);
      }
      if (s.values.length > f.values.length - f.size) {
        throw new Error(`chunk ${seq} brings field '${f.name}' past the ${f.values.length} values the header announces`);
      }
      f.values.set(s.values, f.size);
      f.size += s.values.length;
      carried += s.values.length;
    }
    if (carried === 0) throw new Error(`chunk ${seq} carries no values`);
  }

  // The share of the announced values that has arrived.
  fraction() {
    const total = this.total.reduce((x, y) => x + y, 0) + this.fields.reduce((x, f) => x + f.values.length, 0);
    const size = this.size.reduce((x, y) => x + y, 0) + this.fields.reduce((x, f) => x + f.size, 0);
    return total === 0 ? 1 : size / total;
  }

  take() {
    NAMES.forEach((name, a) => {
      if (this.size[a] !== this.total[a]) {
        throw new Error(`truncated: ${this.size[a]} of ${this.total[a]} ${name} values arrived`);
      }
    });
    let [coords, cells, blockIds, oldToNew, newToOld] = this.arrays;
    if (!this.provenance) {
      // The mesh came back as it went: both maps are the identity.
      oldToNew = Int32Array.from({ length: this.inputNodes }, (_, i) => i);
      newToOld = Int32Array.from({ length: this.cellCount }, (_, i) => i);
    }
    const pointData = {};
    const cellData = {};
    for (const f of this.fields) {
      if (f.size !== f.values.length) throw new Error(`truncated: ${f.size} of ${f.values.length} values of field '${f.name}'`);
      (f.association === 'FIELD_ASSOCIATION_POINT' ? pointData : cellData)[f.name] = f.values;
    }
    return { cellType: this.cellType, cells, coords, blockIds, oldNodesToNewNodes: oldToNew, newCellsToOldCells: newToOld,
      pointData, cellData };
  }
}

// A channel to one meshadapt-server. target: HOST:PORT. options: timeoutS (per call), chunkBytes,
// tlsCa (the server's CA: turns TLS on), tlsCert / tlsKey (mutual TLS), as PEM Buffers or paths, and
// tlsServerName (the name to check instead of the target's host). An empty, unreadable or non-PEM TLS file,
// or a certificate without its key, throws a TypeError naming it.
class Client {
  constructor(target, options = {}) {
    this.timeoutS = options.timeoutS || 0;
    this.chunkBytes = Math.max(options.chunkBytes || DEFAULT_CHUNK_BYTES, MIN_CHUNK_BYTES);
    // The server sends chunks of at most what we ask for, plus its own small messages.
    const channelOptions = {
      'grpc.max_receive_message_length': this.chunkBytes + (1 << 20),
      'grpc.max_send_message_length': -1,
    };
    const given = (x) => x !== undefined && x !== null;
    let credentials;
    if (given(options.tlsCa)) {
      const ca = readPem('TLS CA', options.tlsCa);
      let key = null;
      let cert = null;
      if (given(options.tlsCert) || given(options.tlsKey)) {
        cert = readPem('TLS client certificate', options.tlsCert);
        key = readPem('TLS client key', options.tlsKey);
      }
      credentials = grpc.credentials.createSsl(ca, key, cert);
      if (options.tlsServerName) channelOptions['grpc.ssl_target_name_override'] = options.tlsServerName;
    } else if (given(options.tlsCert) || given(options.tlsKey)) {
      throw new TypeError("a TLS client certificate needs the server's CA as well (tlsCa)");
    } else {
      credentials = grpc.credentials.createInsecure();
    }
    this.stub = new v1.MeshAdaptService(target, credentials, channelOptions);
  }

  close() {
    this.stub.close();
  }

  deadline() {
    return this.timeoutS > 0 ? { deadline: new Date(Date.now() + this.timeoutS * 1000) } : {};
  }

  serverInfo() {
    return new Promise((resolve, reject) => {
      this.stub.GetServerInfo({}, this.deadline(), (err, response) => {
        if (err) reject(fromGrpcError(err));
        else {
          response.supported_cell_types = response.supported_cell_types.map(String);
          resolve(response);
        }
      });
    });
  }

  // Coarsens the mesh inside the region (exactly one of box, sphere, cellIds, blocks; see `meshadapt
  // coarsen`). cells: nested [[...4 or 8 ids], ...] or flat with cellType; coords: nested [[x, y(, z)], ...]
  // or flat x y z; blockIds: one per cell (default 0). Resolves to {cellType, cells, coords, blockIds,
  // oldNodesToNewNodes, newCellsToOldCells, diagnostics, warnings, summary, sha256} (flat typed arrays);
  // rejects with MeshAdaptError carrying the server's status name, TypeError for bad arguments.
  // In place of the region, a size field (levels is then the most levels, 0: 8): sizeField (see
  // sizeFieldProto), nodeSizes (one target per node) or cellSizes (one per cell), hgrad (the gradation;
  // diagnostics.size_fit has the size-fit report: cell_fit, edge_fit, asked_*, gradation). sets: the mesh's side sets,
  // node sets and block names (see setsProto), carried through and resolved as result.sets.
  // onProgress(stage, fraction): 'uploading' as the request's chunks go out, then the server's 'queued',
  // 'validating', 'coarsening', and 'sending' as the output arrives.
  async coarsen(cells, coords, options = {}) {
    return this.call(cells, coords, options, null);
  }

  // Refines the mesh conformingly (`meshadapt refine`, header.operation REFINE) inside the region (box,
  // sphere, cellIds, blocks) or where cells are larger than sizeRatio (default sqrt 2) x the target of
  // sizeField / nodeSizes / cellSizes. levels: 1 to 8 (0 or unset: 1 for a region, 3 with a size field);
  // smoothing: of the template nodes (default true). Other options as coarsen (blockIds, sets, pointData /
  // cellData, featureAngleDeg, hausd, dryRun, onProgress, requestId). result.diagnostics.refine holds
  // cells_refined, cells_templated and level_region_cells.
  async refine(cells, coords, options = {}) {
    const refine = { levels: options.levels || 0 };
    if (options.sizeRatio !== undefined) refine.size_ratio = options.sizeRatio;
    if (options.smoothing !== undefined) refine.smoothing = !!options.smoothing;
    return this.call(cells, coords, options, { operation: 'OPERATION_REFINE', refine, levels: 0 });
  }

  // Adapts the mesh to one size field in both directions (`meshadapt adapt`, header.operation ADAPT):
  // sizeField / nodeSizes / cellSizes required, no region. rounds (0: 3, at most 16) of coarsening
  // (coarsenLevels, 0: 8) then refinement (refineLevels, 0: 3) while the size fit improves. Other options as
  // coarsen. result.diagnostics.adapt holds fit_before, fit_after and the rounds.
  async adapt(cells, coords, options = {}) {
    const refine = { levels: options.refineLevels || 0, rounds: options.rounds || 0 };
    return this.call(cells, coords, options, { operation: 'OPERATION_ADAPT', refine, levels: options.coarsenLevels || 0 });
  }

  // One Coarsen call; op: null for coarsening, else {operation, refine, levels} (header fields 20, 21 and
  // options.levels).
  async call(cells, coords, options, op) {
    const mesh = meshArrays(cells, coords, options.blockIds, options.cellType);
    const header = {
      mesh: { cell_type: `CELL_TYPE_${mesh.cellType}`, node_count: mesh.coords.length / 3, cell_count: mesh.blockIds.length },
      ...(op ? { operation: op.operation, refine: op.refine } : {}),
      options: {
        levels: op ? op.levels : options.levels || 1, dry_run: !!options.dryRun, max_chunk_bytes: this.chunkBytes,
        // --feature-angle / --hausd (docs/coarsening.md "Curved boundaries"); unset: the server's 45 degrees,
        // 0.1 x edge.
        ...(options.featureAngleDeg !== undefined ? { feature_angle_deg: options.featureAngleDeg } : {}),
        hausd: options.hausd || 0,
      },
      request_id: options.requestId || '',
    };
    const regionGiven = ['box', 'sphere', 'cellIds', 'blocks'].some((k) => options[k] !== undefined);
    const fields = ['sizeField', 'nodeSizes', 'cellSizes'].filter((k) => options[k] !== undefined && options[k] !== null);
    if (fields.length > 1) throw new TypeError('give at most one of sizeField, nodeSizes, cellSizes');
    if (fields.length && regionGiven) throw new TypeError('a size field replaces the region: give one or the other');
    let targetSizes = null;
    if (options.sizeField) {
      header.size_field = sizeFieldProto(options.sizeField);
    } else if (fields.length) {
      const perNode = fields[0] === 'nodeSizes';
      targetSizes = Float64Array.from(options[fields[0]]);
      const want = perNode ? mesh.coords.length / 3 : mesh.blockIds.length;
      if (targetSizes.length !== want) {
        throw new TypeError(`${fields[0]}: ${targetSizes.length} values for ${want} ${perNode ? 'nodes' : 'cells'}`);
      }
      header.size_field = perNode ? { node_values: {} } : { cell_values: {} };
    } else if (!options.dryRun || regionGiven) {
      header.region = region(options);
    }
    // --hgrad: the size field's gradation (> 1; 0: off; unset: the server's 2).
    if (options.hgrad !== undefined && options.hgrad !== null) {
      if (!fields.length) throw new TypeError('hgrad goes with a size field (sizeField, nodeSizes or cellSizes)');
      header.size_field.hgrad = options.hgrad;
    }
    if (options.sets) header.mesh.sets = setsProto(options.sets);
    const fieldValues = fieldsToHeader(options, mesh, header.mesh);
    const call = this.stub.Coarsen(this.deadline());
    const reply = new Promise((resolve, reject) => {
      let assembler = null;
      let diagnostics = null;
      let summary = null;
      let protocol = null;
      let outSets = null;
      call.on('data', (response) => {
        if (protocol) return;
        try {
          switch (response.event) {
            case 'progress':
              if (options.onProgress) {
                options.onProgress(STAGES[response.progress.stage] || 'unspecified', response.progress.fraction);
              }
              break;
            case 'diagnostics':
              diagnostics = response.diagnostics;
              break;
            case 'output_mesh':
              assembler = new Assembler(response.output_mesh, mesh.coords.length / 3);
              outSets = setsFromProto(response.output_mesh.sets || { side_sets: [], node_sets: [], block_names: {} });
              break;
            case 'output_chunk':
              if (!assembler) throw new Error('output chunk before the output mesh header');
              assembler.add(response.output_chunk);
              if (options.onProgress) options.onProgress('sending', assembler.fraction());
              break;
            case 'summary':
              summary = response.summary;
              break;
            default:
              break;
          }
        } catch (e) {
          protocol = new MeshAdaptError('DATA_LOSS', `bad reply from the server: ${e.message}`);
          call.cancel();
        }
      });
      call.on('error', (err) => reject(protocol || fromGrpcError(err)));
      call.on('end', () => {
        if (protocol) return reject(protocol);
        if (!assembler || !diagnostics || !summary) {
          return reject(
            new MeshAdaptError('DATA_LOSS', "the server's reply lacks the output mesh, the diagnostics or the summary"));
        }
        // A server older than the operation field ignores it and coarsens: no refine / adapt diagnostics.
        const opKey = op && (op.operation === 'OPERATION_REFINE' ? 'refine' : 'adapt');
        if (opKey && !diagnostics.coarsen[opKey]) {
          return reject(new MeshAdaptError('UNIMPLEMENTED',
            `the server does not know operation ${opKey} (a meshadapt-server older than it)`));
        }
        let out;
        try {
          out = assembler.take();
        } catch (e) {
          return reject(new MeshAdaptError('DATA_LOSS', `bad reply from the server: ${e.message}`));
        }
        const digest = crypto.createHash('sha256').update(canonicalBytes(out)).digest();
        if (!digest.equals(summary.output_sha256)) {
          return reject(new MeshAdaptError('DATA_LOSS', "the output mesh does not match the server's SHA-256"));
        }
        summary.output_sha256 = digest.toString('hex');
        resolve({ ...out, diagnostics: diagnostics.coarsen, warnings: diagnostics.warnings, summary,
          sha256: summary.output_sha256, sets: outSets,
          fieldTransfers: Object.fromEntries((diagnostics.coarsen.field_transfers || []).map((r) => [r.name, r])) });
      });
    });
    // Writes respect flow control; a write after the server has failed the call is dropped (its status says why).
    const send = async () => {
      const write = (message) =>
        call.write(message) ? Promise.resolve() : new Promise((resolve) => call.once('drain', resolve));
      await write({ header });
      const values = mesh.coords.length + mesh.cells.length + mesh.blockIds.length + (targetSizes ? targetSizes.length : 0) +
        fieldValues.reduce((x, v) => x + v.length, 0);
      for (const chunk of chunks(mesh, this.chunkBytes, targetSizes, fieldValues)) {
        // The share of the request's values handed to gRPC (each write waits for flow control), drawn before
        // the write so 100% comes before the server can have the whole mesh and answer 'queued'.
        if (options.onProgress && values > 0) options.onProgress('uploading', chunk.valuesDone / values);
        await write({ chunk });
      }
      call.end();
    };
    send().catch(() => {});
    return reply;
  }
}

function defaultServer() {
  return process.env.MESHADAPT_SERVER || '127.0.0.1:50051';
}

// One call on a fresh channel. options: as Client.coarsen, plus server (default $MESHADAPT_SERVER or
// 127.0.0.1:50051) and the Client options (timeoutS, chunkBytes, tlsCa, tlsCert, tlsKey, tlsServerName).
async function coarsen(cells, coords, options = {}) {
  const client = new Client(options.server || defaultServer(), options);
  try {
    return await client.coarsen(cells, coords, options);
  } finally {
    client.close();
  }
}

// One refine / adapt call on a fresh channel, options as for coarsen().
async function refine(cells, coords, options = {}) {
  const client = new Client(options.server || defaultServer(), options);
  try {
    return await client.refine(cells, coords, options);
  } finally {
    client.close();
  }
}

async function adapt(cells, coords, options = {}) {
  const client = new Client(options.server || defaultServer(), options);
  try {
    return await client.adapt(cells, coords, options);
  } finally {
    client.close();
  }
}

async function serverInfo(server, options = {}) {
  const client = new Client(server || defaultServer(), options);
  try {
    return await client.serverInfo();
  } finally {
    client.close();
  }
}

module.exports = {
  Client,
  MeshAdaptError,
  coarsen,
  refine,
  adapt,
  serverInfo,
  canonicalBytes,
  chunks,
  readVtu: vtu.readVtu,
  writeVtu: vtu.writeVtu,
  DEFAULT_CHUNK_BYTES,
  MIN_CHUNK_BYTES,
  proto: v1,
};
