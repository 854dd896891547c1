/// <reference lib="webworker" />
// The data worker: WebSocket decoding, the sample columns and min–max decimation off the main
// thread (the page only draws what this sends back, once per animation frame).
import { DecimationStore } from '../lib/store';
import type { FromWorker, ToWorker } from '../lib/protocol';
import { SampleBuffer, spliceWindow } from '../lib/samples';
import type { WsFrame } from '../lib/types';

const ctx = self as unknown as DedicatedWorkerGlobalScope;
const store = new DecimationStore();
let ws: WebSocket | null = null;
let overview: SampleBuffer | null = null;
let duration = 0;
let refineSeq = 0;

const post = (m: FromWorker, transfer: Transferable[] = []) => ctx.postMessage(m, transfer);

function close(): void {
  if (ws) {
    ws.onmessage = null;
    ws.onclose = null;
    ws.onerror = null;
    ws.close();
    ws = null;
  }
  store.setBuffer(null);
  overview = null;
}

function onFrame(f: WsFrame): void {
  switch (f.type) {
    case 'header': {
      if (!store.buf) {
        const names = f.channels.map((c) => c.name);
        const maxRows = Math.floor(32_000_000 / Math.max(1, names.length));
        const d = f.run?.duration || duration;
        const est = Math.ceil((d / (f.Ts || 0.0005)) * 1.05) + 16;
        store.setBuffer(new SampleBuffer(names, Math.min(est, 1 << 20, maxRows), maxRows));
      }
      post({ type: 'header', header: { run: f.run, channels: f.channels, joints: f.joints, params: f.params, Ts: f.Ts } });
      break;
    }
    case 'samples':
      if (store.buf) {
        try {
          store.buf.appendFrame(f);
        } catch (e) {
          post({ type: 'error', message: String(e) });
        }
      }
      break;
    case 'event':
      post({ type: 'event', event: f.event });
      break;
    case 'status':
      post({ type: 'status', status: f.status, t: f.t, cause: f.cause });
      break;
    case 'metrics':
      post({ type: 'metrics', metrics: f.metrics });
      break;
    case 'progress':
      post({ type: 'progress', t: f.t, duration: f.duration });
      break;
  }
}

async function series(id: number, channels: string[] | null, maxPoints: number, from?: number, to?: number) {
  const p = new URLSearchParams();
  if (channels) p.set('channels', channels.join(','));
  if (from !== undefined) p.set('from', String(from));
  if (to !== undefined) p.set('to', String(to));
  p.set('max_points', String(maxPoints));
  const res = await fetch(`/api/runs/${id}/series?${p}`);
  const text = await res.text();
  if (!res.ok) {
    let detail = `HTTP ${res.status}`;
    try {
      detail = JSON.parse(text).detail ?? detail;
    } catch {
      /* not JSON */
    }
    throw new Error(detail);
  }
  return JSON.parse(text) as { channels: string[]; data: number[][]; decimated: boolean; total: number };
}

function frame(m: Extract<ToWorker, { type: 'frame' }>): void {
  const ext = store.extent();
  let range: [number, number];
  if (m.view) range = m.view;
  else {
    let [a, b] = m.domain;
    if (ext) {
      if (ext[1] > b) b = ext[1];
      if (ext[0] < a) a = ext[0];
    }
    if (!(b > a)) b = a + 1;
    range = [a, b];
  }
  const plots = m.plots.map((p) => store.plot(p, range[0], range[1]));
  const xy = m.xy.map((p) => store.xy(p, range[0], range[1]));
  store.prune();
  const transfer: Transferable[] = [];
  for (const p of plots) {
    transfer.push(p.x.buffer);
    for (const y of p.ys) if (y.buffer !== p.x.buffer) transfer.push(y.buffer);
  }
  for (const p of xy) transfer.push(p.x.buffer, p.y.buffer);
  const buf = store.buf;
  const probe = m.probe ? store.valuesAt(m.probe.channels, m.probe.t) : null;
  post({ type: 'frame', seq: m.seq, range, samples: buf?.length ?? 0, tLast: ext?.[1] ?? 0, thinned: (buf?.decimatedFrames ?? 0) > 0, plots, xy, probe }, [...new Set(transfer)]);
}

ctx.onmessage = (ev: MessageEvent<ToWorker>) => {
  const m = ev.data;
  switch (m.type) {
    case 'live': {
      close();
      duration = m.duration;
      const sock = new WebSocket(m.url);
      ws = sock;
      sock.onmessage = (e) => {
        if (ws !== sock) return;
        let f: WsFrame;
        try {
          f = JSON.parse(String(e.data)) as WsFrame;
        } catch {
          return;
        }
        onFrame(f);
      };
      sock.onerror = () => ws === sock && post({ type: 'ws-error' });
      sock.onclose = () => {
        if (ws !== sock) return;
        ws = null;
        post({ type: 'closed' });
      };
      break;
    }
    case 'stored': {
      close();
      const seq = ++refineSeq;
      series(m.id, m.channels, m.maxPoints)
        .then((s) => {
          if (seq !== refineSeq) return;
          const buf = new SampleBuffer(s.channels, Math.max(16, s.data[0]?.length ?? 16));
          buf.appendColumns(s.channels, s.data);
          overview = buf;
          store.setBuffer(buf);
          post({ type: 'stored', channels: s.channels, decimated: s.decimated, total: s.total, t: buf.last('t') });
        })
        .catch((e) => post({ type: 'error', message: String(e?.message ?? e) }));
      break;
    }
    case 'refine': {
      const ov = overview;
      if (!ov) break;
      const seq = ++refineSeq;
      series(m.id, ov.channels, m.maxPoints, Math.max(0, m.from), m.to)
        .then((s) => {
          if (seq !== refineSeq || overview !== ov) return;
          store.setBuffer(spliceWindow(ov, s.channels, s.data, Math.max(0, m.from), m.to));
        })
        .catch((e) => post({ type: 'error', message: String(e?.message ?? e) }));
      break;
    }
    case 'overview':
      refineSeq++;
      if (overview) store.setBuffer(overview);
      break;
    case 'columns': {
      close();
      const n = m.data[0]?.length ?? 0;
      const buf = new SampleBuffer(m.names, Math.max(16, n));
      buf.appendColumns(m.names, m.data);
      store.setBuffer(buf);
      break;
    }
    case 'close':
      refineSeq++;
      close();
      break;
    case 'frame':
      frame(m);
      break;
  }
};
