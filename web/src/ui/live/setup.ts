// The run set-up: scenario (its description folded away), controller, and the run options
// (backend, mode, speed, duration, seed, ideal plant). Gains live in ParamsForm.
import { fmtNum } from '../../lib/format';
import { plainWords } from '../../lib/plain';
import { parseNumber } from '../../lib/perjoint';
import type { RunDetail, Scenario } from '../../lib/types';
import type { StartBody } from '../../lib/runagain';
import { clear, h } from '../dom';

function summaryText(v: unknown): string {
  if (v === null || v === undefined) return '—';
  if (typeof v === 'string') return v;
  if (typeof v === 'number' || typeof v === 'boolean') return String(v);
  if (Array.isArray(v)) return v.map(summaryText).join(', ');
  if (typeof v === 'object') {
    const o = v as Record<string, unknown>;
    if (typeof o.summary === 'string') return o.summary;
    if (typeof o.description === 'string') return o.description;
    return Object.entries(o)
      .map(([k, x]) => {
        if (x && typeof x === 'object' && !Array.isArray(x)) {
          const inner = Object.entries(x as Record<string, unknown>).filter(([, y]) => typeof y !== 'object' || y === null);
          return inner.length ? `${k}: ${inner.map(([a, y]) => `${a}=${String(y)}`).join(', ')}` : '';
        }
        return `${k}: ${summaryText(x)}`;
      })
      .filter(Boolean)
      .join('; ');
  }
  return String(v);
}

/** "two_link_point_mass (rigid_body) · m1=0.7, m2=1.8 · rk4, dt 0.5 ms"; other shapes fall back to key: value. */
function plantText(p: unknown): string {
  if (!p || typeof p !== 'object' || Array.isArray(p)) return summaryText(p);
  const o = p as Record<string, unknown>;
  const parts: string[] = [];
  const name = [o.model, o.type && o.model ? `(${String(o.type)})` : o.type].filter(Boolean).join(' ');
  if (name) parts.push(name);
  if (o.params && typeof o.params === 'object' && !Array.isArray(o.params))
    parts.push(Object.entries(o.params as Record<string, unknown>).map(([k, v]) => `${k}=${summaryText(v)}`).join(', '));
  const integ = [o.integrator, typeof o.dt === 'number' ? `dt ${fmtNum(o.dt * 1000)} ms` : null].filter(Boolean).join(', ');
  if (integ) parts.push(integ);
  const rest = Object.fromEntries(Object.entries(o).filter(([k]) => !['model', 'type', 'params', 'integrator', 'dt', 'changes'].includes(k)));
  const restText = summaryText(rest);
  if (restText) parts.push(restText);
  return parts.join(' · ') || summaryText(p);
}

export class RunOptions {
  readonly modeRealtime = h('input', { type: 'radio', name: 'mode', value: 'realtime', id: 'mode-realtime', checked: true });
  readonly modeFast = h('input', { type: 'radio', name: 'mode', value: 'fast', id: 'mode-fast' });
  readonly speedIn = h('input', { type: 'text', inputMode: 'decimal', id: 'speed', value: '1', 'aria-label': 'speed (times real time)' });
  readonly durationIn = h('input', { type: 'text', inputMode: 'decimal', id: 'duration', 'aria-label': 'duration in seconds' });
  readonly seedIn = h('input', { type: 'text', inputMode: 'numeric', id: 'seed', placeholder: 'preset', 'aria-label': 'random seed' });
  readonly idealIn = h('input', { type: 'checkbox', id: 'ideal' });
  readonly backendSim = h('input', { type: 'radio', name: 'backend', value: 'sim', id: 'backend-sim', checked: true });
  readonly backendHw = h('input', { type: 'radio', name: 'backend', value: 'hardware', id: 'backend-hardware', disabled: true });
  readonly backendNote = h('span', { class: 'muted backend-note', id: 'backend-note' }, 'No arm connected (start labd with --hardware).');
  readonly el: HTMLElement;
  hardwarePresent = false;
  running = false;

  constructor() {
    this.el = h(
      'section',
      { class: 'card runctl' },
      h('h2', { class: 'sec-title' }, 'Run options'),
      h('fieldset', { class: 'mode backend' }, h('legend', null, 'Backend'), h('label', null, this.backendSim, ' simulation'), h('label', null, this.backendHw, ' hardware'), this.backendNote),
      h('fieldset', { class: 'mode' }, h('legend', null, 'Mode'), h('label', null, this.modeRealtime, ' real time'), h('label', null, this.modeFast, ' as fast as possible')),
      h('div', { class: 'grid3' }, h('label', null, 'speed ×', this.speedIn), h('label', null, 'duration s', this.durationIn), h('label', null, 'seed', this.seedIn)),
      h('label', { class: 'check', title: "Run on the controllers' nominal model: no parameter changes, friction, disturbances or noise" }, this.idealIn, ' ideal plant (nominal model)'),
    );
    for (const el of [this.modeFast, this.modeRealtime, this.backendSim, this.backendHw]) el.addEventListener('change', () => this.sync());
  }

