// The dashboard's views as one table: each view is a module with its route pattern, its
// navigation label and its element; the shell builds the navigation and the hash router from
// the table, so a new page (sign-in, booking, exercises, studies, ...) is one row in
// app/views.ts and a module of its own.

export interface RouteMatch {
  /** path segments after the view's own, e.g. ["17"] for "#/run/17" */
  parts: string[];
  query: URLSearchParams;
}

export interface ViewModule {
  /** first path segment ("live", "history", ...) */
  id: string;
  /** other first segments that open this view ("run" → live) */
  aliases?: string[];
  /** label in the navigation; no label = not in the navigation */
  label?: string;
  el: HTMLElement;
  /** called each time the route shows this view */
  show(m: RouteMatch): void | Promise<void>;
  /** called once the catalogue is loaded (optional) */
  init?(): void | Promise<void>;
  /** theme changed */
  onTheme?(): void;
}

export function parseHash(hash: string): { head: string; parts: string[]; query: URLSearchParams } {
  const [path, q = ''] = hash.replace(/^#/, '').split('?');
  const segs = path.split('/').filter(Boolean);
  return { head: segs[0] ?? '', parts: segs.slice(1), query: new URLSearchParams(q) };
}

/** The view for a hash: by id or alias, else the first view. */
export function resolve(views: ViewModule[], hash: string): { view: ViewModule; match: RouteMatch } {
  const p = parseHash(hash);
  const view = views.find((v) => v.id === p.head || v.aliases?.includes(p.head)) ?? views[0];
  const parts = view.aliases?.includes(p.head) ? [p.head, ...p.parts] : p.parts;
  return { view, match: { parts, query: p.query } };
}

/** Goes to `hash`; when it is already the current one, the route is shown again. */
export function navigate(hash: string): void {
  if (location.hash === hash) window.dispatchEvent(new HashChangeEvent('hashchange'));
  else location.hash = hash;
}
