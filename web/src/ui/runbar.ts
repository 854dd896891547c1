// The run bar: Start, Stop, the run's status and time, "Run again" — always in sight above
// the set-up and the plots, with its keyboard shortcuts shown on the buttons.
import { fmtNum } from '../lib/format';
import { backendLabel } from '../lib/hardware';
import type { RunSummary } from '../lib/types';
import { statusBadge } from './common';
import { clear, h } from './dom';

export interface RunBarState {
  id: number | null;
  status: string;
  summary: RunSummary | null;
  t: number;
  duration: number;
  running: boolean;
  /** why Start is not possible right now, or null */
  blocked: string | null;
  /** why this user may not stop (or change) the run on screen, or null (accounts) */
  stopRefused?: string | null;
  canRunAgain: boolean;
  /** a stored hardware run: offer its simulated twin */
  canSimBeside?: boolean;
  cause: string;
  readout: string;
}

export const SHORTCUTS: [string, string][] = [
  ['Ctrl+Enter', 'Start with the gains and options shown'],
  ['Ctrl+.', 'Stop'],
  ['Enter', 'apply the value typed in a box'],
  ['← → + − 0', 'pan, zoom, reset the plots (when they have focus)'],
  ['Ctrl+Shift+Space', 'emergency stop (hardware)'],
];

export class RunBar {
  readonly el: HTMLElement;
  readonly startBtn = h('button', { type: 'button', class: 'btn btn-primary', id: 'start', 'aria-keyshortcuts': 'Control+Enter' }, '▶ Start ', h('kbd', null, 'Ctrl+Enter'));
  readonly stopBtn = h('button', { type: 'button', class: 'btn btn-danger', id: 'stop', disabled: true, 'aria-keyshortcuts': 'Control+.' }, '■ Stop ', h('kbd', null, 'Ctrl+.'));
  readonly againBtn = h('button', { type: 'button', class: 'btn', id: 'run-again', hidden: true, title: 'Start a new run with the same starting gains, the same gain changes at the same times, duration, mode, speed, seed and backend' }, '↻ Run again');
  readonly simBtn = h('button', { type: 'button', class: 'btn', id: 'sim-beside', hidden: true, title: 'Run the same experiment, gains and seed in simulation and overlay it on this hardware run' }, '⧉ Simulate beside it');
  private info = h('span', { class: 'runbar-info' });
  private time = h('span', { class: 'run-time', id: 'run-time' });
  readonly progress = h('progress', { id: 'progress', max: 1, value: 0, 'aria-label': 'Run progress' });
  readonly readout = h('span', { class: 'readout', id: 'readout' });
  private blocked = h('span', { class: 'blocked', id: 'start-blocked', role: 'status' });
  private keysBtn = h('button', { type: 'button', class: 'btn btn-sm', 'aria-expanded': 'false', 'aria-controls': 'shortcuts', title: 'Keyboard shortcuts' }, '⌨ keys');
  private keys = h('div', { class: 'shortcuts card', id: 'shortcuts', hidden: true }, h('dl', null, SHORTCUTS.map(([k, v]) => [h('dt', null, h('kbd', null, k)), h('dd', null, v)])));

  onStart: () => void = () => {};
  onStop: () => void = () => {};
  onRunAgain: () => void = () => {};
  onSimBeside: () => void = () => {};

  constructor() {
    this.el = h('div', { class: 'runbar', id: 'runbar', role: 'region', 'aria-label': 'Run controls' }, this.startBtn, this.stopBtn, this.againBtn, this.simBtn, this.info, this.time, this.progress, this.blocked, h('span', { class: 'spacer' }), this.readout, this.keysBtn, this.keys);
    this.startBtn.addEventListener('click', () => this.onStart());
    this.stopBtn.addEventListener('click', () => this.onStop());
    this.againBtn.addEventListener('click', () => this.onRunAgain());
    this.simBtn.addEventListener('click', () => this.onSimBeside());
    this.keysBtn.addEventListener('click', () => {
      this.keys.hidden = !this.keys.hidden;
      this.keysBtn.setAttribute('aria-expanded', String(!this.keys.hidden));
    });
  }

