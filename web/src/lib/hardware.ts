// The hardware backend as the dashboard sees it (GET /api/hardware): whether
// an arm is present, its state (read back from the servos, never assumed),
// per-servo torque, bus health and recent safety events as labelled read-outs.
import { fmtNum } from './format';

export interface BusHealth {
  cycle_ms?: number;
  mean_cycle_ms?: number;
  max_cycle_ms?: number;
  cycles?: number;
  overruns?: number;
  retries?: number;
  timeouts?: number;
  checksum_errors?: number;
  failures?: number;
  late_replies?: number;
}

export type TorqueState = 'on' | 'off' | 'unknown' | string;

export interface ServoStatus {
  id: number;
  joint: string;
  torque: TorqueState;
  errors?: string;
  voltage?: number;
  temperature?: number;
}

export interface HardwareEvent {
  t?: number;
  kind: string;
  safety?: boolean;
  joint?: number;
  joint_name?: string;
  value?: number;
  limit?: number;
  duration?: number;
  what?: string;
}

export interface HardwareStatus {
  backend: 'hardware' | 'none' | string;
  port?: string;
  arm?: string;
  owner?: string | null;
  /** ready, moving_to_start, running, holding, stopped, disconnected, torque_unconfirmed, driver_down */
  state?: string;
  /** true only when every servo read torque off back */
  torque_off?: boolean;
  torque?: TorqueState[];
  servos?: ServoStatus[];
  holding?: boolean;
  health?: BusHealth;
  events?: HardwareEvent[];
  warnings?: string[];
  hint?: string | null;
  last_estop?: { by: string; at: string } | null;
  disconnected?: { error?: string; next_attempt_s?: number };
  error?: string;
}

/** True when labd was started with --hardware (a backend is present). */
export function hardwarePresent(s: HardwareStatus | null | undefined): boolean {
  return !!s && s.backend !== 'none' && typeof s.backend === 'string' && s.backend.length > 0;
}

export interface HealthItem {
  key: string;
  label: string;
  text: string;
  /** A counter that is above zero: worth the user's eye. */
  warn: boolean;
}

const counters: [keyof BusHealth, string][] = [
  ['retries', 'retries'],
  ['timeouts', 'timeouts'],
  ['checksum_errors', 'checksum errors'],
];

/** The bus-health strip: cycle time, mean cycle time, then the error counters. */
export function healthItems(s: HardwareStatus): HealthItem[] {
  const h = s.health ?? {};
  const ms = (v: number | undefined) => (v === undefined ? '—' : `${fmtNum(v, 3)} ms`);
  const items: HealthItem[] = [
    { key: 'cycle_ms', label: 'cycle', text: ms(h.cycle_ms), warn: false },
    { key: 'mean_cycle_ms', label: 'mean', text: ms(h.mean_cycle_ms), warn: false },
  ];
  for (const [key, label] of counters) {
    const v = h[key];
    items.push({ key, label, text: v === undefined ? '—' : String(v), warn: (v ?? 0) > 0 });
  }
  if ((h.overruns ?? 0) > 0) items.push({ key: 'overruns', label: 'overruns', text: String(h.overruns), warn: true });
  return items;
}

const STATE_WORDS: Record<string, string> = {
  ready: 'ready',
  leased: 'reserved',
  moving_to_start: 'moving to the start position',
  running: 'running',
  holding: 'holding',
  stopped: 'stopped',
  disconnected: 'disconnected — reconnecting',
  torque_unconfirmed: 'torque not confirmed off',
  driver_down: 'driver not running',
};

/** The arm's state in plain words (an unknown state shows as it comes). */
export function stateWords(state: string | undefined): string {
  if (!state) return '';
  return STATE_WORDS[state] ?? state.replace(/_/g, ' ');
}

/** Whether the state needs the user's attention (torque not known to be off while idle, no connection). */
export function stateWarns(s: HardwareStatus): boolean {
  return s.state === 'disconnected' || s.state === 'torque_unconfirmed' || s.state === 'driver_down';
}

/** One line on the arm's state: who owns it, what it does, torque as read back. */
export function armStateText(s: HardwareStatus): string {
  const parts = [s.arm ?? 'arm'];
  parts.push(s.owner ? `run #${s.owner}` : 'free');
  if (s.state && s.state !== 'ready' && s.state !== 'running' && s.state !== 'leased') parts.push(stateWords(s.state));
  else if (s.holding) parts.push('holding');
  if (s.torque_off) parts.push('torque off');
  return parts.join(' · ');
}

export interface ServoItem {
  id: number;
  joint: string;
  torque: TorqueState;
  text: string;
  /** unknown torque, or on while nobody runs */
  warn: boolean;
}

/** Per servo: joint, ID and its torque as read back (on / off / unknown). */
export function servoItems(s: HardwareStatus): ServoItem[] {
  const running = !!s.owner;
  const servos: ServoStatus[] = s.servos ?? (s.torque ?? []).map((t, i) => ({ id: i + 1, joint: `servo ${i + 1}`, torque: t }));
  return servos.map((v) => ({
    id: v.id,
    joint: v.joint,
    torque: v.torque,
    text: `${v.joint} torque ${v.torque}`,
    warn: v.torque === 'unknown' || (v.torque === 'on' && !running),
  }));
}

const EVENT_WORDS: Record<string, string> = {
  saturation: 'saturated',
  overrun: 'overran its period',
  position_limit: 'beyond its position limit',
  speed_limit: 'beyond its speed limit',
  temperature_warning: 'hot',
  temperature_stop: 'too hot: torque off',
  voltage_out_of_range: 'supply voltage out of range',
  emergency_stop: 'emergency stop',
  torque_off_unconfirmed: 'torque off NOT confirmed',
  torque_off: 'torque off (read back)',
  communication_timeout: 'bus silent: stopped',
  communication_failure: 'a reading failed',
  shutdown_overload: 'overload: torque off',
  host_lost: 'the driver lost labd',
  hold: 'holding',
  approach_failed: 'did not reach the start position',
  command_refused_invalid: 'invalid command kept the old goal',
};

/** A safety event in plain words ("4R saturated (torque) for 0.42 s at 3.10 s"). */
export function eventText(e: HardwareEvent): string {
  const who = e.joint_name ?? (e.joint !== undefined && e.joint >= 0 ? `joint ${e.joint + 1}` : 'arm');
  let text = `${who} ${EVENT_WORDS[e.kind] ?? e.kind.replace(/_/g, ' ')}`;
  if ((e.kind === 'saturation' || e.kind === 'overrun') && e.what) text += ` (${e.what})`;
  if ((e.kind === 'saturation' || e.kind === 'overrun') && e.duration !== undefined) text += ` for ${fmtNum(e.duration, 2)} s`;
  if (e.t !== undefined && e.t > 0) text += ` at ${fmtNum(e.t, 2)} s`;
  return text;
}

/** The last `n` safety events, newest first. */
export function recentSafetyEvents(s: HardwareStatus, n = 3): HardwareEvent[] {
  const ev = (s.events ?? []).filter((e) => e.safety !== false && e.kind !== 'torque_off');
  return ev.slice(-n).reverse();
}

/** Run-bar label of a run's backend (older servers send none: simulation). */
export function backendLabel(backend: string | undefined): string {
  return backend === 'hardware' ? 'hardware' : 'simulation';
}
