import { describe, expect, it } from 'vitest';
import { links, paperSize } from '../api';

describe('report links', () => {
  it('prints on Letter where it is the norm and A4 elsewhere', () => {
    expect(paperSize('en-US')).toBe('letter');
    expect(paperSize('fr-CA')).toBe('letter');
    expect(paperSize('en-GB')).toBe('a4');
    expect(paperSize('pt-PT')).toBe('a4');
    expect(paperSize('')).toBe('a4');
  });
  it('names the PDF, MATLAB and comparison exports', () => {
    expect(links.pdf(17, 'a4')).toBe('/api/runs/17/report.pdf?paper=a4');
    expect(links.mat(17)).toBe('/api/runs/17/export.mat');
    expect(links.comparePdf([3, 4], 'letter')).toBe('/api/compare/report.pdf?ids=3,4&paper=letter');
  });
});
