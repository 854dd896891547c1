// One study on the study page: progress (done / total, runs/s, time left) over its WebSocket,
// the share of runs that diverged or broke conditions, a scatter of two chosen measures with
// their Pareto front, a heat map over two gains, a histogram of a measure over the sampled
// plants of one gain point, the best runs, and "use these gains" for the selected run.
import { errorMessage } from '../lib/errors';
import { fmtNum } from '../lib/format';
import {
  bestRun,
  deleteBlocked,
  etaText,
  gainAxes,
  gainsText,
  heatMap,
  histogram,
  measures,
  paretoFront,
  percent,
  pointRuns,
  shares,
  type Measure,
  type StudyProgress,
  type StudyRun,
  type StudyRunDetail,
  type StudySummary,
} from '../lib/studies';
import { studyApi, studyLinks, watchStudy } from '../lib/studyapi';
import { clear, confirmDialog, h, toast } from './dom';
import { HeatPlot, HistPlot, ScatterPlot, type ScatterPoint } from './studyplots';

const TONE: Record<string, string> = { complete: 'ok', running: 'active', queued: 'active', interrupted: 'warn', failed: 'bad' };

export function studyBadge(status: string): HTMLElement {
  return h('span', { class: `badge tone-${TONE[status] ?? 'warn'}`, 'data-status': status }, status);
}

const select = (id: string, label: string) => h('select', { id, 'aria-label': label });

export class StudyDetail {
  readonly el: HTMLElement;
  onUseGains: (d: StudyRunDetail) => void = () => {};
  private id = 0;
  private study: StudySummary | null = null;
  private runs: StudyRun[] = [];
  private ms: Measure[] = [];
  private selected: StudyRun | null = null;
  private unwatch: (() => void) | null = null;
  private reloadTimer: ReturnType<typeof setTimeout> | null = null;
  private lastReload = 0;
  private seq = 0;
  /** the user picked the runs the histogram counts (else: the best gain point once there is one) */
  private gpChosen = false;

  private titleEl = h('h2', { class: 'study-title', id: 'study-title' });
  private metaEl = h('div', { class: 'muted hint', id: 'study-meta' });
  private badgeEl = h('span', { id: 'study-status' });
  private bar = h('progress', { id: 'study-progress', max: 1, value: 0 });
  private progressText = h('span', { class: 'num', id: 'study-progress-text' });
  private cancelBtn = h('button', { type: 'button', class: 'btn btn-danger-ghost', id: 'study-cancel', hidden: true }, 'Cancel study');
  private deleteBtn = h('button', { type: 'button', class: 'btn btn-sm btn-danger-ghost', id: 'study-delete' }, 'Delete');
  private sharesEl = h('div', { class: 'study-shares', id: 'study-shares' });
  private exportsEl = h('span', { class: 'exports', id: 'study-exports' });
  private sx = select('scatter-x', 'Measure on the horizontal axis');
  private sy = select('scatter-y', 'Measure on the vertical axis');
  private hx = select('heat-x', 'Gain on the horizontal axis');
  private hy = select('heat-y', 'Gain on the vertical axis');
  private hm = select('heat-m', 'Measure shown by colour');
  private gm = select('hist-m', 'Measure counted');
  private gp = select('hist-point', 'Runs counted');
  private scatter = new ScatterPlot();
  private heat = new HeatPlot();
  private hist = new HistPlot();
  private histNote = h('p', { class: 'hint muted', id: 'hist-note' });
  private selectedEl = h('div', { class: 'study-selected', id: 'study-selected' });
  private bestEl = h('div', { id: 'study-best' });

