// SPDX-License-Identifier: Apache-2.0
// The Node.js client against a real meshadapt-server on 127.0.0.1:0 (MESHADAPT_SERVER_BIN), checked
// against the C++ client (MESHADAPT_CLI coarsen --server).
'use strict';

const assert = require('node:assert/strict');
const { spawn, execFileSync } = require('node:child_process');
const crypto = require('node:crypto');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { after, before, describe, test } = require('node:test');
const ma = require('..');

const root = path.join(__dirname, '..', '..', '..');
const SERVER_BIN = process.env.MESHADAPT_SERVER_BIN || path.join(root, 'build', 'bin', 'meshadapt-server');
const CLI = process.env.MESHADAPT_CLI || path.join(root, 'build', 'bin', 'meshadapt');
const PLATE = path.join(root, 'deploy', 'examples', 'plate_with_hole.msh');
// The quick start's region: the right half of the plate, two levels.
const BOX = [2.6, 0.1, 3.9, 1.9];
const LEVELS = 2;

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'meshadapt_node_'));
let server;
let address;

// An nx x ny grid of unit quads, counter-clockwise, as nested arrays.
function grid(nx, ny) {
  const coords = [];
  for (let j = 0; j <= ny; j++) for (let i = 0; i <= nx; i++) coords.push([i, j]);
  const cells = [];
  for (let j = 0; j < ny; j++) {
    for (let i = 0; i < nx; i++) {
      const v = j * (nx + 1) + i;
      cells.push([v, v + 1, v + nx + 2, v + nx + 1]);
    }
  }
  return { cells, coords };
}

const bytes = (typed) => Buffer.from(typed.buffer, typed.byteOffset, typed.byteLength);

before(async () => {
  const portFile = path.join(tmp, 'port');
  const log = fs.openSync(path.join(tmp, 'server.log'), 'w');
  server = spawn(SERVER_BIN, ['--listen', '127.0.0.1:0', '--port-file', portFile, '--workers', '2'], {
    stdio: ['ignore', log, log],
  });
  const deadline = Date.now() + 15000;
  let port = 0;
  while (!port && Date.now() < deadline) {
    if (server.exitCode !== null) throw new Error(`meshadapt-server exited with ${server.exitCode}`);
    const text = fs.existsSync(portFile) ? fs.readFileSync(portFile, 'utf8').trim() : '';
    port = /^\d+$/.test(text) ? Number(text) : 0;
    await new Promise((r) => setTimeout(r, 50));
  }
  if (!port) throw new Error('meshadapt-server did not write its port');
  address = `127.0.0.1:${port}`;
});

after(async () => {
  const exited = new Promise((resolve) => server.once('exit', resolve));
  server.kill('SIGTERM');
  const code = await exited;
  fs.rmSync(tmp, { recursive: true, force: true });
  assert.equal(code, 0, 'meshadapt-server exits 0 after SIGTERM');
});

describe('the bundled example, as the C++ client coarsens it', () => {
  test('gives the same mesh byte for byte', async () => {
    const input = path.join(tmp, 'plate.vtu');
    const cppOut = path.join(tmp, 'cpp.vtu');
    const report = path.join(tmp, 'cpp.json');
    // Node has no Gmsh reader: the CLI converts the example to a raw appended .vtu (values stored exactly).
    execFileSync(CLI, ['convert', PLATE, input]);
    execFileSync(CLI, ['coarsen', PLATE, cppOut, '--box', BOX.join(','), '--levels', String(LEVELS), '--server',
      address, '--report', report]);
    const mesh = ma.readVtu(input);
    assert.equal(mesh.cellType, 'QUAD4');
    assert.equal(mesh.blockIds.length, 3532);
    const result = await ma.coarsen(mesh.cells, mesh.coords, {
      cellType: mesh.cellType, blockIds: mesh.blockIds, box: BOX, levels: LEVELS, server: address,
    });

    const cpp = ma.readVtu(cppOut);
    assert.ok(bytes(result.coords).equals(bytes(cpp.coords)), 'coordinates (f64) identical');
    assert.ok(bytes(result.cells).equals(bytes(cpp.cells)), 'connectivity (u32) identical');
    assert.ok(bytes(result.blockIds).equals(bytes(cpp.blockIds)), 'block ids (i32) identical');
    const cppBytes = ma.canonicalBytes(cpp);
    assert.ok(ma.canonicalBytes(result).equals(cppBytes));
    assert.equal(result.sha256, crypto.createHash('sha256').update(cppBytes).digest('hex'));

    const d = JSON.parse(fs.readFileSync(report, 'utf8'));
    assert.equal(result.diagnostics.input_cells, d.input.cells);
    assert.equal(result.diagnostics.output_cells, d.output.cells);
    assert.equal(result.diagnostics.output_nodes, d.output.nodes);
    assert.equal(result.diagnostics.region_cells_before, d.region.cells_before);
    assert.equal(result.diagnostics.region_cells_after, d.region.cells_after);
    assert.equal(result.diagnostics.chords_extracted, d.chords.extracted);
    assert.ok(result.blockIds.length < 3532);
    assert.equal(result.summary.output_cells, result.blockIds.length);
  });

  test('small chunks give the same mesh', async () => {
    const input = path.join(tmp, 'plate_small.vtu');
    execFileSync(CLI, ['convert', PLATE, input]);
    const mesh = ma.readVtu(input);
    const opts = { cellType: mesh.cellType, blockIds: mesh.blockIds, box: BOX, levels: LEVELS, server: address };
    const small = await ma.coarsen(mesh.cells, mesh.coords, { ...opts, chunkBytes: ma.MIN_CHUNK_BYTES });
    const large = await ma.coarsen(mesh.cells, mesh.coords, opts);
    assert.ok(ma.canonicalBytes(small).equals(ma.canonicalBytes(large)));
    assert.ok(small.summary.bytes_received > large.summary.bytes_received);
  });
});

