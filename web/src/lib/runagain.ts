// "Run again": the start request that repeats a stored run exactly — its preset entry
// (variant), starting gains, duration, mode and speed, seed, backend and whether it ran on the
// nominal model (ideal) — rather than the preset's defaults.
import type { RunDetail } from './types';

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

/** What "Run again" does not repeat: the gain changes made during the run (it starts from the run's starting gains). */
export function runAgainNote(d: RunDetail): string | null {
  const n = (d.events ?? []).length;
  return n ? `Run again starts from this run's starting gains; the ${n === 1 ? 'gain change' : `${n} gain changes`} made during it ${n === 1 ? 'is' : 'are'} not repeated.` : null;
}
