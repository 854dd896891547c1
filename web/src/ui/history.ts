// Run history as a dashboard (GET /api/history): filters (scenario, controller, status, tag,
// dates), a search box for controller, tags, notes and gains ("smc k>2"), metric columns
// sorted by a click on their header (per joint or the worst joint), tags and notes on runs,
// paging, open, export, delete and selection for comparison.
import { api } from '../api';
import { errorMessage } from '../lib/errors';
import { filterByDate, historyQuery, pageText, type HistoryFilters } from '../lib/filters';
import { fmtDate, fmtNum, metricLabel } from '../lib/format';
import { DEFAULT_COLUMNS, gainsText, metricCell, metricNames, parseTags } from '../lib/history';
import { METRIC_ORDER } from '../lib/metrics';
import { KNOWN_STATUSES } from '../lib/status';
import type { ControllerInfo, HistoryRow, Scenario } from '../lib/types';
import { exportLinks, statusBadge } from './common';
import { clear, confirmDialog, debounce, h, toast } from './dom';

const PAGE = 20;
/** labd compares at most 8 runs at once (docs/api.md) */
const MAX_COMPARE = 8;

export class HistoryView {
  readonly el: HTMLElement;
  private filters: HistoryFilters = { limit: PAGE, offset: 0 };
  private selected = new Set<number>();
  private columns = JSON.parse(localStorage.getItem('rl-history-columns') ?? 'null') ?? DEFAULT_COLUMNS;
  private scenarioSel = h('select', { id: 'f-scenario', 'data-filter': 'scenario' });
  private controllerSel = h('select', { id: 'f-controller', 'data-filter': 'controller' });
  private statusSel = h('select', { id: 'f-status', 'data-filter': 'status' });
  private tagIn = h('input', { type: 'text', id: 'f-tag', 'data-filter': 'tag', placeholder: 'tag', size: 10 });
  private searchIn = h('input', { type: 'search', id: 'f-search', 'data-filter': 'q', placeholder: 'search: smc k>2 tuned', size: 22, 'aria-label': 'Search by controller, scenario, tag, notes or gain (k>2, lambda=10)' });
  private jointSel = h('select', { id: 'f-joint', 'aria-label': 'Joint of the metric columns' });
  private fromIn = h('input', { type: 'date', id: 'f-from', 'data-filter': 'from' });
  private toIn = h('input', { type: 'date', id: 'f-to', 'data-filter': 'to' });
  private columnsBtn = h('button', { type: 'button', class: 'btn btn-sm', id: 'history-columns-btn', 'aria-expanded': 'false' }, 'metric columns');
  private columnsPanel = h('div', { class: 'card columns-menu', id: 'history-columns', hidden: true });
  private tableEl = h('div', { class: 'history-table', id: 'history-table' });
  private pageInfo = h('span', { class: 'muted', id: 'page-info' });
  private prevBtn = h('button', { type: 'button', class: 'btn btn-sm' }, '‹ newer');
  private nextBtn = h('button', { type: 'button', class: 'btn btn-sm' }, 'older ›');
  private compareBtn = h('button', { type: 'button', class: 'btn btn-primary', id: 'compare-selected', disabled: true }, 'Compare selected');
  private seq = 0;
  private known: string[] = [];
  onOpen: (id: number) => void = () => {};
  onCompare: (ids: number[]) => void = () => {};

