// The arm drawn with three.js's WebGL renderer: links as shaded cylinders, joints as spheres,
// the reference pose as a dashed ghost, the preset's walls as translucent patches of their
// planes, the contact force as an arrow at the tool. Same view (orthographic, azimuth VIEW_AZ,
// elevation VIEW_EL) as the 2D canvas it falls back to.
import type * as THREE_NS from 'three';
import { framePoints, type ArmFrame, type Vec3 } from '../../lib/armscene';
import { project } from '../../lib/armmodel';
import { themeColors } from '../plots/axes';
import { VIEW_AZ, VIEW_EL, type ArmRenderer } from './canvas2d';

type Three = typeof THREE_NS;

export class WebGLArmRenderer implements ArmRenderer {
  readonly kind = 'webgl' as const;
  readonly canvas = document.createElement('canvas');
  private renderer: THREE_NS.WebGLRenderer;
  private scene: THREE_NS.Scene;
  private camera: THREE_NS.OrthographicCamera;
  private links: THREE_NS.Mesh[] = [];
  private joints: THREE_NS.Mesh[] = [];
  private ghost: THREE_NS.Line;
  private walls: THREE_NS.Group;
  private arrow: THREE_NS.ArrowHelper;
  private target: THREE_NS.Mesh;
  private linkMat: THREE_NS.MeshLambertMaterial;
  private jointMat: THREE_NS.MeshLambertMaterial;
  private ghostMat: THREE_NS.LineDashedMaterial;
  private wallMat: THREE_NS.MeshBasicMaterial;
  private wallEdgeMat: THREE_NS.LineBasicMaterial;
  private wallKey = '';
  /** called once when the WebGL context is lost (the view then falls back to the 2D canvas) */
  onLost: () => void = () => {};

  /** Throws when the browser gives no WebGL context. */
  constructor(private T: Three) {
    this.renderer = new T.WebGLRenderer({ canvas: this.canvas, antialias: true, alpha: true, preserveDrawingBuffer: true });
    if (!this.renderer.getContext()) throw new Error('no WebGL context');
    this.renderer.setClearColor(0x000000, 0);
    this.canvas.addEventListener('webglcontextlost', (e) => {
      e.preventDefault();
      this.onLost();
    });
    this.scene = new T.Scene();
    this.camera = new T.OrthographicCamera(-1, 1, 1, -1, 0.01, 100);
    this.scene.add(new T.AmbientLight(0xffffff, 0.55));
    const sun = new T.DirectionalLight(0xffffff, 0.9);
    sun.position.set(1, -1.5, 3);
    this.scene.add(sun);
    this.linkMat = new T.MeshLambertMaterial({ color: 0x4da3ff });
    this.jointMat = new T.MeshLambertMaterial({ color: 0xd0d6de });
    this.ghostMat = new T.LineDashedMaterial({ color: 0xb0b8c4, dashSize: 0.03, gapSize: 0.02, transparent: true, opacity: 0.8 });
    this.ghost = new T.Line(new T.BufferGeometry(), this.ghostMat);
    this.scene.add(this.ghost);
    this.wallMat = new T.MeshBasicMaterial({ color: 0xff8a3d, transparent: true, opacity: 0.2, side: T.DoubleSide, depthWrite: false });
    this.wallEdgeMat = new T.LineBasicMaterial({ color: 0xff8a3d, transparent: true, opacity: 0.7 });
    this.walls = new T.Group();
    this.scene.add(this.walls);
    this.arrow = new T.ArrowHelper(new T.Vector3(0, 0, 1), new T.Vector3(), 0.1, 0xffd23d, 0.03, 0.02);
    this.arrow.visible = false;
    this.scene.add(this.arrow);
    this.target = new T.Mesh(new T.SphereGeometry(0.012, 12, 8), new T.MeshBasicMaterial({ color: 0xb0b8c4, wireframe: true }));
    this.target.visible = false;
    this.scene.add(this.target);
  }

  private pool(list: THREE_NS.Mesh[], n: number, make: () => THREE_NS.Mesh): void {
    while (list.length < n) {
      const m = make();
      list.push(m);
      this.scene.add(m);
    }
    list.forEach((m, i) => (m.visible = i < n));
  }

