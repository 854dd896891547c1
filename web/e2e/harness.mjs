// Shared by the end-to-end scripts: starts labd (or the mock) on a free port with a temporary
// database, launches Debian's Chromium through playwright-core, and prints TAP-like lines.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

export const here = path.dirname(fileURLToPath(import.meta.url));
export const webDir = path.resolve(here, '..');
export const dist = process.env.E2E_DIST ? path.resolve(process.env.E2E_DIST) : path.join(webDir, 'dist');
const binEnv = process.env.LABD_BIN || '../build/bin/labd';
export const useMock = binEnv === 'mock';
const bin = useMock ? null : path.resolve(webDir, binEnv);
const chromePath = process.env.CHROMIUM || '/usr/bin/chromium';

export function fail(msg) {
  console.error(`e2e: ${msg}`);
  process.exit(1);
}

export function preflight({ mockAllowed = true } = {}) {
  if (useMock && !mockAllowed) fail('this test needs a real labd (LABD_BIN=path/to/labd), not the mock');
  if (!useMock && !fs.existsSync(bin)) fail(`labd binary not found at ${bin} (set LABD_BIN to the labd executable, or LABD_BIN=mock for the development mock).`);
  if (!fs.existsSync(chromePath) && !process.env.CHROMIUM && process.getuid?.() === 0 && !process.env.E2E_NO_APT) {
    console.log('e2e: /usr/bin/chromium missing, installing Debian package chromium');
    spawnSync('apt-get', ['update', '-qq'], { stdio: 'inherit' });
    spawnSync('apt-get', ['install', '-y', '-qq', 'chromium'], { stdio: 'inherit', env: { ...process.env, DEBIAN_FRONTEND: 'noninteractive' } });
  }
  if (!fs.existsSync(chromePath)) fail(`Chromium not found at ${chromePath} (apt-get install -y chromium, or set CHROMIUM).`);
  if (!fs.existsSync(path.join(dist, 'index.html'))) {
    console.log('e2e: dist/ missing, running npm run build');
    const b = spawnSync('npm', ['run', 'build'], { cwd: webDir, stdio: 'inherit' });
    if (b.status !== 0) fail('npm run build failed');
  }
}

const freePort = () =>
  new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const p = s.address().port;
      s.close(() => resolve(p));
    });
  });

/** Starts the server; returns {base, tmp, log(), stop()}. */
export async function startServer() {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'rl-e2e-'));
  const port = await freePort();
  const base = `http://127.0.0.1:${port}`;
  const args = ['--port', String(port), '--db', path.join(tmp, 'e2e.db'), '--web', dist];
  const server = useMock ? spawn(process.execPath, [path.join(here, 'mock-labd.mjs'), ...args], { stdio: ['ignore', 'pipe', 'pipe'] }) : spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  server.stdout.on('data', (d) => (log += d));
  server.stderr.on('data', (d) => (log += d));
  let exited = false;
  server.on('exit', (code) => {
    exited = true;
    if (code) log += `\n[server exited with ${code}]`;
  });
  const t0 = Date.now();
  for (;;) {
    if (exited || Date.now() - t0 > 20000) throw new Error(`labd did not answer GET /api/health within 20 s\n${log}`);
    try {
      const r = await fetch(`${base}/api/health`);
      if (r.ok) break;
    } catch {
      /* not yet */
    }
    await new Promise((r) => setTimeout(r, 150));
  }
  console.log(`e2e: ${useMock ? 'mock labd' : bin} on ${base}`);
  return {
    base,
    tmp,
    log: () => log,
    stop: () => {
      if (!exited) server.kill('SIGTERM');
      fs.rmSync(tmp, { recursive: true, force: true });
    },
  };
}

