// Run history: filters (scenario, controller, status, date range), paging, open, export,
// delete, and selection for comparison.
import { api } from '../api';
import { errorMessage } from '../lib/errors';
import { filterByDate, historyQuery, pageText, type HistoryFilters } from '../lib/filters';
import { fmtDate, fmtNum } from '../lib/format';
import type { ControllerInfo, RunSummary, Scenario } from '../lib/types';
import { runRefusal } from '../lib/session';
import { exportLinks, statusBadge } from './common';
import { clear, confirmDialog, h, toast } from './dom';

const STATUSES = ['running', 'completed', 'stopped', 'diverged', 'failed', 'aborted'];
const PAGE = 20;
/** labd compares at most 8 runs at once (docs/api.md) */
const MAX_COMPARE = 8;

export class HistoryView {
  readonly el: HTMLElement;
  private filters: HistoryFilters = { limit: PAGE, offset: 0 };
  private selected = new Set<number>();
  private scenarioSel = h('select', { id: 'f-scenario', 'data-filter': 'scenario' });
  private controllerSel = h('select', { id: 'f-controller', 'data-filter': 'controller' });
  private statusSel = h('select', { id: 'f-status', 'data-filter': 'status' });
  private fromIn = h('input', { type: 'date', id: 'f-from', 'data-filter': 'from' });
  private toIn = h('input', { type: 'date', id: 'f-to', 'data-filter': 'to' });
  private ownerIn = h('input', { type: 'search', id: 'f-owner', 'data-filter': 'owner', placeholder: 'anyone', size: 10, 'aria-label': 'user' });
  private tableEl = h('div', { class: 'history-table', id: 'history-table' });
  private pageInfo = h('span', { class: 'muted', id: 'page-info' });
  private prevBtn = h('button', { type: 'button', class: 'btn btn-sm' }, '‹ newer');
  private nextBtn = h('button', { type: 'button', class: 'btn btn-sm' }, 'older ›');
  private compareBtn = h('button', { type: 'button', class: 'btn btn-primary', id: 'compare-selected', disabled: true }, 'Compare selected');
  private seq = 0;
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
        h('label', null, 'scenario ', this.scenarioSel),
        h('label', null, 'controller ', this.controllerSel),
        h('label', null, 'status ', this.statusSel),
        h('label', null, 'from ', this.fromIn),
        h('label', null, 'to ', this.toIn),
        h('label', null, 'user ', this.ownerIn),
        clearBtn,
        refresh,
        h('span', { class: 'spacer' }),
        this.compareBtn,
      ),
      this.tableEl,
      h('div', { class: 'pager' }, this.prevBtn, this.pageInfo, this.nextBtn),
    );
    for (const el of [this.scenarioSel, this.controllerSel, this.statusSel, this.fromIn, this.toIn, this.ownerIn])
      el.addEventListener('change', () => {
        this.readFilters();
        this.filters.offset = 0;
        void this.load();
      });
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
    this.compareBtn.addEventListener('click', () => this.onCompare([...this.selected].sort((a, b) => a - b)));
    this.setOptions([], []);
  }

  setOptions(scenarios: Scenario[], controllers: ControllerInfo[]): void {
    const opt = (v: string, l: string) => h('option', { value: v }, l);
    clear(this.scenarioSel, opt('', 'any'), scenarios.map((s) => opt(s.id, s.id)));
    clear(this.controllerSel, opt('', 'any'), controllers.map((c) => opt(c.id, c.id)));
    clear(this.statusSel, opt('', 'any'), STATUSES.map((s) => opt(s, s)));
    this.writeFilters();
  }

  private readFilters(): void {
    this.filters.scenario = this.scenarioSel.value || undefined;
    this.filters.controller = this.controllerSel.value || undefined;
    this.filters.status = this.statusSel.value || undefined;
    this.filters.from = this.fromIn.value || undefined;
    this.filters.to = this.toIn.value || undefined;
    this.filters.owner = this.ownerIn.value.trim() || undefined;
  }

  private writeFilters(): void {
    this.scenarioSel.value = this.filters.scenario ?? '';
    this.controllerSel.value = this.filters.controller ?? '';
    this.statusSel.value = this.filters.status ?? '';
    this.fromIn.value = this.filters.from ?? '';
    this.toIn.value = this.filters.to ?? '';
    this.ownerIn.value = this.filters.owner ?? '';
  }

  private updateCompareBtn(): void {
    const n = this.selected.size;
    this.compareBtn.disabled = n < 2 || n > MAX_COMPARE;
    this.compareBtn.textContent = n ? `Compare selected (${n})` : 'Compare selected';
    this.compareBtn.title = n < 2 ? 'Select two or more runs' : n > MAX_COMPARE ? `At most ${MAX_COMPARE} runs can be compared` : '';
  }

  async load(): Promise<void> {
    const seq = ++this.seq;
    const f = this.filters;
    this.tableEl.classList.add('pending');
    let runs: RunSummary[];
    let total: number;
    try {
      const r = await api.runs(historyQuery(f));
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
      clear(this.tableEl, h('p', { class: 'error' }, errorMessage(e, 'Loading the run history')));
      return;
    } finally {
      this.tableEl.classList.remove('pending');
    }
    const off = f.offset ?? 0;
    this.pageInfo.textContent = pageText(off, runs.length, total);
    this.prevBtn.disabled = off === 0;
    this.nextBtn.disabled = off + runs.length >= total;
    if (runs.length === 0) {
      const filtered = !!(f.scenario || f.controller || f.status || f.from || f.to || f.owner);
      clear(this.tableEl, h('div', { class: 'empty-state' }, h('h2', null, filtered ? 'No runs match these filters' : 'No runs yet'), h('p', null, filtered ? 'Clear or widen the filters.' : 'Start a run from the Live view; it will be listed here.')));
      this.updateCompareBtn();
      return;
    }
    clear(
      this.tableEl,
      h(
        'table',
        { class: 'table runs' },
        h(
          'thead',
          null,
          h('tr', null, ['', 'id', 'created', 'owner', 'scenario', 'controller', 'status', 'mode', 't / duration', 'steps', 'export', ''].map((c) => h('th', { scope: 'col' }, c))),
        ),
        h('tbody', null, runs.map((r) => this.row(r))),
      ),
    );
    this.updateCompareBtn();
  }

  private row(r: RunSummary): HTMLElement {
    const cb = h('input', { type: 'checkbox', 'aria-label': `Select run ${r.id} for comparison`, 'data-select': String(r.id), checked: this.selected.has(r.id) });
    cb.addEventListener('change', () => {
      if (cb.checked) this.selected.add(r.id);
      else this.selected.delete(r.id);
      this.updateCompareBtn();
    });
    const open = h('button', { type: 'button', class: 'btn btn-sm', 'data-open': String(r.id) }, 'open');
    open.addEventListener('click', () => this.onOpen(r.id));
    const delRefused = runRefusal(r.you_may, 'delete');
    const del = h('button', { type: 'button', class: 'btn btn-sm btn-danger-ghost', 'data-delete': String(r.id), 'aria-label': `Delete run ${r.id}`, disabled: !!delRefused, title: delRefused ?? '' }, 'delete');
    del.addEventListener('click', async () => {
      const ok = await confirmDialog(`Delete run ${r.id}?`, h('p', null, `${r.scenario} · ${r.controller} · ${r.status}. Its samples, events and metrics are removed for good.${r.status === 'running' ? ' The run is stopped first.' : ''}`), 'Delete', true);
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
    return h(
      'tr',
      { 'data-run': String(r.id) },
      h('td', null, cb),
      h('td', { class: 'num' }, String(r.id)),
      h('td', null, fmtDate(r.created_at)),
      h('td', { class: 'owner', 'data-owner': r.owner ?? '' }, r.owner ? `${r.owner}${r.shared ? ' · shared' : ''}` : h('span', { class: 'muted' }, '—')),
      h('td', null, r.scenario),
      h('td', null, r.controller),
      h('td', null, statusBadge(r.status)),
      h('td', null, r.mode === 'realtime' ? `realtime ×${fmtNum(r.speed)}` : r.mode),
      h('td', { class: 'num' }, `${fmtNum(r.t)} / ${fmtNum(r.duration)} s`),
      h('td', { class: 'num' }, String(r.steps ?? '')),
      h('td', null, exportLinks(r.id)),
      h('td', { class: 'row-actions' }, open, del),
    );
  }

  selectIds(ids: number[]): void {
    this.selected = new Set(ids);
    this.updateCompareBtn();
  }
}
