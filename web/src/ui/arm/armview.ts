// The arm beside the plots: the COOL arm from robots/cool_arm.urdf (served by labd, parsed with
// urdf-loader into a three.js scene graph) drawn with WebGL — or, where the browser gives no
// WebGL context (or the user asks for it: localStorage "rl.arm.renderer" = "canvas"), as an
// orthographic projection on a 2D canvas — and the cart-pendulum and planar arms in 2D. Live
// joint angles from the stream, the reference pose as a ghost; on a task-space run the preset's
// walls and the contact force as an arrow at the tool, with x_d marked. For stored runs a time
// slider replays the run, with a line at the same time on the plots.
import { armFrame3, type ArmFrame, type Vec3 } from '../../lib/armscene';
import { armKind, planarPoints, type ArmKind } from '../../lib/armmodel';
import type { Wall } from '../../lib/types';
import { clear, h } from '../dom';
import { CanvasRenderer, type ArmRenderer } from './canvas2d';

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

/** The renderer the user asked for: "canvas" forces the 2D fallback. */
function preferred(): string {
  try {
    return localStorage.getItem('rl.arm.renderer') ?? 'webgl';
  } catch {
    return 'webgl';
  }
}

async function webglRenderer(): Promise<ArmRenderer | null> {
  if (preferred() === 'canvas') return null;
  try {
    const [THREE, { WebGLArmRenderer }] = await Promise.all([import('three'), import('./webgl')]);
    return new WebGLArmRenderer(THREE);
  } catch {
    return null;
  }
}

export class ArmView {
  readonly el: HTMLElement;
  private stage = h('div', { class: 'arm-stage', role: 'img', 'aria-label': 'The arm: measured pose, and the reference as a ghost' });
  readonly slider = h('input', { type: 'range', min: '0', max: '1000', step: '1', value: '1000', id: 'replay', 'aria-label': 'Replay time' });
  private timeEl = h('span', { class: 'muted', id: 'replay-time' });
  private note = h('p', { class: 'muted arm-note' });
  private forceEl = h('span', { class: 'muted arm-force', id: 'arm-force' });
  private renderer: ArmRenderer = new CanvasRenderer();
  private gl: Promise<ArmRenderer | null> | null = null;
  private kind: ArmKind = null;
  private chain: UrdfChain | null = null;
  private joints: string[] = [];
  private walls: Wall[] = [];
  private values: number[] = [];
  private duration = 1;
  /** the replay time chosen with the slider, or null (latest) */
  onReplay: (t: number | null) => void = () => {};

  constructor() {
    this.el = h(
      'section',
      { class: 'card arm', id: 'arm-view', hidden: true },
      h('h2', { class: 'sec-title' }, 'Arm ', h('span', { class: 'muted' }, '(solid: measured, dashed: reference)'), ' ', this.forceEl),
      this.stage,
      h('div', { class: 'replay', hidden: true }, h('label', { for: 'replay' }, 'replay '), this.slider, this.timeEl),
      this.note,
    );
    this.use(this.renderer);
    this.slider.addEventListener('input', () => {
      const t = (Number(this.slider.value) / 1000) * this.duration;
      this.timeEl.textContent = `${t.toFixed(2)} s`;
      this.onReplay(Number(this.slider.value) >= 1000 ? null : t);
    });
  }

  private use(r: ArmRenderer): void {
    if (r !== this.renderer) this.renderer.dispose();
    this.renderer = r;
    clear(this.stage, r.canvas);
    this.el.dataset.renderer = r.kind;
  }

  private get dof(): number {
    return this.kind?.kind === 'urdf' ? this.kind.joints.length : this.kind?.kind === 'cartpole' ? 2 : this.kind?.kind === 'planar' ? this.kind.links : 0;
  }

