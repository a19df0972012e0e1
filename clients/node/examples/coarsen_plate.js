#!/usr/bin/env node
// SPDX-License-Identifier: Apache-2.0
// Coarsens the bundled plate on a meshadapt-server and writes the result as .vtu.
//   node clients/node/examples/coarsen_plate.js [--server HOST:PORT] [--in IN.vtu] [--out OUT.vtu]
// IN is a raw appended .vtu, as `meshadapt convert deploy/examples/plate_with_hole.msh IN.vtu` writes it.
'use strict';

const path = require('node:path');
const { parseArgs } = require('node:util');
const ma = require('..');

const root = path.join(__dirname, '..', '..', '..');
const { values } = parseArgs({
  options: {
    server: { type: 'string', default: process.env.MESHADAPT_SERVER || '127.0.0.1:50051' },
    in: { type: 'string', default: path.join(root, 'build', 'examples', 'plate_with_hole.vtu') },
    out: { type: 'string', default: path.join(root, 'build', 'examples', 'plate_with_hole_coarse_node.vtu') },
    box: { type: 'string', default: '2.6,0.1,3.9,1.9' },
    levels: { type: 'string', default: '2' },
  },
});

async function main() {
  const mesh = ma.readVtu(values.in);
  const result = await ma.coarsen(mesh.cells, mesh.coords, {
    cellType: mesh.cellType,
    blockIds: mesh.blockIds,
    box: values.box.split(',').map(Number),
    levels: Number(values.levels),
    server: values.server,
    timeoutS: 60,
  });
  ma.writeVtu(values.out, result);
  const d = result.diagnostics;
  for (const note of d.notes) console.log(`note: ${note}`);
  console.log(
    `${values.in} -> ${values.out}: cells ${d.input_cells} -> ${d.output_cells}, region cells ` +
      `${d.region_cells_before} -> ${d.region_cells_after}, min scaled Jacobian ` +
      `${d.min_scaled_jacobian_after.toFixed(4)}, sha256 ${result.sha256.slice(0, 16)}...`);
}

main().catch((e) => {
  console.error(`coarsen_plate: ${e.message}`);
  process.exit(1);
});