  constructor() {
    const refresh = h('button', { type: 'button', class: 'btn btn-sm' }, '↻ refresh');
    const clearBtn = h('button', { type: 'button', class: 'btn btn-sm' }, 'clear filters');
    this.el = h(
      'div',
      { class: 'view history', id: 'view-history', hidden: true },
      h(
        'div',
        { class: 'toolbar card', role: 'search' },
        h('label', null, 'search ', this.searchIn),
        h('label', null, 'scenario ', this.scenarioSel),
        h('label', null, 'controller ', this.controllerSel),
        h('label', null, 'status ', this.statusSel),
        h('label', null, 'tag ', this.tagIn),
        h('label', null, 'from ', this.fromIn),
        h('label', null, 'to ', this.toIn),
        h('label', null, 'metrics of ', this.jointSel),
        this.columnsBtn,
        clearBtn,
        refresh,
        h('span', { class: 'spacer' }),
        this.compareBtn,
      ),
      this.columnsPanel,
      this.tableEl,
      h('div', { class: 'pager' }, this.prevBtn, this.pageInfo, this.nextBtn),
    );
    const reload = () => {
      this.readFilters();
      this.filters.offset = 0;
      void this.load();
    };
    for (const el of [this.scenarioSel, this.controllerSel, this.statusSel, this.fromIn, this.toIn, this.tagIn, this.jointSel]) el.addEventListener('change', reload);
    this.searchIn.addEventListener('input', debounce(reload, 350));
    refresh.addEventListener('click', () => void this.load());
    clearBtn.addEventListener('click', () => {
      this.filters = { limit: PAGE, offset: 0 };
      this.writeFilters();
      void this.load();
    });
    this.prevBtn.addEventListener('click', () => {
      this.filters.offset = Math.max(0, (this.filters.offset ?? 0) - PAGE);
      void this.load();
    });
    this.nextBtn.addEventListener('click', () => {
      this.filters.offset = (this.filters.offset ?? 0) + PAGE;
      void this.load();
    });
    this.columnsBtn.addEventListener('click', () => {
      this.columnsPanel.hidden = !this.columnsPanel.hidden;
      this.columnsBtn.setAttribute('aria-expanded', String(!this.columnsPanel.hidden));
      this.renderColumns();
    });
    this.compareBtn.addEventListener('click', () => this.onCompare([...this.selected].sort((a, b) => a - b)));
    this.setOptions([], []);
  }

  setOptions(scenarios: Scenario[], controllers: ControllerInfo[]): void {
    const opt = (v: string, l: string) => h('option', { value: v }, l);
    clear(this.scenarioSel, opt('', 'any'), scenarios.map((s) => opt(s.id, s.id)));
    clear(this.controllerSel, opt('', 'any'), controllers.map((c) => opt(c.id, c.id)));
    clear(this.statusSel, opt('', 'any'), KNOWN_STATUSES.map((s) => opt(s, s)));
    const dof = Math.max(1, ...scenarios.map((s) => s.dof));
    clear(this.jointSel, opt('', 'the worst joint'), Array.from({ length: dof }, (_, i) => opt(String(i + 1), `joint ${i + 1}`)));
    this.writeFilters();
  }

  private readFilters(): void {
    const f = this.filters;
    f.scenario = this.scenarioSel.value || undefined;
    f.controller = this.controllerSel.value || undefined;
    f.status = this.statusSel.value || undefined;
    f.from = this.fromIn.value || undefined;
    f.to = this.toIn.value || undefined;
    f.tag = this.tagIn.value.trim() || undefined;
    f.q = this.searchIn.value.trim() || undefined;
    f.joint = this.jointSel.value || undefined;
  }

  private writeFilters(): void {
    const f = this.filters;
    this.scenarioSel.value = f.scenario ?? '';
    this.controllerSel.value = f.controller ?? '';
    this.statusSel.value = f.status ?? '';
    this.fromIn.value = f.from ?? '';
    this.toIn.value = f.to ?? '';
    this.tagIn.value = f.tag ?? '';
    this.searchIn.value = f.q ?? '';
    this.jointSel.value = f.joint ?? '';
  }

  private renderColumns(): void {
    const all = [...new Set([...METRIC_ORDER, ...this.known])];
    clear(
      this.columnsPanel,
      h('span', { class: 'muted' }, 'Metric columns: '),
      all.map((k) => {
        const cb = h('input', { type: 'checkbox', 'data-column': k, checked: this.columns.includes(k) });
        cb.addEventListener('change', () => {
          this.columns = cb.checked ? [...this.columns, k] : this.columns.filter((c: string) => c !== k);
          localStorage.setItem('rl-history-columns', JSON.stringify(this.columns));
          void this.load();
        });
        return h('label', { class: 'check inline' }, cb, ` ${metricLabel(k)}`);
      }),
    );
  }

