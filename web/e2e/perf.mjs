#!/usr/bin/env node
// Benchmark of the live view (issue 13, finding 7) in headless Chromium against a real labd:
// a 60 s run at 2 kHz (ch2-cool-tracking, 3 joints) with at least 12 plots on screen, while
// gains are changed every 8 s. Measured in the page: frame rate (requestAnimationFrame, per
// second), plot redraws per second, long main-thread tasks (PerformanceObserver "longtask"),
// and gain entry → marker latency (Enter key to the event in the legend).
//
//   LABD_BIN=../build/bin/labd node e2e/perf.mjs [--duration 60] [--controller iadsc]
//   E2E_PERF_OUT=file.json   writes the figures; E2E_PERF_ASSERT=1 fails when a goal is missed
//   (≥ 30 fps median, no task over 50 ms, gain entry → marker ≤ 200 ms).
import fs from 'node:fs';
import os from 'node:os';
import { assert, launch, preflight, startServer, finish, tap } from './harness.mjs';

preflight({ mockAllowed: false });
const arg = (n, d) => {
  const i = process.argv.indexOf(`--${n}`);
  return i > 0 ? process.argv[i + 1] : d;
};
const duration = Number(arg('duration', '60'));
const controller = arg('controller', 'iadsc');
const t = tap();
const { step } = t;
let server = null;
let browser = null;
let error = null;
const out = { scenario: 'ch2-cool-tracking', controller, duration, cores: os.cpus().length, load_before: os.loadavg() };
try {
  server = await startServer();
  browser = await launch();
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.setDefaultTimeout(20000);
  await step('set up ch2-cool-tracking with at least 12 plots', async () => {
    await page.goto(server.base + '/');
    await page.waitForSelector('#params input.num-in');
    await page.selectOption('#scenario', 'ch2-cool-tracking');
    await page.selectOption('#controller', controller);
    await page.waitForSelector('#conditions .cond, #conditions .empty');
    await page.check('#mode-realtime');
    await page.fill('#speed', '1');
    await page.fill('#duration', String(duration));
  });
  await step(`run ${duration} s at 2 kHz and measure`, async () => {
    await page.evaluate(() => {
      const w = window;
      w.__frames = [];
      w.__long = [];
      const loop = (t) => {
        w.__frames.push(t);
        requestAnimationFrame(loop);
      };
      requestAnimationFrame(loop);
      new PerformanceObserver((l) => {
        for (const e of l.getEntries()) w.__long.push({ t: e.startTime, d: e.duration });
      }).observe({ type: 'longtask', buffered: false });
    });
    await page.click('#start');
    await page.waitForSelector('dialog[open], #runbar .badge[data-status="running"]');
    const confirm = page.locator('dialog[open] [data-action="confirm"]');
    if (await confirm.count()) await confirm.click();
    await page.waitForSelector('#runbar .badge[data-status="running"]');
    await page.waitForFunction(() => document.querySelectorAll('#plots .plot').length > 0);
    const nplots = await page.locator('#plots .plot').count();
    // fewer than 12 default plots: add plots of the velocity channels until there are 12
    if (nplots < 12) {
      await page.click('#plots-menu-btn');
      const opts = await page.$$eval('#new-plot-channel option', (o) => o.map((x) => x.value).filter((v) => /^dq\d|^q_true/.test(v)));
      for (let i = 0; i < 12 - nplots && i < opts.length; i++) {
        await page.selectOption('#new-plot-channel', opts[i]);
        await page.click('#new-plot');
      }
      await page.click('#plots-menu-btn');
    }
    out.plots = await page.locator('#plots .plot').count();
    const t0 = await page.evaluate(() => performance.now());
    const lat = [];
    const box = page.locator('[data-field="k1"] input.num-in, [data-field="k"] input.num-in').first();
    const base = Number(await box.inputValue());
    for (let i = 1; ; i++) {
      await page.waitForTimeout(8000);
      const running = await page.locator('#runbar .badge[data-status="running"]').count();
      if (!running || (await page.evaluate(() => performance.now())) - t0 > (duration - 4) * 1000) break;
      await page.evaluate(() => {
        const n0 = document.querySelectorAll('#events li.event').length;
        window.__lat = null;
        document.addEventListener('keydown', (e) => e.key === 'Enter' && (window.__t0 = performance.now()), { once: true, capture: true });
        const mo = new MutationObserver(() => {
          if (document.querySelectorAll('#events li.event').length > n0 && window.__lat === null) {
            window.__lat = performance.now() - window.__t0;
            mo.disconnect();
          }
        });
        mo.observe(document.querySelector('#events'), { childList: true, subtree: true });
      });
      await box.fill(String(Number((base * (1 + 0.05 * i)).toPrecision(4))));
      await box.press('Enter');
      await page.waitForFunction(() => window.__lat !== null, null, { timeout: 10000 }).catch(() => {});
      const l = await page.evaluate(() => window.__lat);
      if (l !== null) lat.push(Math.round(l));
    }
    await page.waitForSelector('#runbar .badge[data-status="completed"]', { timeout: (duration + 30) * 1000 });
    const m = await page.evaluate((t0) => {
      const f = window.__frames.filter((t) => t >= t0);
      const perSec = new Map();
      for (const t of f) perSec.set(Math.floor((t - t0) / 1000), (perSec.get(Math.floor((t - t0) / 1000)) ?? 0) + 1);
      const secs = [...perSec.values()].slice(1, -1);
      const gaps = f.slice(1).map((t, i) => t - f[i]);
      const long = window.__long.filter((e) => e.t >= t0);
      return { secs, gaps, long, samples: Number(document.querySelector('#plots').dataset.samples) };
    }, t0);
    const sorted = (a) => a.slice().sort((x, y) => x - y);
    const q = (a, p) => (a.length ? sorted(a)[Math.min(a.length - 1, Math.floor(p * a.length))] : NaN);
    out.fps_median = q(m.secs, 0.5);
    out.fps_min = Math.min(...m.secs);
    out.frame_gap_p95_ms = Math.round(q(m.gaps, 0.95));
    out.frame_gap_max_ms = Math.round(Math.max(...m.gaps));
    out.frames_over_100ms = m.gaps.filter((g) => g > 100).length;
    out.long_tasks = m.long.length;
    out.long_task_max_ms = Math.round(Math.max(0, ...m.long.map((e) => e.d)));
    out.long_task_total_ms = Math.round(m.long.reduce((s, e) => s + e.d, 0));
    // when they happened: seconds since the run started, and how long each took
    out.long_tasks_at = m.long.map((e) => `${((e.t - t0) / 1000).toFixed(1)} s: ${Math.round(e.d)} ms`);
    out.gain_to_marker_ms = lat;
    out.samples = m.samples;
    out.load_after = os.loadavg();
    console.log(JSON.stringify(out, null, 1));
    assert(m.samples >= duration * 2000 * 0.99, `only ${m.samples} samples received`);
    if (process.env.E2E_PERF_ASSERT) {
      assert(out.fps_median >= 30, `median ${out.fps_median} fps < 30`);
      assert(out.long_task_max_ms <= 50, `a main-thread task took ${out.long_task_max_ms} ms`);
      assert(Math.max(...lat) <= 200, `gain entry → marker took up to ${Math.max(...lat)} ms`);
    }
  });
  if (process.env.E2E_PERF_OUT) fs.writeFileSync(process.env.E2E_PERF_OUT, JSON.stringify(out, null, 1) + '\n');
} catch (e) {
  error = e ?? new Error('thrown: undefined');
}
await finish(t, { error, browser, server, name: 'live view benchmark' });
