// Thin client for labd's HTTP API (docs/api.md). All URLs root-absolute.
import { call, wsUrlOf } from './lib/http';
import type { HardwareStatus } from './lib/hardware';
import type { HardwareSession, Me, MeUser } from './lib/session';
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

/** Called when labd answers 401: the shell shows the sign-in page (lib/http.ts). */
export { authEvents } from './lib/http';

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
  hardware: () => call<HardwareStatus & { session?: HardwareSession }>('GET', '/api/hardware'),
  estop: () => call<{ stopped: boolean; run: number | null; by?: string; torque_off?: boolean }>('POST', '/api/hardware/estop'),
  me: () => call<Me>('GET', '/api/me'),
  login: (user: string, password: string) => call<{ user: MeUser; expires_at: string }>('POST', '/api/login', { user, password }),
  logout: () => call<void>('POST', '/api/logout'),
  share: (id: number, shared: boolean) => call<{ id: number; shared: boolean }>('PATCH', `/api/runs/${id}`, { shared }),
  slots: (from?: string, to?: string) => {
    const p = new URLSearchParams();
    if (from) p.set('from', from);
    if (to) p.set('to', to);
    return call<SlotsAnswer>('GET', `/api/slots?${p}`);
  },
  publishSlots: (from: string, to: string, lengthMinutes: number, cls?: string | null) =>
    call<{ slots: Slot[] }>('POST', '/api/slots', { from, to, length_minutes: lengthMinutes, ...(cls ? { class: cls } : {}) }),
  deleteSlot: (id: number) => call<void>('DELETE', `/api/slots/${id}`),
  book: (id: number) => call<Slot>('POST', `/api/slots/${id}/booking`),
  cancelBooking: (id: number) => call<void>('DELETE', `/api/slots/${id}/booking`),
  joinQueue: () => call<{ position: number | null; slot: Slot | null }>('POST', '/api/hardware/queue'),
  leaveQueue: () => call<void>('DELETE', '/api/hardware/queue'),
  compare: (ids: number[], maxPoints = 2000) => call<CompareResult>('GET', `/api/compare?ids=${ids.join(',')}&max_points=${maxPoints}`),
};

export interface Slot {
  id: number;
  start: string;
  end: string;
  class: string | null;
  state: 'past' | 'now' | 'upcoming';
  holder: { name: string; display_name: string } | null;
  mine: boolean;
  created_by: string;
}

export interface SlotsAnswer {
  now: string;
  slots: Slot[];
  queue: { position: number; name: string; display_name: string; since: string; mine: boolean }[];
  max_bookings: number;
  you: { book: boolean; manage: boolean };
}

/** A4 everywhere but where Letter is the norm. */
export function paperSize(lang: string = typeof navigator === 'undefined' ? '' : navigator.language): 'a4' | 'letter' {
  return /^(en-(US|CA)|es-(MX|US)|fr-CA)$/i.test(lang) ? 'letter' : 'a4';
}

export const links = {
  auditCsv: () => '/api/audit.csv',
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
