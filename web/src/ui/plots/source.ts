// The page's side of the data worker: one worker per plot group, requests answered in order.
import type { FromWorker, HeaderInfo, ToWorker } from '../../lib/protocol';
import type { PlotRequest, XYRequest } from '../../lib/store';
import type { JointMetrics, RunEvent, RunStatus } from '../../lib/types';

export type FrameReply = Extract<FromWorker, { type: 'frame' }>;

export interface SourceHandlers {
  header?: (h: HeaderInfo) => void;
  event?: (e: RunEvent) => void;
  status?: (s: { status: RunStatus; t: number; cause: string }) => void;
  metrics?: (m: JointMetrics[]) => void;
  progress?: (p: { t: number; duration: number }) => void;
  closed?: () => void;
  wsError?: () => void;
  stored?: (s: { channels: string[]; decimated: boolean; total: number; t: number }) => void;
  error?: (message: string) => void;
}

export class DataSource {
  private worker: Worker;
  private seq = 0;
  private waiting = new Map<number, (r: FrameReply) => void>();
  handlers: SourceHandlers = {};
  /** bumped on every message that may change the data */
  version = 0;

  constructor() {
    this.worker = new Worker(new URL('../../worker/data.worker.ts', import.meta.url), { type: 'module' });
    this.worker.onmessage = (ev: MessageEvent<FromWorker>) => this.onMessage(ev.data);
  }

  private onMessage(m: FromWorker): void {
    const h = this.handlers;
    switch (m.type) {
      case 'frame': {
        const cb = this.waiting.get(m.seq);
        this.waiting.delete(m.seq);
        cb?.(m);
        return;
      }
      case 'header':
        this.version++;
        h.header?.(m.header);
        return;
      case 'event':
        h.event?.(m.event);
        return;
      case 'status':
        h.status?.(m);
        return;
      case 'metrics':
        h.metrics?.(m.metrics);
        return;
      case 'progress':
        h.progress?.(m);
        return;
      case 'closed':
        h.closed?.();
        return;
      case 'ws-error':
        h.wsError?.();
        return;
      case 'stored':
        this.version++;
        h.stored?.(m);
        return;
      case 'error':
        h.error?.(m.message);
        return;
    }
  }

  private send(m: ToWorker): void {
    this.worker.postMessage(m);
  }

  live(url: string, duration: number): void {
    this.version++;
    this.send({ type: 'live', url, duration });
  }
  stored(id: number, channels: string[] | null, maxPoints = 20000): void {
    this.version++;
    this.send({ type: 'stored', id, channels, maxPoints });
  }
  refine(id: number, from: number, to: number, maxPoints = 6000): void {
    this.version++;
    this.send({ type: 'refine', id, from, to, maxPoints });
  }
  overview(): void {
    this.version++;
    this.send({ type: 'overview' });
  }
  columns(names: string[], data: number[][]): void {
    this.version++;
    this.send({ type: 'columns', names, data });
  }
  close(): void {
    this.version++;
    this.send({ type: 'close' });
  }

  frame(view: [number, number] | null, domain: [number, number], plots: PlotRequest[], xy: XYRequest[], probe?: { channels: string[]; t: number | null }): Promise<FrameReply> {
    const seq = ++this.seq;
    return new Promise((resolve) => {
      this.waiting.set(seq, resolve);
      this.send({ type: 'frame', seq, view, domain, plots, xy, probe });
    });
  }
}
