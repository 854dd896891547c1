import { describe, expect, it } from 'vitest';
import { resolve, type ViewModule } from './router';

const v = (id: string, aliases?: string[]): ViewModule => ({ id, aliases, el: {} as HTMLElement, show: () => {} });

describe('route table', () => {
  const views = [v('live', ['run']), v('history'), v('compare')];
  it('finds views by id and alias, with the rest of the path and the query', () => {
    expect(resolve(views, '#/run/17').view.id).toBe('live');
    expect(resolve(views, '#/run/17').match.parts).toEqual(['run', '17']);
    const c = resolve(views, '#/compare?ids=3,4');
    expect(c.view.id).toBe('compare');
    expect(c.match.query.get('ids')).toBe('3,4');
  });
  it('falls back to the first view', () => {
    expect(resolve(views, '').view.id).toBe('live');
    expect(resolve(views, '#/nope').view.id).toBe('live');
  });
});