  constructor() {
    const card = (title: string, ...body: (HTMLElement | null)[]) => h('section', { class: 'card' }, h('h3', { class: 'sec-title' }, title), ...body);
    this.el = h(
      'div',
      { class: 'study-detail', id: 'study-detail', hidden: true },
      h(
        'div',
        { class: 'card study-head' },
        h('div', { class: 'study-head-row' }, h('a', { href: '#/studies', class: 'btn btn-sm' }, '‹ studies'), this.titleEl, this.badgeEl, h('span', { class: 'spacer' }), this.cancelBtn),
        this.metaEl,
        h('div', { class: 'study-progress-row' }, this.bar, this.progressText),
        h('div', { class: 'study-head-row' }, this.sharesEl, h('span', { class: 'spacer' }), this.exportsEl, this.deleteBtn),
      ),
      h(
        'div',
        { class: 'study-grid' },
        card('Two measures of every run', h('div', { class: 'study-controls' }, h('label', null, 'across ', this.sx), h('label', null, 'up ', this.sy)), this.scatter.el, h('p', { class: 'hint muted' }, 'Blue: feasible runs; grey: infeasible; red: diverged. Green line: the Pareto front of the feasible runs (nothing beats them on both). Click a point to select its run.')),
        card('Over two gains', h('div', { class: 'study-controls' }, h('label', null, 'across ', this.hx), h('label', null, 'up ', this.hy), h('label', null, 'colour ', this.hm)), this.heat.el, h('p', { class: 'hint muted' }, 'Each cell: the mean over its runs (plants and seeds). Crossed cells had a run that diverged.')),
        card('Over the sampled plants', h('div', { class: 'study-controls' }, h('label', null, 'count ', this.gm), h('label', null, 'of ', this.gp)), this.hist.el, this.histNote),
        card('Selected run', this.selectedEl, h('h3', { class: 'sec-title' }, 'Best feasible runs'), this.bestEl),
      ),
    );
    for (const s of [this.sx, this.sy]) s.addEventListener('change', () => this.drawScatter());
    for (const s of [this.hx, this.hy, this.hm]) s.addEventListener('change', () => this.drawHeat());
    for (const s of [this.gm, this.gp]) s.addEventListener('change', () => this.drawHist());
    this.gp.addEventListener('change', () => (this.gpChosen = true));
    this.scatter.onPick = (i) => this.select(this.runs.find((r) => r.index === i) ?? null);
    this.cancelBtn.addEventListener('click', () => void this.cancel());
    this.deleteBtn.addEventListener('click', () => void this.remove());
  }

  async open(id: number): Promise<void> {
    if (this.id !== id) {
      this.close();
      this.id = id;
      this.runs = [];
      this.selected = null;
      this.gpChosen = false;
      this.ms = [];
      clear(this.selectedEl, h('p', { class: 'empty' }, 'Pick a run on the scatter plot or in the list below.'));
    }
    await this.reload(true);
    const st = this.study?.status;
    if (st === 'running' || st === 'queued') this.watch();
  }

  close(): void {
    this.unwatch?.();
    this.unwatch = null;
    if (this.reloadTimer) clearTimeout(this.reloadTimer);
    this.reloadTimer = null;
    this.id = 0;
  }

  redraw(): void {
    if (!this.id) return;
    this.drawScatter();
    this.drawHeat();
    this.drawHist();
  }

  private watch(): void {
    this.unwatch?.();
    const id = this.id;
    this.unwatch = watchStudy(
      id,
      (f) => {
        if (this.id !== id) return;
        this.showProgress(f);
        if (f.type === 'end') void this.reload(true);
        else this.scheduleReload();
      },
      () => {
        if (this.id === id) void this.reload(true);
      },
    );
  }

  /** While it runs: the results again at most every 3 s. */
  private scheduleReload(): void {
    if (this.reloadTimer) return;
    const wait = Math.max(0, 3000 - (Date.now() - this.lastReload));
    this.reloadTimer = setTimeout(() => {
      this.reloadTimer = null;
      void this.reload(false);
    }, wait);
  }

  private async reload(withStudy: boolean): Promise<void> {
    const id = this.id;
    const seq = ++this.seq;
    this.lastReload = Date.now();
    try {
      const [s, runs] = await Promise.all([withStudy || !this.study ? studyApi.get(id) : Promise.resolve(this.study), studyApi.runs(id)]);
      if (this.id !== id || seq !== this.seq) return;
      this.study = s;
      this.runs = runs;
      this.renderHead();
      this.renderResults();
    } catch (e) {
      if (this.id === id) toast(errorMessage(e, `Loading study ${id}`), 'error');
    }
  }

  private renderHead(): void {
    const s = this.study;
    if (!s) return;
    this.titleEl.textContent = s.title || s.name;
    this.metaEl.textContent = `${s.name} · ${s.scenario} · ${s.controller}`;
    clear(this.badgeEl, studyBadge(s.live?.status ?? s.status));
    this.showProgress(s.live ?? { type: 'end', study: s.id, name: s.name, status: s.status, done: s.done, total: s.total, ran: 0, rate: 0, eta: 0, elapsed: 0, infeasible: 0, diverged: 0, jobs: 0 });
    clear(
      this.exportsEl,
      h('a', { class: 'btn btn-sm', href: studyLinks.csv(s.id), download: `study-${s.id}.csv`, 'data-export': 'csv' }, 'CSV'),
      h('a', { class: 'btn btn-sm', href: studyLinks.json(s.id), download: `study-${s.id}.json`, 'data-export': 'json' }, 'JSON'),
    );
  }

