#!/usr/bin/env node
// End-to-end test of the exercises pages in Debian's headless Chromium against a real labd:
// a student opens exercise 3 (instructions with KaTeX equations), sets gains outside the
// range (refused on the page), runs the reference gains, submits, sees the grade per criterion
// and the feedback; runs the thesis's gains, submits, sees them fail on TV; then the
// instructor's grade table shows the latest submission, opens its run, and exports the CSV.
//
//   LABD_BIN=/path/to/labd node e2e/run-exercises-e2e.mjs
import { assert, launch, preflight, startServer, finish, tap } from './harness.mjs';

preflight({ mockAllowed: false });
const t = tap();
const { step, onFail } = t;
let server = null;
let browser = null;
let error = null;

async function setGains(task, gains) {
  for (const [name, v] of Object.entries(gains)) await task.locator(`input[data-param="${name}"]`).fill(String(v));
}

const taskOf = (page, id) => page.locator(`[data-task="${id}"]`);

/** Runs the task with `gains`, waits for the end; returns the run's id. */
async function runTask(task, gains) {
  await setGains(task, gains);
  await task.locator('[data-action=run]').click();
  // Wait for this run to end (the status names it and links it).
  await task.locator('[data-action=run]:not([disabled])').waitFor({ timeout: 120000 });
  await task.locator('.ex-status[data-run]').waitFor({ timeout: 120000 });
  return Number(await task.locator('.ex-status').getAttribute('data-run'));
}

async function runAndSubmit(page, taskId, gains, choice) {
  const task = taskOf(page, taskId);
  await setGains(task, gains);
  await task.locator(`input[type=radio][value="${choice}"]`).check();
  const shown = task.locator('.grade[data-submission]');
  const before = (await shown.count()) ? await shown.first().getAttribute('data-submission') : null;
  await task.locator('[data-action=run]').click();
  // Wait for this run to end (the status names it and links it), then submit.
  await task.locator('[data-action=run]:not([disabled])').waitFor({ timeout: 120000 });
  await task.locator('.ex-status[data-run]').waitFor({ timeout: 120000 });
  const run = Number(await task.locator('.ex-status').getAttribute('data-run'));
  await task.locator('[data-action=submit]:not([disabled])').click();
  // The new grade replaces the one shown before.
  await page.waitForFunction(
    ([sel, prev]) => {
      const g = document.querySelector(sel);
      return g && g.getAttribute('data-submission') && g.getAttribute('data-submission') !== prev;
    },
    [`[data-task="${taskId}"] .grade[data-submission]`, before],
    { timeout: 60000 },
  );
  return run;
}

/** Answers the page's next prompts/confirms in order: a string accepts with it, null dismisses. */
function answerDialogs(page, answers) {
  const left = [...answers];
  const seen = [];
  const on = (d) => {
    seen.push(d.message());
    const a = left.shift();
    if (a === null || a === undefined) void d.dismiss();
    else void d.accept(a);
    if (!left.length) page.off('dialog', on);
  };
  page.on('dialog', on);
  return seen;
}