export async function launch() {
  return chromium.launch({
    executablePath: chromePath,
    headless: !process.env.E2E_HEADFUL,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

export function tap() {
  let passed = 0;
  let failed = 0;
  let failHook = null;
  const step = async (name, fn) => {
    const t0 = Date.now();
    try {
      await fn();
      passed++;
      console.log(`ok ${passed + failed} - ${name} (${Date.now() - t0} ms)`);
    } catch (e) {
      failed++;
      console.log(`not ok ${passed + failed} - ${name}\n  ${String(e?.stack ?? e).split('\n').slice(0, 8).join('\n  ')}`);
      if (failHook) await failHook(name).catch(() => {});
      throw e;
    }
  };
  return { step, counts: () => ({ passed, failed }), noteFailure: () => failed++, onFail: (f) => (failHook = f) };
}

/**
 * The end of every e2e script, after its try block: an error thrown outside a step (starting
 * labd or the browser, a helper between steps) is reported as "not ok - setup: …" and counts as
 * a failure (a step's own error is already reported); then the browser is closed, the server
 * stopped, the counts printed, and the process exits 1 on any failure or when no step passed.
 *   let error; try { … } catch (e) { error = e ?? new Error('thrown: undefined'); }
 *   await finish(t, { error, browser, server, name: 'exercises e2e' });
 */
export async function finish(t, { error = null, browser = null, server = null, name = 'e2e', note = '' } = {}) {
  if (error) {
    if (t.counts().failed === 0) {
      t.noteFailure();
      console.log(`not ok - setup: ${String(error?.stack ?? error)}`);
    }
    if (server) console.log(`--- server log (tail) ---\n${server.log().slice(-3000)}`);
  }
  try {
    if (browser) await browser.close();
  } catch {
    /* the browser is gone already */
  }
  server?.stop();
  const { passed, failed } = t.counts();
  console.log(`# ${name}: ${passed} passed, ${failed} failed${note}`);
  process.exit(failed || passed === 0 ? 1 : 0);
}

export const assert = (c, msg) => {
  if (!c) throw new Error(msg);
};

/** Page-side helper: WCAG contrast of every visible text element against its background. */
export async function contrastFailures(page) {
  return page.evaluate(() => {
    const parse = (c) => {
      const m = /rgba?\(([^)]+)\)/.exec(c);
      if (!m) return null;
      const p = m[1].split(/[\s,/]+/).filter(Boolean).map(Number);
      return [p[0], p[1], p[2], p[3] ?? 1];
    };
    const lum = ([r, g, b]) => {
      const f = (v) => {
        const x = v / 255;
        return x <= 0.03928 ? x / 12.92 : Math.pow((x + 0.055) / 1.055, 2.4);
      };
      return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b);
    };
    const bgOf = (el) => {
      const layers = [];
      for (let e = el; e; e = e.parentElement) {
        const c = parse(getComputedStyle(e).backgroundColor);
        if (c && c[3] > 0) {
          layers.push(c);
          if (c[3] >= 1) break;
        }
      }
      let out = [255, 255, 255];
      for (const l of layers.reverse()) out = [0, 1, 2].map((i) => l[i] * l[3] + out[i] * (1 - l[3]));
      return out;
    };
    const bad = [];
    const els = document.querySelectorAll('body *');
    for (const el of els) {
      if (!(el instanceof HTMLElement)) continue;
      const own = [...el.childNodes].some((n) => n.nodeType === 3 && n.textContent.trim().length > 0);
      if (!own) continue;
      const r = el.getBoundingClientRect();
      if (r.width === 0 || r.height === 0 || r.bottom < 0 || r.top > innerHeight) continue;
      if (el.closest('[hidden], dialog:not([open])') || el.closest(':disabled') || el.matches(':disabled')) continue;
      const cs = getComputedStyle(el);
      if (cs.visibility === 'hidden' || Number(cs.opacity) < 0.5) continue;
      let op = 1;
      for (let e = el; e; e = e.parentElement) op *= Number(getComputedStyle(e).opacity);
      if (op < 0.5) continue; // faded = disabled controls (WCAG exempts inactive components)
      const fg = parse(cs.color);
      if (!fg) continue;
      const bg = bgOf(el);
      const f = [0, 1, 2].map((i) => fg[i] * fg[3] + bg[i] * (1 - fg[3]));
      const l1 = lum(f);
      const l2 = lum(bg);
      const ratio = (Math.max(l1, l2) + 0.05) / (Math.min(l1, l2) + 0.05);
      const size = parseFloat(cs.fontSize);
      const large = size >= 24 || (size >= 18.66 && Number(cs.fontWeight) >= 700);
      if (ratio < (large ? 3 : 4.5)) bad.push(`${ratio.toFixed(2)} "${el.textContent.trim().slice(0, 30)}" <${el.tagName.toLowerCase()} class="${el.className}">`);
      if (size < 11.5) bad.push(`font ${size}px "${el.textContent.trim().slice(0, 30)}" <${el.tagName.toLowerCase()} class="${el.className}">`);
    }
    return bad;
  });
}