  private updateCompareBtn(): void {
    const n = this.selected.size;
    this.compareBtn.disabled = n < 2 || n > MAX_COMPARE;
    this.compareBtn.textContent = n ? `Compare selected (${n})` : 'Compare selected';
    this.compareBtn.title = n < 2 ? 'Select two or more runs' : n > MAX_COMPARE ? `At most ${MAX_COMPARE} runs can be compared` : '';
  }

  private sortBy(key: string): void {
    const f = this.filters;
    const metric = key !== 'id' && key !== 'duration';
    if (f.sort === key || (!f.sort && key === 'id')) f.order = (f.order ?? (metric ? 'asc' : 'desc')) === 'asc' ? 'desc' : 'asc';
    else {
      f.sort = key;
      f.order = metric ? 'asc' : 'desc';
    }
    f.offset = 0;
    void this.load();
  }

  async load(): Promise<void> {
    const seq = ++this.seq;
    const f = this.filters;
    this.tableEl.classList.add('pending');
    let runs: HistoryRow[];
    let total: number;
    try {
      const r = await api.history(historyQuery(f));
      if (seq !== this.seq) return;
      if (f.from || f.to) {
        const all = filterByDate(r.runs, f.from, f.to);
        total = all.length;
        runs = all.slice(f.offset ?? 0, (f.offset ?? 0) + PAGE);
      } else {
        runs = r.runs;
        total = r.total;
      }
    } catch (e) {
      if (seq !== this.seq) return;
      clear(this.tableEl, h('p', { class: 'error', 'data-testid': 'history-error' }, errorMessage(e, 'Loading the run history')));
      return;
    } finally {
      this.tableEl.classList.remove('pending');
    }
    this.known = [...new Set([...this.known, ...metricNames(runs)])];
    const off = f.offset ?? 0;
    this.pageInfo.textContent = pageText(off, runs.length, total);
    this.prevBtn.disabled = off === 0;
    this.nextBtn.disabled = off + runs.length >= total;
    if (runs.length === 0) {
      const filtered = !!(f.scenario || f.controller || f.status || f.from || f.to || f.tag || f.q);
      clear(this.tableEl, h('div', { class: 'empty-state' }, h('h2', null, filtered ? 'No runs match these filters' : 'No runs yet'), h('p', null, filtered ? 'Clear or widen the filters.' : 'Start a run from the Live view; it will be listed here.')));
      this.updateCompareBtn();
      return;
    }
    const sortKey = f.sort ?? 'id';
    const arrow = (k: string) => (sortKey === k ? ((f.order ?? (k === 'id' || k === 'duration' ? 'desc' : 'asc')) === 'asc' ? ' ▲' : ' ▼') : '');
    const sortable = (k: string, label: string) => {
      const b = h('button', { type: 'button', class: 'th-sort', 'data-sort': k, title: `Sort by ${label}` }, label, arrow(k));
      b.addEventListener('click', () => this.sortBy(k));
      return h('th', { scope: 'col', 'aria-sort': sortKey === k ? ((f.order ?? 'desc') === 'asc' ? 'ascending' : 'descending') : 'none' }, b);
    };
    const joint = f.joint ? Number(f.joint) : undefined;
    clear(
      this.tableEl,
      h(
        'table',
        { class: 'table runs', 'data-sort': sortKey },
        h(
          'thead',
          null,
          h(
            'tr',
            null,
            h('th', { scope: 'col' }, ''),
            sortable('id', 'id'),
            h('th', { scope: 'col' }, 'created'),
            h('th', { scope: 'col' }, 'experiment · controller'),
            h('th', { scope: 'col' }, 'status'),
            sortable('duration', 't / duration'),
            this.columns.map((k: string) => sortable(k, metricLabel(k))),
            h('th', { scope: 'col' }, 'tags · notes'),
            h('th', { scope: 'col' }, 'export'),
            h('th', { scope: 'col' }, ''),
          ),
        ),
        h('tbody', null, runs.map((r) => this.row(r, joint))),
      ),
    );
    this.updateCompareBtn();
  }