  draw(f: ArmFrame, W: number, H: number): void {
    const T = this.T;
    const dpr = devicePixelRatio;
    if (this.canvas.width !== Math.floor(W * dpr) || this.canvas.height !== Math.floor(H * dpr)) {
      this.renderer.setPixelRatio(dpr);
      this.renderer.setSize(W, H, true);
    }
    const c = themeColors();
    this.ghostMat.color.set(c.ref);
    this.jointMat.color.set(c.axis);
    this.wallMat.color.set(c.kinds.gain);
    this.wallEdgeMat.color.set(c.kinds.gain);
    (this.target.material as THREE_NS.MeshBasicMaterial).color.set(c.ref);
    const v = (p: Vec3) => new T.Vector3(p[0], p[1], p[2]);
    // links and joints of the measured pose
    const pts = f.measured;
    this.pool(this.links, Math.max(0, pts.length - 1), () => new T.Mesh(new T.CylinderGeometry(0.014, 0.014, 1, 14), this.linkMat));
    this.pool(this.joints, pts.length, () => new T.Mesh(new T.SphereGeometry(0.011, 14, 10), this.jointMat));
    const yAxis = new T.Vector3(0, 1, 0);
    for (let i = 0; i + 1 < pts.length; i++) {
      const a = v(pts[i]);
      const b = v(pts[i + 1]);
      const d = b.clone().sub(a);
      const len = d.length();
      const m = this.links[i];
      m.visible = len > 1e-6;
      if (!m.visible) continue;
      m.position.copy(a).addScaledVector(d, 0.5);
      m.quaternion.setFromUnitVectors(yAxis, d.normalize());
      m.scale.set(1, len, 1);
    }
    pts.forEach((p, i) => this.joints[i].position.copy(v(p)));
    // the reference pose, dashed
    this.ghost.visible = f.ghost.length > 1;
    if (this.ghost.visible) {
      this.ghost.geometry.setFromPoints(f.ghost.map(v));
      this.ghost.computeLineDistances();
    }
    // walls: rebuilt only when they move (they follow the tool's projection onto their plane)
    const key = f.walls.map((w) => w.corners.flat().map((x) => x.toFixed(3)).join(',')).join('|');
    if (key !== this.wallKey) {
      this.wallKey = key;
      for (const ch of [...this.walls.children]) {
        this.walls.remove(ch);
        (ch as THREE_NS.Mesh).geometry.dispose();
      }
      for (const w of f.walls) {
        const [p0, p1, p2, p3] = w.corners.map(v);
        const g = new T.BufferGeometry().setFromPoints([p0, p1, p2, p0, p2, p3]);
        this.walls.add(new T.Mesh(g, this.wallMat));
        this.walls.add(new T.LineLoop(new T.BufferGeometry().setFromPoints([p0, p1, p2, p3]), this.wallEdgeMat));
      }
    }
    // the reference point x_d and the contact force
    this.target.visible = !!f.target;
    if (f.target) this.target.position.copy(v(f.target));
    this.arrow.visible = !!f.force;
    if (f.force) {
      const dir = v(f.force.vec);
      const len = dir.length();
      this.arrow.position.copy(v(f.force.from));
      this.arrow.setDirection(dir.normalize());
      this.arrow.setLength(len, Math.min(0.05, len * 0.4), Math.min(0.035, len * 0.3));
    }
    // the camera: orthographic, fitted around the frame as the 2D view is
    const all = framePoints(f);
    if (!all.length) return;
    let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
    let centre = new T.Vector3();
    for (const p of all) {
      const [x, y] = project(p, VIEW_AZ, VIEW_EL);
      [x0, x1, y0, y1] = [Math.min(x0, x), Math.max(x1, x), Math.min(y0, y), Math.max(y1, y)];
      centre.add(v(p));
    }
    centre = centre.multiplyScalar(1 / all.length);
    const span = Math.max(x1 - x0, y1 - y0, 1e-3) * 1.25;
    const s = span / Math.min(W, H);
    const [sa, ca, se, ce] = [Math.sin(VIEW_AZ), Math.cos(VIEW_AZ), Math.sin(VIEW_EL), Math.cos(VIEW_EL)];
    const right = new T.Vector3(ca, -sa, 0);
    const up = new T.Vector3(-sa * se, -ca * se, ce);
    const back = right.clone().cross(up);
    // the screen centre of the 2D view is the middle of the projected bounds
    const [pcx, pcy] = project([centre.x, centre.y, centre.z], VIEW_AZ, VIEW_EL);
    const mid = centre
      .clone()
      .addScaledVector(right, (x0 + x1) / 2 - pcx)
      .addScaledVector(up, (y0 + y1) / 2 - pcy);
    this.camera.left = (-W / 2) * s;
    this.camera.right = (W / 2) * s;
    this.camera.top = (H / 2) * s;
    this.camera.bottom = (-H / 2) * s;
    this.camera.position.copy(mid).addScaledVector(back, 10);
    this.camera.up.copy(up);
    this.camera.lookAt(mid);
    this.camera.updateProjectionMatrix();
    this.renderer.render(this.scene, this.camera);
  }

  dispose(): void {
    this.renderer.dispose();
  }
}
