// "Run again": the start request that repeats a stored run exactly — its starting gains,
// duration, mode and speed, seed and backend — rather than the preset's defaults.
import type { RunDetail } from './types';

export interface StartBody {
  scenario: string;
  controller?: string;
  params?: Record<string, number | number[]>;
  duration?: number;
  seed?: number;
  mode?: 'realtime' | 'fast';
  speed?: number;
  ideal?: boolean;
  backend?: 'sim' | 'hardware';
}

export function runAgainRequest(d: RunDetail & { ideal?: boolean }): StartBody {
  const req: StartBody = {
    scenario: d.scenario,
    controller: d.controller,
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
export function simBesideRequest(d: RunDetail & { ideal?: boolean }): StartBody {
  const req = runAgainRequest(d);
  delete req.backend;
  delete req.speed;
  req.mode = 'fast';
  return req;
}
