// The exercises' instructions: a small, safe subset of Markdown with $…$ and $$…$$
// equations. Exercise files are written by instructors, but the page must never run their
// HTML: everything is escaped first, then headings, paragraphs, lists, **bold**, *italic* and
// `code` become elements. Equations are cut out before the Markdown pass (so "_" and "*" in
// TeX stay TeX) and handed to `renderMath` (KaTeX in the page; plain text in tests).
// A full Markdown library would bring raw HTML and link handling we do not want here.

export type MathRenderer = (tex: string, display: boolean) => string;

export function escapeHtml(s: string): string {
  return s.replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c] as string);
}

const plainMath: MathRenderer = (tex, display) =>
  display ? `<div class="math display">${escapeHtml(tex)}</div>` : `<span class="math">${escapeHtml(tex)}</span>`;

function inline(text: string): string {
  return text
    .replace(/`([^`]+)`/g, '<code>$1</code>')
    .replace(/\*\*([^*]+)\*\*/g, '<strong>$1</strong>')
    .replace(/(^|[^*])\*([^*\s][^*]*)\*/g, '$1<em>$2</em>');
}

/** Markdown with equations → HTML (safe: no HTML of the source survives). */
export function renderInstructions(md: string, renderMath: MathRenderer = plainMath): string {
  const maths: string[] = [];
  const keep = (html: string) => `\u0000${maths.push(html) - 1}\u0000`;
  // Display equations first (they may span lines), then inline ones.
  let src = md.replace(/\$\$([\s\S]+?)\$\$/g, (_m, tex: string) => `\n\n${keep(renderMath(tex.trim(), true))}\n\n`);
  src = src.replace(/\$([^$\n]+?)\$/g, (_m, tex: string) => keep(renderMath(tex.trim(), false)));
  src = escapeHtml(src);
  const out: string[] = [];
  for (const block of src.split(/\n\s*\n/)) {
    const b = block.trim();
    if (!b) continue;
    const lines = b.split('\n');
    const heading = /^(#{1,4})\s+(.*)$/.exec(b);
    if (heading && lines.length === 1) {
      const level = Math.min(6, heading[1].length + 2);  // the page's own title is h2
      out.push(`<h${level}>${inline(heading[2])}</h${level}>`);
    } else if (lines.every((l) => /^\s*[-*]\s+/.test(l) || /^\s{2,}\S/.test(l))) {
      out.push(`<ul>${joinItems(lines, /^\s*[-*]\s+/).map((i) => `<li>${inline(i)}</li>`).join('')}</ul>`);
    } else if (lines.every((l) => /^\s*\d+\.\s+/.test(l) || /^\s{2,}\S/.test(l))) {
      out.push(`<ol>${joinItems(lines, /^\s*\d+\.\s+/).map((i) => `<li>${inline(i)}</li>`).join('')}</ol>`);
    } else if (/^\u0000\d+\u0000$/.test(b)) {
      out.push(b);
    } else {
      out.push(`<p>${inline(lines.join(' '))}</p>`);
    }
  }
  return out.join('\n').replace(/\u0000(\d+)\u0000/g, (_m, i: string) => maths[Number(i)]);
}

// List items with their continuation lines.
function joinItems(lines: string[], marker: RegExp): string[] {
  const items: string[] = [];
  for (const l of lines) {
    if (marker.test(l)) items.push(l.replace(marker, ''));
    else if (items.length) items[items.length - 1] += ' ' + l.trim();
  }
  return items;
}
