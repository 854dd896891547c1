// The one fetch helper of the dashboard's API clients (api.ts, studyapi.ts, the exercises
// page): JSON in and out, labd's error body turned into an ApiError, 204 / empty bodies as
// undefined; and the WebSocket URL of a stream path on the page's own host.
import { apiErrorFrom } from './errors';

/** Called when labd answers 401 (the session ended, or nobody signed in): the shell shows the sign-in page. */
export const authEvents = { onUnauthorized: (): void => {} };

export async function call<T>(method: string, url: string, body?: unknown): Promise<T> {
  const init: RequestInit = { method, headers: { Accept: 'application/json' } };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    (init.headers as Record<string, string>)['Content-Type'] = 'application/json';
  }
  const res = await fetch(url, init);
  const text = await res.text();
  if (res.status === 401 && !url.startsWith('/api/login')) authEvents.onUnauthorized();
  if (!res.ok) throw apiErrorFrom(res.status, text);
  if (res.status === 204 || text === '') return undefined as T;
  return JSON.parse(text) as T;
}

/** ws(s)://host/path on the page's own host; `path` starts with '/'. */
export function wsUrlOf(path: string, loc: Pick<Location, 'protocol' | 'host'> = location): string {
  return `${loc.protocol === 'https:' ? 'wss:' : 'ws:'}//${loc.host}${path}`;
}
