import { afterEach, describe, expect, it, vi } from 'vitest';
import { ApiError } from './errors';
import { call, wsUrlOf } from './http';

const reply = (status: number, body: string) => vi.fn(async () => new Response(status === 204 ? null : body, { status }));

describe('call', () => {
  afterEach(() => vi.unstubAllGlobals());

  it('parses JSON and sends the body as JSON', async () => {
    const f = reply(201, '{"id": 7}');
    vi.stubGlobal('fetch', f);
    expect(await call<{ id: number }>('POST', '/api/x', { a: 1 })).toEqual({ id: 7 });
    const [url, init] = f.mock.calls[0] as unknown as [string, RequestInit];
    expect(url).toBe('/api/x');
    expect(init.body).toBe('{"a":1}');
    expect((init.headers as Record<string, string>)['Content-Type']).toBe('application/json');
  });

  it('returns undefined for 204 and for an empty body (a DELETE, a PATCH without reply)', async () => {
    vi.stubGlobal('fetch', reply(204, ''));
    expect(await call('DELETE', '/api/runs/1')).toBeUndefined();
    vi.stubGlobal('fetch', reply(200, ''));
    expect(await call('PATCH', '/api/submissions/1', { points: null })).toBeUndefined();
  });

  it("throws labd's error as an ApiError with its detail", async () => {
    vi.stubGlobal('fetch', reply(400, '{"error":"out_of_range","detail":"points 9 is out of range; allowed: [0, 7]"}'));
    const err = (await call('PATCH', '/api/submissions/1', { points: 9 }).catch((e: unknown) => e)) as ApiError;
    expect(err).toBeInstanceOf(ApiError);
    expect(err.status).toBe(400);
    expect(err.detail).toContain('allowed: [0, 7]');
  });
});

describe('wsUrlOf', () => {
  it('follows the page: ws on http, wss on https, same host', () => {
    expect(wsUrlOf('/ws/runs/3', { protocol: 'http:', host: '127.0.0.1:8080' })).toBe('ws://127.0.0.1:8080/ws/runs/3');
    expect(wsUrlOf('/ws/studies/2', { protocol: 'https:', host: 'lab.example' })).toBe('wss://lab.example/ws/studies/2');
  });
});
