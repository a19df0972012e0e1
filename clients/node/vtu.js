// SPDX-License-Identifier: Apache-2.0
// VTK XML unstructured grids (.vtu) with raw appended data, the encoding `meshadapt convert` and
// `meshadapt coarsen` write by default (not --compress, --ascii or --base64): enough to hand the bundled
// examples to the client and look at its output in ParaView. Values are read and written exactly.
'use strict';

const fs = require('node:fs');

const VTK_QUAD = 9;
const VTK_HEXAHEDRON = 12;
const TYPES = {
  Int8: [1, 'getInt8'],
  UInt8: [1, 'getUint8'],
  Int16: [2, 'getInt16'],
  UInt16: [2, 'getUint16'],
  Int32: [4, 'getInt32'],
  UInt32: [4, 'getUint32'],
  Int64: [8, 'getBigInt64'],
  UInt64: [8, 'getBigUint64'],
  Float32: [4, 'getFloat32'],
  Float64: [8, 'getFloat64'],
};
// meshadapt's readers take the block id from the first of these cell data arrays.
const TAG_NAMES = ['gmsh:physical', 'MaterialIds', 'CellEntityIds', 'block_id'];

function attributes(tag) {
  const out = {};
  for (const m of tag.matchAll(/([\w:]+)="([^"]*)"/g)) out[m[1]] = m[2];
  return out;
}

// {cellType: 'QUAD4' | 'HEX8', cells: Uint32Array, coords: Float64Array (x y z per node), blockIds:
// Int32Array} of the file's quads or hexahedra (its highest-dimensional cells, in file order); lower-
// dimensional cells (boundary lines, faces) are skipped.
function readVtu(path) {
  const data = fs.readFileSync(path);
  const marker = data.indexOf('<AppendedData');
  if (marker < 0) throw new Error(`${path}: no <AppendedData>: only raw appended .vtu files are read here`);
  const xml = data.subarray(0, marker).toString('latin1');
  const appended = attributes(data.subarray(marker, data.indexOf('>', marker)).toString('latin1'));
  if (appended.encoding !== 'raw') throw new Error(`${path}: AppendedData encoding "${appended.encoding}", expected raw`);
  const root = attributes(xml.match(/<VTKFile\b[^>]*>/)[0]);
  if (root.compressor) throw new Error(`${path}: compressed (${root.compressor}); write it without --compress`);
  if ((root.byte_order || 'LittleEndian') !== 'LittleEndian') throw new Error(`${path}: big-endian data`);
  const headerBytes = root.header_type === 'UInt64' ? 8 : 4;
  const start = data.indexOf('_', marker) + 1;
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);

  const arrays = {};
  let section = null;
  for (const m of xml.matchAll(/<(\/?)(Points|Cells|CellData|PointData|DataArray)\b([^>]*)>/g)) {
    if (m[2] !== 'DataArray') {
      section = m[1] ? null : m[2];
      continue;
    }
    const a = attributes(m[3]);
    if (a.format !== 'appended') throw new Error(`${path}: DataArray ${a.Name} is ${a.format}, expected appended`);
    const [size, getter] = TYPES[a.type] || [];
    if (!size) throw new Error(`${path}: DataArray ${a.Name} has type ${a.type}`);
    const at = start + Number(a.offset);
    const bytes = headerBytes === 8 ? Number(view.getBigUint64(at, true)) : view.getUint32(at, true);
    const values = new Array(bytes / size);
    for (let i = 0; i < values.length; i++) values[i] = Number(view[getter](at + headerBytes + i * size, true));
    arrays[`${section}/${a.Name}`] = values;
  }
  const points = arrays['Points/Points'] || arrays[Object.keys(arrays).find((k) => k.startsWith('Points/'))];
  const conn = arrays['Cells/connectivity'];
  const offsets = arrays['Cells/offsets'];
  const types = arrays['Cells/types'];
  if (!points || !conn || !offsets || !types) throw new Error(`${path}: missing points or cell arrays`);
  const top = types.includes(VTK_HEXAHEDRON) ? VTK_HEXAHEDRON : VTK_QUAD;
  const tagName = TAG_NAMES.find((n) => arrays[`CellData/${n}`]);
  const tags = tagName ? arrays[`CellData/${tagName}`] : null;
  const cells = [];
  const blockIds = [];
  types.forEach((type, c) => {
    if (type === top) {
      for (let i = c ? offsets[c - 1] : 0; i < offsets[c]; i++) cells.push(conn[i]);
      blockIds.push(tags ? tags[c] : 0);
    }
  });
  if (blockIds.length === 0) throw new Error(`${path}: no quad or hexahedron cells`);
  return {
    cellType: top === VTK_QUAD ? 'QUAD4' : 'HEX8',
    cells: Uint32Array.from(cells),
    coords: Float64Array.from(points),
    blockIds: Int32Array.from(blockIds),
  };
}

// Writes {cellType, cells, coords, blockIds} (as readVtu returns, or a coarsen result) as a raw appended
// .vtu with cell data block_id.
function writeVtu(path, mesh) {
  const k = mesh.cellType === 'HEX8' ? 8 : 4;
  const ncells = mesh.blockIds.length;
  const nnodes = mesh.coords.length / 3;
  const blocks = [
    ['Float64', 'Points', Buffer.from(Float64Array.from(mesh.coords).buffer), ' NumberOfComponents="3"'],
    ['Int64', 'connectivity', Buffer.from(BigInt64Array.from(mesh.cells, BigInt).buffer), ''],
    ['Int64', 'offsets', Buffer.from(BigInt64Array.from({ length: ncells }, (_, c) => BigInt(k * (c + 1))).buffer), ''],
    ['UInt8', 'types', Buffer.alloc(ncells, k === 8 ? VTK_HEXAHEDRON : VTK_QUAD), ''],
    ['Int32', 'block_id', Buffer.from(Int32Array.from(mesh.blockIds).buffer), ''],
  ];
  let offset = 0;
  const tags = blocks.map(([type, name, bytes, extra]) => {
    const tag = `<DataArray type="${type}" Name="${name}"${extra} format="appended" offset="${offset}"/>`;
    offset += 8 + bytes.length;
    return tag;
  });
  const xml =
    '<?xml version="1.0"?>\n' +
    '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n' +
    '  <UnstructuredGrid>\n' +
    `    <Piece NumberOfPoints="${nnodes}" NumberOfCells="${ncells}">\n` +
    `      <Points>\n        ${tags[0]}\n      </Points>\n` +
    `      <Cells>\n        ${tags.slice(1, 4).join('\n        ')}\n      </Cells>\n` +
    `      <CellData Scalars="block_id">\n        ${tags[4]}\n      </CellData>\n` +
    '    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding="raw">\n   _';
  const parts = [Buffer.from(xml, 'latin1')];
  for (const [, , bytes] of blocks) {
    const size = Buffer.alloc(8);
    size.writeBigUInt64LE(BigInt(bytes.length));
    parts.push(size, bytes);
  }
  parts.push(Buffer.from('\n  </AppendedData>\n</VTKFile>\n', 'latin1'));
  fs.writeFileSync(path, Buffer.concat(parts));
}

module.exports = { readVtu, writeVtu };