try {
  server = await startServer();
  browser = await launch();
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  onFail(async (name) => console.log(`  server log:\n${server.log().slice(-2000)}\n  page errors: ${errors.join('\n')}`));

  await step('the course lists the shipped exercises', async () => {
    await page.goto(`${server.base}/#/exercises`);
    await page.locator('[data-exercise="03-robustness"] a').waitFor({ timeout: 20000 });
    const n = await page.locator('.ex-list li').count();
    assert(n === 7, `7 exercises listed, got ${n}`);
  });

  const task = page.locator('[data-task="tune"]');
  await step('exercise 3 shows its instructions with typeset equations', async () => {
    await page.locator('[data-exercise="03-robustness"] a').click();
    await page.locator('.ex-exercise h2').waitFor();
    assert((await page.locator('.ex-exercise .katex').count()) > 3, 'KaTeX rendered the equations');
    assert(!(await page.locator('.ex-exercise').innerText()).includes('$$'), 'no raw TeX delimiters left');
    await task.locator('input[data-param="c1"]').waitFor();
    assert((await task.locator('.ex-locked').innerText()).includes('fixed:'), 'the locked gains are shown');
  });

  await step('a gain outside the exercise range is refused before running', async () => {
    await setGains(task, { c1: 500 });
    await task.locator('[data-action=run]').click();
    await page.waitForFunction(() => document.querySelector('[data-task="tune"] .ex-status')?.textContent?.includes('outside [0.5, 100]'));
  });

  let goodRun = 0;
  await step('the reference gains pass: grade, measured values, bounds and feedback', async () => {
    goodRun = await runAndSubmit(page, 'tune', { c1: 6, c2: 6, W: 60 }, 1);
    const api = await (await fetch(`${server.base}/api/runs/${goodRun}`)).json();
    assert(api.status === 'completed', `the run completed (${api.status})`);
    assert((await task.locator('.ex-status').getAttribute('data-end')) === 'completed', 'the status shows the end status of the API');
    assert((await task.locator('.ex-status').innerText()).includes(`run ${goodRun} in simulation: completed`), `status: ${await task.locator('.ex-status').innerText()}`);
    assert((await task.locator('.ex-left').innerText()) === '4 submissions left', `after one of 5: ${await task.locator('.ex-left').innerText()}`);
    const grade = task.locator('.grade').first();
    assert((await grade.locator('[data-grade]').getAttribute('data-grade')) === 'passed', 'passed');
    assert((await grade.locator('.points').innerText()).startsWith('7 / 7'), 'all 7 points');
    const row = grade.locator('tr[data-criterion="settling_time[all] ≤ 1"]');
    assert((await row.getAttribute('class')) === 'pass', 'settling time passes');
    assert((await row.locator('td').nth(3).innerText()) === '≤ 1', 'bound shown');
    assert(Number(await row.locator('td').nth(2).innerText()) <= 1, 'measured shown');
  });

  await step('changing a gain after the run takes its run away from Submit', async () => {
    assert(await task.locator('[data-action=submit]:not([disabled])').count(), 'Submit is enabled after the run');
    await task.locator('input[data-param="c1"]').fill('7');
    assert(await task.locator('[data-action=submit][disabled]').count(), 'Submit is disabled once the gains changed');
    assert(!(await task.locator('.ex-status[data-run]').count()), 'the status no longer offers the run');
    assert((await task.locator('.ex-stale').innerText()).includes('run again to submit'), 'the status says why');
    await task.locator('input[data-param="c1"]').fill('6');
    assert(await task.locator('[data-action=submit][disabled]').count(), 'changing it back does not bring the old run back');
  });

  let badRun = 0;
  await step('the thesis gains fail on TV with the feedback of the exercise', async () => {
    badRun = await runAndSubmit(page, 'tune', { c1: 20, c2: 30, W: 100 }, 0);
    assert((await task.locator('.ex-left').innerText()) === '3 submissions left', 'the line counts the second submission');
    const grade = task.locator('.grade').first();
    assert((await grade.locator('[data-grade]').getAttribute('data-grade')) === 'failed', 'not passed');
    const tv = grade.locator('tr[data-criterion="tv[all] ≤ 1000"]');
    assert((await tv.getAttribute('class')) === 'fail', 'TV criterion fails');
    assert((await tv.locator('.feedback').innerText()).includes('lower W'), 'feedback of the exercise shown');
    assert(badRun > goodRun, 'a new run');
  });

  await step('the grade table shows the latest submission, opens its run, exports CSV', async () => {
    await page.goto(`${server.base}/#/exercises/class/-`);
    const cell = page.locator('[data-student="local"] [data-cell="03-robustness/tune"]');
    await cell.waitFor({ timeout: 20000 });
    assert((await cell.getAttribute('class')).includes('failed'), 'latest (failing) submission counts');
    assert((await cell.locator('a').getAttribute('href')) === `#/run/${badRun}`, 'the cell opens the submitted run');
    await page.selectOption('#ex-f-task', '03-robustness/tune');
    await page.selectOption('#ex-f-state', 'passed');
    await page.locator('.ex-class-table .empty-state').waitFor();
    const href = await page.locator('#ex-csv').getAttribute('href');
    const csv = await (await fetch(`${server.base}${href}`)).text();
    const [head, row] = csv.split('\r\n');
    assert(head.startsWith('username,display_name,class,') && head.includes('03-robustness tune (7)'), `CSV header: ${head}`);
    assert(row.startsWith('local,'), `CSV row: ${row}`);
  });

  await step("the instructor's override: refused input sends nothing; points with a reason; empty removes it", async () => {
    const patches = [];
    page.on('request', (r) => r.method() === 'PATCH' && r.url().includes('/api/submissions/') && patches.push(r.postDataJSON()));
    await page.selectOption('#ex-f-state', 'any');
    const cell = page.locator('[data-student="local"] [data-cell="03-robustness/tune"]');
    await cell.waitFor();
    const pencil = () => page.locator('[data-student="local"] [data-cell="03-robustness/tune"] button');
    for (const [typed, says] of [['abc', 'not a number'], ['9', 'outside [0, 7]'], ['-1', 'outside [0, 7]']]) {
      answerDialogs(page, [typed]);
      await pencil().click();
      await page.waitForFunction((s) => [...document.querySelectorAll('#toasts .toast-error')].some((t) => t.textContent.includes(s)), says);
    }
    answerDialogs(page, ['5', null]); // the reason cancelled
    await pencil().click();
    await page.waitForTimeout(300);
    assert(patches.length === 0, `nothing sent for refused or cancelled input: ${JSON.stringify(patches)}`);
    answerDialogs(page, ['5', 'e2e: well argued in the report']);
    await pencil().click();
    await page.waitForFunction(() => document.querySelector('[data-student="local"] [data-cell="03-robustness/tune"] .ex-points')?.textContent === '5*');
    assert(JSON.stringify(patches) === JSON.stringify([{ points: 5, comment: 'e2e: well argued in the report' }]), `sent: ${JSON.stringify(patches)}`);
    const seen = answerDialogs(page, ['']);
    await pencil().click();
    await page.locator('dialog[open] [data-action=confirm]').click();
    await page.waitForFunction(() => !document.querySelector('[data-student="local"] [data-cell="03-robustness/tune"] .ex-points')?.textContent.includes('*'));
    assert(/leave empty to remove the override/.test(seen[0]), `the prompt says what empty does: ${seen[0]}`);
    assert(JSON.stringify(patches[1]) === JSON.stringify({ points: null, comment: '' }), `removal sent: ${JSON.stringify(patches[1])}`);
  });

  await step('a grade cell whose run was deleted is plain text, not a link', async () => {
    const del = await fetch(`${server.base}/api/runs/${badRun}`, { method: 'DELETE' });
    assert(del.ok, `DELETE run ${badRun}: ${del.status}`);
    await page.goto(`${server.base}/#/exercises`);
    await page.goto(`${server.base}/#/exercises/class/-`);
    const cell = page.locator('[data-student="local"] [data-cell="03-robustness/tune"]');
    // (the table is rendered again from the reply: wait for the new one)
    await cell.locator('span.ex-points').waitFor({ timeout: 20000 });
    assert((await cell.locator('a').count()) === 0, 'no link');
  });

  await step('a run that diverged says so, with its cause', async () => {
    // labd's runs of this exercise do not diverge: the run's end as the API would send it for one that did.
    await page.route('**/api/runs/*', async (route) => {
      const res = await route.fetch();
      const j = await res.json();
      if (j.status !== 'running') Object.assign(j, { status: 'diverged', end: { status: 'diverged', t: j.t, cause: 'e2e: joint 2 left ±10 rad' } });
      await route.fulfill({ response: res, json: j });
    });
    await page.goto(`${server.base}/#/exercises/03-robustness`);
    await task.locator('input[data-param="c1"]').waitFor();
    await runTask(task, { c1: 6, c2: 6, W: 60 });
    await page.unroute('**/api/runs/*');
    const text = await task.locator('.ex-status').innerText();
    assert(text.includes('diverged (e2e: joint 2 left ±10 rad)'), `status: ${text}`);
  });

  await step('with no submission left, Submit stays disabled and the line says 0', async () => {
    await page.route('**/api/exercises/03-robustness', async (route) => {
      const res = await route.fetch();
      const j = await res.json();
      for (const t of j.tasks) if (t.you) t.you.submissions_left = 1;
      await route.fulfill({ response: res, json: j });
    });
    await page.goto(`${server.base}/#/exercises`);
    await page.goto(`${server.base}/#/exercises/03-robustness`);
    // (the page is re-rendered from the routed reply: wait for it before the route goes)
    await page.waitForFunction(() => document.querySelector('[data-task="tune"] .ex-left')?.textContent === '1 submission left');
    await page.unroute('**/api/exercises/03-robustness');
    await runAndSubmit(page, 'tune', { c1: 6, c2: 6, W: 60 }, 1);
    assert((await task.locator('.ex-left').innerText()) === '0 submissions left', await task.locator('.ex-left').innerText());
    assert(await task.locator('[data-action=submit][disabled]').count(), 'Submit is disabled');
    await runTask(task, { c1: 6, c2: 6, W: 61 });
    assert(await task.locator('[data-action=submit][disabled]').count(), 'and stays so after another run');
    assert((await task.locator('[data-action=submit]').getAttribute('title')).includes('used every submission'), 'its title says why');
  });

  await step('a hardware task runs on the arm in real time; one that allows simulation offers the choice', async () => {
    // Exercise 7's tasks allow simulation; the same exercise as labd sends it with 'direct' on the arm only.
    await page.route('**/api/exercises/07-servo-torque-control', async (route) => {
      const res = await route.fetch();
      const j = await res.json();
      for (const t of j.tasks) if (t.id === 'direct') t.simulation_allowed = false;
      await route.fulfill({ response: res, json: j });
    });
    await page.goto(`${server.base}/#/exercises/07-servo-torque-control`);
    const direct = taskOf(page, 'direct');
    const torque = taskOf(page, 'torque');
    await direct.locator('[data-action=run]').waitFor();
    await page.unroute('**/api/exercises/07-servo-torque-control');
    assert((await direct.locator('.ex-where').innerText()).startsWith('On the arm, 12 s'), await direct.locator('.ex-where').innerText());
    assert((await direct.locator('select.ex-backend').count()) === 0, 'no choice when the task needs the arm');
    let req = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/tasks/direct/runs'));
    await direct.locator('[data-action=run]').click();
    let body = (await req).postDataJSON();
    assert(body.backend === 'hardware' && body.mode === 'realtime', `sent ${JSON.stringify(body)}`);
    await page.waitForFunction(() => /--hardware/.test(document.querySelector('[data-task="direct"] .ex-status')?.textContent ?? ''));

    assert((await torque.locator('.ex-where').innerText()).startsWith('On the arm or in simulation (choose below), 12 s'), await torque.locator('.ex-where').innerText());
    const options = await torque.locator('select.ex-backend option').allInnerTexts();
    assert(JSON.stringify(options) === '["On the arm","In simulation"]', `choices ${options}`);
    req = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/tasks/torque/runs'));
    await torque.locator('[data-action=run]').click();
    body = (await req).postDataJSON();
    assert(body.backend === 'hardware' && body.mode === 'realtime', `the arm by default: sent ${JSON.stringify(body)}`);
    await page.waitForFunction(() => /--hardware/.test(document.querySelector('[data-task="torque"] .ex-status')?.textContent ?? ''));
    await torque.locator('select.ex-backend').selectOption('sim');
    req = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/tasks/torque/runs'));
    await torque.locator('[data-action=run]:not([disabled])').click();
    body = (await req).postDataJSON();
    assert(body.backend === 'sim' && body.mode === 'fast', `sent ${JSON.stringify(body)}`);
    await torque.locator('.ex-status[data-run]').waitFor({ timeout: 120000 });
    assert((await torque.locator('.ex-status').innerText()).includes('in simulation: '), await torque.locator('.ex-status').innerText());
  });

  await step('no page errors', async () => {
    assert(errors.length === 0, errors.join('\n'));
  });
} catch (e) {
  error = e ?? new Error('thrown: undefined');
}
await finish(t, { error, browser, server, name: 'exercises e2e' });
