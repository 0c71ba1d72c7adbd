#!/usr/bin/env node
// Writes scenes/meshes/bunny.obj from the npm package `bunny` (the Stanford bunny as
// `positions` [[x, y, z], ...] and `cells` [[i, j, k], ...], 0-based, counter-clockwise seen from outside),
// and scenes/meshes/bunny_smooth.obj: the same vertices and faces with a vertex normal per vertex
// (`vn`, the area-weighted mean of the normals of the faces around it; Max 1999 compares the weightings).
// Run from the project root: node scripts/convert_bunny.js
// It installs the package into a temporary folder (npm install --prefix), not into the project.
'use strict';

const { execFileSync } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');

const PACKAGE = 'bunny';
const VERSION = '1.0.1';
const OUT = path.join('scenes', 'meshes', 'bunny.obj');
const OUT_SMOOTH = path.join('scenes', 'meshes', 'bunny_smooth.obj');

/// Unit vertex normals: each face's (b - a) x (c - a), whose length is twice its area, summed
/// at its three vertices, then normalized.
function vertexNormals(positions, cells) {
  const sum = positions.map(() => [0, 0, 0]);
  for (const [i, j, k] of cells) {
    const a = positions[i], b = positions[j], c = positions[k];
    const e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]], e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    for (const v of [i, j, k]) for (let d = 0; d < 3; ++d) sum[v][d] += n[d];
  }
  return sum.map(n => {
    const length = Math.hypot(n[0], n[1], n[2]);
    if (!(length > 0)) throw new Error('a vertex with no face area around it');
    return n.map(x => Number((x / length).toPrecision(7)));
  });
}

function writeAtomically(file, lines) {
  const tmp = file + '.tmp';
  fs.writeFileSync(tmp, lines.join('\n') + '\n');
  fs.renameSync(tmp, file);
}

function main() {
  if (!fs.existsSync(path.join('scenes', 'meshes'))) {
    throw new Error('run from the project root (scenes/meshes/ not found in ' + process.cwd() + ')');
  }
  const prefix = fs.mkdtempSync(path.join(os.tmpdir(), 'raylanes-bunny-'));
  try {
    execFileSync('npm', ['install', '--prefix', prefix, '--no-audit', '--no-fund', '--no-save', '--silent',
      PACKAGE + '@' + VERSION], { stdio: ['ignore', 'inherit', 'inherit'] });
    const root = path.join(prefix, 'node_modules', PACKAGE);
    const version = JSON.parse(fs.readFileSync(path.join(root, 'package.json'), 'utf8')).version;
    if (version !== VERSION) throw new Error('npm installed ' + PACKAGE + ' ' + version + ', expected ' + VERSION);
    const bunny = require(root);
    const { positions, cells } = bunny;
    for (const p of positions) {
      if (p.length !== 3 || !p.every(Number.isFinite)) throw new Error('bad position ' + JSON.stringify(p));
    }
    for (const c of cells) {
      if (c.length !== 3 || !c.every(i => Number.isInteger(i) && i >= 0 && i < positions.length)) {
        throw new Error('bad cell ' + JSON.stringify(c));
      }
    }

    const lines = [
      '# The Stanford bunny (Stanford 3D Scanning Repository), as packaged on npm:',
      '#   ' + PACKAGE + ' ' + VERSION + ' by Mikola Lysenko (github.com/mikolalysenko/bunny), license "Public Domain".',
      '# Converted by scripts/convert_bunny.js; edit the script, not this file.',
      '# ' + positions.length + ' vertices, ' + cells.length + ' triangles; about x -5..5, y 0..9.7, z -3.7..3.8;',
      '# faces counter-clockwise seen from outside.',
    ];
    // String(x): the shortest text that reads back as the same double (the package's own digits).
    for (const [x, y, z] of positions) lines.push('v ' + x + ' ' + y + ' ' + z);
    for (const [i, j, k] of cells) lines.push('f ' + (i + 1) + ' ' + (j + 1) + ' ' + (k + 1));

    writeAtomically(OUT, lines);
    console.log('wrote ' + OUT + ': ' + positions.length + ' vertices, ' + cells.length + ' triangles');

    const smooth = [
      lines[0], lines[1], lines[2].replace('Converted by', 'Converted (with vertex normals) by'), lines[3],
      '# faces counter-clockwise seen from outside; vn i: the area-weighted mean face normal at vertex i.',
    ];
    for (const [x, y, z] of positions) smooth.push('v ' + x + ' ' + y + ' ' + z);
    for (const [x, y, z] of vertexNormals(positions, cells)) smooth.push('vn ' + x + ' ' + y + ' ' + z);
    for (const [i, j, k] of cells) smooth.push('f ' + (i + 1) + '//' + (i + 1) + ' ' + (j + 1) + '//' + (j + 1) + ' ' + (k + 1) + '//' + (k + 1));
    writeAtomically(OUT_SMOOTH, smooth);
    console.log('wrote ' + OUT_SMOOTH + ': ' + positions.length + ' vertices with normals, ' + cells.length + ' triangles');
  } finally {
    fs.rmSync(prefix, { recursive: true, force: true });
  }
}

try {
  main();
} catch (e) {
  console.error('convert_bunny: error: ' + e.message);
  process.exit(1);
}
