// Run statuses as the dashboard shows them: any status the server sends gets a tone, so new
// ones (degraded, estopped, interrupted, ...) need no special case.
export type Tone = 'ok' | 'active' | 'warn' | 'bad';

const TONES: Record<string, Tone> = {
  completed: 'ok',
  running: 'active',
  stopped: 'warn',
  interrupted: 'warn',
  degraded: 'warn',
  diverged: 'bad',
  failed: 'bad',
  aborted: 'bad',
  estopped: 'bad',
};

/** Statuses offered in the history filter (the server may send others; they show as they come). */
export const KNOWN_STATUSES = Object.keys(TONES);

export function statusTone(status: string): Tone {
  return TONES[status] ?? (/stop|abort|fail|error|diverg/.test(status) ? 'bad' : 'warn');
}

/** A status in plain words ("estopped" → "emergency-stopped"). */
export function statusWords(status: string): string {
  if (status === 'estopped') return 'emergency-stopped';
  return status.replace(/_/g, ' ');
}
