// The arm beside the plots: the COOL arm from robots/cool_arm.urdf (served by labd, parsed with
// urdf-loader into a three.js scene graph, drawn as an orthographic projection on a canvas so that
// it needs no GPU), the cart-pendulum and planar arms in 2D. Live joint angles from the stream,
// the reference pose as a ghost; for stored runs a time slider replays the run, with a line at
// the same time on the plots.
import { armKind, planarPoints, project, type ArmKind } from '../../lib/armmodel';
import { h } from '../dom';
import { themeColors } from '../plots/axes';

type Vec3 = [number, number, number];
interface UrdfChain {
  pose(q: Record<string, number>): Vec3[];
}

async function loadUrdf(robot: string): Promise<UrdfChain> {
  const [{ default: URDFLoader }, THREE] = await Promise.all([import('urdf-loader'), import('three')]);
  const res = await fetch(`/api/robots/${encodeURIComponent(robot)}`);
  if (!res.ok) throw new Error(`the robot description ${robot} could not be loaded (HTTP ${res.status})`);
  const loader = new URDFLoader();
  loader.parseVisual = false;
  loader.parseCollision = false;
  const model = loader.parse(await res.text());
  const links = Object.values(model.links);
  const v = new THREE.Vector3();
  return {
    pose(q) {
      model.setJointValues(q);
      model.updateMatrixWorld(true);
      return links.map((l) => {
        l.getWorldPosition(v);
        return [v.x, v.y, v.z] as Vec3;
      });
    },
  };
}

export class ArmView {
  readonly el: HTMLElement;
  private canvas = h('canvas', { role: 'img', 'aria-label': 'The arm: measured pose, and the reference as a ghost' });
  readonly slider = h('input', { type: 'range', min: '0', max: '1000', step: '1', value: '1000', id: 'replay', 'aria-label': 'Replay time' });
  private timeEl = h('span', { class: 'muted', id: 'replay-time' });
  private note = h('p', { class: 'muted arm-note' });
  private kind: ArmKind = null;
  private chain: UrdfChain | null = null;
  private joints: string[] = [];
  private q: number[] = [];
  private qd: number[] = [];
  private duration = 1;
  /** the replay time chosen with the slider, or null (latest) */
  onReplay: (t: number | null) => void = () => {};

  constructor() {
    this.el = h('section', { class: 'card arm', id: 'arm-view', hidden: true }, h('h2', { class: 'sec-title' }, 'Arm ', h('span', { class: 'muted' }, '(solid: measured, dashed: reference)')), this.canvas, h('div', { class: 'replay', hidden: true }, h('label', { for: 'replay' }, 'replay '), this.slider, this.timeEl), this.note);
    this.slider.addEventListener('input', () => {
      const t = (Number(this.slider.value) / 1000) * this.duration;
      this.timeEl.textContent = `${t.toFixed(2)} s`;
      this.onReplay(Number(this.slider.value) >= 1000 ? null : t);
    });
  }

  /** The channels to read each frame: q and q_d of every joint. */
  get channels(): string[] {
    const n = this.kind?.kind === 'urdf' ? this.kind.joints.length : this.kind?.kind === 'cartpole' ? 2 : this.kind?.kind === 'planar' ? this.kind.links : 0;
    return [...Array.from({ length: n }, (_, i) => `q${i + 1}`), ...Array.from({ length: n }, (_, i) => `qd${i + 1}`)];
  }

  async setScenario(plant: unknown, dof: number): Promise<void> {
    this.kind = armKind(plant, dof);
    this.chain = null;
    this.el.hidden = !this.kind;
    this.note.textContent = '';
    if (this.kind?.kind === 'urdf') {
      const k = this.kind;
      this.joints = k.joints;
      try {
        this.chain = await loadUrdf(k.robot);
      } catch (e) {
        this.note.textContent = String((e as Error).message ?? e);
      }
    }
    this.draw();
  }