  /** The channels to read each frame: q and q_d of every joint, then (3D arms) x, x_d and F of the tool (NaN where a run has none). */
  get channels(): string[] {
    const n = this.dof;
    const task = this.kind?.kind === 'urdf' ? ['x', 'xd', 'f'].flatMap((g) => [1, 2, 3].map((i) => `${g}${i}`)) : [];
    return [...Array.from({ length: n }, (_, i) => `q${i + 1}`), ...Array.from({ length: n }, (_, i) => `qd${i + 1}`), ...task];
  }

  async setScenario(plant: unknown, dof: number, walls: Wall[] = []): Promise<void> {
    this.kind = armKind(plant, dof);
    this.walls = walls;
    this.chain = null;
    this.el.hidden = !this.kind;
    this.note.textContent = '';
    this.values = [];
    if (this.kind?.kind === 'urdf') {
      const k = this.kind;
      this.joints = k.joints;
      // 3D: WebGL when the browser has it, else the projection on the canvas
      this.gl ??= webglRenderer();
      const [gl] = await Promise.all([
        this.gl,
        loadUrdf(k.robot)
          .then((c) => (this.chain = c))
          .catch((e) => (this.note.textContent = String((e as Error).message ?? e))),
      ]);
      if (gl && this.kind === k) {
        (gl as { onLost?: () => void }).onLost = () => {
          this.gl = Promise.resolve(null);
          this.use(new CanvasRenderer());
          this.note.textContent = 'The WebGL view was lost; the arm is drawn on a plain canvas.';
          this.draw();
        };
        this.use(gl);
      }
    } else if (this.renderer.kind !== 'canvas') this.use(new CanvasRenderer());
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

  /** Values of `channels` at the probed time. */
  update(values: number[]): void {
    this.values = values;
    this.draw();
  }

  private frame(): ArmFrame | null {
    const n = this.dof;
    const v = this.values;
    const q = v.slice(0, n);
    const qd = v.slice(n, 2 * n);
    const ok = (a: number[]) => a.length > 0 && a.every((x) => Number.isFinite(x));
    const flat = (p: [number, number][]): Vec3[] => p.map(([x, y]) => [x, y, 0]);
    const k = this.kind;
    if (!k) return null;
    if (k.kind === 'urdf') {
      if (!this.chain) return null;
      const pose = (a: number[]) => this.chain!.pose(Object.fromEntries(this.joints.map((j, i) => [j, a[i] ?? 0])));
      return armFrame3(pose(ok(q) ? q : this.joints.map(() => 0)), ok(qd) ? pose(qd) : [], v.slice(2 * n, 2 * n + 3), v.slice(2 * n + 3, 2 * n + 6), v.slice(2 * n + 6, 2 * n + 9), this.walls);
    }
    const base = { dims: 2 as const, tool: null, target: null, walls: [], force: null };
    if (k.kind === 'planar') return { ...base, measured: flat(planarPoints(ok(q) ? q : Array(n).fill(0))), ghost: ok(qd) ? flat(planarPoints(qd)) : [] };
    const cp = (y: number, th: number): Vec3[] => [
      [y, 0, 0],
      [y + Math.sin(th), Math.cos(th), 0],
    ];
    return { ...base, measured: cp(Number.isFinite(q[0]) ? q[0] : 0, Number.isFinite(q[1]) ? q[1] : 0), ghost: ok(qd) ? cp(qd[0], qd[1]) : [] };
  }

  private draw(): void {
    const f = this.frame();
    if (!f) return;
    const W = Math.max(200, Math.floor(this.el.clientWidth - 20) || 260);
    this.renderer.draw(f, W, 200, this.kind?.kind === 'cartpole');
    const q = this.values.slice(0, this.dof);
    this.el.dataset.pose = q.map((x) => x.toFixed(3)).join(',');
    this.el.dataset.walls = String(f.walls.length);
    this.el.dataset.force = f.force ? f.force.magnitude.toFixed(2) : '0';
    this.forceEl.textContent = f.force ? `· contact force ${f.force.magnitude.toFixed(1)} N` : f.walls.length ? '· no contact' : '';
  }
}