  private showProgress(f: StudyProgress): void {
    const running = f.status === 'running' || f.status === 'queued';
    this.bar.max = Math.max(1, f.total);
    this.bar.value = f.done;
    this.el.dataset.status = f.status;
    this.el.dataset.done = String(f.done);
    this.el.dataset.total = String(f.total);
    clear(this.badgeEl, studyBadge(f.status));
    const parts = [`${f.done} / ${f.total} runs`];
    if (running && f.rate > 0) parts.push(`${fmtNum(f.rate, 3)} runs/s on ${f.jobs} ${f.jobs === 1 ? 'core' : 'cores'}`, `about ${etaText(f.eta)} left`);
    if (f.status === 'queued') parts.push('waiting for the study before it');
    if (f.error) parts.push(`failed: ${f.error}`);
    this.progressText.textContent = parts.join(' · ');
    this.cancelBtn.hidden = !running;
    const blocked = deleteBlocked(f.status);
    this.deleteBtn.disabled = blocked !== '';
    this.deleteBtn.title = blocked;
  }

  private renderResults(): void {
    const s = this.study;
    const sh = shares(this.runs);
    const item = (key: string, label: string, n: number) => h('span', { class: 'study-share', 'data-share': key, 'data-count': n }, h('strong', null, percent(n, sh.runs)), ` ${label} (${n})`);
    clear(
      this.sharesEl,
      sh.runs
        ? [item('diverged', 'diverged', sh.diverged), item('conditions', 'broke a stability condition', sh.conditionsFail), item('infeasible', 'infeasible', sh.infeasible)]
        : h('span', { class: 'muted' }, 'No run has finished yet.'),
      sh.runs ? h('span', { class: 'muted' }, ` of ${sh.runs} runs`) : null,
    );
    const keep = (sel: HTMLSelectElement) => sel.value;
    const prev = { sx: keep(this.sx), sy: keep(this.sy), hx: keep(this.hx), hy: keep(this.hy), hm: keep(this.hm), gm: keep(this.gm), gp: keep(this.gp) };
    this.ms = measures(this.runs, s?.spec);
    const opts = (sel: HTMLSelectElement, list: { v: string; l: string }[], want: string, fallback: string) => {
      clear(sel, list.map((o) => h('option', { value: o.v }, o.l)));
      sel.value = list.some((o) => o.v === want) ? want : list.some((o) => o.v === fallback) ? fallback : (list[0]?.v ?? '');
    };
    const mlist = this.ms.map((m) => ({ v: m.key, l: m.label }));
    const terms = this.ms.filter((m) => m.key.startsWith('obj:'));
    opts(this.sx, mlist, prev.sx, terms.length >= 2 ? terms[0].key : 'objective');
    opts(this.sy, mlist, prev.sy, terms.length >= 2 ? terms[1].key : 'm:u_max:max');
    const gains = gainAxes(this.runs).map((g) => ({ v: g, l: g }));
    opts(this.hx, gains, prev.hx, gains[0]?.v ?? '');
    opts(this.hy, gains, prev.hy, gains[1]?.v ?? gains[0]?.v ?? '');
    opts(this.hm, mlist, prev.hm, 'objective');
    opts(this.gm, mlist, prev.gm, 'objective');
    const best = bestRun(this.runs);
    const points = [
      ...(best ? [{ v: 'best', l: `the best gain point (${gainsText(best.params)})` }] : []),
      ...(this.selected ? [{ v: 'selected', l: `the selected run’s gain point` }] : []),
      { v: 'all', l: 'every run' },
    ];
    opts(this.gp, points, this.gpChosen ? prev.gp : '', best ? 'best' : 'all');
    this.renderBest();
    this.redraw();
  }

  private measure(key: string): Measure | undefined {
    return this.ms.find((m) => m.key === key);
  }

  private drawScatter(): void {
    const mx = this.measure(this.sx.value);
    const my = this.measure(this.sy.value);
    if (!mx || !my) return;
    const pts: ScatterPoint[] = [];
    for (const r of this.runs) {
      const x = mx.value(r);
      const y = my.value(r);
      if (x !== null && y !== null) pts.push({ x, y, index: r.index, feasible: r.feasible, diverged: r.status === 'diverged' });
    }
    const feasible = pts.map((p, i) => ({ p, i })).filter(({ p }) => p.feasible);
    const front = paretoFront(feasible.map(({ p }) => p)).map((k) => feasible[k].i);
    this.scatter.set(pts, front, mx.label, my.label, this.selected?.index ?? null);
  }

  private drawHeat(): void {
    const m = this.measure(this.hm.value);
    if (!m || !this.hx.value) return this.heat.set({ xs: [], ys: [], binned: false, cells: [], min: 0, max: 1 }, '', '', '');
    this.heat.set(heatMap(this.runs, this.hx.value, this.hy.value || this.hx.value, m), this.hx.value, this.hy.value, m.label);
  }

