// The Draw panel: draw a zone, a directed line or a speed calibration on the live canvas,
// send it in full-resolution frame pixels, list the camera's shapes with delete buttons.

import { del, get, post, put, seg } from './api.js';
import { cameraById, updateCamera } from './state.js';
import { el, num, setChildren } from './util.js';
import { toCanvas } from './views.js';

const round1 = (v) => Math.round(v * 10) / 10;

export function mountShapes(box, id, ctl) {
  const nameInput = el('input', { id: 'shape-name', type: 'text', placeholder: 'name (e.g. entrance)', autocomplete: 'off' });
  const zoneBtn = el('button', { id: 'draw-zone', class: 'btn' }, 'Zone');
  const lineBtn = el('button', { id: 'draw-line', class: 'btn' }, 'Line');
  const calBtn = el('button', { id: 'draw-calibration', class: 'btn' }, 'Calibration');
  const finishBtn = el('button', { id: 'finish-drawing', class: 'btn primary' }, 'Finish');
  const cancelBtn = el('button', { id: 'cancel-drawing', class: 'btn' }, 'Cancel');
  const dirAB = el('input', { id: 'line-dir-ab', type: 'text', placeholder: 'A→B name (optional)', autocomplete: 'off' });
  const dirBA = el('input', { id: 'line-dir-ba', type: 'text', placeholder: 'B→A name (optional)', autocomplete: 'off' });
  const world = [0, 1, 2, 3].map((i) => [
    el('input', { id: `world-x-${i}`, class: 'world', type: 'number', step: 'any', placeholder: 'X m' }),
    el('input', { id: `world-y-${i}`, class: 'world', type: 'number', step: 'any', placeholder: 'Y m' }),
  ]);
  const error = el('div', { id: 'draw-error', class: 'error-line', role: 'alert' });
  const status = el('div', { id: 'draw-status', class: 'status-line' });
  const list = el('ul', { id: 'shapes-list', class: 'shapes-list' });
  const modeText = el('div', { id: 'draw-mode', class: 'muted small' }, 'Pick a shape, then click on the live view.');

  setChildren(box,
    el('label', { class: 'field' }, el('span', {}, 'Name'), nameInput),
    el('div', { class: 'buttons' }, zoneBtn, lineBtn, calBtn),
    modeText,
    el('div', { class: 'sub', id: 'line-inputs' }, el('div', { class: 'sub-title' }, 'Line directions (optional)'),
      el('div', { class: 'row2' }, dirAB, dirBA)),
    el('div', { class: 'sub', id: 'calibration-inputs' }, el('div', { class: 'sub-title' }, 'Calibration: world X, Y of points 1–4 (metres)'),
      el('div', { class: 'world-grid' }, world.map(([x, y], i) => [el('span', { class: 'muted' }, `${i + 1}`), x, y]))),
    el('div', { class: 'buttons' }, finishBtn, cancelBtn),
    error, status,
    el('h3', {}, 'Zones, lines, calibration'),
    list);

  const say = (text, isError = false) => {
    error.textContent = isError ? text : '';
    error.classList.toggle('shown', !!isError);
    status.textContent = isError ? '' : text;
  };

  const frameTolerance = () => { // 4 canvas px in frame px
    const a = toCanvas(id, 0, 0); const b = toCanvas(id, 100, 0);
    return a && b ? 400 / Math.max(1e-6, b[0] - a[0]) : 4;
  };

  function makeTool(kind) {
    const tool = {
      kind, points: [], hover: null,
      hint: kind === 'zone' ? 'Zone: click the corners; double-click or Finish to close it.'
        : kind === 'line' ? 'Line: click A, then B (crossing A→B from its left to its right is the first direction).'
          : 'Calibration: click four ground points, then enter their world X, Y in metres.',
      shape() { return { kind, points: tool.points, hover: tool.hover }; },
      onClick(p) {
        if (kind === 'line' && tool.points.length >= 2) tool.points[1] = p;
        else if (kind === 'calibration' && tool.points.length >= 4) { say('four points already: Finish, or Cancel to start again'); return; }
        else tool.points.push(p);
        progress();
      },
      onDblClick() {
        if (kind !== 'zone') return;
        const tol = frameTolerance();
        const pts = [];
        for (const p of tool.points) {
          const q = pts[pts.length - 1];
          if (!q || Math.hypot(p[0] - q[0], p[1] - q[1]) > tol) pts.push(p);
        }
        tool.points = pts;
        finish();
      },
      onMove(p) { tool.hover = p; },
      onLeave() { tool.hover = null; },
      cancel() { // replaced by another tool, or Escape
        for (const b of [zoneBtn, lineBtn, calBtn]) b.classList.remove('active');
        modeText.textContent = 'Pick a shape, then click on the live view.';
      },
    };
    return tool;
  }

  function progress() {
    const t = ctl.tool;
    if (!t || !t.kind) return;
    const n = t.points.length;
    modeText.textContent = `${t.kind}: ${n} point${n === 1 ? '' : 's'}`
      + (t.kind === 'calibration' && n ? ` · ${t.points.map((p, i) => `${i + 1}: ${num(p[0])},${num(p[1])}`).join('  ')}` : '');
  }

  function start(kind) {
    say('');
    ctl.setTool(makeTool(kind));
    for (const [b, k] of [[zoneBtn, 'zone'], [lineBtn, 'line'], [calBtn, 'calibration']]) b.classList.toggle('active', k === kind);
    progress();
  }

  function stop() {
    if (ctl.tool && ctl.tool.kind) ctl.setTool(null);
    for (const b of [zoneBtn, lineBtn, calBtn]) b.classList.remove('active');
    modeText.textContent = 'Pick a shape, then click on the live view.';
  }

  function defaultName(kind) {
    const cam = cameraById(id) || {};
    const taken = new Set([...(cam.zones || []), ...(cam.lines || [])].map((s) => s.name));
    let i = 1;
    while (taken.has(`${kind}${i}`)) i += 1;
    return `${kind}${i}`;
  }

  async function refresh() {
    try { updateCamera(await get(`/api/cameras/${seg(id)}`)); } catch (err) { say(err.message, true); }
  }

  async function finish() {
    const t = ctl.tool;
    if (!t || !t.kind) { say('nothing is being drawn: pick Zone, Line or Calibration first', true); return; }
    const pts = t.points.map(([x, y]) => [round1(x), round1(y)]);
    const name = nameInput.value.trim() || defaultName(t.kind);
    let request;
    if (t.kind === 'zone') {
      if (pts.length < 3) { say('a zone needs at least three points', true); return; }
      request = () => post(`/api/cameras/${seg(id)}/zones`, { name, polygon: pts });
    } else if (t.kind === 'line') {
      if (pts.length < 2) { say('a line needs two points: A then B', true); return; }
      const body = { name, a: pts[0], b: pts[1] };
      const ab = dirAB.value.trim(); const ba = dirBA.value.trim();
      if (ab || ba) {
        if (!ab || !ba) { say('give both direction names, or neither', true); return; }
        body.directions = [ab, ba];
      }
      request = () => post(`/api/cameras/${seg(id)}/lines`, body);
    } else {
      if (pts.length !== 4) { say('a calibration needs four image points', true); return; }
      const wp = world.map(([x, y]) => [x.value.trim(), y.value.trim()]);
      if (wp.some(([x, y]) => x === '' || y === '' || !Number.isFinite(Number(x)) || !Number.isFinite(Number(y)))) {
        say('enter the world X and Y (metres) of all four points', true);
        return;
      }
      request = () => put(`/api/cameras/${seg(id)}/calibration`, {
        image_points: pts, world_points: wp.map(([x, y]) => [Number(x), Number(y)]),
      });
    }
    finishBtn.disabled = true;
    try {
      const res = await request();
      const kind = t.kind;
      stop();
      if (res && typeof res === 'object' && res.id === id) updateCamera(res); else await refresh();
      const where = res && (res.saved_to || res.path) ? ` to ${res.saved_to || res.path}` : '';
      say(kind === 'calibration' ? `calibration saved${where}` : `${kind} ${name} saved${where}`);
      nameInput.value = '';
    } catch (err) {
      say(err.detail || err.message, true);
    } finally {
      finishBtn.disabled = false;
    }
  }

  async function remove(kind, name) {
    say('');
    const path = kind === 'calibration'
      ? `/api/cameras/${seg(id)}/calibration`
      : `/api/cameras/${seg(id)}/${kind === 'zone' ? 'zones' : 'lines'}/${seg(name)}`;
    try {
      const res = await del(path);
      if (res && typeof res === 'object' && res.id === id) updateCamera(res); else await refresh();
      say(kind === 'calibration' ? 'calibration removed' : `${kind} ${name} removed`);
    } catch (err) {
      say(err.detail || err.message, true);
    }
  }

  zoneBtn.addEventListener('click', () => start('zone'));
  lineBtn.addEventListener('click', () => start('line'));
  calBtn.addEventListener('click', () => start('calibration'));
  finishBtn.addEventListener('click', () => finish());
  cancelBtn.addEventListener('click', () => { stop(); say('cancelled'); });

  let shown = '';
  function update() {
    const cam = cameraById(id) || {};
    const key = JSON.stringify([cam.zones, cam.lines, cam.calibration]);
    if (key === shown) return;
    shown = key;
    const items = [];
    for (const z of cam.zones || []) {
      items.push(el('li', { class: 'shape', dataset: { kind: 'zone', name: z.name } },
        el('span', { class: 'shape-kind zone' }, 'zone'), el('span', { class: 'shape-name' }, z.name),
        el('span', { class: 'muted small' }, `${(z.polygon || []).length} points`),
        el('button', { class: 'btn small danger delete-shape', title: `delete zone ${z.name}`, onclick: () => remove('zone', z.name) }, 'Delete')));
    }
    for (const l of cam.lines || []) {
      items.push(el('li', { class: 'shape', dataset: { kind: 'line', name: l.name } },
        el('span', { class: 'shape-kind line' }, 'line'), el('span', { class: 'shape-name' }, l.name),
        el('span', { class: 'muted small' }, (l.directions || []).join(' / ')),
        el('button', { class: 'btn small danger delete-shape', title: `delete line ${l.name}`, onclick: () => remove('line', l.name) }, 'Delete')));
    }
    if (cam.calibration) {
      items.push(el('li', { class: 'shape', dataset: { kind: 'calibration', name: 'calibration' } },
        el('span', { class: 'shape-kind calibration' }, 'calib'), el('span', { class: 'shape-name' }, 'speed calibration'),
        el('span', { class: 'muted small' }, '4 points'),
        el('button', { class: 'btn small danger delete-shape', title: 'delete the calibration', onclick: () => remove('calibration') }, 'Delete')));
      const wp = cam.calibration.world_points;
      if (Array.isArray(wp)) {
        world.forEach(([x, y], i) => {
          if (wp[i] && x.value === '' && y.value === '') { x.value = wp[i][0]; y.value = wp[i][1]; }
        });
      }
    }
    if (!items.length) items.push(el('li', { class: 'muted' }, 'none yet'));
    setChildren(list, items);
  }
  update();

  return { update, destroy: () => stop() };
}
