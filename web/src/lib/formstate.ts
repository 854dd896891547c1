// What the parameter form shows, value by value: the text in each box and whether it is a
// valid value. A run (or a live change) may only use what is on screen, so any box in error
// blocks Start with the reason, and the stability conditions are evaluated only when every
// box holds a valid value.
import { checkValue, isInteger } from './schema';
import { parseNumber } from './perjoint';
import type { ParamSpec } from './types';

export interface FieldIssue {
  name: string;
  index: number;
  /** "k (joint 1)" */
  where: string;
  message: string;
}

/** Parses one box of parameter `spec`; `where` names it ("k (joint 1)"). Plain words. */
export function parseField(spec: ParamSpec, text: string, where: string): { value: number } | { error: string } {
  const t = text.trim();
  if (t === '') return { error: `${where} is empty: enter a number.` };
  const v = parseNumber(t);
  if (v === null) {
    const example = isInteger(spec) ? 'for example 3' : 'for example 2.5 or 1e-3';
    return { error: `${where}: “${t}” is not a number (${example}).` };
  }
  const err = checkValue(spec, v);
  if (err) return { error: err.replace(new RegExp(`^${spec.name.replace(/[.*+?^${}()|[\]\\]/g, '\\$&')}\\b`), where) };
  return { value: v };
}

export class FormState {
  private issues = new Map<string, FieldIssue>();

  private key(name: string, index: number): string {
    return `${name}#${index}`;
  }

  set(name: string, index: number, where: string, error: string | null): void {
    const k = this.key(name, index);
    if (error) this.issues.set(k, { name, index, where, message: error });
    else this.issues.delete(k);
  }

  clear(): void {
    this.issues.clear();
  }

  get valid(): boolean {
    return this.issues.size === 0;
  }

  list(): FieldIssue[] {
    return [...this.issues.values()];
  }

  errorOf(name: string, index: number): string | null {
    return this.issues.get(this.key(name, index))?.message ?? null;
  }

  /** The reason Start is blocked, or null. */
  blockReason(): string | null {
    const l = this.list();
    if (l.length === 0) return null;
    const first = l[0];
    return l.length === 1 ? `Fix ${first.where} first: ${first.message}` : `Fix ${l.length} parameter values first (${l.map((i) => i.where).join(', ')}).`;
  }
}