  private drawHist(): void {
    const m = this.measure(this.gm.value);
    if (!m) return;
    let runs = this.runs;
    let what = 'every run';
    const best = bestRun(this.runs);
    if (this.gp.value === 'best' && best) {
      runs = pointRuns(this.runs, best.point);
      what = `the best gain point (${gainsText(best.params)})`;
    } else if (this.gp.value === 'selected' && this.selected) {
      runs = pointRuns(this.runs, this.selected.point);
      what = `the gain point ${gainsText(this.selected.params)}`;
    }
    const hs = histogram(runs.map((r) => m.value(r)));
    this.hist.set(hs, m.label);
    const plants = new Set(runs.map((r) => r.plant)).size;
    this.histNote.textContent = `${m.label} over ${runs.length} runs of ${what}: ${plants} sampled ${plants === 1 ? 'plant' : 'plants'}${hs.undefined ? `; ${hs.undefined} undefined, not counted` : ''}.`;
  }

  private renderBest(): void {
    const best = this.runs
      .filter((r) => r.feasible && r.objective !== null)
      .sort((a, b) => (a.objective as number) - (b.objective as number) || a.index - b.index)
      .slice(0, 5);
    if (!best.length) return void clear(this.bestEl, h('p', { class: 'empty' }, 'No feasible run yet.'));
    clear(
      this.bestEl,
      h(
        'table',
        { class: 'table' },
        h('thead', null, h('tr', null, ['run', 'gains', 'plant', 'objective', ''].map((c) => h('th', { scope: 'col' }, c)))),
        h(
          'tbody',
          null,
          best.map((r) => {
            const pick = h('button', { type: 'button', class: 'btn btn-sm', 'data-pick': r.index }, 'select');
            pick.addEventListener('click', () => this.select(r));
            return h('tr', { 'data-run-index': r.index }, h('td', { class: 'num' }, r.index), h('td', null, gainsText(r.params)), h('td', null, gainsText(r.plant_values) || '—'), h('td', { class: 'num' }, fmtNum(r.objective)), h('td', null, pick));
          }),
        ),
      ),
    );
  }

  private select(r: StudyRun | null): void {
    this.selected = r;
    if (!r) return;
    const use = h('button', { type: 'button', class: 'btn btn-primary', id: 'use-gains', 'data-run-index': r.index }, 'Use these gains');
    use.addEventListener('click', () => void this.useGains(r.index));
    clear(
      this.selectedEl,
      h(
        'dl',
        { class: 'kv study-kv', 'data-run-index': r.index },
        h('dt', null, 'run'),
        h('dd', null, `${r.index} (gain point ${r.point}, plant ${r.plant}, seed ${r.seed})`),
        h('dt', null, 'gains'),
        h('dd', { id: 'selected-gains' }, gainsText(r.params) || 'the study’s fixed gains'),
        h('dt', null, 'plant'),
        h('dd', null, gainsText(r.plant_values) || 'the preset’s'),
        h('dt', null, 'ended'),
        h('dd', null, r.status === 'completed' ? `completed at ${fmtNum(r.t_end)} s` : `${r.status} at ${fmtNum(r.t_end)} s${r.cause ? ` (${r.cause})` : ''}`),
        h('dt', null, 'objective'),
        h('dd', null, fmtNum(r.objective)),
        h('dt', null, 'feasible'),
        h('dd', null, r.feasible ? 'yes' : `no: ${r.violations.join('; ')}`),
      ),
      h('div', { class: 'actions' }, use, h('span', { class: 'hint muted' }, 'opens the run set-up with the whole gain set of this run (on the preset’s plant)')),
    );
    this.drawScatter();
    if (this.gp.value === 'selected' || !this.gp.querySelector('option[value="selected"]')) this.renderResults();
  }

  private async useGains(index: number): Promise<void> {
    try {
      const d = await studyApi.run(this.id, index);
      if (!d.gains) return void toast(d.gains_note ?? 'The gains of this run cannot be rebuilt.', 'error');
      this.onUseGains(d);
    } catch (e) {
      toast(errorMessage(e, `Reading run ${index} of the study`), 'error');
    }
  }

  private async cancel(): Promise<void> {
    try {
      await studyApi.cancel(this.id);
      toast('The study stops after the runs under way; what finished is kept. Run it again to resume.', 'info');
    } catch (e) {
      toast(errorMessage(e, 'Cancelling the study'), 'error');
    }
  }

  private async remove(): Promise<void> {
    const s = this.study;
    if (!s) return;
    if (!(await confirmDialog('Delete this study?', `“${s.title || s.name}” and its ${s.done} stored runs are deleted.`, 'Delete', true))) return;
    try {
      await studyApi.remove(s.id);
      location.hash = '#/studies';
    } catch (e) {
      toast(errorMessage(e, 'Deleting the study'), 'error');
    }
  }
}