describe('function API', () => {
  test('coarsens a grid inside a box and reports progress', async () => {
    const { cells, coords } = grid(24, 24);
    const stages = [];
    const result = await ma.coarsen(cells, coords, {
      box: [6, 6, 18, 18], levels: 1, server: address, onProgress: (stage) => stages.push(stage),
    });
    const ncells = result.blockIds.length;
    assert.ok(ncells < 24 * 24);
    assert.equal(result.cells.length, 4 * ncells);
    assert.equal(result.coords.length, 3 * result.diagnostics.output_nodes);
    assert.equal(result.diagnostics.inverted_cells_after, 0);
    assert.equal(result.diagnostics.conforming_after, true);
    assert.ok(result.diagnostics.min_scaled_jacobian_after > 0);
    assert.equal(result.oldNodesToNewNodes.length, coords.length);
    assert.equal(result.newCellsToOldCells.length, ncells);
    assert.equal(stages[0], 'queued');
    assert.equal(stages[stages.length - 1], 'sending');
    assert.ok(stages.includes('coarsening'));
  });

  test('curved boundary options reach the server', async () => {
    // A polar grid (8 x 64, radii 1 and 2), a box through the wall.
    const nr = 8, nt = 64;
    const coords = [];
    for (let i = 0; i <= nr; i++) {
      for (let j = 0; j < nt; j++) {
        const r = 1 + i / nr, t = (2 * Math.PI * j) / nt;
        coords.push([r * Math.cos(t), r * Math.sin(t)]);
      }
    }
    const node = (a, b) => a * nt + (b % nt);
    const cells = [];
    for (let a = 0; a < nr; a++) for (let b = 0; b < nt; b++) cells.push([node(a, b), node(a + 1, b), node(a + 1, b + 1), node(a, b + 1)]);
    const box = [0.3, -0.8, 2.2, 0.8];
    const result = await ma.coarsen(cells, coords, { box, featureAngleDeg: 30, hausd: 0.05, server: address });
    assert.ok(result.blockIds.length < cells.length);
    assert.ok(result.diagnostics.boundary.smooth_parts > 0);
    assert.ok(result.diagnostics.boundary.max_deviation <= 0.05);
    await assert.rejects(ma.coarsen(cells, coords, { box, featureAngleDeg: 200, server: address }),
      (e) => e.code === 'INVALID_ARGUMENT' && e.details.includes('feature_angle_deg'));
  });

  test('dry run returns the mesh unchanged', async () => {
    const { cells, coords } = grid(4, 3);
    const result = await ma.coarsen(cells, coords, { dryRun: true, server: address });
    assert.equal(result.summary.unchanged, true);
    assert.deepEqual(Array.from(result.cells), cells.flat());
  });

  test('hex mesh, flat arrays, dry run', async () => {
    const n = 3;
    const idx = (i, j, k) => (k * (n + 1) + j) * (n + 1) + i;
    const coords = [];
    for (let k = 0; k <= n; k++) for (let j = 0; j <= n; j++) for (let i = 0; i <= n; i++) coords.push(i, j, k);
    const cells = [];
    for (let k = 0; k < n; k++) {
      for (let j = 0; j < n; j++) {
        for (let i = 0; i < n; i++) {
          cells.push(idx(i, j, k), idx(i + 1, j, k), idx(i + 1, j + 1, k), idx(i, j + 1, k), idx(i, j, k + 1),
            idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1), idx(i, j + 1, k + 1));
        }
      }
    }
    const blockIds = Array.from({ length: 27 }, (_, c) => c % 2);
    const result = await ma.coarsen(cells, coords, { cellType: 'HEX8', blockIds, dryRun: true, server: address });
    assert.equal(result.cellType, 'HEX8');
    assert.ok(ma.canonicalBytes(result).equals(ma.canonicalBytes({ cellType: 'HEX8', cells, coords, blockIds })));
  });

  test('server info', async () => {
    const info = await ma.serverInfo(address);
    assert.equal(info.api, 'meshadapt.v1');
    assert.deepEqual(info.supported_cell_types, ['CELL_TYPE_QUAD4', 'CELL_TYPE_HEX8']);
    assert.equal(info.workers, 2);
    assert.equal(info.max_levels, 64);
  });

  test('server errors keep their code', async () => {
    const { cells, coords } = grid(4, 4);
    await assert.rejects(ma.coarsen(cells, coords, { box: [100, 100, 101, 101], server: address }),
      (e) => e instanceof ma.MeshAdaptError && e.code === 'INVALID_ARGUMENT');
    const bad = cells.map((c) => c.slice());
    bad[3][2] = 999;
    await assert.rejects(ma.coarsen(bad, coords, { box: [0, 0, 4, 4], server: address }),
      (e) => e.code === 'INVALID_ARGUMENT' && e.details.includes('999'));
    await assert.rejects(ma.coarsen(cells, coords, { server: address }), TypeError);  // no region
    await assert.rejects(ma.coarsen(cells, coords, { box: [0, 0, 2, 2], server: '127.0.0.1:1', timeoutS: 5 }),
      (e) => e.code === 'UNAVAILABLE');
  });

  test('example script writes a mesh the C++ CLI reads', () => {
    const input = path.join(tmp, 'example_in.vtu');
    const out = path.join(tmp, 'example_out.vtu');
    execFileSync(CLI, ['convert', PLATE, input]);
    const stdout = execFileSync(process.execPath,
      [path.join(__dirname, '..', 'examples', 'coarsen_plate.js'), '--server', address, '--in', input, '--out', out],
      { encoding: 'utf8' });
    assert.match(stdout, /cells 3532 -> \d+/);
    const info = JSON.parse(execFileSync(CLI, ['info', out, '--json'], { encoding: 'utf8' }));
    assert.equal(info.valid, true);
    assert.equal(info.cells, ma.readVtu(out).blockIds.length);
  });
});

