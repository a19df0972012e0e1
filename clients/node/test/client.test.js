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
    assert.equal(stages[0], 'uploading');  // ours, then the server's from queued on
    assert.equal(stages[stages.indexOf('queued') - 1], 'uploading');
    assert.equal(stages[stages.length - 1], 'sending');
    assert.ok(stages.includes('coarsening'));
  });

  test('fields come back transferred: linear exact, integral kept, materials by majority', async () => {
    const { cells, coords } = grid(24, 24);
    const nodes = coords.length;
    const T = coords.map(([x, y]) => 1 + 2 * x - 0.5 * y);
    const blocks = cells.map((c) => (c.reduce((s, n) => s + coords[n][0], 0) / 4 >= 12 ? 2 : 1));
    const rho = cells.map((c) => 2 + Math.sin(0.3 * (c.reduce((s, n) => s + coords[n][0], 0) / 4)));
    const result = await ma.coarsen(cells, coords, {
      box: [4, 4, 20, 20], levels: 2, blockIds: blocks, server: address,
      pointData: { T }, cellData: { rho, material: blocks }, categorical: ['material'],
    });
    const ncells = result.blockIds.length;
    assert.ok(ncells < 24 * 24);
    assert.equal(result.pointData.T.length, result.coords.length / 3);
    for (let n = 0; n < result.coords.length / 3; n++) {
      const want = 1 + 2 * result.coords[3 * n] - 0.5 * result.coords[3 * n + 1];
      assert.ok(Math.abs(result.pointData.T[n] - want) < 1e-9 * 50, `node ${n}`);
    }
    assert.deepEqual(Array.from(result.cellData.material), Array.from(result.blockIds));
    const r = result.fieldTransfers.rho;
    assert.ok(Math.abs(r.integral_after / r.integral_before - 1) < 1e-12);
    assert.ok(nodes > 0);
    await assert.rejects(ma.coarsen(cells, coords, { box: [4, 4, 20, 20], server: address, pointData: { T: T.slice(1) } }),
      /field 'T': 624 values/);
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

// Side set 7 "bottom" (facet 0 of the bottom row) and node set 3 "left" (x = 0) of grid(nx, ny).
function leftAndBottom(nx, ny) {
  return {
    sideSets: [{ id: 7, name: 'bottom', cells: Array.from({ length: nx }, (_, i) => i), localFacets: new Array(nx).fill(0) }],
    nodeSets: [{ id: 3, name: 'left', nodes: Array.from({ length: ny + 1 }, (_, j) => j * (nx + 1)) }],
    blockNames: { 0: 'plate' },
  };
}

describe('size fields and boundary sets', () => {
  test('a size ball gives the C++ client\'s mesh', async () => {
    const input = path.join(tmp, 'plate_ball.vtu');
    const cppOut = path.join(tmp, 'cpp_ball.vtu');
    const ball = [3.2, 1.0, 0.6, 0.12, 0.5, 0.4];
    execFileSync(CLI, ['convert', PLATE, input]);
    execFileSync(CLI, ['coarsen', PLATE, cppOut, '--size-ball', ball.join(','), '--levels', '3', '--server', address]);
    const mesh = ma.readVtu(input);
    const r = await ma.coarsen(mesh.cells, mesh.coords, {
      cellType: mesh.cellType, blockIds: mesh.blockIds, levels: 3, server: address,
      sizeField: { ball: { center: ball.slice(0, 2), radius: ball[2], vIn: ball[3], vOut: ball[4], thickness: ball[5] } },
    });
    const cpp = ma.readVtu(cppOut);
    assert.ok(r.blockIds.length < mesh.blockIds.length);
    assert.ok(ma.canonicalBytes(r).equals(ma.canonicalBytes(cpp)));
  });

  test('node and cell sizes', async () => {
    const { cells, coords } = grid(16, 16);
    const target = coords.map((p) => (p[0] > 8 ? 4 : 1));
    const r = await ma.coarsen(cells, coords, { nodeSizes: target, levels: 2, server: address });
    assert.ok(r.blockIds.length < 256);
    const perCell = cells.map((c) => (c.reduce((x, v) => x + coords[v][0], 0) / 4 > 8 ? 4 : 1));
    const c = await ma.coarsen(cells, coords, { cellSizes: perCell, levels: 2, server: address });
    assert.ok(c.blockIds.length < 256);
    await assert.rejects(ma.coarsen(cells, coords, { nodeSizes: [1, 2, 3], server: address }),
      { name: 'TypeError', message: 'nodeSizes: 3 values for 289 nodes' });
    await assert.rejects(ma.coarsen(cells, coords, { nodeSizes: target, box: [0, 0, 4, 4], server: address }),
      /replaces the region/);
    const bad = target.slice();
    bad[5] = -1;
    await assert.rejects(ma.coarsen(cells, coords, { nodeSizes: bad, server: address }),
      (e) => e.code === 'INVALID_ARGUMENT' && e.details.includes('target_sizes[5]'));
  });

  test('hgrad and the size-fit report', async () => {
    const { cells, coords } = grid(16, 16);
    // A jump x16 at x = 8: graded to 2, 4, 8 over the next three columns (16 cells each).
    const perCell = cells.map((c) => (c.reduce((x, v) => x + coords[v][0], 0) / 4 > 8 ? 16 : 1));
    const r = await ma.coarsen(cells, coords, { cellSizes: perCell, levels: 3, server: address });
    const fit = r.diagnostics.size_fit;
    assert.equal(fit.gradation.hgrad, 2);
    assert.equal(fit.gradation.cells_lowered, 48);
    assert.equal(fit.gradation.max_ratio, 16);
    assert.deepEqual([fit.gradation.max_ratio_small_cell, fit.gradation.max_ratio_large_cell], [7, 8]);
    for (const key of ['cell_fit', 'edge_fit', 'asked_cell_fit', 'asked_edge_fit']) {
      assert.equal(fit[key].histogram.length, 7, key);
      assert.equal(fit[key].histogram.reduce((a, b) => a + b, 0), fit[key].count, key);
    }
    assert.equal(fit.cell_fit.count, r.blockIds.length);
    const off = await ma.coarsen(cells, coords, { cellSizes: perCell, levels: 3, hgrad: 0, server: address });
    assert.equal(off.diagnostics.size_fit.gradation.hgrad, 0);
    assert.equal(off.diagnostics.size_fit.gradation.cells_lowered, 0);
    await assert.rejects(ma.coarsen(cells, coords, { box: [0, 0, 4, 4], hgrad: 2, server: address }),
      { name: 'TypeError', message: 'hgrad goes with a size field (sizeField, nodeSizes or cellSizes)' });
    await assert.rejects(ma.coarsen(cells, coords, { cellSizes: perCell, hgrad: 1, server: address }),
      (e) => e.code === 'INVALID_ARGUMENT' && e.details.includes('header.size_field.hgrad'));
  });

  test('side sets and node sets travel and stay on the boundary', async () => {
    const { cells, coords } = grid(12, 12);
    const r = await ma.coarsen(cells, coords, { box: [0, 0, 8, 8], sets: leftAndBottom(12, 12), server: address });
    assert.ok(r.blockIds.length < 144);
    assert.deepEqual(r.sets.blockNames, { 0: 'plate' });
    assert.equal(r.sets.sideSets.length, 1);
    const side = r.sets.sideSets[0];
    assert.deepEqual([side.id, side.name], [7, 'bottom']);
    assert.ok(side.cells.length > 0 && side.cells.length < 12);
    side.cells.forEach((c, k) => {
      const f = side.localFacets[k];
      const a = r.cells[4 * c + f];
      const b = r.cells[4 * c + ((f + 1) % 4)];
      assert.deepEqual([r.coords[3 * a + 1], r.coords[3 * b + 1]], [0, 0]);
    });
    const nodes = r.sets.nodeSets[0];
    assert.deepEqual([nodes.id, nodes.name], [3, 'left']);
    assert.ok(nodes.nodes.length > 0);
    for (const v of nodes.nodes) assert.equal(r.coords[3 * v], 0);
    const t = await ma.coarsen(cells, coords, {
      sets: leftAndBottom(12, 12), levels: 2, server: address,
      sizeField: { threshold: { distMin: 1, distMax: 6, sizeMin: 1, sizeMax: 4, sideSetId: 7 } },
    });
    assert.ok(t.blockIds.length < 144);
    assert.equal(t.sets.sideSets.length, 1);
  });

  test('progress by work done: monotone, 1 only at the end of each stage', async () => {
    const { cells, coords } = grid(120, 120);
    const events = [];
    const client = new ma.Client(address, { chunkBytes: 16 << 10 });
    try {
      await client.coarsen(cells, coords, { box: [10, 10, 110, 110], levels: 3, onProgress: (s, f) => events.push([s, f]) });
    } finally {
      client.close();
    }
    const order = ['uploading', 'queued', 'validating', 'coarsening', 'sending'];
    const runs = events.map(([s]) => s).filter((s, i, all) => i === 0 || all[i - 1] !== s);
    assert.deepEqual(runs, order.filter((s) => runs.includes(s)));
    for (const stage of ['uploading', 'coarsening', 'sending']) {
      const values = events.filter(([s]) => s === stage).map(([, f]) => f);
      assert.deepEqual(values, values.slice().sort((a, b) => a - b), stage);
      assert.equal(values[values.length - 1], 1, stage);
      assert.ok(values.slice(0, -1).every((f) => f < 1), `${stage} reached 1 before its end: ${values}`);
    }
    assert.ok(events.filter(([s, f]) => s === 'uploading' && f > 0 && f < 1).length > 10);
    assert.ok(events.filter(([s, f]) => s === 'sending' && f > 0 && f < 1).length > 5);
  });
});

describe('refine and adapt (header.operation)', () => {
  // The converted plate refined / adapted by the CLI in-process and through the server: the same bytes.
  const input = path.join(tmp, 'plate_refine.vtu');
  const inProcess = (args) => {
    const out = path.join(tmp, `${args[0]}_cli.vtu`);
    execFileSync(CLI, [args[0], input, out, ...args.slice(1)]);
    return ma.readVtu(out);
  };
  test('refine in a box equals meshadapt refine in-process', async () => {
    execFileSync(CLI, ['convert', PLATE, input]);
    const mesh = ma.readVtu(input);
    const cli = inProcess(['refine', '--box', BOX.join(','), '--levels', '1']);
    const r = await ma.refine(mesh.cells, mesh.coords, {
      cellType: mesh.cellType, blockIds: mesh.blockIds, box: BOX, levels: 1, server: address,
    });
    assert.ok(r.blockIds.length > mesh.blockIds.length);
    assert.ok(ma.canonicalBytes(r).equals(ma.canonicalBytes(cli)));
    assert.ok(r.diagnostics.refine.cells_refined > 0);
    assert.equal(r.oldNodesToNewNodes.length, mesh.coords.length / 3);
  });
  test('adapt to a size ball equals meshadapt adapt in-process', async () => {
    const mesh = ma.readVtu(input);
    const ball = [3.2, 1.0, 0.6, 0.03, 0.3, 0.4];
    const cli = inProcess(['adapt', '--size-ball', ball.join(','), '--rounds', '2']);
    const r = await ma.adapt(mesh.cells, mesh.coords, {
      cellType: mesh.cellType, blockIds: mesh.blockIds, rounds: 2, server: address,
      sizeField: { ball: { center: ball.slice(0, 2), radius: ball[2], vIn: ball[3], vOut: ball[4], thickness: ball[5] } },
    });
    assert.ok(ma.canonicalBytes(r).equals(ma.canonicalBytes(cli)));
    const fit = r.diagnostics.adapt;
    assert.ok(fit.fit_after.within_factor_2 > fit.fit_before.within_factor_2);
  });
  test('bad settings keep their code', async () => {
    const { cells, coords } = grid(4, 4);
    await assert.rejects(ma.refine(cells, coords, { box: [1, 1, 3, 3], levels: 9, server: address }),
      (e) => e.code === 'INVALID_ARGUMENT' && e.message.includes('header.refine.levels'));
    await assert.rejects(ma.adapt(cells, coords, { box: [1, 1, 3, 3], server: address }),
      (e) => e.code === 'INVALID_ARGUMENT' && e.message.includes('size_field'));
  });
});

describe('TLS', () => {
  const haveOpenssl = (() => {
    try {
      execFileSync('openssl', ['version']);
      return true;
    } catch {
      return false;
    }
  })();

  test('mutual TLS, and bad TLS files refused by name', { skip: !haveOpenssl && 'no openssl' }, async () => {
    const d = fs.mkdtempSync(path.join(tmp, 'tls_'));
    const key = '-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes';
    execFileSync('bash', ['-c', [
      `openssl req -x509 ${key} -keyout ca.key -out ca.pem -days 1 -subj /CN=meshadapt-test-ca`,
      `openssl req ${key} -keyout server.key -out server.csr -subj /CN=localhost`,
      "printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n' > san.ext",
      'openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 1 -extfile san.ext',
      `openssl req ${key} -keyout client.key -out client.csr -subj /CN=client`,
      'openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 1',
    ].join(' && ')], { cwd: d, stdio: 'ignore' });
    const portFile = path.join(d, 'port');
    const tlsServer = spawn(SERVER_BIN, ['--listen', '127.0.0.1:0', '--port-file', portFile, '--workers', '1',
      '--tls-cert', path.join(d, 'server.pem'), '--tls-key', path.join(d, 'server.key'),
      '--tls-client-ca', path.join(d, 'ca.pem')], { stdio: 'ignore' });
    try {
      const deadline = Date.now() + 15000;
      while (!(fs.existsSync(portFile) && /^\d+$/.test(fs.readFileSync(portFile, 'utf8').trim())) && Date.now() < deadline) {
        await new Promise((r) => setTimeout(r, 50));
      }
      const target = `localhost:${fs.readFileSync(portFile, 'utf8').trim()}`;
      const tls = { tlsCa: path.join(d, 'ca.pem'), tlsCert: path.join(d, 'client.pem'), tlsKey: path.join(d, 'client.key') };
      const { cells, coords } = grid(8, 8);
      const r = await ma.coarsen(cells, coords, { box: [2, 2, 6, 6], server: target, timeoutS: 20, ...tls });
      assert.ok(r.blockIds.length < 64);
      await assert.rejects(ma.serverInfo(target, { tlsCa: tls.tlsCa, timeoutS: 5 }), (e) => e.code === 'UNAVAILABLE');
      fs.writeFileSync(path.join(d, 'empty.pem'), '');
      fs.writeFileSync(path.join(d, 'junk.pem'), 'not a certificate\n');
      const cases = [
        [{ tlsCa: path.join(d, 'empty.pem') }, `TLS CA: ${path.join(d, 'empty.pem')} is empty`],
        [{ tlsCa: d }, `TLS CA: ${d} is a directory`],
        [{ tlsCa: path.join(d, 'junk.pem') }, `TLS CA: ${path.join(d, 'junk.pem')} holds no PEM block`],
        [{ tlsCa: path.join(d, 'missing.pem') }, `TLS CA: cannot read ${path.join(d, 'missing.pem')}`],
        [{ tlsCa: tls.tlsCa, tlsCert: tls.tlsCert }, 'TLS client key: no file given'],
        [{ tlsCert: tls.tlsCert, tlsKey: tls.tlsKey }, "needs the server's CA"],
      ];
      for (const [options, message] of cases) {
        assert.throws(() => new ma.Client(target, options), (e) => e instanceof TypeError && e.message.includes(message),
          message);
      }
    } finally {
      tlsServer.kill('SIGTERM');
    }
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
      // A per-node size field: its values follow the block ids, still within the limit.
      const sizes = Float64Array.from({ length: mesh.coords.length / 3 }, (_, i) => 1 + i / 7);
      const carried = [];
      let last = 0;
      for (const chunk of ma.chunks(mesh, limit, sizes)) {
        assert.ok(serialize({ chunk }).length <= Math.max(limit, 1024));
        if (chunk.target_sizes) {
          assert.equal(chunk.target_sizes_offset, carried.length);
          carried.push(...chunk.target_sizes);
        }
        assert.ok(chunk.valuesDone > last);
        last = chunk.valuesDone;
      }
      assert.deepEqual(carried, Array.from(sizes));
      assert.equal(last, mesh.coords.length + mesh.cells.length + mesh.blockIds.length + sizes.length);
    }
  });
});
