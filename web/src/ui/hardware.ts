// The hardware strip under the top bar, shown while labd has an arm
// (`labd --hardware`): the arm's state and each servo's torque as read back,
// the bus health, the latest safety events and warnings (polled once a second
// from GET /api/hardware) and the emergency stop (POST /api/hardware/estop).
import { api } from '../api';
import { errorMessage } from '../lib/errors';
import { armStateText, eventText, hardwarePresent, healthItems, recentSafetyEvents, servoItems, stateWarns, type HardwareStatus } from '../lib/hardware';
import { sentence, sessionText, watchersText, type HardwareSession } from '../lib/session';
import { clear, h, toast } from './dom';

export class HardwareBar {
  readonly el: HTMLElement;
  /** Called after each poll with whether an arm is present. */
  onPresence: (present: boolean) => void = () => {};
  private state = h('span', { class: 'hw-state', id: 'hw-state' });
  private health = h('span', { class: 'hw-health', id: 'hw-health', 'aria-label': 'Bus health' });
  // Hardware sessions (accounts): who drives, time left, the next holder, who watches.
  private driver = h('span', { class: 'hw-driver', id: 'hw-driver', 'aria-live': 'polite' });
  private watchers = h('span', { class: 'hw-watchers muted', id: 'hw-watchers' });
  private estopReason = h('span', { class: 'hw-estop-reason muted', id: 'estop-reason' });
  /** Called after each poll with the hardware session (null without accounts or arm). */
  onSession: (s: HardwareSession | null) => void = () => {};
  private servos = h('span', { class: 'hw-servos', id: 'hw-servos', 'aria-label': 'Servo torque, read back' });
  private safety = h('span', { class: 'hw-events', id: 'hw-events', 'aria-label': 'Latest safety events', 'aria-live': 'polite' });
  private estopBtn = h(
    'button',
    { type: 'button', class: 'btn estop', id: 'estop', 'aria-keyshortcuts': 'Control+Shift+Space', title: 'Emergency stop: torque off on every servo and stop the run (Ctrl+Shift+Space)' },
    '■ EMERGENCY STOP',
  );
  private timer: ReturnType<typeof setInterval> | null = null;

  constructor() {
    this.el = h('section', { class: 'hwbar', id: 'hwbar', role: 'region', 'aria-label': 'Hardware', hidden: true }, h('span', { class: 'hw-title' }, 'Hardware'), this.state, this.servos, this.driver, this.watchers, this.health, this.safety, h('span', { class: 'spacer' }), this.estopReason, this.estopBtn);
    this.estopBtn.addEventListener('click', () => void this.estop());
    // A keyboard shortcut from anywhere on the page while the arm is present.
    document.addEventListener('keydown', (e) => {
      if (!this.el.hidden && !this.estopBtn.disabled && e.ctrlKey && e.shiftKey && e.code === 'Space') {
        e.preventDefault();
        void this.estop();
      }
    });
  }

  start(): void {
    void this.poll();
    this.timer ??= setInterval(() => void this.poll(), 1000);
  }

  private async poll(): Promise<void> {
    let s: (HardwareStatus & { session?: HardwareSession }) | null = null;
    try {
      s = await api.hardware();
    } catch {
      s = null; // older labd without the endpoint, or unreachable: no arm to show
    }
    const present = hardwarePresent(s);
    this.el.hidden = !present;
    document.body.classList.toggle('has-hardware', present);
    if (present && s) {
      this.state.textContent = armStateText(s);
      this.state.classList.toggle('warn', stateWarns(s));
      const notes = [...(s.warnings ?? []), s.hint ?? '', s.disconnected?.error ?? '', s.error ?? ''].filter((t) => t);
      this.state.title = notes.join('\n\n');
      clear(
        this.servos,
        servoItems(s).map((i) => h('span', { class: `hw-item hw-torque-${i.torque}${i.warn ? ' warn' : ''}`, 'data-servo': String(i.id) }, i.text)),
      );
      clear(
        this.safety,
        recentSafetyEvents(s).map((e) => h('span', { class: 'hw-item hw-event', 'data-kind': e.kind }, eventText(e))),
      );
      clear(
        this.health,
        healthItems(s).map((i) => h('span', { class: `hw-item${i.warn ? ' warn' : ''}`, 'data-key': i.key }, h('span', { class: 'muted' }, `${i.label} `), i.text)),
      );
      const ses = s.session ?? null;
      this.driver.textContent = sessionText(ses);
      if (ses?.run) this.driver.append(' ', h('a', { href: `#/run/${ses.run}`, id: 'hw-watch', class: 'hw-watch' }, 'watch'));
      this.driver.dataset.driver = ses?.driver?.name ?? '';
      this.watchers.textContent = watchersText(ses);
      const refused = ses && !ses.you.estop.allowed ? sentence(ses.you.estop.reason ?? '') : '';
      this.estopBtn.disabled = !!refused;
      this.estopBtn.title = refused || 'Emergency stop: torque off on every servo and stop the run (Ctrl+Shift+Space)';
      this.estopReason.textContent = refused;
      this.onSession(ses);
    } else {
      this.onSession(null);
    }
    this.onPresence(present);
  }

  private async estop(): Promise<void> {
    try {
      const r = await api.estop();
      const off = r.torque_off;
      const torque = off === false ? 'torque off NOT confirmed — cut the servo power' : 'torque off';
      toast(r.run ? `Emergency stop: ${torque}, run #${r.run} stopped.` : `Emergency stop: ${torque}.`, off === false ? 'error' : 'ok');
    } catch (e) {
      toast(errorMessage(e, 'Emergency stop'), 'error');
    }
    void this.poll();
  }
}