  /** Stored run: show the slider; live run: hide it. */
  private replayKey = '';
  setReplay(stored: boolean, duration: number): void {
    const key = `${stored}|${duration}`;
    if (key === this.replayKey) return;
    this.replayKey = key;
    this.duration = Math.max(1e-3, duration);
    (this.slider.parentElement as HTMLElement).hidden = !stored;
    this.slider.value = '1000';
    this.timeEl.textContent = stored ? 'end' : '';
  }

  /** Values of `channels` (q…, then q_d…) at the probed time. */
  update(values: number[]): void {
    const n = values.length / 2;
    this.q = values.slice(0, n);
    this.qd = values.slice(n);
    this.draw();
  }

  private draw(): void {
    if (!this.kind) return;
    const W = Math.max(200, Math.floor(this.el.clientWidth - 20) || 260);
    const H = 200;
    const dpr = devicePixelRatio;
    if (this.canvas.width !== W * dpr) {
      this.canvas.width = W * dpr;
      this.canvas.height = H * dpr;
      this.canvas.style.width = `${W}px`;
      this.canvas.style.height = `${H}px`;
    }
    const ctx = this.canvas.getContext('2d')!;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const c = themeColors();
    const ok = (a: number[]) => a.length > 0 && a.every((x) => Number.isFinite(x));
    let poses: [number, number][][] = [];
    if (this.kind.kind === 'urdf' && this.chain) {
      const pose = (q: number[]) => this.chain!.pose(Object.fromEntries(this.joints.map((j, i) => [j, q[i] ?? 0])));
      const toScreen = (pts: Vec3[]) => pts.map((p) => project(p, 0.8, 0.35));
      poses = [ok(this.qd) ? toScreen(pose(this.qd)) : [], toScreen(pose(ok(this.q) ? this.q : this.joints.map(() => 0)))];
    } else if (this.kind.kind === 'planar') {
      poses = [ok(this.qd) ? planarPoints(this.qd) : [], planarPoints(ok(this.q) ? this.q : [0, 0])];
    } else if (this.kind.kind === 'cartpole') {
      const cp = (y: number, th: number): [number, number][] => [[y, 0], [y + Math.sin(th), Math.cos(th)]];
      poses = [ok(this.qd) ? cp(this.qd[0], this.qd[1]) : [], cp(this.q[0] ?? 0, this.q[1] ?? 0)];
    }
    const all = poses.flat();
    if (!all.length) return;
    let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
    for (const [x, y] of all) [x0, x1, y0, y1] = [Math.min(x0, x), Math.max(x1, x), Math.min(y0, y), Math.max(y1, y)];
    const span = Math.max(x1 - x0, y1 - y0, 1e-3) * 1.25;
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    const s = Math.min(W, H) / span;
    const X = (x: number) => W / 2 + (x - cx) * s;
    const Y = (y: number) => H / 2 - (y - cy) * s;
    ctx.strokeStyle = c.grid;
    ctx.beginPath();
    ctx.moveTo(0, Y(this.kind.kind === 'urdf' ? 0 : 0));
    ctx.lineTo(W, Y(0));
    ctx.stroke();
    poses.forEach((pts, k) => {
      if (!pts.length) return;
      ctx.save();
      ctx.lineCap = 'round';
      ctx.lineJoin = 'round';
      ctx.lineWidth = k === 0 ? 3 : 6;
      ctx.strokeStyle = k === 0 ? c.ref : '#4da3ff';
      if (k === 0) {
        ctx.setLineDash([6, 5]);
        ctx.globalAlpha = 0.7;
      }
      ctx.beginPath();
      pts.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
      ctx.stroke();
      if (this.kind?.kind === 'cartpole') ctx.strokeRect(X(pts[0][0]) - 14, Y(pts[0][1]) - 8, 28, 16);
      ctx.restore();
      if (k === 1) {
        ctx.fillStyle = c.fg;
        for (const [x, y] of pts) {
          ctx.beginPath();
          ctx.arc(X(x), Y(y), 3, 0, 2 * Math.PI);
          ctx.fill();
        }
      }
    });
    this.canvas.dataset.pose = this.q.map((x) => x.toFixed(3)).join(',');
  }
}