describe('chunker', () => {
  // Serialized CoarsenRequest sizes, by the same encoder grpc-js uses for the call.
  const serialize = ma.proto.MeshAdaptService.service.Coarsen.requestSerialize;

  test('follows mesh_wire.cc: within the limit, arrays in order, greedy', () => {
    const { cells, coords } = grid(30, 20);
    const mesh = {
      cellType: 'QUAD4',
      cells: Uint32Array.from(cells.flat()),
      coords: Float64Array.from(coords.flatMap((p) => [p[0], p[1], 0])),
      blockIds: Int32Array.from(cells, (_, c) => (c % 3 === 0 ? -7 : 2000)),  // negative ids take 10 bytes
    };
    for (const limit of [1, 1024, 1500, 4096, 1 << 20]) {
      const got = { coordinates: [], connectivity: [], block_ids: [] };
      let seq = 0;
      for (const chunk of ma.chunks(mesh, limit)) {
        assert.equal(chunk.sequence, seq++);
        assert.ok(serialize({ chunk }).length <= Math.max(limit, 1024));
        for (const name of Object.keys(got)) {
          if (!chunk[name]) continue;
          assert.equal(chunk[`${name}_offset`], got[name].length);
          got[name].push(...chunk[name]);
        }
      }
      assert.deepEqual(got.coordinates, Array.from(mesh.coords));
      assert.deepEqual(got.connectivity, Array.from(mesh.cells));
      assert.deepEqual(got.block_ids, Array.from(mesh.blockIds));
      if (limit === 1024) {
        const first = ma.chunks(mesh, limit).next().value;
        assert.equal(first.coordinates.length, 112);  // (1024 - 128) / 8
      }
      if (limit === 1 << 20) assert.equal(seq, 1);
    }
  });
});
