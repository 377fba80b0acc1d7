// The Target panel: drag a box on the live canvas (or lock on the next moving object) to
// follow one object with a single-target tracker; show its state and reason.

import { del, get, post, seg } from './api.js';
import { methods } from './methods.js';
import { cameraById, liveOf, updateCamera } from './state.js';
import { el, num, setChildren } from './util.js';

const round1 = (v) => Math.round(v * 10) / 10;

export function mountTarget(box, id, ctl) {
  const selectBtn = el('button', { id: 'target-select', class: 'btn' }, 'Select target');
  const autoBtn = el('button', { id: 'target-auto', class: 'btn' }, 'Lock on next moving object');
  const stopBtn = el('button', { id: 'target-stop', class: 'btn danger' }, 'Stop');
  const trackerSel = el('select', { id: 'target-tracker' });
  const stateText = el('div', { id: 'target-state', class: 'target-state' }, 'off');
  const error = el('div', { id: 'target-error', class: 'error-line', role: 'alert' });

  setChildren(box,
    el('label', { class: 'field' }, el('span', {}, 'Single-target tracker'), trackerSel),
    el('div', { class: 'buttons' }, selectBtn, autoBtn, stopBtn),
    stateText, error);

  const say = (text) => { error.textContent = text || ''; error.classList.toggle('shown', !!text); };
  let userPicked = false;
  trackerSel.addEventListener('change', () => { userPicked = true; });

  function fillTrackers(entries) {
    const current = cameraById(id)?.settings?.target_tracker;
    const names = entries.map((e) => e.name);
    if (current && !names.includes(current)) names.unshift(current);
    const keep = trackerSel.value;
    trackerSel.replaceChildren(...names.map((n) => {
      const e = entries.find((x) => x.name === n);
      return el('option', { value: n, title: e?.summary || '' }, e?.default ? `${n} (default)` : n);
    }));
    if (userPicked && keep && names.includes(keep)) trackerSel.value = keep;
    else if (current) trackerSel.value = current;
  }
  let entries = [];
  let alive = true;
  methods().then((m) => { if (alive) { entries = m.single; fillTrackers(entries); } }).catch(() => {});
  fillTrackers(entries);

  async function send(body) {
    say('');
    if (trackerSel.value) body.tracker = trackerSel.value;
    try {
      const res = await post(`/api/cameras/${seg(id)}/target`, body);
      if (res && typeof res === 'object' && res.id === id) updateCamera(res);
      stateText.textContent = body.auto ? 'waiting for a moving object…' : 'locking…';
    } catch (err) {
      say(err.detail || err.message);
    }
  }

  const dragTool = {
    hint: 'Target: drag a box around the object on the live view.',
    start: null, end: null, dragging: false,
    shape() { return dragTool.start && dragTool.end ? { kind: 'target', box: [...dragTool.start, ...dragTool.end] } : null; },
    onDown(p, ev) { if (ev.button !== 0) return; dragTool.start = p; dragTool.end = p; dragTool.dragging = true; },
    onMove(p) { if (dragTool.dragging) dragTool.end = p; },
    onUp(p) {
      if (!dragTool.dragging) return;
      dragTool.dragging = false;
      dragTool.end = p;
      const [x1, y1] = dragTool.start; const [x2, y2] = p;
      const b = [Math.min(x1, x2), Math.min(y1, y2), Math.max(x1, x2), Math.max(y1, y2)].map(round1);
      const size = liveOf(id).message?.size || cameraById(id)?.size;
      if (Array.isArray(size)) {
        b[0] = Math.max(0, b[0]); b[1] = Math.max(0, b[1]);
        b[2] = Math.min(size[0], b[2]); b[3] = Math.min(size[1], b[3]);
      }
      dragTool.start = dragTool.end = null;
      ctl.setTool(null);
      selectBtn.classList.remove('active');
      if (b[2] - b[0] < 2 || b[3] - b[1] < 2) { say('drag a larger box'); return; }
      send({ box: b });
    },
    cancel() { dragTool.start = dragTool.end = null; dragTool.dragging = false; selectBtn.classList.remove('active'); },
  };

  selectBtn.addEventListener('click', () => {
    say('');
    ctl.setTool(dragTool);
    selectBtn.classList.add('active');
  });
  autoBtn.addEventListener('click', () => send({ auto: true }));
  stopBtn.addEventListener('click', async () => {
    say('');
    if (ctl.tool === dragTool) ctl.setTool(null);
    try {
      const res = await del(`/api/cameras/${seg(id)}/target`);
      if (res && typeof res === 'object' && res.id === id) updateCamera(res);
      else get(`/api/cameras/${seg(id)}`).then(updateCamera).catch(() => {});
      stateText.textContent = 'off';
    } catch (err) {
      say(err.detail || err.message);
    }
  });

  let lastText = '';
  function update() {
    const m = liveOf(id).latestMessage;
    let text;
    const t = m?.target;
    if (t && typeof t === 'object') {
      text = `${t.state || '?'}`;
      if (t.score !== undefined && t.score !== null) text += ` · score ${num(t.score, 2)}`;
      if (t.reason) text += ` · ${t.reason}`;
      stateText.dataset.state = t.state || '';
    } else if (m) {
      text = m.mode && m.mode !== 'motion' ? `off (${m.mode} mode)` : 'off (multi-object tracking)';
      stateText.dataset.state = 'off';
    } else return;
    if (text !== lastText) { stateText.textContent = text; lastText = text; }
  }

  let shownCurrent;
  function cameraChanged() {
    const current = cameraById(id)?.settings?.target_tracker;
    if (current !== shownCurrent) { shownCurrent = current; fillTrackers(entries); }
    update();
  }

  return { update, cameraChanged, destroy: () => { alive = false; } };
}
