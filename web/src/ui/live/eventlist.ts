// The events legend: every marker on the plots by its number — gain changes, scheduled plant
// changes, safety events (any kind the server sends) — with its time and what changed.
import { fmtTime } from '../../lib/format';
import type { MarkerEvent } from '../../lib/markers';
import { clear, h } from '../dom';

const KIND_WORDS: Record<string, string> = { gain: 'gain change', plant: 'plant change' };

export function kindWord(kind: string): string {
  return KIND_WORDS[kind] ?? kind.replace(/_/g, ' ');
}

export class EventList {
  readonly el = h('ol', { class: 'events', id: 'events', 'aria-live': 'polite' });
  private shown = '';

  render(events: MarkerEvent[], emptyText: string): void {
    const key = JSON.stringify(events.map((e) => [e.n, e.t, e.text]));
    if (key === this.shown) return;
    this.shown = key;
    if (!events.length) {
      clear(this.el, h('li', { class: 'empty' }, emptyText));
      return;
    }
    clear(
      this.el,
      events.map((e) =>
        h(
          'li',
          { class: `event kind-${e.kind}`, 'data-event': e.name, 'data-kind': e.kind, 'data-n': String(e.n) },
          h('span', { class: 'ev-n', 'aria-label': `marker ${e.n}` }, String(e.n)),
          h('span', { class: 'ev-t' }, fmtTime(e.t)),
          h('span', { class: 'ev-kind' }, kindWord(e.kind)),
          h('span', { class: 'ev-change' }, e.text),
        ),
      ),
    );
    this.el.scrollTop = this.el.scrollHeight;
  }
}
