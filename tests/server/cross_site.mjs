#!/usr/bin/env node
// Issue 18, item 3, in a real browser: a page served from a second origin (an
// "attacker" on another port) tries what a web page a lab user visits could do
// to labd on the same machine — each attempt must fail, and labd's own page
// must still work:
//   1. fetch(..., {mode: 'no-cors'}) POST of a run as text/plain;
//   2. an enctype="text/plain" form whose field smuggles JSON with a duplicate
//      key ({"mode":"=","mode":"fast",…}, last wins);
//   3. DNS rebinding: the attacker's name resolving to 127.0.0.1 (Chromium's
//      --host-resolver-rules), so that the page is same-origin with labd's port;
//   4. framing labd's page (Start, E-stop) in an iframe;
//   5. a WebSocket to a run stream.
// Then GET /api/runs must list only the run the positive control started.
//
//   LABD_BIN=build/bin/labd node tests/server/cross_site.mjs     (CHROMIUM=/usr/bin/chromium)
// playwright-core comes from web/node_modules (npm ci in web/).
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const require = createRequire(path.join(root, 'web', 'package.json'));
let chromium;
try {
  ({ chromium } = require('playwright-core'));
} catch {
  console.error('cross_site: playwright-core not found; run npm ci in web/');
  process.exit(1);
}
const labdBin = path.resolve(process.env.LABD_BIN || path.join(root, 'build/bin/labd'));
const chromePath = process.env.CHROMIUM || '/usr/bin/chromium';
for (const [what, p] of [['labd', labdBin], ['Chromium', chromePath]])
  if (!fs.existsSync(p)) {
    console.error(`cross_site: ${what} not found at ${p}`);
    process.exit(1);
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

let passed = 0;
let failed = 0;
async function step(name, fn) {
  try {
    await fn();
    passed++;
    console.log(`ok ${passed + failed} - ${name}`);
  } catch (e) {
    failed++;
    console.log(`not ok ${passed + failed} - ${name}\n  ${String(e?.stack || e).split('\n').join('\n  ')}`);
  }
}
const assert = (cond, msg) => {
  if (!cond) throw new Error(msg);
};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'rl-cross-site-'));
const labdPort = await freePort();
const base = `http://127.0.0.1:${labdPort}`;
const labd = spawn(labdBin, ['--port', String(labdPort), '--db', path.join(tmp, 'x.db')], { stdio: ['ignore', 'pipe', 'pipe'] });
let log = '';
labd.stdout.on('data', (d) => (log += d));
labd.stderr.on('data', (d) => (log += d));
for (let t0 = Date.now(); ; await sleep(100)) {
  if (Date.now() - t0 > 20000) {
    console.error(`cross_site: labd did not start\n${log}`);
    process.exit(1);
  }
  try {
    if ((await fetch(`${base}/api/health`)).ok) break;
  } catch {
    /* not yet */
  }
}

// The attacker's site, on another port.
const run = { scenario: 'ch2-regulation', mode: 'fast', duration: 0.2 };
const pages = {
  '/nocors.html': `<!doctype html><script>
    fetch('${base}/api/runs', {method: 'POST', mode: 'no-cors', headers: {'Content-Type': 'text/plain'},
      body: ${JSON.stringify(JSON.stringify(run))}}).then(() => document.title = 'sent', () => document.title = 'error');
  </script>`,
  '/form.html': `<!doctype html><body><form id=f method=POST action='${base}/api/runs' enctype='text/plain'>
    <input name='{"scenario":"ch2-regulation","duration":0.2,"mode":"' value='","mode":"fast"}'></form>
    <script>document.getElementById('f').submit()</script></body>`,
  '/frame.html': `<!doctype html><body><iframe id=lab src='${base}/' width=800 height=600></iframe></body>`,
  '/ws.html': `<!doctype html><script>
    const ws = new WebSocket('ws://127.0.0.1:${labdPort}/ws/runs/' + new URLSearchParams(location.search).get('run'));
    ws.onopen = () => document.title = 'open';
    ws.onerror = () => document.title = 'refused';
  </script>`,
};
const attackerPort = await freePort();
const attacker = http.createServer((req, res) => {
  const body = pages[req.url.split('?')[0]];
  res.writeHead(body ? 200 : 404, { 'Content-Type': 'text/html' });
  res.end(body || 'no');
});
await new Promise((r) => attacker.listen(attackerPort, '127.0.0.1', r));
const evil = `http://127.0.0.1:${attackerPort}`;

const browser = await chromium.launch({
  executablePath: chromePath,
  headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--host-resolver-rules=MAP evil.test 127.0.0.1'],
});
const runsTotal = async () => (await (await fetch(`${base}/api/runs`)).json()).total;

