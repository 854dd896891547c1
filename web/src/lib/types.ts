// Types of the labd HTTP / WebSocket API (docs/api.md).

export type Shape = 'scalar' | 'per_joint';

export interface ParamSpec {
  name: string;
  symbol: string;
  unit: string;
  shape: Shape;
  default: number;
  min: number | null;
  max: number | null;
  min_exclusive: boolean;
  tunable: boolean;
  description: string;
  equation: string;
}

export interface SignalSpec {
  name: string;
  unit: string;
  description: string;
}

export interface ControllerInfo {
  id: string;
  name: string;
  equations?: unknown;
  law?: string;
  params: ParamSpec[];
  signals: SignalSpec[];
}

export interface ScenarioController {
  id: string;
  /** the preset entry's key (ch3-impedance: variable_c2, constant_c2); default the controller id */
  variant?: string;
  label: string;
  params: Record<string, number | number[]>;
}

export interface Scenario {
  id: string;
  title: string;
  thesis: string;
  description: string;
  plant: unknown;
  dof: number;
  joints: string[];
  duration: number;
  Ts: number;
  dt: number;
  task: 'step' | 'tracking';
  controllers: ScenarioController[];
  claims: string[];
  sensing: unknown;
  reference: unknown;
  /** labd also sends these (not in docs/api.md) */
  reference_text?: string;
  initial?: unknown;
  nominal?: unknown;
  /** "joint" (q_d per joint) or "task" (x_d per axis of the tool point) */
  reference_space?: 'joint' | 'task';
  /** task-space axes (x, y, z) of task presets */
  axes?: string[];
  /** contact walls of the plant, world frame (m, N/m) */
  walls?: Wall[];
}

/** A one-sided spring wall: the plane through `point` with unit `normal` pointing into free space. */
export interface Wall {
  name: string;
  normal: [number, number, number];
  point: [number, number, number];
  stiffness: number;
}

export interface Condition {
  id: string;
  equation: string;
  statement: string;
  holds: boolean;
  margin: number | null;
  detail: string;
}

export interface ConditionsResult {
  conditions: Condition[];
  all_hold: boolean;
}

export type RunStatus = 'running' | 'completed' | 'stopped' | 'diverged' | 'failed' | 'aborted' | string;

export interface RunSummary {
  id: number;
  scenario: string;
  controller: string;
  status: RunStatus;
  mode: 'realtime' | 'fast' | string;
  speed: number;
  seed: number;
  duration: number;
  created_at: string;
  ended_at: string | null;
  t: number;
  steps: number;
  Ts?: number;
  samples?: number;
  /** "sim" or "hardware" (absent from older servers: simulation). */
  backend?: 'sim' | 'hardware' | string;
  /** who started it (null: single-user mode or before accounts), their class, shared with everyone signed in */
  owner?: string | null;
  class?: string | null;
  shared?: boolean;
  /** what the asker may do with the run: true, or the reason it is refused (accounts) */
  you_may?: Record<'control' | 'delete' | 'share', true | string>;
  /** ran on the controllers' nominal model */
  ideal?: boolean;
  /** the preset entry its gains came from ("" if none) */
  variant?: string;
}

export interface RunEvent {
  t: number;
  name: string;
  old: number[];
  new: number[];
  /** "gain" (a gain change), "plant" or "safety"; runs stored before kinds were recorded: absent (gain) */
  kind?: string;
  /** a gain change the start request scheduled ("Run again"), not one made live */
  scheduled?: boolean;
}

export type MetricValues = Record<string, number | null>;

export interface JointMetrics {
  name: string;
  /** "joint" or "task" (a task-space axis); older servers: absent (joint) */
  space?: 'joint' | 'task' | string;
  /** unit of the error metrics (rad, m) and of the effort metrics (N·m; N, the contact force, on task axes) */
  unit?: string;
  effort_unit?: string;
  metrics: MetricValues;
  reasons: Record<string, string>;
}

export interface Channel {
  name: string;
  unit: string;
  group: string;
  joint: number | string | null;
  description: string;
}

export interface RunDetail extends RunSummary {
  params: Record<string, number[]>;
  /** gains with every event applied (newer labd) */
  params_now?: Record<string, number[]>;
  /** what the asker may do with the run: true, or the reason it is refused */
  you_may?: Record<'control' | 'delete' | 'share', true | string>;
  stored?: boolean;
  events: RunEvent[];
  metrics: JointMetrics[] | null;
  conditions: Condition[];
  end: { status: string; t: number; cause: string } | null;
  channels: Channel[];
  joints: string[];
}

export interface SeriesResult {
  channels: string[];
  data: number[][];
  decimated: boolean;
  total: number;
}

export interface CompareResult {
  runs: (RunSummary & { metrics: JointMetrics[] | null })[];
  series: { t: number[] } & Record<string, Record<string, number[]> | number[]>;
}

export type WsFrame =
  | { type: 'header'; run: RunSummary; channels: Channel[]; joints: string[]; params: Record<string, number[]>; Ts: number }
  | { type: 'samples'; first: number; count: number; stride: number; decimated: boolean; data: number[][] }
  | { type: 'event'; event: RunEvent }
  | { type: 'status'; status: RunStatus; t: number; cause: string }
  | { type: 'metrics'; metrics: JointMetrics[] }
  | { type: 'progress'; t: number; duration: number };

export interface ApiErrorBody {
  error?: string;
  detail?: string;
  allowed?: string[];
}

/** A row of GET /api/history: the summary, starting gains, metrics per joint, tags and notes. */
export interface HistoryRow extends RunSummary {
  params: Record<string, number[]>;
  metrics: Record<string, (number | null)[]>;
  joints: string[];
  /** what each entry of the metric columns is (joints, then task axes) */
  entries?: MetricEntry[];
  tags: string[];
  notes: string;
}

export interface MetricEntry {
  name: string;
  space: 'joint' | 'task' | string;
  unit: string;
  effort_unit: string;
}
