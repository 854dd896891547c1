// The stability-conditions panel beside the gains: evaluated on exactly what the form shows
// (or saying it cannot be while a box is in error), a summary that stays in sight while
// tuning, and — when the conditions fail — plain words on what that means plus the nearest
// gains that satisfy them (found from the conditions endpoint, lib/nearest).
import { api } from '../../api';
import { conditionView, conditionsSummary } from '../../lib/conditions';
import { errorMessage } from '../../lib/errors';
import { fmtNum } from '../../lib/format';
import { nearestSatisfying, type NearestResult } from '../../lib/nearest';
import { bodyValue, type ParamValues } from '../../lib/schema';
import type { ConditionsResult, ParamSpec } from '../../lib/types';
import { clear, debounce, h } from '../dom';

export interface ConditionsContext {
  scenario: string;
  controller: string;
  specs: ParamSpec[];
  values: ParamValues;
  /** the form's reason for not evaluating (a box in error), or null */
  invalid: string | null;
  /** the preset's gains for this scenario/controller (normalised), to tell "the thesis's gains" */
  preset: ParamValues | null;
  presetLabel: string;
}

export function body(specs: ParamSpec[], values: ParamValues): Record<string, number | number[]> {
  const out: Record<string, number | number[]> = {};
  for (const s of specs) out[s.name] = bodyValue(s, values[s.name] ?? [s.default]);
  return out;
}

const same = (a: ParamValues, b: ParamValues | null) => !!b && Object.keys(b).every((k) => (a[k] ?? []).every((x, i) => x === b[k][i]));

export class ConditionsPanel {
  readonly el = h('div', { class: 'conditions', id: 'conditions', 'aria-live': 'polite' });
  readonly summary = h('span', { class: 'cond-summary', id: 'cond-summary' });
  /** the summary that stays in sight at the bottom of the set-up */
  readonly sticky = h('a', { class: 'cond-sticky', id: 'cond-sticky', href: '#conditions-card' });
  private seq = 0;
  private nearSeq = 0;
  result: ConditionsResult | null = null;
  error = '';
  private ctx: ConditionsContext | null = null;
  private near: { key: string; r: NearestResult | null; busy: boolean } | null = null;
  /** whether a run is streaming (the search then waits for the button) */
  busy: () => boolean = () => false;
  /** the user chose the nearest gains */
  onUse: (values: ParamValues) => void = () => {};

  constructor() {
    this.sticky.addEventListener('click', (e) => {
      e.preventDefault();
      document.getElementById('conditions-card')?.scrollIntoView({ block: 'nearest', behavior: 'smooth' });
    });
  }

  readonly schedule = debounce(() => void this.evaluate(), 250);

  /** Stops a search for the nearest gains (a run starts: it would compete with it). */
  cancelNearest(): void {
    if (this.near?.busy) {
      this.nearSeq++;
      this.near = null;
    }
  }

  setContext(ctx: ConditionsContext): void {
    this.ctx = ctx;
  }

  /** Conditions of a gain set (the current one when omitted); null while a box is in error. */
  async check(values?: ParamValues): Promise<ConditionsResult> {
    const c = this.ctx!;
    return api.conditions(c.scenario, c.controller, body(c.specs, values ?? c.values));
  }

  async evaluate(): Promise<ConditionsResult | null> {
    const c = this.ctx;
    if (!c) return null;
    const seq = ++this.seq;
    if (c.invalid) {
      this.result = null;
      this.error = '';
      this.render();
      return null;
    }
    this.el.classList.add('pending');
    try {
      const r = await this.check();
      if (seq !== this.seq) return r;
      this.result = r;
      this.error = '';
    } catch (e) {
      if (seq !== this.seq) return null;
      this.result = null;
      this.error = errorMessage(e);
    } finally {
      if (seq === this.seq) this.el.classList.remove('pending');
    }
    this.render();
    return this.result;
  }

  private key(c: ConditionsContext): string {
    return JSON.stringify([c.scenario, c.controller, c.values]);
  }

  private async findNearest(): Promise<void> {
    const c = this.ctx;
    if (!c) return;
    const key = this.key(c);
    if (this.near?.key === key) return;
    const seq = ++this.nearSeq;
    this.near = { key, r: null, busy: true };
    this.render();
    let r: NearestResult | null = null;
    try {
      r = await nearestSatisfying(c.specs, c.values, (v) => {
        if (seq !== this.nearSeq) throw new Error('cancelled');
        return api.conditions(c.scenario, c.controller, body(c.specs, v));
      });
    } catch {
      r = null;
    }
    if (seq !== this.nearSeq) return;
    this.near = { key, r, busy: false };
    this.render();
  }

