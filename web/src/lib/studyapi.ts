// labd's study endpoints (docs/api.md "Studies"), beside the run API of api.ts.
import { call, wsUrlOf } from './http';
import type { StudyProgress, StudyRun, StudyRunDetail, StudySummary } from './studies';

/** labd sends at most this many runs per page */
const PAGE = 20000;

export const studyApi = {
  list: () => call<StudySummary[]>('GET', '/api/studies'),
  get: (id: number) => call<StudySummary>('GET', `/api/studies/${id}`),
  start: (spec: unknown, replace = false) => call<StudySummary>('POST', `/api/studies${replace ? '?replace=true' : ''}`, spec),
  cancel: (id: number) => call<StudySummary>('POST', `/api/studies/${id}/cancel`),
  remove: (id: number) => call<void>('DELETE', `/api/studies/${id}`),
  run: (id: number, index: number) => call<StudyRunDetail>('GET', `/api/studies/${id}/runs/${index}`),
  /** Every stored run, page by page. */
  async runs(id: number): Promise<StudyRun[]> {
    const out: StudyRun[] = [];
    for (let offset = 0; ; offset += PAGE) {
      const page = await call<{ runs: StudyRun[] }>('GET', `/api/studies/${id}/runs?offset=${offset}&limit=${PAGE}`);
      out.push(...page.runs);
      if (page.runs.length < PAGE) return out;
    }
  },
};

export const studyLinks = {
  csv: (id: number) => `/api/studies/${id}/export.csv`,
  json: (id: number) => `/api/studies/${id}/export.json`,
};

/** Follows a study's progress (/ws/studies/{id}) until its "end" frame; returns a function that stops. */
export function watchStudy(id: number, onFrame: (f: StudyProgress) => void, onClose: () => void): () => void {
  const ws = new WebSocket(wsUrlOf(`/ws/studies/${id}`));
  let closed = false;
  ws.onmessage = (e) => {
    try {
      const f = JSON.parse(String(e.data));
      if (f && (f.type === 'progress' || f.type === 'end')) onFrame(f as StudyProgress);
    } catch {
      /* not a frame of ours */
    }
  };
  ws.onclose = () => {
    if (!closed) onClose();
    closed = true;
  };
  return () => {
    closed = true;
    ws.close();
  };
}
