// The camera beside the plots (labd --camera): the relay's latest frame, refreshed a few times a
// second while the live view is on screen (GET /api/hardware/camera.jpg?after=N answers 204 until a
// newer frame arrives). Hidden when labd has no camera or the user may not watch it.
import { h } from './dom';

export class CameraPanel {
  readonly el: HTMLElement;
  private img = h('img', { id: 'camera-img', alt: 'Camera view of the arm', width: 320, height: 240 });
  private note = h('span', { class: 'muted', id: 'camera-note' });
  private seq = 0;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private url: string | null = null;

  constructor(private visible: () => boolean) {
    this.el = h('section', { class: 'card camera', id: 'camera', hidden: true, 'aria-label': 'Camera' }, h('h2', { class: 'sec-title' }, 'Camera ', this.note), this.img);
  }

  async start(): Promise<void> {
    try {
      const r = await fetch('/api/hardware/camera', { headers: { Accept: 'application/json' } });
      if (!r.ok) return;
      const s = await r.json();
      if (!s.url) return;
    } catch {
      return;
    }
    this.el.hidden = false;
    this.tick();
  }

  private tick(): void {
    this.timer = setTimeout(() => void this.fetchFrame(), 150);
  }

  private async fetchFrame(): Promise<void> {
    if (!this.visible()) return this.tick();
    try {
      const r = await fetch(`/api/hardware/camera.jpg?after=${this.seq}`, { cache: 'no-store' });
      if (r.status === 200) {
        this.seq = Number(r.headers.get('X-Frame-Seq') ?? this.seq);
        const blob = await r.blob();
        if (this.url) URL.revokeObjectURL(this.url);
        this.url = URL.createObjectURL(blob);
        this.img.src = this.url;
        this.img.dataset.seq = String(this.seq);
        this.note.textContent = '';
      } else if (r.status !== 204) {
        this.note.textContent = r.status === 503 ? '(no picture from the camera)' : `(HTTP ${r.status})`;
      }
    } catch {
      this.note.textContent = '(unreachable)';
    }
    this.tick();
  }

  stop(): void {
    if (this.timer) clearTimeout(this.timer);
  }
}
