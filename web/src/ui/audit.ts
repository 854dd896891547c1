// The audit log (#/audit), for admins and instructors: who did what, when and from where
// (GET /api/audit), filtered by user and action, and the CSV export (GET /api/audit.csv).
import { links } from '../api';
import { errorMessage } from '../lib/errors';
import { fmtDate } from '../lib/format';
import { clear, h } from './dom';

interface AuditRow {
  id: number;
  at: string;
  user: string | null;
  class: string | null;
  remote: string;
  action: string;
  target: string;
  ok: boolean;
  detail: Record<string, unknown>;
}

export class AuditView {
  readonly el: HTMLElement;
  private userIn = h('input', { type: 'search', id: 'audit-user', placeholder: 'anyone', size: 10 });
  private actionIn = h('input', { type: 'search', id: 'audit-action', placeholder: 'any action', size: 14 });
  private table = h('div', { id: 'audit-table' });
  private csv = h('a', { class: 'btn btn-sm', id: 'audit-csv', download: 'robustlab-audit.csv' }, 'export CSV');

  constructor() {
    for (const el of [this.userIn, this.actionIn]) el.addEventListener('change', () => void this.load());
    this.el = h(
      'div',
      { class: 'view audit', id: 'view-audit', hidden: true },
      h('div', { class: 'toolbar card', role: 'search' }, h('label', null, 'user ', this.userIn), h('label', null, 'action ', this.actionIn), h('span', { class: 'spacer' }), this.csv),
      h('section', { class: 'card' }, this.table),
    );
  }

  private query(): string {
    const p = new URLSearchParams();
    if (this.userIn.value.trim()) p.set('user', this.userIn.value.trim());
    if (this.actionIn.value.trim()) p.set('action', this.actionIn.value.trim());
    return p.toString();
  }

  async load(): Promise<void> {
    const q = this.query();
    this.csv.setAttribute('href', `${links.auditCsv()}${q ? `?${q}` : ''}`);
    let rows: AuditRow[];
    let total = 0;
    try {
      const res = await fetch(`/api/audit?limit=200${q ? `&${q}` : ''}`, { headers: { Accept: 'application/json' } });
      const j = await res.json();
      if (!res.ok) throw new Error(j.detail ?? `HTTP ${res.status}`);
      rows = j.rows;
      total = j.total;
    } catch (e) {
      clear(this.table, h('p', { class: 'error' }, errorMessage(e, 'Loading the audit log')));
      return;
    }
    clear(
      this.table,
      h('p', { class: 'muted' }, `${total} row(s)${total > rows.length ? `, the newest ${rows.length} shown` : ''}`),
      h(
        'table',
        { class: 'table audit-rows' },
        h('thead', null, h('tr', null, ['when', 'who', 'class', 'from', 'what', 'on', 'ok', 'detail'].map((c) => h('th', { scope: 'col' }, c)))),
        h(
          'tbody',
          null,
          rows.map((r) =>
            h(
              'tr',
              { 'data-action': r.action, class: r.ok ? '' : 'refused' },
              h('td', null, fmtDate(r.at)),
              h('td', null, r.user ?? '—'),
              h('td', null, r.class ?? ''),
              h('td', null, r.remote),
              h('td', null, r.action),
              h('td', null, r.target),
              h('td', null, r.ok ? '✓' : '✗'),
              h('td', { class: 'muted detail' }, Object.keys(r.detail ?? {}).length ? JSON.stringify(r.detail) : ''),
            ),
          ),
        ),
      ),
    );
  }
}