  /** Global shortcuts; `active` tells whether the live view is on screen. */
  bindKeys(active: () => boolean): void {
    document.addEventListener('keydown', (e) => {
      if (!active() || document.querySelector('dialog[open]')) return;
      if ((e.ctrlKey || e.metaKey) && e.key === 'Enter') {
        e.preventDefault();
        if (!this.startBtn.disabled) this.onStart();
      } else if ((e.ctrlKey || e.metaKey) && e.key === '.') {
        e.preventDefault();
        if (!this.stopBtn.disabled) this.onStop();
      }
    });
  }

  private lastKey = '';

  /** Updates the time, progress and read-out only (called up to 10 times a second while streaming). */
  tick(t: number, duration: number, status: string, readout: string): void {
    const time = `${t.toFixed(2)} / ${fmtNum(duration)} s`;
    if (this.time.textContent !== time) this.time.textContent = time;
    const frac = status === 'completed' ? 1 : duration > 0 ? Math.min(1, t / duration) : 0;
    if (Math.abs(this.progress.value - frac) > 0.002) this.progress.value = frac;
    if (this.readout.textContent !== readout) this.readout.textContent = readout;
  }

  render(s: RunBarState): void {
    this.startBtn.disabled = s.running || !!s.blocked;
    // Refused to this user (another's run): disabled on every render, not only when the key changes.
    this.stopBtn.disabled = !s.running || !!s.stopRefused;
    const key = JSON.stringify([s.id, s.status, s.running, s.blocked, s.stopRefused, s.canRunAgain, s.canSimBeside, s.cause, s.summary?.mode, s.summary?.speed, s.summary?.backend, s.summary?.scenario]);
    if (key === this.lastKey) {
      if (s.id !== null) this.tick(s.t, s.duration, s.status, s.readout);
      return;
    }
    this.lastKey = key;
    this.startBtn.title = s.blocked ?? 'Start a run with the gains and options shown (Ctrl+Enter)';
    this.stopBtn.disabled = !s.running || !!s.stopRefused;
    this.stopBtn.title = s.stopRefused ?? 'Stop the run (Ctrl+.)';
    this.againBtn.hidden = !s.canRunAgain;
    this.simBtn.hidden = !s.canSimBeside;
    const note = s.blocked ?? (s.running && s.stopRefused ? s.stopRefused : null);
    this.blocked.textContent = note ?? '';
    this.blocked.hidden = !note;
    const sum = s.summary;
    if (s.id === null) {
      clear(this.info, h('span', { class: 'muted' }, 'No run yet'));
      this.time.textContent = '';
      this.progress.value = 0;
    } else {
      clear(
        this.info,
        h('span', { class: 'run-title', 'data-run-id': String(s.id) }, `Run #${s.id}`),
        statusBadge(s.status),
        sum ? h('span', { class: 'muted run-what' }, `${sum.scenario} · ${sum.controller} · ${sum.mode === 'fast' ? 'fast' : `real time ×${fmtNum(sum.speed)}`}`) : null,
        sum ? h('span', { class: `badge backend-badge ${sum.backend === 'hardware' ? 'hw' : ''}`, 'data-backend': sum.backend ?? 'sim', title: 'Backend the run ran on' }, backendLabel(sum.backend)) : null,
        sum?.owner ? h('span', { class: 'run-owner muted', id: 'run-owner', 'data-owner': sum.owner, title: 'Who started the run' }, `by ${sum.owner}${sum.shared ? ' · shared' : ''}`) : null,
        s.cause ? h('span', { class: 'muted cause', title: s.cause }, s.cause) : null,
      );
      this.tick(s.t, s.duration, s.status, s.readout);
    }
  }
}
