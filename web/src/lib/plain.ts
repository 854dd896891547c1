// Plain user-facing words for text that comes from the catalogue (scenario descriptions,
// parameter descriptions and equation references): internal references such as "SPEC 2.2"
// (the project's specification) and notes to developers ("see the header") are removed, so
// a student reads the physics and the thesis's equation numbers only.

const SPEC = String.raw`SPEC\s+\d+(?:\.\d+)*`;

export function plainWords(text: string | null | undefined): string {
  if (!text) return '';
  let s = String(text);
  // "(SPEC 2.2)" → ""
  s = s.replace(new RegExp(String.raw`\s*\(${SPEC}\)`, 'g'), '');
  // "(SPEC 2.3, q = ...)" / "(SPEC 2.6: P loop ...)" → "(q = ...)"
  s = s.replace(new RegExp(String.raw`\(${SPEC}\s*[,:;]\s*`, 'g'), '(');
  // "(joints 1R, 4R, 7R; SPEC 2.4)" → "(joints 1R, 4R, 7R)"
  s = s.replace(new RegExp(String.raw`\s*[,;]\s*${SPEC}\s*\)`, 'g'), ')');
  // "(2.17) corrected per SPEC 3" → "(2.17) corrected"; "(A.76), SPEC 3" → "(A.76)"
  s = s.replace(new RegExp(String.raw`\s*(?:,|;)?\s*(?:as |see |per |in )?${SPEC}`, 'g'), '');
  // developer notes
  s = s.replace(/\s*[;,]\s*see the header/gi, '').replace(/\s*\(see the header\)/gi, '');
  s = s.replace(/\(\s*\)/g, '').replace(/\s{2,}/g, ' ').replace(/\s+([,.;)])/g, '$1');
  return s.trim();
}
