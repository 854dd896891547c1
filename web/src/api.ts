// Thin client for labd's HTTP API (docs/api.md). All URLs root-absolute.
import { call, wsUrlOf } from './lib/http';
import type { HardwareStatus } from './lib/hardware';
import type {
  CompareResult,
  HistoryRow,
  ConditionsResult,
  ControllerInfo,
  RunDetail,
  RunSummary,
  Scenario,
  SeriesResult,
} from './lib/types';

export type StartRequest = {
  scenario: string;
  controller?: string;
  params?: Record<string, number | number[]>;
  duration?: number;
  seed?: number;
  mode?: 'realtime' | 'fast';
  speed?: number;
  ideal?: boolean;
  backend?: 'sim' | 'hardware';
};

export const api = {
  health: () => call<{ status: string; version: string; runs_active: number }>('GET', '/api/health'),
  scenarios: () => call<Scenario[]>('GET', '/api/scenarios'),
  controllers: () => call<ControllerInfo[]>('GET', '/api/controllers'),
  conditions: (scenario: string, controller: string, params: Record<string, number | number[]>) =>
    call<ConditionsResult>('POST', '/api/conditions', { scenario, controller, params }),
  start: (req: StartRequest) => call<{ id: number }>('POST', '/api/runs', req),
  runs: (query: string) => call<{ total: number; runs: RunSummary[] }>('GET', `/api/runs?${query}`),
  history: (query: string) => call<{ total: number; runs: HistoryRow[] }>('GET', `/api/history?${query}`),
  annotate: (id: number, a: { tags?: string[]; notes?: string }) => call<{ tags: string[]; notes: string }>('PUT', `/api/runs/${id}/annotations`, a),
  run: (id: number) => call<RunDetail>('GET', `/api/runs/${id}`),
  patch: (id: number, params: Record<string, number | number[]>) =>
    call<{ applied: Record<string, number[]> }>('PATCH', `/api/runs/${id}/params`, params),
  stop: (id: number) => call<{ status: string }>('POST', `/api/runs/${id}/stop`),
  remove: (id: number) => call<void>('DELETE', `/api/runs/${id}`),
  series: (id: number, channels: string[] | null, maxPoints: number, from?: number, to?: number) => {
    const p = new URLSearchParams();
    if (channels) p.set('channels', channels.join(','));
    if (from !== undefined) p.set('from', String(from));
    if (to !== undefined) p.set('to', String(to));
    p.set('max_points', String(maxPoints));
    return call<SeriesResult>('GET', `/api/runs/${id}/series?${p}`);
  },
  hardware: () => call<HardwareStatus>('GET', '/api/hardware'),
  estop: () => call<{ stopped: boolean; run: number | null; by?: string; torque_off?: boolean }>('POST', '/api/hardware/estop'),
  compare: (ids: number[], maxPoints = 2000) => call<CompareResult>('GET', `/api/compare?ids=${ids.join(',')}&max_points=${maxPoints}`),
};

/** A4 everywhere but where Letter is the norm. */
export function paperSize(lang: string = typeof navigator === 'undefined' ? '' : navigator.language): 'a4' | 'letter' {
  return /^(en-(US|CA)|es-(MX|US)|fr-CA)$/i.test(lang) ? 'letter' : 'a4';
}

export const links = {
  csv: (id: number) => `/api/runs/${id}/export.csv`,
  json: (id: number) => `/api/runs/${id}/export.json`,
  mat: (id: number) => `/api/runs/${id}/export.mat`,
  report: (id: number) => `/api/runs/${id}/report.html`,
  pdf: (id: number, paper = paperSize()) => `/api/runs/${id}/report.pdf?paper=${paper}`,
  compareReport: (ids: number[]) => `/api/compare/report.html?ids=${ids.join(',')}`,
  comparePdf: (ids: number[], paper = paperSize()) => `/api/compare/report.pdf?ids=${ids.join(',')}&paper=${paper}`,
};

export function wsUrl(id: number): string {
  return wsUrlOf(`/ws/runs/${id}`);
}