  render(): void {
    const c = this.ctx;
    const r = this.result;
    let summary: string;
    let cls: string;
    if (c?.invalid) {
      summary = 'not evaluated: a value is in error';
      cls = 'fails';
    } else if (this.error) {
      summary = 'could not be evaluated';
      cls = 'fails';
    } else {
      summary = conditionsSummary(r);
      cls = r && !r.all_hold ? 'fails' : r ? 'holds' : '';
    }
    this.summary.textContent = `— ${summary}`;
    this.summary.className = `cond-summary ${cls}`;
    clear(this.sticky, h('span', { class: 'muted' }, 'Stability conditions: '), h('span', { class: `cond-summary ${cls}` }, summary));
    this.sticky.dataset.state = cls || 'none';
    if (c?.invalid) {
      clear(this.el, h('p', { class: 'error', 'data-testid': 'cond-blocked' }, `The conditions cannot be evaluated on what is shown. ${c.invalid}`));
      return;
    }
    if (this.error) {
      clear(this.el, h('p', { class: 'error' }, this.error));
      return;
    }
    if (!r || r.conditions.length === 0) {
      clear(this.el, h('p', { class: 'empty' }, r ? 'This controller declares no stability conditions.' : 'Not evaluated yet.'));
      return;
    }
    const fails = r.conditions.filter((x) => !x.holds);
    const list = h(
      'ul',
      { class: 'cond-list' },
      r.conditions.map((x) => {
        const v = conditionView(x);
        return h(
          'li',
          { class: `cond ${v.state}`, 'data-condition': v.id, 'data-holds': String(x.holds) },
          h('div', { class: 'cond-head' }, h('span', { class: `badge ${v.state}` }, v.badge), h('span', { class: 'eq' }, v.equation), h('span', { class: 'margin' }, v.marginText)),
          h('div', { class: 'cond-stmt' }, v.statement),
          v.detail ? h('div', { class: 'cond-detail' }, v.detail) : null,
        );
      }),
    );
    const extra: (HTMLElement | null)[] = [];
    if (fails.length && c) {
      const preset = same(c.values, c.preset);
      extra.push(
        h(
          'div',
          { class: 'cond-note', 'data-testid': preset ? 'preset-note' : 'fail-note' },
          preset
            ? h('p', null, h('strong', null, 'These are the thesis’s gains'), ` (${c.presetLabel}). The conditions are sufficient, not necessary: failing them does not mean the run diverges, only that the proof does not cover these gains. The thesis’s own runs with them are stable.`)
            : h('p', null, 'The conditions are sufficient, not necessary: with these gains the proof of stability does not apply, and the run may or may not diverge.'),
          this.nearView(c),
        ),
      );
      // found by itself for the thesis's gains, but not while a run streams (it costs a few hundred evaluations)
      if (preset && this.near?.key !== this.key(c) && !this.busy()) void this.findNearest();
    }
    clear(this.el, list, ...extra);
  }

  private nearView(c: ConditionsContext): HTMLElement {
    const n = this.near?.key === this.key(c) ? this.near : null;
    if (!n) {
      const b = h('button', { type: 'button', class: 'btn btn-sm', 'data-action': 'find-nearest' }, 'Find the nearest gains that satisfy them');
      b.addEventListener('click', () => void this.findNearest());
      return h('div', { class: 'nearest' }, b);
    }
    if (n.busy) return h('p', { class: 'nearest muted', 'data-testid': 'nearest-busy' }, 'Looking for the nearest gains that satisfy every condition…');
    if (!n.r) return h('p', { class: 'nearest muted', 'data-testid': 'nearest-none' }, 'No gains near these satisfy every condition (searched by scaling each gain up to ×256).');
    const res = n.r;
    const use = h('button', { type: 'button', class: 'btn btn-sm btn-primary', 'data-action': 'use-nearest' }, 'Use these gains');
    use.addEventListener('click', () => this.onUse(res.values));
    return h(
      'div',
      { class: 'nearest', 'data-testid': 'nearest' },
      h('p', null, 'Nearest gains that satisfy every condition:'),
      h(
        'table',
        { class: 'table nearest-table' },
        h('tbody', null, res.changed.map((k) => h('tr', { 'data-param': k }, h('th', { scope: 'row' }, k), h('td', { class: 'num' }, c.values[k].map((x) => fmtNum(x)).join(', ')), h('td', null, '→'), h('td', { class: 'num' }, res.values[k].map((x) => fmtNum(x)).join(', '))))),
      ),
      use,
    );
  }
}
