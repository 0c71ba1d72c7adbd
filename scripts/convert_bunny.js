#!/usr/bin/env node
// Writes scenes/meshes/bunny.obj from the npm package `bunny` (the Stanford bunny as
// `positions` [[x, y, z], ...] and `cells` [[i, j, k], ...], 0-based, counter-clockwise seen from outside).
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

    const tmp = OUT + '.tmp';
    fs.writeFileSync(tmp, lines.join('\n') + '\n');
    fs.renameSync(tmp, OUT);
    console.log('wrote ' + OUT + ': ' + positions.length + ' vertices, ' + cells.length + ' triangles');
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
