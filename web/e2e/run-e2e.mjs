#!/usr/bin/env node
// End-to-end test of the dashboard in Debian's headless Chromium (playwright-core, no browser
// download) against a real labd: the tuning flow of issue 13 (what runs is what is on screen,
// live guardrails, one event per action, the run bar, preset gains and the nearest gains that
// satisfy their conditions, run again, ticks/legends/plant events, plain words and contrast,
// phone layout, plots users choose) and the rest of the dashboard (history, compare, export).
//
//   LABD_BIN=/path/to/labd npm run e2e      (default: ../build/bin/labd relative to web/)
//   LABD_BIN=mock npm run e2e               (development mock, e2e/mock-labd.mjs)
//   CHROMIUM=/usr/bin/chromium  E2E_SCREENSHOT=../docs/dashboard.png  E2E_SHOTS_DIR=dir  E2E_HEADFUL=1
import fs from 'node:fs';
import path from 'node:path';
import { assert, contrastFailures, launch, preflight, startServer, finish, tap, useMock, webDir } from './harness.mjs';

preflight();
const shot = path.resolve(webDir, process.env.E2E_SCREENSHOT || '../docs/dashboard.png');
const shotsDir = process.env.E2E_SHOTS_DIR;
const t = tap();
const { step, onFail } = t;
let server = null;
let browser = null;
let error = null;

const runsTotal = async () => (await (await fetch(`${server.base}/api/runs?limit=1`)).json()).total;
const getRun = async (id) => (await fetch(`${server.base}/api/runs/${id}`)).json();
const kBox = (page, i = 0) => page.locator('[data-field="k"] input.num-in').nth(i);
const runId = async (page) => Number(await page.getAttribute('.run-title[data-run-id]', 'data-run-id'));
/** Waits until the page shows a run newer than `prev`; returns its id. */
const newRunAfter = async (page, prev) => {
  await page.waitForFunction((p) => Number(document.querySelector('.run-title[data-run-id]')?.getAttribute('data-run-id')) > p, prev);
  return runId(page);
};
const samples = (page) => page.evaluate(() => Number(document.querySelector('#plots')?.dataset.samples ?? 0));
const inViewport = (page, sel) =>
  page.evaluate((s) => {
    const el = document.querySelector(s);
    if (!el) return false;
    const r = el.getBoundingClientRect();
    return r.width > 0 && r.top >= 0 && r.left >= 0 && r.bottom <= innerHeight && r.right <= innerWidth;
  }, sel);
// pixels the arm view has drawn (its WebGL canvas keeps its buffer, so both renderers can be read)
const armPainted = (page) =>
  page.evaluate(() => {
    const c = document.querySelector('#arm-view canvas');
    if (!c || !c.width) return 0;
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, t.width, t.height).data;
    let n = 0;
    for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
    return n;
  });
async function pick(page, scenario, controller) {
  await page.selectOption('#scenario', scenario);
  await page.selectOption('#controller', controller);
  await page.waitForSelector('#conditions .cond, #conditions .empty');
  await page.waitForFunction(() => !document.querySelector('#conditions.pending'));
}
async function waitStatus(page, status, timeout = 30000) {
  await page.waitForSelector(`#runbar .badge[data-status="${status}"]`, { timeout });
}

