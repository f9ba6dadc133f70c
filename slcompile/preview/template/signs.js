// The list of signs of the preview page: each sign's SignWriting, every symbol its own SVG
// element (so that the player can highlight the symbols of the segment being played), its
// name, gloss and reading.  Symbols are drawn with the Sutton SignWriting fonts embedded in the
// page, 30 px per em so that one FSW unit is one unit of the drawing.
const SVG = 'http://www.w3.org/2000/svg';
const SCALE = 1.5;  // the drawing at 1.5 px per FSW unit

export function drawSign(drawing, svg) {
  // one <g> per symbol, index = the symbol's index in the output contract's segments
  svg.setAttribute('class', 'signwriting');
  svg.setAttribute('viewBox', `-2 -2 ${drawing.width + 4} ${drawing.height + 4}`);
  svg.setAttribute('width', SCALE * (drawing.width + 4));
  svg.setAttribute('height', SCALE * (drawing.height + 4));
  svg.replaceChildren();
  drawing.symbols.forEach((symbol, index) => {
    const group = document.createElementNS(SVG, 'g');
    group.dataset.index = index;
    group.dataset.key = symbol.key;
    for (const [kind, text] of [['fill', symbol.fill], ['line', symbol.line]]) {
      const glyph = document.createElementNS(SVG, 'text');
      glyph.setAttribute('class', kind);
      glyph.setAttribute('x', symbol.x);
      glyph.setAttribute('y', symbol.y);
      glyph.textContent = text;
      group.appendChild(glyph);
    }
    const title = document.createElementNS(SVG, 'title');
    title.textContent = symbol.key;
    group.appendChild(title);
    svg.appendChild(group);
  });
}

export function listSigns(data, list, picked) {
  // one <li> per sign and one for the sentence; returns [clip name, row] for every clip the
  // page plays (the letters too, which have no <li>)
  const rows = [];
  const entries = data.signs.map((sign) => ({ ...sign, kind: 'sign' }));
  if (data.sentence) entries.push({ ...data.sentence, kind: 'sentence' });
  for (const sign of entries) {
    const item = document.createElement('li');
    item.className = 'sign';
    item.dataset.clip = sign.name;
    const svg = document.createElementNS(SVG, 'svg');
    if (sign.drawing) {
      drawSign(sign.drawing, svg);
      item.appendChild(svg);
    } else item.classList.add('undrawn');
    item.appendChild(element('div', 'name', sign.name));
    item.appendChild(element('div', 'meta', sign.kind === 'sentence'
      ? `the text: ${sign.signs.join(', ')}, with their transitions`
      : [sign.gloss && `gloss ${sign.gloss}`, sign.entry && `entry ${sign.entry}`,
        `clamped ${sign.clamped}`].filter(Boolean).join(' \u00b7 ')));
    if (sign.reading && sign.reading.length) {
      const reading = element('ul', 'reading');
      for (const line of sign.reading) reading.appendChild(element('li', null, line));
      item.appendChild(reading);
    }
    if (sign.problems && sign.problems.length) {
      item.appendChild(element('pre', 'problems', sign.problems.join('\n')));
    }
    item.addEventListener('click', () => picked(sign.name));
    list.appendChild(item);
    rows.push([sign.name, { segments: sign.segments, element: item,
      svg: sign.drawing ? svg : null, signs: sign.signs || null }]);
  }
  for (const letter of data.letters) {
    rows.push([letter.clip, { segments: letter.segments, drawing: letter.drawing, letter: true }]);
  }
  return rows;
}

function element(tag, className, text) {
  const made = document.createElement(tag);
  if (className) made.className = className;
  if (text !== undefined) made.textContent = text;
  return made;
}
