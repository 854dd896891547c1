#!/usr/bin/env node
// Installs the locked dependencies when node_modules is missing (fresh clones, CI), so that
// `npm test` and `npm run e2e` work straight after checkout. Runs as npm's pretest/pree2e.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const webDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const need = ['vitest', 'vite', 'uplot', 'three', 'urdf-loader', 'katex', 'playwright-core', 'ws', 'typescript'];
const missing = need.filter((p) => !fs.existsSync(path.join(webDir, 'node_modules', p, 'package.json')));
if (missing.length) {
  console.log(`web: installing locked dependencies (missing: ${missing.join(', ')})`);
  const r = spawnSync('npm', ['ci', '--no-audit', '--no-fund'], { cwd: webDir, stdio: 'inherit' });
  process.exit(r.status ?? 1);
}
