// Pieces shared by the live, history and comparison views.
import { fmtNum, metricLabel } from '../lib/format';
import { metricKeys } from '../lib/metrics';
import { statusTone, statusWords } from '../lib/status';
import type { JointMetrics } from '../lib/types';
import { links } from '../api';
import { h } from './dom';

export const RUN_COLORS = ['#4da3ff', '#ff8a3d', '#3ddc97', '#c77dff', '#ffd23d', '#ff5c8a', '#5ce1e6', '#b0b8c4'];
export { jointCount } from '../lib/plotdefs';

/** Metrics of one run: rows = metrics, columns = joints; null values "—" with the reason as tooltip. */
export function metricsTable(metrics: JointMetrics[] | null | undefined, joints?: string[]): HTMLElement {
  if (!metrics || metrics.length === 0) return h('p', { class: 'empty' }, 'No metrics for this run.');
  const keys = metricKeys([metrics]);
  return h(
    'table',
    { class: 'table metrics', 'data-testid': 'metrics-table' },
    h('thead', null, h('tr', null, h('th', { scope: 'col' }, 'metric'), metrics.map((m, i) => h('th', { scope: 'col' }, joints?.[i] && joints[i] !== m.name ? `${m.name} (${joints[i]})` : m.name)))),
    h(
      'tbody',
      null,
      keys.map((k) =>
        h(
          'tr',
          { 'data-metric': k },
          h('th', { scope: 'row' }, metricLabel(k)),
          metrics.map((m) => {
            const v = m.metrics?.[k];
            if (typeof v === 'number') return h('td', { class: 'num' }, fmtNum(v));
            const why = m.reasons?.[k] || 'not defined for this run';
            return h('td', { class: 'num null', title: why, 'aria-label': `not defined: ${why}` }, '—');
          }),
        ),
      ),
    ),
  );
}

export function exportLinks(id: number): HTMLElement {
  return h(
    'span',
    { class: 'exports' },
    h('a', { class: 'btn btn-sm', href: links.csv(id), download: `run-${id}.csv`, 'data-export': 'csv' }, 'CSV'),
    h('a', { class: 'btn btn-sm', href: links.json(id), download: `run-${id}.json`, 'data-export': 'json' }, 'JSON'),
    h('a', { class: 'btn btn-sm', href: links.report(id), target: '_blank', rel: 'noopener', 'data-export': 'html' }, 'HTML report'),
  );
}

export function statusBadge(status: string): HTMLElement {
  return h('span', { class: `badge st-${status} tone-${statusTone(status)}`, 'data-status': status }, statusWords(status));
}
