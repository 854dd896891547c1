#!/usr/bin/env node
// End-to-end test of accounts in Debian's headless Chromium against a real labd driving the
// emulated arm (`labctl hw emulate --arm cool3` on a pty link in a temporary folder): an
// instructor and two students, each in their own browser context, prove the permission table on
// the real UI — sign-in, name and role in the header, the booking calendar, only the slot holder
// drives, the other student watches (named in the hardware strip), cannot stop or change the
// holder's run (disabled, with the reason) and can e-stop it; the instructor sees the owner in the
// history and the audit log.
//
//   LABD_BIN=../build/bin/labd LABCTL_BIN=../build/bin/labctl npm run e2e:accounts
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { assert, dist, launch, preflight, tap, useMock, webDir } from './harness.mjs';

preflight({ mockAllowed: false });
if (useMock) process.exit(0);
const labd = path.resolve(webDir, process.env.LABD_BIN || '../build/bin/labd');
const labctl = path.resolve(webDir, process.env.LABCTL_BIN || path.join(path.dirname(labd), 'labctl'));
if (!fs.existsSync(labctl)) {
  console.error(`e2e: labctl not found at ${labctl} (set LABCTL_BIN)`);
  process.exit(1);
}
const { step, counts, onFail } = tap();
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'rl-e2e-acc-'));
const db = path.join(tmp, 'lab.db');
const link = path.join(tmp, 'arm');
const procs = [];
const PASSWORD = 'e2e-password-1';

const freePort = () =>
  new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const p = s.address().port;
      s.close(() => resolve(p));
    });
  });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function addUser(name, role, cls) {
  const args = ['users', 'add', name, '--role', role, '--password-stdin', '--db', db];
  if (cls) args.push('--class', cls);
  const r = spawnSync(labctl, args, { input: `${PASSWORD}\n`, encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`labctl users add ${name}: ${r.stderr}`);
}

let base = '';
let labdLog = '';
let browser = null;
const pages = {};

async function signIn(name) {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 860 } });
  const page = await ctx.newPage();
  page.setDefaultTimeout(20000);
  page.on('pageerror', (e) => console.log(`  [${name}] page error: ${e}`));
  await page.goto(`${base}/`);
  await page.waitForSelector('#signin-form:visible');
  await page.fill('#signin-user', name);
  await page.fill('#signin-password', PASSWORD);
  await page.click('#signin-submit');
  await page.waitForSelector(`#who[data-user="${name}"]`);
  pages[name] = page;
  return page;
}

const apiFrom = (page, method, url, body) =>
  page.evaluate(
    async ([m, u, b]) => {
      const r = await fetch(u, { method: m, headers: { 'Content-Type': 'application/json' }, body: b === undefined ? undefined : JSON.stringify(b) });
      return { status: r.status, body: await r.text() };
    },
    [method, url, body],
  );

