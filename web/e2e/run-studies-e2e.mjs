#!/usr/bin/env node
// End-to-end test of the study page in Debian's headless Chromium against a real labd: a tiny
// study (2 × 2 gains × 2 sampled plants, 1 s runs) typed on the page runs in labd; its progress
// reaches the end over the WebSocket; the shares, the scatter with its Pareto front, the heat
// map over the two gains and the histogram over the plants show what the API holds; "use these
// gains" opens the run set-up with the selected run's gains.
//
//   LABD_BIN=/path/to/labd node e2e/run-studies-e2e.mjs
import { assert, launch, preflight, startServer, finish, tap } from './harness.mjs';

preflight({ mockAllowed: false });
const t = tap();
const { step, onFail } = t;
let server = null;
let browser = null;
let error = null;

const study = {
  id: 'e2e-tiny',
  title: 'e2e: k against W on two plants',
  scenario: 'ch2-regulation',
  controller: 'smc',
  duration: 1,
  params: { lambda: 10 },
  design: {
    sampling: 'grid',
    gains: { k: [4, 12], W: [50, 100] },
    plants: { count: 2, sampling: 'random', seed: 5, vary: { m2: { scale: { uniform: [0.8, 1.2] } } } },
  },
  objectives: [
    { metric: 'settling_time', joint: 'max', weight: 1 },
    { metric: 'tv', joint: 'sum', weight: 1e-6 },
  ],
  constraints: { conditions: 'none', divergence: false },
};