  private async editNotes(r: HistoryRow): Promise<void> {
    const tags = h('input', { type: 'text', id: 'annot-tags', value: r.tags.join(', '), placeholder: 'tuned, week 3', size: 40 });
    const notes = h('textarea', { id: 'annot-notes', rows: 5, cols: 48, maxLength: 4000 });
    notes.value = r.notes;
    const ok = await confirmDialog(`Tags and notes of run ${r.id}`, h('div', { class: 'annot' }, h('label', null, 'tags (comma-separated) ', tags), h('label', null, 'notes ', notes)), 'Save');
    if (!ok) return;
    try {
      await api.annotate(r.id, { tags: parseTags(tags.value), notes: notes.value });
      toast(`Run ${r.id}: tags and notes saved.`, 'ok');
      void this.load();
    } catch (e) {
      toast(errorMessage(e, `Saving the notes of run ${r.id}`), 'error');
    }
  }

  private row(r: HistoryRow, joint?: number): HTMLElement {
    const cb = h('input', { type: 'checkbox', 'aria-label': `Select run ${r.id} for comparison`, 'data-select': String(r.id), checked: this.selected.has(r.id) });
    cb.addEventListener('change', () => {
      if (cb.checked) this.selected.add(r.id);
      else this.selected.delete(r.id);
      this.updateCompareBtn();
    });
    const open = h('button', { type: 'button', class: 'btn btn-sm', 'data-open': String(r.id) }, 'open');
    open.addEventListener('click', () => this.onOpen(r.id));
    const del = h('button', { type: 'button', class: 'btn btn-sm btn-danger-ghost', 'data-delete': String(r.id), 'aria-label': `Delete run ${r.id}` }, 'delete');
    del.addEventListener('click', async () => {
      const ok = await confirmDialog(`Delete run ${r.id}?`, h('p', null, `${r.scenario} · ${r.controller} · ${r.status}. Its samples, events, metrics, tags and notes are removed for good.${r.status === 'running' ? ' The run is stopped first.' : ''}`), 'Delete', true);
      if (!ok) return;
      try {
        await api.remove(r.id);
        this.selected.delete(r.id);
        toast(`Run ${r.id} deleted.`, 'ok');
        void this.load();
      } catch (e) {
        toast(errorMessage(e, `Deleting run ${r.id}`), 'error');
      }
    });
    const annot = h('button', { type: 'button', class: 'btn btn-sm', 'data-annotate': String(r.id), 'aria-label': `Tags and notes of run ${r.id}` }, '✎');
    annot.addEventListener('click', () => void this.editNotes(r));
    return h(
      'tr',
      { 'data-run': String(r.id) },
      h('td', null, cb),
      h('td', { class: 'num' }, String(r.id)),
      h('td', null, fmtDate(r.created_at)),
      h('td', { title: gainsText(r.params) }, `${r.scenario} · ${r.controller}`, h('div', { class: 'muted gains' }, gainsText(r.params))),
      h('td', null, statusBadge(r.status), r.backend === 'hardware' ? h('span', { class: 'badge backend-badge hw' }, 'hardware') : null),
      h('td', { class: 'num' }, `${fmtNum(r.t)} / ${fmtNum(r.duration)} s`),
      this.columns.map((k: string) => {
        const c = metricCell(r, k, joint);
        return h('td', { class: 'num', title: c.title, 'data-metric': k }, c.text);
      }),
      h('td', { class: 'tags' }, r.tags.map((t) => h('span', { class: 'chip', 'data-tag': t }, t)), r.notes ? h('span', { class: 'notes', title: r.notes }, ` ${r.notes.slice(0, 40)}${r.notes.length > 40 ? '…' : ''}`) : null, annot),
      h('td', null, exportLinks(r.id)),
      h('td', { class: 'row-actions' }, open, del),
    );
  }

  selectIds(ids: number[]): void {
    this.selected = new Set(ids);
    this.updateCompareBtn();
  }
}