try {
  addUser('teach', 'instructor', 'ctrl101');
  addUser('alice', 'student', 'ctrl101');
  addUser('bob', 'student', 'ctrl101');
  const emu = spawn(labctl, ['hw', 'emulate', '--link', link, '--arm', 'cool3', '--baud', '1000000'], { stdio: ['ignore', 'ignore', 'pipe'] });
  procs.push(emu);
  for (let i = 0; i < 250 && !fs.existsSync(link); i++) await sleep(20);
  assert(fs.existsSync(link), 'the emulator did not create its link');
  const port = await freePort();
  base = `http://127.0.0.1:${port}`;
  const server = spawn(labd, ['--port', String(port), '--db', db, '--web', dist, '--hardware', link], { stdio: ['ignore', 'pipe', 'pipe'] });
  procs.push(server);
  server.stdout.on('data', (d) => (labdLog += d));
  server.stderr.on('data', (d) => (labdLog += d));
  for (let t0 = Date.now(); ; ) {
    if (Date.now() - t0 > 30000) throw new Error(`labd did not start\n${labdLog}`);
    try {
      if ((await fetch(`${base}/api/health`)).ok) break;
    } catch {
      /* not yet */
    }
    await sleep(150);
  }
  console.log(`e2e: labd on ${base} with the emulated arm on ${link}`);
  browser = await launch();
  onFail(async (name) => {
    for (const [who, page] of Object.entries(pages)) {
      const f = path.join(os.tmpdir(), `rl-e2e-accounts-${who}.png`);
      await page.screenshot({ path: f }).catch(() => {});
      console.log(`  screenshot (${who}): ${f}`);
    }
    console.log(`  labd log:\n${labdLog.split('\n').slice(-15).join('\n')}`);
  });

  await step('anonymous visitors get the sign-in page, and a wrong password is refused', async () => {
    const ctx = await browser.newContext();
    const page = await ctx.newPage();
    await page.goto(`${base}/#/history`);
    await page.waitForSelector('#signin-form:visible');
    await page.fill('#signin-user', 'alice');
    await page.fill('#signin-password', 'not-the-password');
    await page.click('#signin-submit');
    await page.waitForFunction(() => /wrong user name or password/i.test(document.querySelector('#signin-message')?.textContent ?? ''));
    await ctx.close();
  });

  let teach, alice, bob;
  await step('three people sign in, each in their own browser; the header names them and their role', async () => {
    teach = await signIn('teach');
    alice = await signIn('alice');
    bob = await signIn('bob');
    const who = await alice.textContent('#who');
    assert(/alice · student · ctrl101/.test(who ?? ''), `header: "${who}"`);
    assert(!(await alice.isVisible('[data-tab="audit"]')), 'a student sees no audit tab');
    assert(await teach.isVisible('[data-tab="audit"]'), 'the instructor has the audit tab');
  });

  await step('before any booking, nobody but the instructor may drive: the hardware choice is disabled with the reason', async () => {
    await bob.goto(`${base}/#/live`);
    await bob.waitForSelector('#hwbar:not([hidden])');
    await bob.waitForFunction(() => document.querySelector('#backend-hardware')?.disabled === true && /book a hardware slot/i.test(document.querySelector('#backend-note')?.textContent ?? ''));
  });

  await step('the instructor publishes slots; alice books the one under way; bob sees it taken', async () => {
    await teach.goto(`${base}/#/bookings`);
    await teach.waitForSelector('#publish:not([hidden])');
    const local = (d) => {
      const p = (n) => String(n).padStart(2, '0');
      return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())}T${p(d.getHours())}:${p(d.getMinutes())}`;
    };
    const from = new Date(Date.now() - 2 * 60e3);
    await teach.fill('#pub-from', local(from));
    await teach.fill('#pub-to', local(new Date(from.getTime() + 30 * 60e3)));  // one slot: the queue waits
    await teach.fill('#pub-length', '30');
    await teach.click('#pub-submit');
    await teach.waitForSelector('tr.slot.now');
    await alice.goto(`${base}/#/bookings`);
    await alice.click('tr.slot.now [data-book]');
    await alice.waitForSelector('tr.slot.now.mine');
    await bob.goto(`${base}/#/bookings`);
    await bob.waitForSelector('tr.slot.now .slot-holder:has-text("alice")');
    assert((await bob.locator('tr.slot.now [data-book]').count()) === 0, 'bob can book the slot alice holds');
    // Bob queues for the next free slot.
    await bob.click('#queue-join');
    await bob.waitForSelector('#queue-list li.mine');
  });

  let runId = 0;
  await step('the slot holder drives: alice starts a hardware run; the strip names her as the driver', async () => {
    await alice.goto(`${base}/#/live`);
    await alice.waitForSelector('#scenario option[value="ch5-cool-absmc-5ms"]', { state: 'attached' });
    await alice.selectOption('#scenario', 'ch5-cool-absmc-5ms');
    await alice.selectOption('#controller', 'servo_direct');
    await alice.waitForFunction(() => document.querySelector('#backend-hardware') && !document.querySelector('#backend-hardware').disabled);
    await alice.check('#backend-hardware');
    await alice.fill('#duration', '40');
    await alice.click('#start');
    await alice.waitForSelector('#runbar .badge[data-status="running"]');
    runId = Number(await alice.getAttribute('.run-title[data-run-id]', 'data-run-id'));
    assert(runId > 0, 'no run id');
    await alice.waitForFunction(() => /alice drives run #\d+/.test(document.querySelector('#hw-driver')?.textContent ?? ''));
    assert(/by alice/.test((await alice.textContent('#run-owner')) ?? ''), 'the run bar names the owner');
  });

  await step('bob cannot drive in alice\'s slot, and the page says why', async () => {
    await bob.goto(`${base}/#/live`);
    await bob.waitForFunction(() => document.querySelector('#backend-hardware')?.disabled === true && /booked by alice/i.test(document.querySelector('#backend-note')?.textContent ?? ''));
    const r = await apiFrom(bob, 'POST', '/api/runs', { scenario: 'ch5-cool-absmc-5ms', controller: 'servo_direct', duration: 5, backend: 'hardware' });
    assert(r.status === 403, `bob's hardware run: ${r.status} ${r.body}`);
  });

  await step('bob watches: he is listed as a watcher, Stop and the gains are disabled with the reason, the server refuses his stop', async () => {
    await bob.click('#hw-watch');
    await bob.waitForSelector(`.run-title[data-run-id="${runId}"]`);
    await bob.waitForSelector('#runbar .badge[data-status="running"]');
    await bob.waitForFunction(() => {
      const s = document.querySelector('#stop');
      return s && s.disabled && /only when it is their own/.test(s.title);
    });
    assert(await bob.locator('#params input.num-in').first().isDisabled(), 'bob can edit alice\'s gains');
    await alice.waitForFunction(() => /watching: bob/.test(document.querySelector('#hw-watchers')?.textContent ?? ''));
    const r = await apiFrom(bob, 'POST', `/api/runs/${runId}/stop`);
    assert(r.status === 403, `bob's stop of alice's run: ${r.status} ${r.body}`);
    const p = await apiFrom(bob, 'PATCH', `/api/runs/${runId}/params`, { kp: 1 });
    assert(p.status === 403, `bob's gain change: ${p.status} ${p.body}`);
    assert(await alice.isEnabled('#stop'), 'the driver can stop her own run');
  });

  await step('the instructor sees the run in the history with its owner', async () => {
    await teach.goto(`${base}/#/history`);
    await teach.waitForSelector(`tr[data-run="${runId}"] td.owner[data-owner="alice"]`);
  });

  await step('the watcher presses the emergency stop: torque off, alice\'s run ends, the audit log names bob', async () => {
    await bob.waitForFunction(() => !document.querySelector('#estop')?.disabled);
    await bob.click('#estop');
    await alice.waitForSelector('#runbar .badge[data-status="estopped"]', { timeout: 30000 });
    const run = JSON.parse((await apiFrom(alice, 'GET', `/api/runs/${runId}`)).body);
    assert(/emergency stop by bob/.test(run.end?.cause ?? run.cause ?? ''), `the run's cause does not name bob: ${JSON.stringify(run.end ?? run.cause)}`);
    const arm = JSON.parse((await apiFrom(alice, 'GET', '/api/hardware')).body);
    assert(arm.torque_off === true, `torque not read back off after the e-stop: ${JSON.stringify(arm.torque_off)}`);
    await teach.goto(`${base}/#/audit`);
    await teach.waitForSelector('#audit-table tr[data-action="estop"]');
    const row = await teach.textContent('#audit-table tr[data-action="estop"]');
    assert(/bob/.test(row ?? ''), `the e-stop row: ${row}`);
    const hw = await (await fetch(`${base}/api/hardware`)).status;
    assert(hw === 401, `anonymous GET /api/hardware: ${hw}`);
  });

  await step('alice cancels her slot: the queue gives it to bob, who may now drive', async () => {
    await alice.goto(`${base}/#/bookings`);
    await alice.click('tr.slot.now [data-cancel]');
    await bob.goto(`${base}/#/bookings`);
    await bob.waitForSelector('tr.slot.now.mine', { timeout: 20000 });
    await bob.goto(`${base}/#/live`);
    await bob.waitForFunction(() => document.querySelector('#backend-hardware') && !document.querySelector('#backend-hardware').disabled, null, { timeout: 20000 });
  });

  await step('studies: a student may read them but not run one (the button says why); the instructor may', async () => {
    await bob.goto(`${base}/#/studies`);
    await bob.waitForSelector('#study-start');
    assert(await bob.isDisabled('#study-start'), 'a student can start a study');
    const why = (await bob.textContent('#study-refused')) ?? '';
    assert(/stud/i.test(why), `no reason shown: "${why}"`);
    const r = await apiFrom(bob, 'POST', '/api/studies', {});
    assert(r.status === 403, `a student's study: ${r.status} ${r.body}`);
    await teach.goto(`${base}/#/studies`);
    await teach.waitForSelector('#study-start');
    assert(await teach.isEnabled('#study-start'), 'the instructor cannot start a study');
  });

  await step('exercises: bob signs in, runs exercise 3 and submits; the grade is his; the instructor sees it in the class table and its CSV', async () => {
    await bob.goto(`${base}/#/exercises/03-robustness`);
    const task = bob.locator('[data-task="tune"]');
    await task.locator('input[data-param="c1"]').waitFor();
    for (const [name, v] of Object.entries({ c1: 6, c2: 6, W: 60 })) await task.locator(`input[data-param="${name}"]`).fill(String(v));
    await task.locator('input[type=radio][value="1"]').check();
    await task.locator('[data-action=run]').click();
    await task.locator('[data-action=run]:not([disabled])').waitFor({ timeout: 120000 });
    await task.locator('.ex-status[data-run]').waitFor({ timeout: 120000 });
    const run = Number(await task.locator('.ex-status').getAttribute('data-run'));
    const owner = JSON.parse((await apiFrom(bob, 'GET', `/api/runs/${run}`)).body).owner;
    assert(owner === 'bob', `the attempt's run belongs to ${owner}`);
    await task.locator('[data-action=submit]:not([disabled])').click();
    await task.locator('.grade[data-submission] [data-grade="passed"]').waitFor({ timeout: 60000 });
    // alice may not submit bob's run
    const steal = await apiFrom(alice, 'POST', '/api/exercises/03-robustness/tasks/tune/submissions', { run });
    assert(steal.status === 403 || steal.status === 400, `alice submitted bob's run: ${steal.status} ${steal.body}`);
    await teach.goto(`${base}/#/exercises/class/ctrl101`);
    const cell = teach.locator('[data-student="bob"] [data-cell="03-robustness/tune"]');
    await cell.waitFor({ timeout: 20000 });
    assert((await cell.getAttribute('class')).includes('passed'), `bob's cell: ${await cell.getAttribute('class')}`);
    const csv = (await apiFrom(teach, 'GET', '/api/classes/ctrl101/grades.csv')).body;
    assert(csv.split('\r\n').some((l) => l.startsWith('bob,')), `bob is not in the CSV: ${csv.slice(0, 300)}`);
    const refused = await apiFrom(bob, 'GET', '/api/classes/ctrl101/grades');
    assert(refused.status === 403, `a student read the class's grades: ${refused.status}`);
  });

  await step('sign out ends the session', async () => {
    await alice.click('#signout');
    await alice.waitForSelector('#signin-form:visible');
    const r = await apiFrom(alice, 'GET', '/api/runs');
    assert(r.status === 401, `after sign-out: ${r.status}`);
  });
} catch (e) {
  if (!counts().failed) console.log(`not ok - setup: ${e?.stack ?? e}\n${labdLog.split('\n').slice(-20).join('\n')}`);
  process.exitCode = 1;
} finally {
  await browser?.close().catch(() => {});
  for (const p of procs.reverse()) p.kill('SIGINT');
  await sleep(300);
  for (const p of procs) if (p.exitCode === null) p.kill('SIGKILL');
  fs.rmSync(tmp, { recursive: true, force: true });
  const { passed, failed } = counts();
  console.log(`${passed} passed, ${failed} failed`);
  if (failed) process.exitCode = 1;
}
