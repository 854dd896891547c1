// Messages between the page and the data worker (src/worker/data.worker.ts). The worker owns
// the WebSocket and the samples: it decodes frames, keeps the columns and answers each
// animation frame's request with data decimated to the plots' pixel widths.
import type { PlotData, PlotRequest, XYData, XYRequest } from './store';
import type { Channel, JointMetrics, RunEvent, RunStatus, RunSummary } from './types';

export type ToWorker =
  | { type: 'live'; url: string; duration: number }
  | { type: 'stored'; id: number; channels: string[] | null; maxPoints: number }
  | { type: 'refine'; id: number; from: number; to: number; maxPoints: number }
  | { type: 'overview' }
  | { type: 'columns'; names: string[]; data: number[][] }
  | { type: 'close' }
  | { type: 'frame'; seq: number; view: [number, number] | null; domain: [number, number]; plots: PlotRequest[]; xy: XYRequest[]; probe?: { channels: string[]; t: number | null } };

export interface HeaderInfo {
  run: RunSummary;
  channels: Channel[];
  joints: string[];
  params: Record<string, number[]>;
  Ts: number;
}

export type FromWorker =
  | { type: 'header'; header: HeaderInfo }
  | { type: 'event'; event: RunEvent }
  | { type: 'status'; status: RunStatus; t: number; cause: string }
  | { type: 'metrics'; metrics: JointMetrics[] }
  | { type: 'progress'; t: number; duration: number }
  | { type: 'closed' }
  | { type: 'ws-error' }
  | { type: 'stored'; channels: string[]; decimated: boolean; total: number; t: number }
  | { type: 'error'; message: string }
  | { type: 'frame'; seq: number; range: [number, number]; samples: number; tLast: number; thinned: boolean; plots: PlotData[]; xy: XYData[]; probe: { t: number; values: number[] } | null };
