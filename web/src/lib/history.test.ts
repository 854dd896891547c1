import { describe, expect, it } from 'vitest';
import { gainsText, metricCell, metricNames, parseTags } from './history';
import type { HistoryRow } from './types';

const row = { id: 1, metrics: { rmse: [0.02, -0.05], tv: [10, null] }, joints: ['shoulder', 'elbow'], params: { k: [3, 4] } } as unknown as HistoryRow;

describe('history as a dashboard (new capability)', () => {
  it('shows the worst joint by default, one joint on request, all joints in the title', () => {
    expect(metricCell(row, 'rmse').value).toBe(-0.05);
    expect(metricCell(row, 'rmse', 1).value).toBe(0.02);
    expect(metricCell(row, 'rmse').title).toBe('shoulder: 0.02, elbow: -0.05');
    expect(metricCell(row, 'nope').text).toBe('—');
  });
  it('lists metric columns and reads tags and gains', () => {
    expect(metricNames([row])).toEqual(['rmse', 'tv']);
    expect(parseTags(' tuned, week 3,tuned ,, ')).toEqual(['tuned', 'week 3']);
    expect(gainsText(row.params)).toBe('k 3, 4');
  });
});
