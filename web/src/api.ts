// Thin client for labd's HTTP API (docs/api.md). All URLs root-absolute.
import { apiErrorFrom } from './lib/errors';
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

async function call<T>(method: string, url: string, body?: unknown): Promise<T> {
  const init: RequestInit = { method, headers: { Accept: 'application/json' } };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    (init.headers as Record<string, string>)['Content-Type'] = 'application/json';
  }
  const res = await fetch(url, init);
  const text = await res.text();
  if (!res.ok) throw apiErrorFrom(res.status, text);
  if (res.status === 204 || text === '') return undefined as T;
  return JSON.parse(text) as T;
}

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

export const links = {
  csv: (id: number) => `/api/runs/${id}/export.csv`,
  json: (id: number) => `/api/runs/${id}/export.json`,
  report: (id: number) => `/api/runs/${id}/report.html`,
  compareReport: (ids: number[]) => `/api/compare/report.html?ids=${ids.join(',')}`,
};

export function wsUrl(id: number): string {
  const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${proto}//${location.host}/ws/runs/${id}`;
}