try {
  server = await startServer();
  const base = server.base;
  browser = await launch();
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true, colorScheme: 'dark' });
  const page = await ctx.newPage();
  const consoleErrors = [];
  page.on('console', (m) => m.type() === 'error' && consoleErrors.push(m.text()));
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  page.setDefaultTimeout(15000);
  onFail(async () => {
    const f = path.join(shotsDir || server.tmp, 'failure.png');
    await page.screenshot({ path: f });
    if (!shotsDir) fs.copyFileSync(f, path.join(process.env.TMPDIR || '/tmp', 'rl-e2e-failure.png'));
    console.log(`  screenshot of the failure: ${shotsDir ? f : path.join(process.env.TMPDIR || '/tmp', 'rl-e2e-failure.png')}`);
    console.log(`  conditions: ${(await page.textContent('#conditions-card').catch(() => '')).slice(0, 400)}`);
  });

  await step('open the dashboard', async () => {
    await page.goto(base + '/');
    await page.waitForSelector('#scenario option[value="ch2-regulation"]', { state: 'attached' });
    await page.waitForSelector('.health.ok');
    await page.waitForSelector('#params input.num-in');
  });

  await step('finding 4: Start and Stop are on screen at once, a few Tab presses away, shortcuts shown', async () => {
    assert(await inViewport(page, '#start'), 'Start is not in the viewport on the default preset');
    assert(await inViewport(page, '#stop'), 'Stop is not in the viewport');
    const kbd = await page.textContent('#start kbd');
    assert(/Ctrl\+Enter/.test(kbd ?? ''), `Start shows no shortcut ("${kbd}")`);
    await page.evaluate(() => document.activeElement?.blur());
    let presses = 0;
    for (; presses < 12; presses++) {
      if ((await page.evaluate(() => document.activeElement?.id)) === 'start') break;
      await page.keyboard.press('Tab');
    }
    assert(presses <= 10, `Start is ${presses}+ Tab presses away`);
    console.log(`  Start is ${presses} Tab presses from the top`);
  });

  await step('finding 10: no internal references ("SPEC", "see the header") in any experiment or controller', async () => {
    const scen = await page.$$eval('#scenario option', (o) => o.map((x) => x.value));
    const leaks = [];
    for (const s of scen) {
      await page.selectOption('#scenario', s);
      const ctrls = await page.$$eval('#controller option', (o) => o.map((x) => x.value));
      for (const c of ctrls) {
        await page.selectOption('#controller', c);
        const text = await page.evaluate(() => {
          document.querySelectorAll('details').forEach((d) => (d.open = true));
          return document.body.innerText;
        });
        const m = /.{0,30}\b(SPEC \d|see the header)\b.{0,20}/.exec(text);
        if (m) leaks.push(`${s}/${c}: …${m[0]}…`);
      }
    }
    assert(leaks.length === 0, `internal wording on screen:\n${leaks.join('\n')}`);
  });

  await step('finding 10: letters in a box give a plain error naming the box', async () => {
    await pick(page, 'ch2-regulation', 'smc');
    await kBox(page).fill('abc');
    await kBox(page).press('Tab');
    const msg = (await page.textContent('[data-field="k"] .field-error')) ?? '';
    assert(/“abc” is not a number/.test(msg) && !/"" is not a number/.test(msg), `field error reads "${msg}"`);
  });

  await step('finding 1: a box in error blocks Start with the reason; conditions say they cannot be evaluated', async () => {
    const before = await runsTotal();
    await kBox(page).fill('-5');
    await kBox(page).press('Tab');
    await page.waitForSelector('#start:disabled');
    const why = (await page.textContent('#start-blocked')) ?? '';
    assert(/k \(.*\)/.test(why) && /at least 0/.test(why), `no reason shown for the blocked Start: "${why}"`);
    await page.waitForSelector('[data-testid="cond-blocked"]');
    await page.keyboard.press('Control+Enter');
    await page.waitForTimeout(600);
    assert((await runsTotal()) === before, 'a run started with a box in error');
    await kBox(page).fill('3');
    await kBox(page).press('Enter');
    await page.waitForSelector('#start:not(:disabled)');
    await page.waitForSelector('#conditions .cond');
  });

  await step('a gain set that violates a condition is flagged and Start asks for confirmation', async () => {
    const old = await kBox(page).inputValue();
    await kBox(page).fill('0');
    await kBox(page).press('Enter');
    await page.waitForSelector('#conditions .cond[data-holds="false"]');
    await page.click('#start');
    await page.waitForSelector('dialog[open] [data-action="confirm"]');
    assert(/fail/i.test((await page.textContent('dialog[open]')) ?? ''), 'confirmation dialog does not name the failing condition');
    await page.click('dialog[open] [data-action="cancel"]');
    await page.waitForSelector('dialog[open]', { state: 'detached' });
    assert(!(await page.locator('#runbar .badge[data-status="running"]').count()), 'a run started without confirmation');
    await kBox(page).fill(old);
    await kBox(page).press('Enter');
    await page.waitForFunction(() => document.querySelectorAll('#conditions .cond[data-holds="false"]').length === 0);
  });

  let run1 = 0;
  await step('start a realtime run and see the plots receive samples', async () => {
    await page.check('#mode-realtime');
    await page.fill('#speed', '1');
    await page.fill('#duration', '25');
    await page.click('#start');
    await waitStatus(page, 'running');
    await page.waitForFunction(() => Number(document.querySelector('#plots')?.dataset.samples ?? 0) > 200);
    const n1 = await samples(page);
    await page.waitForTimeout(400);
    assert((await samples(page)) > n1, 'sample count did not grow');
    run1 = await runId(page);
    assert(run1 > 0, 'no run id shown');
    assert((await page.locator('#plots .plot canvas').count()) >= 3, 'no plot canvases');
    assert(await inViewport(page, '#stop:not(:disabled)'), 'Stop is not on screen while running');
  });

  await step('finding 2: a live change that breaks a condition asks first; cancel keeps the gains', async () => {
    const before = await page.locator('#events li.event[data-event="k"]').count();
    const old = await kBox(page).inputValue();
    await kBox(page).fill('0');
    await kBox(page).press('Enter');
    await page.waitForSelector('dialog[open] [data-action="confirm"]');
    assert(/breaks a stability condition/.test((await page.textContent('dialog[open]')) ?? ''), 'no guardrail dialog');
    await page.click('dialog[open] [data-action="cancel"]');
    await page.waitForTimeout(500);
    assert((await kBox(page).inputValue()) === old, 'the box was not put back after Cancel');
    assert((await page.locator('#events li.event[data-event="k"]').count()) === before, 'a cancelled change was applied');
    // the conditions stay in sight next to the gains
    await kBox(page).scrollIntoViewIfNeeded();
    assert(await inViewport(page, '#cond-sticky'), 'the conditions summary is not visible beside the gains');
  });

  await step('finding 3: one slider drag is one gain change; events are numbered in a legend', async () => {
    const before = await page.locator('#events li.event[data-event="k"]').count();
    const slider = page.locator('[data-field="k"] input[type=range]').first();
    const box = await slider.boundingBox();
    await page.mouse.move(box.x + box.width * 0.55, box.y + box.height / 2);
    await page.mouse.down();
    for (let i = 1; i <= 16; i++) await page.mouse.move(box.x + box.width * (0.55 + i * 0.02), box.y + box.height / 2);
    await page.mouse.up();
    await page.waitForFunction((n) => document.querySelectorAll('#events li.event[data-event="k"]').length > n, before);
    await page.waitForTimeout(900);
    const after = await page.locator('#events li.event[data-event="k"]').count();
    assert(after === before + 1, `one drag gave ${after - before} events`);
    const nums = await page.$$eval('#events li.event', (l) => l.map((x) => x.getAttribute('data-n')));
    assert(nums.every((n, i) => Number(n) === i + 1), `legend numbers ${nums}`);
    const marks = await page.getAttribute('#plots', 'data-markers');
    assert((marks ?? '').split(' ').filter(Boolean).length === nums.length, `plots carry markers "${marks}" for ${nums.length} events`);
  });

  await step('gain entry → marker latency', async () => {
    const lat = [];
    for (const v of ['5', '6', '7']) {
      await page.evaluate(() => {
        const box = document.querySelector('[data-field="k"] input.num-in');
        const n0 = document.querySelectorAll('#events li.event').length;
        window.__lat = null;
        box.addEventListener('keydown', (e) => e.key === 'Enter' && (window.__t0 = performance.now()), { once: true, capture: true });
        const mo = new MutationObserver(() => {
          if (document.querySelectorAll('#events li.event').length > n0 && window.__lat === null) {
            window.__lat = performance.now() - window.__t0;
            mo.disconnect();
          }
        });
        mo.observe(document.querySelector('#events'), { childList: true, subtree: true });
      });
      await kBox(page).fill(v);
      await kBox(page).press('Enter');
      await page.waitForFunction(() => window.__lat !== null, null, { timeout: 20000 });
      lat.push(await page.evaluate(() => window.__lat));
    }
    console.log(`  gain entry → marker: ${lat.map((x) => x.toFixed(0)).join(', ')} ms (goal ≤ 200 ms)`);
    assert(Math.min(...lat) <= 1000, `a gain change took ${Math.min(...lat)} ms to show`);
  });

  await step('a second tab joining the running run gets its samples and events', async () => {
    const p2 = await ctx.newPage();
    try {
      await p2.goto(`${base}/#/run/${run1}`);
      await p2.waitForFunction(() => Number(document.querySelector('#plots')?.dataset.samples ?? 0) > 1000);
      await p2.waitForSelector('#events li.event[data-event="k"]');
      const n1 = await page.locator('#events li.event[data-event="k"]').count();
      const n2 = await p2.locator('#events li.event[data-event="k"]').count();
      assert(n1 === n2, `the joining tab lists ${n2} k changes, the first ${n1}`);
    } finally {
      await p2.close();
    }
  });

  await step('metrics when the run ends; rise and settling marked on the error plots', async () => {
    await waitStatus(page, 'completed', 30000);
    await page.waitForSelector('#metrics table[data-testid="metrics-table"] tbody tr');
    assert((await page.locator('#metrics tbody tr').count()) >= 5, 'metrics table too short');
    await page.waitForFunction(() => /rise/.test(document.querySelector('.plot[data-plot="e1"]')?.dataset.localMarkers ?? ''));
    assert((await samples(page)) > 25000, 'too few samples drawn for a 25 s run at 2 kHz');
  });

  await step(`screenshot of the main view → ${path.relative(webDir, shot)}`, async () => {
    fs.mkdirSync(path.dirname(shot), { recursive: true });
    await page.evaluate(() => document.querySelectorAll('.toast').forEach((t) => t.remove()));
    await page.waitForTimeout(300);
    await page.screenshot({ path: shot });
  });

  await step('finding 10: text meets WCAG AA contrast (dark and light theme)', async () => {
    const dark = await contrastFailures(page);
    await page.click('button[aria-label="Toggle dark/light theme"]');
    await page.waitForTimeout(300);
    const light = await contrastFailures(page);
    await page.click('button[aria-label="Toggle dark/light theme"]');
    assert(dark.length === 0 && light.length === 0, `low contrast or small text:\ndark: ${dark.join('\n')}\nlight: ${light.join('\n')}`);
  });

  await step('finding 9: plots have readable ticks and legend values', async () => {
    // The theme toggle above rebuilt the plots: wait until every one has drawn its axes again.
    await page
      .waitForFunction(
        () => [...document.querySelectorAll('#plots .plot[data-kind="time"]')].every((c) => (c.dataset.yticks ?? '') !== ''),
        undefined,
        { timeout: 15000 },
      )
      .catch(() => {});
    const bad = await page.$$eval('#plots .plot[data-kind="time"]', (cells) =>
      cells
        .map((c) => ({ id: c.dataset.plot, ticks: (c.dataset.yticks ?? '').split('|').filter(Boolean), legend: c.querySelector('.u-legend')?.textContent ?? '' }))
        .filter((x) => x.ticks.length < 3 || /e-\d{3}/.test(x.legend) || x.ticks.some((t) => /e-\d{3}/.test(t))),
    );
    assert(bad.length === 0, `plots with unreadable axes or legends: ${JSON.stringify(bad).slice(0, 400)}`);
  });

  await step('plots users choose: remove a plot, add a signal, add the phase portrait with s = 0', async () => {
    await page.click('#plots-menu-btn');
    // removing one plot keeps the others as they are (they are not built again: that lays out the page)
    await page.evaluate(() => { document.querySelector('.plot[data-plot="q1"] canvas').__kept = true; });
    await page.click('[data-remove-plot="tau2"]');
    await page.waitForSelector('.plot[data-plot="tau2"]', { state: 'detached' });
    assert(await page.evaluate(() => document.querySelector('.plot[data-plot="q1"] canvas').__kept === true), 'removing a plot rebuilt the others');
    await page.selectOption('#add-to-e1', 'dq1');
    await page.click('[data-add-series="e1"]');
    await page.waitForFunction(() => /dq1/.test(document.querySelector('.plot[data-plot="e1"] .u-legend')?.textContent ?? ''));
    await page.click('[data-add-xy="phase1"]');
    await page.waitForSelector('.plot[data-plot="phase1"]');
    await page.waitForFunction(() => Number(document.querySelector('.plot[data-plot="phase1"]')?.dataset.points ?? 0) > 10);
    assert(/s = 0/.test((await page.textContent('.plot[data-plot="phase1"]')) ?? ''), 'the phase portrait has no sliding line');
    await page.click('#plots-reset');
    await page.waitForSelector('.plot[data-plot="tau2"]');
    await page.click('#plots-menu-btn');
  });

  await step('findings 5 and 9: the thesis’s gains that fail their conditions are explained, the nearest passing gains offered; plant changes marked', async () => {
    await pick(page, 'ch2-yang-tracking', 'iadsc');
    await page.waitForSelector('[data-testid="preset-note"]');
    assert(/sufficient, not necessary/.test((await page.textContent('[data-testid="preset-note"]')) ?? ''), 'the note does not explain sufficiency');
    await page.waitForSelector('[data-testid="nearest"], [data-testid="nearest-none"]', { timeout: 30000 });
    assert(await page.locator('[data-testid="nearest"]').count(), 'no nearest gains found for the preset');
    // run the thesis's gains (confirmed) past the +50 % change at 40 s
    await page.check('#mode-fast');
    await page.fill('#duration', '41');
    await page.click('#start');
    await page.click('dialog[open] [data-action="confirm"]');
    await waitStatus(page, 'completed', 60000);
    await page.waitForSelector('#metrics table[data-testid="metrics-table"]', { timeout: 30000 });
    await page.waitForSelector('#events li.event[data-kind="plant"]');
    assert(/40\.000 s/.test((await page.textContent('#events li.event[data-kind="plant"]')) ?? ''), 'the plant change is not at 40 s');
    assert(/plant/.test((await page.getAttribute('#plots', 'data-markers')) ?? ''), 'the plant change is not marked on the plots');
    // use the nearest gains: every condition holds
    await page.click('[data-action="use-nearest"]');
    await page.waitForFunction(() => document.querySelectorAll('#conditions .cond').length > 0 && document.querySelectorAll('#conditions .cond[data-holds="false"]').length === 0, null, { timeout: 15000 });
  });

  await step('the arm view: the COOL arm from its URDF, live pose, replay of a stored run synced to the plots', async () => {
    await pick(page, 'ch2-cool-tracking', 'smc');
    await page.check('#mode-fast');
    await page.fill('#duration', '3');
    await page.click('#start');
    await page.waitForSelector('dialog[open], #runbar .badge[data-status="running"], #runbar .badge[data-status="completed"]');
    if (await page.locator('dialog[open] [data-action="confirm"]').count()) await page.click('dialog[open] [data-action="confirm"]');
    await page.waitForSelector('#metrics table[data-testid="metrics-table"]', { timeout: 30000 });
    await page.waitForFunction(() => (document.querySelector('#arm-view')?.dataset.pose ?? '').split(',').length === 3);
    const end = await page.getAttribute('#arm-view', 'data-pose');
    assert((await page.getAttribute('#arm-view', 'data-renderer')) === 'webgl', `the 3D arm is drawn with ${await page.getAttribute('#arm-view', 'data-renderer')}, not WebGL`);
    assert((await armPainted(page)) > 200, 'the WebGL arm view drew nothing');
    await page.waitForSelector('#replay', { state: 'visible' });
    await page.fill('#replay', '300');
    await page.dispatchEvent('#replay', 'input');
    await page.waitForFunction((e) => (document.querySelector('#arm-view')?.dataset.pose ?? e) !== e, end);
    const cur = Number(await page.getAttribute('#plots', 'data-cursor'));
    assert(Math.abs(cur - 0.9) < 0.01, `the plots show the replay time at ${cur} s, expected 0.9`);
    await page.fill('#replay', '1000');
    await page.dispatchEvent('#replay', 'input');
  });

  let run2 = 0;
  await step('finding 8: reopening a run restores it; "Run again" repeats it exactly', async () => {
    await pick(page, 'ch2-regulation', 'smc');
    await page.check('#mode-fast');
    await page.fill('#duration', '2.5');
    await page.fill('#seed', '7');
    await kBox(page).fill('6');
    await kBox(page).press('Enter');
    await page.waitForTimeout(300);
    // the run on screen before Start (the arm view's run): the new run's id is above it
    const shown = await runId(page);
    await page.click('#start');
    run2 = await newRunAfter(page, shown);
    await waitStatus(page, 'completed');
    // change the set-up, then reopen the run from history
    await page.fill('#duration', '9');
    await page.check('#mode-realtime');
    await page.click('a.tab[data-tab="history"]');
    await page.click(`button[data-open="${run2}"]`);
    await page.waitForSelector(`.run-title[data-run-id="${run2}"]`);
    assert((await page.inputValue('#duration')) === '2.5', 'duration not restored');
    assert((await page.inputValue('#seed')) === '7', 'seed not restored');
    assert(await page.isChecked('#mode-fast'), 'mode not restored');
    await page.click('#run-again');
    const run3 = await newRunAfter(page, run2);
    await waitStatus(page, 'completed');
    const [a, b] = [await getRun(run2), await getRun(run3)];
    for (const k of ['scenario', 'controller', 'duration', 'mode', 'seed', 'backend']) assert(JSON.stringify(a[k]) === JSON.stringify(b[k]), `run again changed ${k}: ${a[k]} → ${b[k]}`);
    assert(JSON.stringify(a.params) === JSON.stringify(b.params), 'run again changed the gains');
  });

  await step('finding 8: "Run again" repeats the gain changes made during the run, at the same times', async () => {
    await pick(page, 'ch2-regulation', 'smc');
    await page.check('#mode-realtime');
    await page.fill('#duration', '3');
    await kBox(page).fill('3');
    await kBox(page).press('Enter');
    await page.waitForTimeout(300);
    const shown = await runId(page);
    await page.click('#start');
    const live = await newRunAfter(page, shown);
    await waitStatus(page, 'running');
    for (const v of ['5', '7']) {
      const n = await page.locator('#events li.event[data-event="k"]').count();
      await page.waitForTimeout(600);
      await kBox(page).fill(v);
      await kBox(page).press('Enter');
      await page.waitForFunction((n0) => document.querySelectorAll('#events li.event[data-event="k"]').length > n0, n);
    }
    await waitStatus(page, 'completed');
    await page.click('#run-again');
    const again = await newRunAfter(page, live);
    await waitStatus(page, 'completed');
    const gains = (r) => r.events.filter((e) => (e.kind ?? 'gain') === 'gain').map((e) => ({ t: e.t, name: e.name, new: e.new }));
    const [a, b] = [await getRun(live), await getRun(again)];
    assert(gains(a).length === 2, `the live run has ${gains(a).length} gain changes: ${JSON.stringify(a.events)}`);
    assert(JSON.stringify(gains(a)) === JSON.stringify(gains(b)), `run again changed the gain changes: ${JSON.stringify(gains(a))} → ${JSON.stringify(gains(b))}`);
    assert(b.events.filter((e) => e.kind === 'gain').every((e) => e.scheduled === true), 'the repeated changes are not marked as scheduled');
    const legend = await page.$$eval('#events li.event[data-event="k"] .ev-change', (l) => l.map((x) => x.textContent));
    assert(legend.length === 2 && legend.every((x) => /\(scheduled\)$/.test(x ?? '')), `the events legend does not say the changes were scheduled: ${legend}`);
    assert(JSON.stringify(a.metrics) === JSON.stringify(b.metrics), 'the repeated run\'s metrics differ from the run it repeats');
  });

  await step('task space (ch3-impedance, constant c2): x vs x_d, e_x and the contact force per axis; the (x, z) path with both walls; metrics in m and N; "Run again" keeps the preset entry and the nominal model', async () => {
    await pick(page, 'ch3-impedance', 'constant_c2');
    await page.check('#mode-fast');
    await page.fill('#duration', '1');
    await page.check('#ideal');
    const before = await runId(page);
    await page.click('#start');
    await page.waitForSelector('dialog[open], #runbar .badge[data-status="running"], #runbar .badge[data-status="completed"]');
    if (await page.locator('dialog[open] [data-action="confirm"]').count()) await page.click('dialog[open] [data-action="confirm"]');
    const first = await newRunAfter(page, before);
    await waitStatus(page, 'completed', 60000);
    for (const id of ['task-x1', 'task-ex1', 'task-f1', 'task-x3', 'task-ex3', 'task-f3']) assert(await page.locator(`[data-plot="${id}"]`).count(), `no plot ${id} on a task-space run`);
    const unit = await page.textContent('[data-plot="task-f3"] .plot-title');
    assert(/\[N\]/.test(unit ?? ''), `the contact force plot is not in N: ${unit}`);
    await page.locator('[data-plot="task-path"]').scrollIntoViewIfNeeded();
    await page.waitForFunction(() => {
      const p = document.querySelector('[data-plot="task-path"]');
      return p && Number(p.dataset.points) > 10 && Number(p.dataset.refPoints) > 10 && p.dataset.guides === '2';
    });
    const legend = await page.textContent('[data-plot="task-path"] .xy-legend');
    assert(/10,000 N\/m/.test(legend ?? '') && /2,000 N\/m/.test(legend ?? ''), `the path does not name both walls: ${legend}`);
    await page.waitForSelector('#metrics th[data-space="task"][data-entry="z"]');
    assert(await page.locator('#metrics td[data-space="task"][data-unit="N"]').count(), 'no task-axis metric in N (contact force)');
    assert(await page.locator('#metrics td[data-space="joint"][data-unit="N·m"]').count(), 'no joint metric in N·m');
    // the arm view: both walls of the preset and the contact force as an arrow at the tool
    await page.waitForFunction(() => document.querySelector('#arm-view')?.dataset.walls === '2');
    const force = Number(await page.getAttribute('#arm-view', 'data-force'));
    assert(force > 0.05, `no contact force arrow at the end of the run (|F| = ${force} N)`);
    assert(/contact force \d/.test((await page.textContent('#arm-force')) ?? ''), 'the contact force is not named');
    // the same in the 2D fallback (no WebGL)
    const p2 = await ctx.newPage();
    await p2.addInitScript(() => localStorage.setItem('rl.arm.renderer', 'canvas'));
    await p2.goto(`${base}/#/run/${first}`);
    await p2.waitForFunction(() => document.querySelector('#arm-view')?.dataset.renderer === 'canvas' && document.querySelector('#arm-view')?.dataset.walls === '2' && Number(document.querySelector('#arm-view')?.dataset.force) > 0.05, null, { timeout: 30000 });
    assert((await armPainted(p2)) > 200, 'the 2D fallback arm view drew nothing');
    await p2.evaluate(() => localStorage.removeItem('rl.arm.renderer'));
    await p2.close();
    await page.click('#run-again');
    const again = await newRunAfter(page, first);
    await waitStatus(page, 'completed', 60000);
    const [a, b] = [await getRun(first), await getRun(again)];
    for (const k of ['scenario', 'controller', 'variant', 'ideal', 'duration', 'mode', 'seed']) assert(JSON.stringify(a[k]) === JSON.stringify(b[k]), `run again changed ${k}: ${a[k]} → ${b[k]}`);
    assert(a.variant === 'constant_c2' && a.ideal === true, `the run was stored as ${a.variant}, ideal ${a.ideal}`);
    assert(JSON.stringify(a.params) === JSON.stringify(b.params), 'run again changed the gains');
    // reopened from history, the set-up shows the preset entry and the nominal model it ran with
    await page.selectOption('#controller', 'variable_c2');
    await page.uncheck('#ideal');
    await page.click('a.tab[data-tab="history"]');
    await page.click(`button[data-open="${first}"]`);
    await page.waitForSelector(`.run-title[data-run-id="${first}"]`);
    await page.waitForFunction(() => document.querySelector('#controller')?.value === 'constant_c2' && document.querySelector('#ideal')?.checked);
    await page.uncheck('#ideal');
  });

  await step('an API error is shown in plain words (duration out of range)', async () => {
    await page.evaluate(() => document.querySelectorAll('.toast').forEach((t) => t.remove()));
    await page.fill('#duration', '99999');
    await page.click('#start');
    const toast = await page.waitForSelector('.toast-error');
    const text = (await toast.textContent()) ?? '';
    assert(/duration/i.test(text), `error toast does not name the duration: "${text}"`);
    assert(!/\{|"error"/.test(text), `error toast shows raw JSON: "${text}"`);
    await page.evaluate(() => document.querySelectorAll('.toast').forEach((t) => t.remove()));
  });

  await step('start and stop a realtime run (Ctrl+Enter, Ctrl+.)', async () => {
    await page.check('#mode-realtime');
    await page.fill('#duration', '30');
    await page.locator('#plots').focus();
    await page.keyboard.press('Control+Enter');
    await waitStatus(page, 'running');
    await page.waitForFunction(() => Number(document.querySelector('#plots')?.dataset.samples ?? 0) > 100);
    await page.keyboard.press('Control+.');
    await waitStatus(page, 'stopped', 15000);
    assert(!(await page.locator('#start').isDisabled()), 'Start stays disabled after Stop');
  });

  await step('compare two runs: metrics side by side, best highlighted', async () => {
    await page.click('a.tab[data-tab="history"]');
    await page.waitForSelector(`tr[data-run="${run1}"]`);
    await page.check(`input[data-select="${run1}"]`);
    await page.check(`input[data-select="${run2}"]`);
    await page.click('#compare-selected');
    await page.waitForSelector('table[data-testid="compare-table"] tbody tr');
    assert((await page.locator('table[data-testid="compare-table"] td.best').count()) > 0, 'no best value highlighted');
    await page.waitForFunction(() => Number(document.querySelector('#compare-plots')?.dataset.samples ?? 0) > 10);
    if (shotsDir) await page.screenshot({ path: path.join(shotsDir, 'compare.png'), fullPage: true });
  });

  await step('download the run CSV and check its contents', async () => {
    await page.click('a.tab[data-tab="history"]');
    await page.waitForSelector(`tr[data-run="${run1}"] a[data-export="csv"]`);
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`tr[data-run="${run1}"] a[data-export="csv"]`)]);
    const file = path.join(server.tmp, 'run.csv');
    await dl.saveAs(file);
    const lines = fs.readFileSync(file, 'utf8').trim().split(/\r?\n/);
    assert(lines[0].startsWith('t,q1,qd1,e1,tau1'), `CSV header is "${lines[0].slice(0, 60)}"`);
    assert(lines.length > 25000, `CSV has only ${lines.length} lines`);
  });

  await step('open a past run from history: drawn from stored series, events kept', async () => {
    await page.click(`tr[data-run="${run1}"] button[data-open="${run1}"]`);
    await page.waitForSelector(`.run-title[data-run-id="${run1}"]`);
    await page.waitForFunction(() => Number(document.querySelector('#plots')?.dataset.samples ?? 0) > 100);
    await page.waitForSelector('#events li.event[data-event="k"]');
  });

  await step('zoom by dragging on a plot, double-click resets', async () => {
    const span = () => page.evaluate(() => Number(document.querySelector('#plots').dataset.xmax) - Number(document.querySelector('#plots').dataset.xmin));
    const full = await span();
    const over = page.locator('#plots .plot').first().locator('.u-over');
    await over.scrollIntoViewIfNeeded();
    const box = await over.boundingBox();
    await page.mouse.move(box.x + box.width * 0.2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.5, box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    await page.waitForFunction((f) => Number(document.querySelector('#plots').dataset.xmax) - Number(document.querySelector('#plots').dataset.xmin) < f * 0.6, full);
    await over.dblclick();
    await page.waitForFunction((f) => Math.abs(Number(document.querySelector('#plots').dataset.xmax) - Number(document.querySelector('#plots').dataset.xmin) - f) < 1e-6, full);
  });

  await step('history as a dashboard: metric columns sorted by a click, tags and notes, search by gain and tag', async () => {
    await page.click('a.tab[data-tab="history"]');
    await page.waitForSelector(`tr[data-run="${run2}"] td[data-metric="rmse"]`);
    await page.click('th button[data-sort="rmse"]');
    await page.waitForSelector('table.runs[data-sort="rmse"]');
    const vals = await page.$$eval('tr[data-run] td[data-metric="rmse"]', (t) => t.map((x) => Math.abs(Number(x.textContent))).filter((v) => Number.isFinite(v)));
    assert(vals.length >= 2 && vals.every((v, i) => i === 0 || vals[i - 1] <= v * (1 + 1e-3) + 1e-12), `rmse column not ascending: ${vals}`);
    await page.click(`button[data-annotate="${run2}"]`);
    await page.fill('#annot-tags', 'tuned, week 3');
    await page.fill('#annot-notes', 'k = 6 settles fast');
    await page.click('dialog[open] [data-action="confirm"]');
    await page.waitForSelector(`tr[data-run="${run2}"] .chip[data-tag="tuned"]`);
    await page.fill('#f-tag', 'tuned');
    await page.dispatchEvent('#f-tag', 'change');
    await page.waitForFunction((id) => [...document.querySelectorAll('tr[data-run]')].map((r) => r.dataset.run).join() === String(id), run2);
    await page.fill('#f-tag', '');
    await page.dispatchEvent('#f-tag', 'change');
    await page.fill('#f-search', 'smc k=6');
    await page.waitForFunction(() => {
      const rows = [...document.querySelectorAll('tr[data-run]')];
      return rows.length > 0 && rows.every((r) => /k 6, /.test(r.querySelector('.gains')?.textContent ?? ''));
    });
    await page.fill('#f-search', 'k>>');
    await page.waitForSelector('[data-testid="history-error"]');
    assert(/gain condition/.test((await page.textContent('[data-testid="history-error"]')) ?? ''), 'a malformed search is not explained');
    await page.fill('#f-search', '');
    await page.click('th button[data-sort="id"]');
  });

  await step('history filters and delete with confirmation', async () => {
    await page.click('a.tab[data-tab="history"]');
    await page.waitForSelector(`tr[data-run="${run2}"]`);
    await page.selectOption('#f-status', 'diverged');
    await page.waitForSelector('#history-table .empty-state');
    await page.selectOption('#f-status', 'completed');
    await page.selectOption('#f-scenario', 'ch2-regulation');
    await page.waitForSelector(`tr[data-run="${run2}"]`);
    await page.click(`button[data-delete="${run2}"]`);
    await page.click('dialog[open] [data-action="confirm"]');
    await page.waitForSelector(`tr[data-run="${run2}"]`, { state: 'detached' });
    assert((await fetch(`${base}/api/runs/${run2}`)).status === 404, 'deleted run still answers');
    await page.click('.toolbar button:has-text("clear filters")');
  });

  await step('finding 6: phone layout at 390×844 — no sideways scrolling, run bar on top, plots stacked, set-up collapsible', async () => {
    const phone = await browser.newContext({ viewport: { width: 390, height: 844 }, colorScheme: 'dark', isMobile: true, hasTouch: true });
    const p = await phone.newPage();
    p.on('pageerror', (e) => consoleErrors.push(String(e)));
    try {
      await p.goto(`${base}/#/run/${run1}`);
      await p.waitForFunction(() => Number(document.querySelector('#plots')?.dataset.samples ?? 0) > 100);
      const wide = await p.evaluate(() => document.scrollingElement.scrollWidth);
      assert(wide <= 391, `the page is ${wide} px wide at 390 px`);
      assert(await inViewport(p, '#start'), 'Start is not on screen');
      const xs = await p.$$eval('#plots .plot', (c) => [...new Set(c.map((x) => Math.round(x.getBoundingClientRect().left)))]);
      assert(xs.length === 1, `plots are not stacked (columns at ${xs})`);
      await p.click('#setup-toggle');
      assert(await p.locator('#setup.collapsed').count(), 'set-up does not collapse');
      await p.evaluate(() => window.scrollTo(0, document.body.scrollHeight));
      await p.waitForTimeout(200);
      assert(await inViewport(p, '#runbar'), 'the run bar scrolls away on a phone');
      const bad = await contrastFailures(p);
      assert(bad.length === 0, `contrast on the phone layout:\n${bad.join('\n')}`);
      if (shotsDir) await p.screenshot({ path: path.join(shotsDir, 'phone.png') });
    } finally {
      await phone.close();
    }
  });

  await step('no uncaught errors in the page', async () => {
    const real = consoleErrors.filter((e) => !/favicon|Failed to load resource: the server responded with a status of 4\d\d/.test(e));
    assert(real.length === 0, `console errors:\n${real.join('\n')}`);
  });
} catch (e) {
  error = e ?? new Error('thrown: undefined');
}
await finish(t, { error, browser, server, name: 'dashboard e2e', note: useMock ? ' (mock labd)' : '' });