try {
  server = await startServer();
  browser = await launch();
  const page = await browser.newPage({ viewport: { width: 1280, height: 1000 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  // One console error is expected: the 400 of the bad study this test sends on purpose (POST
  // /api/studies, while `badStudy` is open). Any other — another 400 included — is a failure.
  let badStudy = false;
  let bad400 = 0;
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const url = m.location()?.url ?? '';
    if (badStudy && bad400 === 0 && /status of 400/.test(m.text()) && new URL(url, server.base).pathname === '/api/studies') {
      bad400++;
      return;
    }
    errors.push(`${m.text()} (${url})`);
  });
  onFail(async () => console.log(`  server log:\n${server.log().slice(-2000)}\n  page errors: ${errors.join('\n')}`));
  let id = 0;

  await step('a study typed on the page runs in labd and its progress reaches the end', async () => {
    await page.goto(`${server.base}/#/studies`);
    await page.locator('#study-json').waitFor();
    await page.locator('#study-json').fill('{"id": "x", "scenario": "ch2-regulation", "controller": "nope", "design": {}}');
    badStudy = true;
    await page.locator('#study-start').click();
    await page.locator('#study-error:not([hidden])').waitFor();
    await page.waitForTimeout(200);
    badStudy = false;
    assert(/nope/.test(await page.textContent('#study-error')), 'the error names the unknown controller');
    assert(bad400 === 1, `the bad study's 400 was logged once (${bad400}); other errors: ${errors.join('; ')}`);
    await page.locator('#study-json').fill(JSON.stringify(study));
    await page.locator('#study-start').click();
    await page.waitForFunction(() => /^#\/studies\/\d+$/.test(location.hash));
    id = Number((await page.evaluate(() => location.hash)).split('/')[2]);
    await page.locator('#study-detail[data-status="complete"]').waitFor({ timeout: 120000 });
    assert((await page.getAttribute('#study-detail', 'data-done')) === '8', 'all 8 runs done');
    assert((await page.locator('#study-progress').evaluate((p) => [p.value, p.max].join('/'))) === '8/8', 'the bar is full');
    assert(/8 \/ 8 runs/.test(await page.textContent('#study-progress-text')), 'done / total shown');
  });

  await step('shares, scatter with its Pareto front, heat map and histogram show what the API holds', async () => {
    const runs = (await (await fetch(`${server.base}/api/studies/${id}/runs`)).json()).runs;
    assert(runs.length === 8, `8 runs over the API, got ${runs.length}`);
    const diverged = runs.filter((r) => r.status === 'diverged').length;
    const infeasible = runs.filter((r) => !r.feasible).length;
    await page.locator('[data-share="diverged"]').waitFor();
    assert(Number(await page.getAttribute('[data-share="diverged"]', 'data-count')) === diverged, 'diverged count');
    assert(Number(await page.getAttribute('[data-share="infeasible"]', 'data-count')) === infeasible, 'infeasible count');
    // default scatter: the two objective terms
    assert((await page.inputValue('#scatter-x')) === 'obj:0' && (await page.inputValue('#scatter-y')) === 'obj:1', 'scatter of the two objective terms');
    const points = Number(await page.getAttribute('#study-scatter', 'data-points'));
    assert(points === runs.filter((r) => r.objectives.every((v) => v !== null)).length && points > 0, `scatter points ${points}`);
    const front = (await page.getAttribute('#study-scatter', 'data-front')).split(',').filter(Boolean).map(Number);
    assert(front.length >= 1, 'a Pareto front');
    // the front: feasible runs nothing beats on both terms (checked here from the API's numbers)
    const feas = runs.filter((r) => r.feasible);
    for (const i of front) {
      const r = runs.find((x) => x.index === i);
      assert(r.feasible, `front run ${i} is feasible`);
      const beaten = feas.some((q) => q.objectives[0] <= r.objectives[0] && q.objectives[1] <= r.objectives[1] && (q.objectives[0] < r.objectives[0] || q.objectives[1] < r.objectives[1]));
      assert(!beaten, `front run ${i} is beaten`);
    }
    await page.selectOption('#scatter-y', 'm:u_max:max');
    assert(Number(await page.getAttribute('#study-scatter', 'data-points')) > 0, 'scatter redrawn for another measure');
    assert((await page.getAttribute('#study-heat', 'data-size')) === '2x2', 'heat map over the two gains: 2 × 2');
    assert((await page.getAttribute('#study-heat', 'data-cells')) === '4', '4 cells');
    const hv = await page.getAttribute('#study-hist', 'data-values');
    assert(hv === '2', `histogram over the 2 plants of the best gain point: ${hv} values (${await page.textContent('#hist-note')}, ${await page.inputValue('#hist-point')}, ${await page.inputValue('#hist-m')})`);
    assert(/2 sampled plants/.test(await page.textContent('#hist-note')), 'the histogram says what it counts');
    await page.selectOption('#hist-point', 'all');
    assert((await page.getAttribute('#study-hist', 'data-values')) === '8', 'histogram over every run');
  });

  await step('"use these gains" opens the run set-up with the selected run\'s gains', async () => {
    await page.locator('#study-best [data-pick]').first().click();
    await page.locator('#use-gains').waitFor();
    const index = Number(await page.getAttribute('#use-gains', 'data-run-index'));
    const detail = await (await fetch(`${server.base}/api/studies/${id}/runs/${index}`)).json();
    assert(Array.isArray(detail.gains?.k), 'the run has its whole gain set');
    await page.locator('#use-gains').click();
    await page.waitForFunction(() => location.hash === '#/live');
    await page.waitForFunction(
      ([k, W]) => {
        const v = (f) => [...document.querySelectorAll(`[data-field="${f}"] input.num-in`)].map((i) => Number(i.value));
        return v('k')[0] === k && v('W')[0] === W;
      },
      [detail.gains.k[0], detail.gains.W[0]],
      { timeout: 10000 },
    );
    assert((await page.inputValue('#controller')) === 'smc', 'the controller of the study');
  });

  await step('Delete is off while a study runs ("Cancel the study first") and back once it is cancelled', async () => {
    assert(!(await page.locator('#study-delete').isDisabled()), 'no block on a complete study');
    const big = { ...study, id: 'e2e-big', duration: 20, design: { ...study.design, gains: { k: [4, 6, 8, 10, 12], W: [50, 60, 70, 80, 90, 100] } } };
    const res = await fetch(`${server.base}/api/studies`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(big) });
    const text = await res.text();
    assert(res.ok, `POST the big study: ${res.status} ${text}`);
    const bigId = JSON.parse(text).id;
    await page.goto(`${server.base}/#/studies/${bigId}`);
    await page.locator('#study-detail[data-status="running"], #study-detail[data-status="queued"]').waitFor({ timeout: 20000 });
    assert(await page.locator('#study-delete').isDisabled(), 'Delete is disabled while it runs');
    assert((await page.getAttribute('#study-delete', 'title')) === 'Cancel the study first', 'its title says why');
    await page.locator('#study-cancel').click();
    await page.locator('#study-detail[data-status="interrupted"]').waitFor({ timeout: 60000 });
    assert(!(await page.locator('#study-delete').isDisabled()), 'Delete is back once cancelled');
  });

  await step('no page errors', async () => {
    assert(errors.length === 0, errors.join('\n'));
  });
} catch (e) {
  error = e ?? new Error('thrown: undefined');
}
await finish(t, { error, browser, server, name: 'studies e2e' });
