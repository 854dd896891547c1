// The arm's calendar (#/bookings): slots by day with their holder, Book / Cancel, the queue for
// the next free slot, and — for instructors and admins — publishing and deleting slots
// (GET/POST /api/slots, /api/slots/{id}/booking, /api/hardware/queue; docs/api.md).
import { api, type Slot, type SlotsAnswer } from '../api';
import { session } from '../app/session';
import { errorMessage } from '../lib/errors';
import { clear, h, toast } from './dom';

const time = (iso: string) => new Date(iso).toLocaleTimeString([], { hour: '2-digit', minute: '2-digit' });
const day = (iso: string) => new Date(iso).toLocaleDateString([], { weekday: 'long', year: 'numeric', month: 'short', day: 'numeric' });

function localInput(d: Date): string {
  const p = (n: number) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())}T${p(d.getHours())}:${p(d.getMinutes())}`;
}

export class BookingsView {
  readonly el: HTMLElement;
  private list = h('div', { class: 'slots', id: 'slots' });
  private queueEl = h('div', { class: 'queue', id: 'queue' });
  private publishEl: HTMLElement;
  private fromIn = h('input', { type: 'datetime-local', id: 'pub-from' });
  private toIn = h('input', { type: 'datetime-local', id: 'pub-to' });
  private lengthIn = h('input', { type: 'number', id: 'pub-length', min: 1, max: 1440, value: 30 });
  private classIn = h('input', { id: 'pub-class', placeholder: 'everyone' });
  private data: SlotsAnswer | null = null;

  constructor() {
    const publish = h('button', { type: 'submit', class: 'btn btn-primary', id: 'pub-submit' }, 'Publish slots');
    const form = h(
      'form',
      { class: 'publish', id: 'publish-form' },
      h('label', null, 'from ', this.fromIn),
      h('label', null, 'to ', this.toIn),
      h('label', null, 'slot length (min) ', this.lengthIn),
      h('label', null, 'class ', this.classIn),
      publish,
    );
    form.addEventListener('submit', (e) => {
      e.preventDefault();
      void this.publish();
    });
    this.publishEl = h('section', { class: 'card', id: 'publish', hidden: true }, h('h2', { class: 'sec-title' }, 'Publish bookable slots'), form);
    const refresh = h('button', { type: 'button', class: 'btn btn-sm' }, '↻ refresh');
    refresh.addEventListener('click', () => void this.load());
    this.el = h(
      'div',
      { class: 'view bookings', id: 'view-bookings', hidden: true },
      h('div', { class: 'toolbar card' }, h('h1', { class: 'sec-title' }, 'The arm’s calendar'), h('span', { class: 'muted' }, 'Only the holder of the slot under way can drive the arm; everyone signed in can watch.'), h('span', { class: 'spacer' }), refresh),
      h('div', { class: 'bookings-body' }, h('section', { class: 'card grow' }, h('h2', { class: 'sec-title' }, 'Slots'), this.list), h('aside', null, h('section', { class: 'card' }, h('h2', { class: 'sec-title' }, 'Queue for the next free slot'), this.queueEl), this.publishEl)),
    );
    const now = new Date();
    now.setMinutes(0, 0, 0);
    now.setHours(now.getHours() + 1);
    this.fromIn.value = localInput(now);
    this.toIn.value = localInput(new Date(now.getTime() + 4 * 3600e3));
  }

  async load(): Promise<void> {
    try {
      this.data = await api.slots();
    } catch (e) {
      clear(this.list, h('p', { class: 'error' }, errorMessage(e, 'Loading the calendar')));
      return;
    }
    this.render();
  }

  private render(): void {
    const d = this.data;
    if (!d) return;
    this.publishEl.hidden = !d.you.manage;
    const byDay = new Map<string, Slot[]>();
    for (const s of d.slots.filter((x) => x.state !== 'past')) {
      const k = day(s.start);
      byDay.set(k, [...(byDay.get(k) ?? []), s]);
    }
    if (byDay.size === 0) {
      clear(this.list, h('p', { class: 'empty' }, d.you.manage ? 'No slots yet: publish some on the right.' : 'No slots are published yet; ask your instructor, or join the queue.'));
    } else {
      clear(
        this.list,
        [...byDay].map(([k, slots]) =>
          h('div', { class: 'slot-day' }, h('h3', null, k), h('table', { class: 'slot-table' }, h('tbody', null, slots.map((s) => this.row(s))))),
        ),
      );
    }
    const mineQueued = d.queue.some((q) => q.mine);
    const join = h('button', { type: 'button', class: 'btn', id: mineQueued ? 'queue-leave' : 'queue-join', disabled: !d.you.book, title: d.you.book ? '' : session.refusal('book_hardware') ?? '' }, mineQueued ? 'Leave the queue' : 'Queue for the next free slot');
    join.addEventListener('click', () => void this.act(mineQueued ? () => api.leaveQueue() : () => api.joinQueue(), mineQueued ? 'Leaving the queue' : 'Joining the queue'));
    clear(
      this.queueEl,
      d.queue.length ? h('ol', { id: 'queue-list' }, d.queue.map((q) => h('li', { class: q.mine ? 'mine' : '' }, q.display_name, q.mine ? ' (you)' : ''))) : h('p', { class: 'muted' }, 'Nobody is waiting.'),
      join,
      d.you.book ? null : h('p', { class: 'muted reason' }, session.refusal('book_hardware') ?? ''),
    );
  }

  private row(s: Slot): HTMLElement {
    const d = this.data!;
    const actions: HTMLElement[] = [];
    if (!s.holder && d.you.book) {
      const b = h('button', { type: 'button', class: 'btn btn-sm btn-primary', 'data-book': String(s.id) }, 'Book');
      b.addEventListener('click', () => void this.act(() => api.book(s.id), 'Booking'));
      actions.push(b);
    }
    const me = session.me;
    const mayCancel = s.mine || (s.holder && (me?.mode === 'single-user' || me?.user?.role === 'admin' || (me?.user?.role === 'instructor' && d.you.manage)));
    if (s.holder && mayCancel) {
      const c = h('button', { type: 'button', class: 'btn btn-sm', 'data-cancel': String(s.id) }, s.mine ? 'Cancel my booking' : 'Cancel booking');
      c.addEventListener('click', () => void this.act(() => api.cancelBooking(s.id), 'Cancelling'));
      actions.push(c);
    }
    if (d.you.manage) {
      const x = h('button', { type: 'button', class: 'btn btn-sm btn-danger', 'data-delete-slot': String(s.id), title: 'Delete the slot' }, '✕');
      x.addEventListener('click', () => void this.act(() => api.deleteSlot(s.id), 'Deleting the slot'));
      actions.push(x);
    }
    return h(
      'tr',
      { class: `slot ${s.state}${s.mine ? ' mine' : ''}`, 'data-slot': String(s.id) },
      h('td', { class: 'slot-time' }, `${time(s.start)} – ${time(s.end)}`, s.state === 'now' ? h('span', { class: 'badge now' }, 'now') : null),
      h('td', { class: 'slot-class muted' }, s.class ?? 'everyone'),
      h('td', { class: 'slot-holder' }, s.holder ? `${s.holder.display_name}${s.mine ? ' (you)' : ''}` : h('span', { class: 'muted' }, 'free')),
      h('td', { class: 'slot-actions' }, actions),
    );
  }

  private async act(f: () => Promise<unknown>, what: string): Promise<void> {
    try {
      await f();
    } catch (e) {
      toast(errorMessage(e, what), 'error');
    }
    await this.load();
  }

  private async publish(): Promise<void> {
    const from = new Date(this.fromIn.value), to = new Date(this.toIn.value);
    if (Number.isNaN(from.getTime()) || Number.isNaN(to.getTime())) return void toast('Enter the first slot’s start and the last one’s end.', 'error');
    try {
      const r = await api.publishSlots(from.toISOString(), to.toISOString(), Number(this.lengthIn.value), this.classIn.value.trim() || null);
      toast(`${r.slots.length} slot(s) published.`, 'ok');
    } catch (e) {
      toast(errorMessage(e, 'Publishing slots'), 'error');
    }
    await this.load();
  }
}
