// Comparison of two or more runs: overlaid plots from GET /api/compare, metrics side by side
// with the best value of each metric highlighted, link to the comparison report.
import { api, links } from '../api';
import { errorMessage } from '../lib/errors';
import { fmtNum, metricLabel } from '../lib/format';
import { comparisonRows } from '../lib/metrics';
import { compareColumns } from '../lib/compare';
import type { TimePlotDef } from '../lib/plotdefs';
import type { CompareResult } from '../lib/types';
import { RUN_COLORS, jointCount, statusBadge } from './common';
import { clear, h } from './dom';
import { PlotGroup } from './plots/group';

export class CompareView {
  readonly el: HTMLElement;
  private head = h('div', { class: 'toolbar card' });
  private plotsEl = h('div', { class: 'plots', id: 'compare-plots' });
  private metricsEl = h('div', { class: 'card', id: 'compare-metrics' });
  private plots: PlotGroup;
  private ids: number[] = [];

  constructor() {
    this.plots = new PlotGroup(this.plotsEl, 170);
    this.el = h('div', { class: 'view compare', id: 'view-compare', hidden: true }, this.head, this.plotsEl, this.metricsEl);
    this.renderEmpty();
  }

  private renderEmpty(): void {
    clear(this.head, h('span', { class: 'run-title' }, 'Comparison'));
    this.plots.setDefs([]);
    clear(this.metricsEl, h('div', { class: 'empty-state' }, h('h2', null, 'Nothing to compare'), h('p', null, 'In History, tick two or more runs and press "Compare selected".')));
  }

  private defs: TimePlotDef[] = [];
  onTheme(): void {
    this.plots.rebuild(this.defs);
  }

  async show(ids: number[]): Promise<void> {
    this.ids = ids;
    if (ids.length < 2) return this.renderEmpty();
    clear(this.head, h('span', { class: 'run-title' }, `Comparing runs ${ids.join(', ')}`), h('span', { class: 'muted' }, 'loading…'));
    let r: CompareResult;
    try {
      r = await api.compare(ids);
    } catch (e) {
      clear(this.head, h('span', { class: 'run-title' }, 'Comparison'), h('p', { class: 'error' }, errorMessage(e, 'Loading the comparison')));
      return;
    }
    if (this.ids !== ids) return;
    const cols = compareColumns(r);
    const has = new Set(cols.names);
    const first = r.series[String(r.runs[0]?.id)] as Record<string, number[]> | undefined;
    const dof = jointCount(Object.keys(first ?? {}));
    const defs: TimePlotDef[] = [];
    const colorOf = (i: number) => RUN_COLORS[i % RUN_COLORS.length];
    for (let j = 1; j <= dof; j++) {
      for (const [ch, title] of [
        [`q${j}`, `joint ${j} · q`],
        [`e${j}`, `joint ${j} · error e`],
        [`tau${j}`, `joint ${j} · torque τ`],
      ] as const) {
        const series = r.runs.map((run, i) => ({ channel: `${run.id}:${ch}`, label: `#${run.id}`, color: colorOf(i) }));
        if (ch.startsWith('q') && has.has(`${r.runs[0].id}:qd${j}`))
          series.unshift({ channel: `${r.runs[0].id}:qd${j}`, label: 'q_d', color: getComputedStyle(document.documentElement).getPropertyValue('--plot-ref').trim() || '#999', dash: [5, 4] } as never);
        defs.push({ kind: 'time', id: `${ch}`, title, unit: ch.startsWith('tau') ? 'N·m' : 'rad', series });
      }
    }
    this.defs = defs;
    this.plots.reset();
    this.plots.source.columns(cols.names, cols.data);
    this.plots.setDefs(defs);
    const tl = cols.data[0][cols.data[0].length - 1];
    this.plots.setDomain(0, Number.isFinite(tl) ? tl : 1);
    clear(
      this.head,
      h('span', { class: 'run-title' }, `Comparing ${r.runs.length} runs`),
      r.runs.map((run, i) => h('span', { class: 'legend-chip' }, h('span', { class: 'swatch', style: { background: colorOf(i) } }), `#${run.id} ${run.scenario} · ${run.controller} `, statusBadge(run.status))),
      h('span', { class: 'spacer' }),
      h('a', { class: 'btn btn-sm', href: links.compareReport(ids), target: '_blank', rel: 'noopener', 'data-export': 'compare-html', download: `compare-${ids.join('-')}.html` }, 'Export comparison report'),
    );
    const rows = comparisonRows(r.runs.map((x) => x.metrics));
    if (rows.length === 0) {
      clear(this.metricsEl, h('p', { class: 'empty' }, 'These runs have no metrics to compare.'));
      return;
    }
    clear(
      this.metricsEl,
      h('h2', { class: 'sec-title' }, 'Metrics side by side ', h('span', { class: 'muted' }, '(best per row highlighted; lower magnitude is better)')),
      h(
        'table',
        { class: 'table metrics compare-table', 'data-testid': 'compare-table' },
        h('thead', null, h('tr', null, h('th', { scope: 'col' }, 'joint'), h('th', { scope: 'col' }, 'metric'), r.runs.map((run, i) => h('th', { scope: 'col' }, h('span', { class: 'swatch', style: { background: colorOf(i) } }), `#${run.id} ${run.controller}`)))),
        h(
          'tbody',
          null,
          rows.map((row) =>
            h(
              'tr',
              { 'data-metric': row.metric, 'data-joint': row.joint },
              h('td', null, row.joint),
              h('th', { scope: 'row' }, metricLabel(row.metric)),
              row.values.map((v, i) =>
                v === null
                  ? h('td', { class: 'num null', title: row.reasons[i] ?? 'not defined' }, '—')
                  : h('td', { class: `num${row.best.has(i) ? ' best' : ''}`, title: row.best.has(i) ? 'best' : null }, fmtNum(v)),
              ),
            ),
          ),
        ),
      ),
    );
  }
}