  sync(): void {
    const hw = this.backendHw.checked;
    if (hw) {
      this.modeRealtime.checked = true;
      this.speedIn.value = '1';
    }
    for (const el of [this.modeRealtime, this.durationIn, this.seedIn, this.idealIn, this.backendSim]) el.disabled = this.running;
    this.backendHw.disabled = this.running || !this.hardwarePresent;
    this.modeFast.disabled = hw || this.running;
    this.speedIn.disabled = this.modeFast.checked || hw || this.running;
  }

  setHardware(present: boolean): void {
    this.hardwarePresent = present;
    if (!present && this.backendHw.checked) this.backendSim.checked = true;
    this.backendNote.hidden = present;
    this.sync();
  }

  /** Fills the options from a stored run, so that what is shown is what it ran with. */
  fill(d: RunDetail): void {
    (d.mode === 'fast' ? this.modeFast : this.modeRealtime).checked = true;
    this.speedIn.value = String(d.speed > 0 ? d.speed : 1);
    this.durationIn.value = String(d.duration);
    this.seedIn.value = Number.isInteger(d.seed) ? String(d.seed) : '';
    (d.backend === 'hardware' && this.hardwarePresent ? this.backendHw : this.backendSim).checked = true;
    this.sync();
  }

  /** The options part of a start request, or the reason it cannot be made. */
  read(scenarioDuration: number): { ok: true; req: Partial<StartBody> } | { ok: false; error: string } {
    const req: Partial<StartBody> = { mode: this.modeFast.checked ? 'fast' : 'realtime' };
    if (this.backendHw.checked) req.backend = 'hardware';
    else if (!this.modeFast.checked) {
      const sp = parseNumber(this.speedIn.value);
      if (sp === null || sp <= 0) return { ok: false, error: 'Speed must be a positive number, for example 1 (real time) or 0.5.' };
      req.speed = sp;
    }
    const d = parseNumber(this.durationIn.value);
    if (this.durationIn.value.trim() !== '') {
      if (d === null || d <= 0) return { ok: false, error: 'Duration must be a positive number of seconds.' };
      req.duration = d;
    } else req.duration = scenarioDuration;
    if (this.seedIn.value.trim() !== '') {
      const seed = parseNumber(this.seedIn.value);
      if (seed === null || seed < 0 || !Number.isInteger(seed)) return { ok: false, error: 'Seed must be a whole number, 0 or more (or empty for the preset’s).' };
      req.seed = seed;
    }
    if (this.idealIn.checked) req.ideal = true;
    return { ok: true, req };
  }
}

/** The scenario's facts, folded away under its title so the gains come first. */
export function scenarioInfo(s: Scenario): HTMLElement {
  const claims = s.claims?.length ? h('ul', { class: 'claims' }, s.claims.map((c) => h('li', null, plainWords(c)))) : null;
  return h(
    'details',
    { class: 'scenario-details' },
    h('summary', null, 'About this experiment'),
    h('p', { class: 'desc' }, plainWords(s.description)),
    h(
      'dl',
      { class: 'kv' },
      h('dt', null, 'plant'),
      h('dd', null, plantText(s.plant), ` · ${s.dof} DOF`, s.joints?.length ? ` (${s.joints.join(', ')})` : ''),
      s.nominal ? h('dt', null, 'nominal') : null,
      s.nominal ? h('dd', null, plantText(s.nominal), " (controllers' model)") : null,
      h('dt', null, 'reference'),
      h('dd', null, plainWords(s.reference_text) || summaryText(s.reference), ` · ${s.task}`),
      s.initial ? h('dt', null, 'initial') : null,
      s.initial ? h('dd', null, summaryText(s.initial)) : null,
      h('dt', null, 'sensing'),
      h('dd', null, summaryText(s.sensing)),
      h('dt', null, 'timing'),
      h('dd', null, `duration ${fmtNum(s.duration)} s · Ts ${fmtNum(s.Ts * 1000)} ms (${fmtNum(1 / s.Ts)} Hz) · dt ${fmtNum(s.dt * 1000)} ms`),
      h('dt', null, 'thesis'),
      h('dd', null, plainWords(s.thesis)),
    ),
    claims ? h('details', null, h('summary', null, `what the thesis shows (${s.claims.length})`), claims) : null,
  );
}

export { clear };