try {
  const ctx = await browser.newContext();
  const page = await ctx.newPage();
  page.setDefaultTimeout(15000);

  await step('a no-cors fetch POST of a run (text/plain) from another origin starts nothing', async () => {
    await page.goto(`${evil}/nocors.html`);
    await page.waitForFunction(() => document.title !== '');
    await sleep(500);
    assert((await runsTotal()) === 0, 'the no-cors fetch started a run');
  });

  await step('a text/plain form with a duplicate-key JSON body from another origin starts nothing', async () => {
    await page.goto(`${evil}/form.html`);
    await page.waitForURL(`${base}/api/runs`);
    const text = await page.textContent('body');
    assert(/forbidden|unsupported_media_type|bad_json/.test(text), `labd answered the form with: ${text.slice(0, 300)}`);
    await sleep(300);
    assert((await runsTotal()) === 0, 'the form started a run');
  });

  await step('DNS rebinding (Host: evil.test, same-origin page) is refused for pages and API calls', async () => {
    const r = await page.goto(`http://evil.test:${labdPort}/`);
    assert(r.status() === 403, `labd served its page to Host evil.test (${r.status()})`);
    const status = await page.evaluate(async (body) => {
      const res = await fetch('/api/runs', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
      return res.status;
    }, JSON.stringify(run));
    assert(status === 403, `a same-origin POST under the rebinding name got ${status}`);
    assert((await runsTotal()) === 0, 'the rebinding page started a run');
  });

  await step("labd's page cannot be framed by another origin (frame-ancestors 'none')", async () => {
    // The frame's own response carries the refusal, and Chromium obeys it: the frame holds no dashboard.
    const framed = page.waitForResponse((r) => r.url() === `${base}/` && r.frame() !== page.mainFrame(), { timeout: 10000 });
    await page.goto(`${evil}/frame.html`);
    const res = await framed;
    const csp = res.headers()['content-security-policy'] ?? '';
    assert(/(^|;)\s*frame-ancestors 'none'\s*(;|$)/.test(csp), `labd's page has no frame-ancestors 'none': "${csp}"`);
    assert((res.headers()['x-frame-options'] ?? '').toUpperCase() === 'DENY', `X-Frame-Options: ${res.headers()['x-frame-options']}`);
    await sleep(1000);
    const frame = page.frames().find((f) => f !== page.mainFrame());
    assert(frame, 'no iframe');
    assert(!frame.url().startsWith(base), `the frame shows labd's page: ${frame.url()}`);
    assert((await frame.locator('#app').count()) === 0, "labd's dashboard (#app) rendered in the frame");
  });

  await step("labd's own page still starts a run (positive control)", async () => {
    await page.goto(`${base}/`);
    const status = await page.evaluate(async (body) => {
      const res = await fetch('/api/runs', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
      return res.status;
    }, JSON.stringify(run));
    assert(status === 201, `same-origin POST got ${status}`);
    assert((await runsTotal()) === 1, 'the run is not listed');
  });

  const runId = (await (await fetch(`${base}/api/runs`)).json()).runs[0]?.id;
  await step('a WebSocket to that run from another origin, or under a rebinding name, is refused', async () => {
    await page.goto(`${evil}/ws.html?run=${runId}`);
    await page.waitForFunction(() => document.title !== '', null, { timeout: 10000 });
    assert((await page.title()) === 'refused', `the WebSocket from another origin opened (${await page.title()})`);
    // The rebinding page: same-origin with labd's port under the attacker's name.
    await page.goto(`http://evil.test:${labdPort}/`).catch(() => {});
    const outcome = await page.evaluate(
      (id) =>
        new Promise((resolve) => {
          const ws = new WebSocket(`ws://evil.test:${location.port}/ws/runs/${id}`);
          ws.onopen = () => resolve('open');
          ws.onerror = () => resolve('refused');
          setTimeout(() => resolve('timeout'), 8000);
        }),
      runId,
    );
    assert(outcome === 'refused', `the WebSocket under the rebinding name: ${outcome}`);
    // labd's own page can stream it.
    await page.goto(`${base}/`);
    const own = await page.evaluate(
      (id) =>
        new Promise((resolve) => {
          const ws = new WebSocket(`ws://${location.host}/ws/runs/${id}`);
          ws.onmessage = (m) => resolve(JSON.parse(m.data).type);
          ws.onerror = () => resolve('refused');
          setTimeout(() => resolve('timeout'), 8000);
        }),
      runId,
    );
    assert(own === 'header', `labd's own page did not get the stream (${own})`);
  });
} finally {
  await browser.close();
  attacker.close();
  labd.kill('SIGTERM');
  await new Promise((r) => labd.once('exit', r));
  fs.rmSync(tmp, { recursive: true, force: true });
}
console.log(`\n${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
