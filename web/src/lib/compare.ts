// Comparison series (GET /api/compare) → columns "t", "<id>:<channel>" (for the data worker).
import { SampleBuffer } from './samples';
import type { CompareResult } from './types';

export function compareColumns(r: CompareResult): { names: string[]; data: number[][] } {
  const t = r.series.t as number[];
  const names = ['t'];
  const data: number[][] = [t];
  for (const run of r.runs) {
    const s = r.series[String(run.id)] as Record<string, number[]> | undefined;
    if (!s) continue;
    for (const [ch, arr] of Object.entries(s)) {
      names.push(`${run.id}:${ch}`);
      data.push(arr.map((v) => (v === null ? NaN : v)));
    }
  }
  return { names, data };
}

/** The same as one columnar buffer (null → NaN). */
export function compareBuffer(r: CompareResult): SampleBuffer {
  const { names, data } = compareColumns(r);
  const buf = new SampleBuffer(names, Math.max(16, data[0].length));
  buf.appendColumns(names, data);
  return buf;
}
