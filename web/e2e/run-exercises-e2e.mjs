#!/usr/bin/env node
// End-to-end test of the exercises pages in Debian's headless Chromium against a real labd:
// a student opens exercise 3 (instructions with KaTeX equations), sets gains outside the
// range (refused on the page), runs the reference gains, submits, sees the grade per criterion
// and the feedback; runs the thesis's gains, submits, sees them fail on TV; then the
// instructor's grade table shows the latest submission, opens its run, and exports the CSV.
//
//   LABD_BIN=/path/to/labd node e2e/run-exercises-e2e.mjs
import { assert, launch, preflight, startServer, tap } from './harness.mjs';

preflight({ mockAllowed: false });
const { step, counts, onFail } = tap();
let server = null;
let browser = null;

async function setGains(task, gains) {
  for (const [name, v] of Object.entries(gains)) await task.locator(`input[data-param="${name}"]`).fill(String(v));
}

async function runAndSubmit(page, task, gains, choice) {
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
    ['[data-task="tune"] .grade[data-submission]', before],
    { timeout: 60000 },
  );
  return run;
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
    goodRun = await runAndSubmit(page, task, { c1: 6, c2: 6, W: 60 }, 1);
    const grade = task.locator('.grade').first();
    assert((await grade.locator('[data-grade]').getAttribute('data-grade')) === 'passed', 'passed');
    assert((await grade.locator('.points').innerText()).startsWith('7 / 7'), 'all 7 points');
    const row = grade.locator('tr[data-criterion="settling_time[all] ≤ 1"]');
    assert((await row.getAttribute('class')) === 'pass', 'settling time passes');
    assert((await row.locator('td').nth(3).innerText()) === '≤ 1', 'bound shown');
    assert(Number(await row.locator('td').nth(2).innerText()) <= 1, 'measured shown');
  });

  let badRun = 0;
  await step('the thesis gains fail on TV with the feedback of the exercise', async () => {
    badRun = await runAndSubmit(page, task, { c1: 20, c2: 30, W: 100 }, 0);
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

  await step('no page errors', async () => {
    assert(errors.length === 0, errors.join('\n'));
  });
} catch {
  /* reported by the step */
} finally {
  await browser?.close();
  server?.stop();
  const { passed, failed } = counts();
  console.log(`# exercises e2e: ${passed} passed, ${failed} failed`);
  process.exit(failed || passed === 0 ? 1 : 0);
}
