// "Run again": the start request that repeats a stored run exactly — its preset entry
// (variant), starting gains, the gain changes made during it (at the same times), duration, mode
// and speed, seed, backend and whether it ran on the nominal model (ideal) — rather than the
// preset's defaults.
import type { RunDetail, RunEvent } from './types';

export interface StartBody {
  scenario: string;
  controller?: string;
  /** the preset entry (ch3-impedance: variable_c2 or constant_c2) */
  variant?: string;
  params?: Record<string, number | number[]>;
  duration?: number;
  seed?: number;
  mode?: 'realtime' | 'fast';
  speed?: number;
  ideal?: boolean;
  backend?: 'sim' | 'hardware';
  /** gain changes at given times of the run, applied as if made live */
  gain_changes?: { t: number; name: string; value: number[] }[];
}

/** A gain change among a run's events (plant and safety events are the run's own, not repeated). */
export function isGainChange(e: RunEvent): boolean {
  return (e.kind ?? 'gain') === 'gain' && Array.isArray(e.new) && typeof e.name === 'string';
}

export function runAgainRequest(d: RunDetail): StartBody {
  const req: StartBody = {
    scenario: d.scenario,
    controller: d.controller,
    ...(d.variant ? { variant: d.variant } : {}),
    params: Object.fromEntries(Object.entries(d.params ?? {}).map(([k, v]) => [k, v.slice()])),
    duration: d.duration,
    mode: d.mode === 'fast' ? 'fast' : 'realtime',
  };
  if (Number.isInteger(d.seed) && d.seed >= 0) req.seed = d.seed;
  if (req.mode === 'realtime') req.speed = d.speed > 0 ? d.speed : 1;
  if (d.backend === 'hardware') {
    req.backend = 'hardware';
    req.speed = 1;
  }
  if (d.ideal === true) req.ideal = true;
  const changes = (d.events ?? []).filter(isGainChange);
  if (changes.length) req.gain_changes = changes.map((e) => ({ t: e.t, name: e.name, value: e.new.slice() }));
  return req;
}

/** The same experiment in simulation, as fast as possible: to overlay a hardware run with its simulated twin. */
export function simBesideRequest(d: RunDetail): StartBody {
  const req = runAgainRequest(d);
  delete req.backend;
  delete req.speed;
  req.mode = 'fast';
  return req;
}

/** What "Run again" repeats besides the starting gains: the gain changes made during the run, at the same times. */
export function runAgainNote(d: RunDetail): string | null {
  const n = (d.events ?? []).filter(isGainChange).length;
  return n ? `Run again repeats the ${n === 1 ? 'gain change' : `${n} gain changes`} made during this run at the same times.` : null;
}
