import { describe, expect, it } from 'vitest';
import { filterByDate, filtersFromHash, filtersToHash, historyQuery, pageText } from './filters';

describe('run-history filters → query string', () => {
  it('encodes scenario, controller, status and paging', () => {
    expect(historyQuery({ scenario: 'ch2-regulation', controller: 'smc', status: 'completed', limit: 20, offset: 40 })).toBe('scenario=ch2-regulation&controller=smc&status=completed&limit=20&offset=40');
  });
  it('omits empty filters and defaults paging', () => {
    expect(historyQuery({})).toBe('limit=50&offset=0');
    expect(historyQuery({ scenario: '', status: undefined })).toBe('limit=50&offset=0');
  });
  it('fetches wide when a date range is set (the API has no date parameters)', () => {
    expect(historyQuery({ from: '2026-01-01', offset: 20, limit: 20 })).toBe('limit=500&offset=0');
  });
  it('keeps limit within what labd serves', () => {
    expect(historyQuery({ limit: 9999 })).toBe('limit=500&offset=0');
  });
  it('encodes the dashboard query: tag, search, sort by a metric of a joint (GET /api/history)', () => {
    expect(historyQuery({ tag: 'week 3', q: 'smc k>2', sort: 'rmse', order: 'asc', joint: '2' })).toBe('tag=week+3&q=smc+k%3E2&sort=rmse&order=asc&joint=2&limit=50&offset=0');
    expect(filtersFromHash(filtersToHash({ sort: 'tv', order: 'desc', q: 'x' }))).toEqual({ sort: 'tv', order: 'desc', q: 'x' });
  });
  it('escapes values', () => {
    expect(historyQuery({ scenario: 'a b&c' })).toBe('scenario=a+b%26c&limit=50&offset=0');
  });
  it('filters by local calendar days, both ends inclusive', () => {
    const runs = [new Date(2026, 11, 13, 23, 59).toISOString(), new Date(2026, 11, 14, 0, 1).toISOString(), new Date(2026, 11, 15, 23, 0).toISOString(), 'garbage'].map((created_at, id) => ({ id, created_at }));
    expect(filterByDate(runs, '2026-12-14').map((r) => r.id)).toEqual([1, 2]);
    expect(filterByDate(runs, undefined, '2026-12-14').map((r) => r.id)).toEqual([0, 1]);
    expect(filterByDate(runs, '2026-12-14', '2026-12-14').map((r) => r.id)).toEqual([1]);
  });
  it('round-trips through the location hash', () => {
    const f = { scenario: 'x', status: 'completed', from: '2026-12-01', offset: 20 };
    expect(filtersFromHash(filtersToHash(f))).toEqual(f);
    expect(filtersToHash({ offset: 0 })).toBe('');
  });
  it('describes the page', () => {
    expect(pageText(20, 20, 57)).toBe('21–40 of 57');
    expect(pageText(0, 0, 0)).toBe('0 of 0');
  });
});
