// Pieces shared by the live, history and comparison views.
import { fmtNum, metricLabel } from '../lib/format';
import { entryGroups, metricKeys, metricUnit } from '../lib/metrics';
import { statusTone, statusWords } from '../lib/status';
import type { JointMetrics } from '../lib/types';
import { links } from '../api';
import { h } from './dom';
import { downloadPdf } from './pdf';

export const RUN_COLORS = ['#4da3ff', '#ff8a3d', '#3ddc97', '#c77dff', '#ffd23d', '#ff5c8a', '#5ce1e6', '#b0b8c4'];
export { jointCount } from '../lib/plotdefs';

/**
 * Metrics of one run: rows = metrics, columns = joints then task-space axes, under a heading per
 * space and units (joints in rad and N·m, task axes in m with the contact force in N); each value
 * cell names its unit; null values "—" with the reason as tooltip.
 */
export function metricsTable(metrics: JointMetrics[] | null | undefined, joints?: string[]): HTMLElement {
  if (!metrics || metrics.length === 0) return h('p', { class: 'empty' }, 'No metrics for this run.');
  const keys = metricKeys([metrics]);
  const groups = entryGroups(metrics);
  const spaceOf = (i: number) => (metrics[i].space === 'task' ? 'task' : 'joint');
  const nameOf = (m: JointMetrics, i: number) => (spaceOf(i) === 'joint' && joints?.[i] && joints[i] !== m.name ? `${m.name} (${joints[i]})` : m.name);
  const unitRow = groups.some((g) => g.unit);
  const table = h(
    'table',
    { class: 'table metrics', 'data-testid': 'metrics-table' },
    h(
      'thead',
      null,
      unitRow ? h('tr', { class: 'groups' }, h('td', null), groups.map((g) => h('th', { scope: 'colgroup', colSpan: g.count, 'data-space': g.space, 'data-unit': g.unit, 'data-effort-unit': g.effort }, g.label))) : null,
      h('tr', null, h('th', { scope: 'col' }, 'metric'), metrics.map((m, i) => h('th', { scope: 'col', 'data-space': spaceOf(i), 'data-entry': m.name }, nameOf(m, i)))),
    ),
    h(
      'tbody',
      null,
      keys.map((k) =>
        h(
          'tr',
          { 'data-metric': k },
          h('th', { scope: 'row' }, metricLabel(k)),
          metrics.map((m, i) => {
            const v = m.metrics?.[k];
            const unit = metricUnit(k, m.unit ?? '', m.effort_unit ?? '');
            if (typeof v === 'number') return h('td', { class: 'num', 'data-space': spaceOf(i), 'data-unit': unit }, fmtNum(v), unit ? h('span', { class: 'unit' }, ` ${unit}`) : null);
            const why = m.reasons?.[k] || 'not defined for this run';
            return h('td', { class: 'num null', title: why, 'aria-label': `not defined: ${why}` }, '—');
          }),
        ),
      ),
    ),
  );
  const task = groups.some((g) => g.space === 'task');
  return task ? h('div', { class: 'metrics-wrap' }, table, h('p', { class: 'muted note' }, 'On the task-space axes the error is e_x = x − x_d and the effort is the contact force: max |u| is the peak contact force. The joints keep their torque metrics.')) : table;
}

export function exportLinks(id: number): HTMLElement {
  return h(
    'span',
    { class: 'exports' },
    h('a', { class: 'btn btn-sm', href: links.csv(id), download: `run-${id}.csv`, 'data-export': 'csv' }, 'CSV'),
    h('a', { class: 'btn btn-sm', href: links.json(id), download: `run-${id}.json`, 'data-export': 'json' }, 'JSON'),
    h('a', { class: 'btn btn-sm', href: links.mat(id), download: `run-${id}.mat`, 'data-export': 'mat', title: 'MATLAB / Octave: load run-N.mat' }, 'MATLAB'),
    h('a', { class: 'btn btn-sm', href: links.report(id), target: '_blank', rel: 'noopener', 'data-export': 'html' }, 'HTML report'),
    h(
      'a',
      {
        class: 'btn btn-sm',
        href: links.pdf(id),
        'data-export': 'pdf',
        onclick: (e: Event) => {
          e.preventDefault();
          void downloadPdf(links.pdf(id), `run-${id}-report.pdf`);
        },
      },
      'PDF report',
    ),
  );
}

export function statusBadge(status: string): HTMLElement {
  return h('span', { class: `badge st-${status} tone-${statusTone(status)}`, 'data-status': status }, statusWords(status));
}
