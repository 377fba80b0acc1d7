// #/camera/ID : the large live view, its layer toggles, stage timings, recent events,
// pause / resume, and the methods, drawing and target panels.

import { post, seg } from './api.js';
import { timingsChart, fitChart } from './charts.js';
import { drawShape } from './draw.js';
import { configure } from './live.js';
import { mountSettings } from './settings.js';
import { mountShapes } from './shapes.js';
import { cameraById, hooks, layerKeys, liveOf, onCameras, onFrame, patchCamera, saveLayers, updateCamera } from './state.js';
import { mountTarget } from './target.js';
import { el, eventPlace, nodeText, num, setChildren, timeOfDay, debounce } from './util.js';
import { addView, autoSize, cameraStatus, redraw, scheduleRedraw, toFrame } from './views.js';

const LIVE_FPS = 15;
const LAYER_LABELS = {
  frame: 'Frame', motion: 'Motion mask', detections: 'Detections', tracks: 'Tracks',
  trails: 'Trails', zones: 'Zones', lines: 'Lines', speed: 'Speed', faces: 'Liveness faces',
};

export function mountCamera(root, id) {
  if (hooks.ready && !cameraById(id)) return mountMissing(root, id);
  const canvas = el('canvas', { id: 'live', class: 'live-canvas', tabindex: '0' });
  const statusBadge = el('span', { id: 'camera-status', class: 'badge' }, '…');
  const info = el('span', { id: 'camera-info', class: 'muted' });
  const pauseBtn = el('button', { id: 'pause', class: 'btn' }, 'Pause');
  const resumeBtn = el('button', { id: 'resume', class: 'btn' }, 'Resume');
  const actionError = el('span', { id: 'camera-error', class: 'error-line' });
  const hint = el('div', { id: 'canvas-hint', class: 'canvas-hint' });
  const timingsCanvas = el('canvas', { id: 'timings-chart', class: 'chart' });
  const eventsList = el('ul', { id: 'recent-events', class: 'event-list' });
  const facesBox = el('div', { id: 'faces-list', class: 'faces-list muted' }, 'no faces');
  const layersBox = el('div', { class: 'layers' });
  const settingsBox = el('div');
  const shapesBox = el('div');
  const targetBox = el('div');

  for (const key of layerKeys) {
    const box = el('input', { type: 'checkbox', id: `layer-${key}`, checked: !!hooks.layers[key] });
    box.addEventListener('change', () => {
      hooks.layers[key] = box.checked;
      saveLayers();
      if (key === 'motion') configure({ mask: box.checked });
      scheduleRedraw();
    });
    layersBox.append(el('label', { class: 'check', for: `layer-${key}` }, box, LAYER_LABELS[key] || key));
  }

  const panel = (title, ...body) => el('section', { class: 'panel' }, el('h2', {}, title), ...body);
  setChildren(root,
    el('div', { class: 'page-head' },
      el('a', { href: '#/', class: 'back', title: 'all cameras' }, '←'),
      el('h1', {}, id), statusBadge, info, el('span', { class: 'spacer' }), actionError, pauseBtn, resumeBtn),
    el('div', { class: 'camera-layout' },
      el('div', { class: 'camera-main' },
        el('div', { class: 'live-wrap' }, canvas, hint),
        panel('Stage timings (ms per frame, last 60 s)', el('div', { class: 'chart-box' }, timingsCanvas)),
        el('div', { class: 'two-col' },
          panel('Recent events', eventsList),
          panel('Liveness', facesBox))),
      el('aside', { class: 'camera-side' },
        panel('Layers', layersBox),
        panel('Methods', settingsBox),
        panel('Draw', shapesBox),
        panel('Target', targetBox))));

  // --- the canvas and its tool (drawing a shape, dragging a target box) ------------------
  let tool = null;
  const ctl = {
    camera: id,
    get tool() { return tool; },
    setTool(next) {
      if (tool && tool !== next && tool.cancel) tool.cancel();
      tool = next;
      canvas.classList.toggle('tool-active', !!tool);
      hint.textContent = tool?.hint || '';
      hint.hidden = !tool;
      scheduleRedraw();
    },
    setHint(text) { hint.textContent = text || ''; hint.hidden = !text; },
    redraw: () => scheduleRedraw(),
  };
  hint.hidden = true;

  const view = {
    camera: id, canvas, kind: 'live',
    extra: (ctx, toC) => { if (tool && tool.shape) drawShape(ctx, toC, tool.shape()); },
  };
  const aspect = () => {
    const s = liveOf(id).message?.size || cameraById(id)?.size;
    return Array.isArray(s) && s[0] > 0 ? s[1] / s[0] : 0.75;
  };
  const sendSize = debounce((h) => configure({ height: Math.max(120, Math.min(1080, h)) }), 400);
  const sizer = autoSize(canvas, aspect, () => Math.max(240, window.innerHeight * 0.72), (w, h) => {
    redraw(id);
    sendSize(h);
  });
  const unview = addView(view);
  configure({ cameras: [id], height: Math.max(120, Math.min(1080, canvas.height || 480)), fps: LIVE_FPS, mask: !!hooks.layers.motion });

  const framePoint = (ev) => {
    const r = canvas.getBoundingClientRect();
    const p = toFrame(id, ev.clientX - r.left, ev.clientY - r.top);
    return p ? [Math.round(p[0] * 10) / 10, Math.round(p[1] * 10) / 10] : null;
  };
  const forward = (name) => (ev) => {
    if (!tool || !tool[name]) return;
    const p = framePoint(ev);
    if (!p) return;
    ev.preventDefault();
    tool[name](p, ev);
    scheduleRedraw();
  };
  canvas.addEventListener('click', forward('onClick'));
  canvas.addEventListener('dblclick', forward('onDblClick'));
  canvas.addEventListener('mousedown', forward('onDown'));
  canvas.addEventListener('mousemove', forward('onMove'));
  const onUp = (ev) => { if (tool && tool.onUp) forward('onUp')(ev); };
  window.addEventListener('mouseup', onUp);
  const onMoveWin = (ev) => { if (tool && tool.dragging && ev.target !== canvas) forward('onMove')(ev); };
  window.addEventListener('mousemove', onMoveWin);
  canvas.addEventListener('mouseleave', () => { if (tool && tool.onLeave) { tool.onLeave(); scheduleRedraw(); } });
  const onKey = (ev) => { if (ev.key === 'Escape' && tool) ctl.setTool(null); };
  window.addEventListener('keydown', onKey);

  // --- panels ------------------------------------------------------------------------------
  const settings = mountSettings(settingsBox, id);
  const shapes = mountShapes(shapesBox, id, ctl);
  const target = mountTarget(targetBox, id, ctl);

  // --- pause / resume ----------------------------------------------------------------------
  async function action(path, paused) {
    actionError.textContent = '';
    try {
      const res = await post(`/api/cameras/${seg(id)}/${path}`);
      if (res && typeof res === 'object' && res.id === id) updateCamera({ paused, ...res });
      else patchCamera(id, { paused });
      liveOf(id).status = { status: paused ? 'paused' : 'live', error: null };
      updateStatus();
      scheduleRedraw();
    } catch (err) {
      actionError.textContent = err.message;
    }
  }
  pauseBtn.addEventListener('click', () => action('pause', true));
  resumeBtn.addEventListener('click', () => action('resume', false));

  // --- status, info, events, faces, timings -----------------------------------------------
  function updateStatus() {
    const cam = cameraById(id);
    const { status, error } = cameraStatus(id);
    statusBadge.textContent = status;
    statusBadge.className = `badge status-${status}`;
    statusBadge.title = error || '';
    const m = liveOf(id).latestMessage;
    const parts = [];
    if (status === 'offline' && error) parts.push(error);
    const fps = m?.fps ?? cam?.fps;
    if (fps !== undefined && fps !== null && status !== 'offline') parts.push(`${num(fps, 1)} fps`);
    const objects = m && Array.isArray(m.tracks) ? m.tracks.length : cam?.objects;
    if (status !== 'offline' && objects !== undefined && objects !== null) parts.push(`${objects} object${objects === 1 ? '' : 's'}`);
    const mode = m?.mode ?? cam?.mode;
    if (mode) parts.push(`${mode} mode`);
    const size = m?.size ?? cam?.size;
    if (Array.isArray(size)) parts.push(`${size[0]}×${size[1]}`);
    if (m?.frame !== undefined) parts.push(`frame ${m.frame}`);
    if (cam?.node?.ip) parts.push(`node ${nodeText(cam.node)}`);
    info.textContent = parts.join(' · ');
    pauseBtn.classList.toggle('primary', status !== 'paused');
    resumeBtn.classList.toggle('primary', status === 'paused');
  }

  let eventsVersion = -1;
  function updateEvents() {
    const state = liveOf(id);
    if (state.eventsVersion === eventsVersion) return;
    eventsVersion = state.eventsVersion;
    const items = state.events.slice(0, 40).map((e) => el('li', { class: 'event-item', dataset: { kind: e.kind || '' } },
      el('span', { class: 'ev-time' }, timeOfDay(typeof e.time === 'number' ? e.time : e.received_ms / 1000)),
      el('span', { class: `ev-kind kind-${e.kind}` }, e.kind),
      el('span', { class: 'ev-phase' }, e.phase || ''),
      el('span', { class: 'ev-track' }, e.track_id !== undefined && e.track_id >= 0 ? `#${e.track_id}` : ''),
      el('span', { class: 'ev-place' }, eventPlace(e))));
    if (!items.length) items.push(el('li', { class: 'muted' }, 'no events yet'));
    setChildren(eventsList, items);
  }

  let facesKey = '';
  function updateFaces() {
    const faces = liveOf(id).latestMessage?.faces;
    const key = JSON.stringify(faces?.map((f) => [f.track_id, f.label, Math.round((f.score ?? 0) * 100)]) ?? null);
    if (key === facesKey) return;
    facesKey = key;
    if (!Array.isArray(faces)) { setChildren(facesBox, 'not in liveness mode'); facesBox.className = 'faces-list muted'; return; }
    facesBox.className = 'faces-list';
    if (!faces.length) { setChildren(facesBox, el('span', { class: 'muted' }, 'no faces in view')); return; }
    setChildren(facesBox, faces.map((f) => el('div', { class: `face face-${f.label || 'unknown'}` },
      el('b', {}, f.label || 'unknown'), ` ${num(f.score, 2)}`,
      f.track_id !== undefined ? el('span', { class: 'muted' }, ` #${f.track_id}`) : null,
      f.cues ? el('div', { class: 'cues' }, Object.entries(f.cues).map(([k, v]) => `${k} ${typeof v === 'number' ? num(v, 2) : v}`).join(' · ')) : null)));
  }

  function updateTimings() {
    fitChart(timingsCanvas, 190);
    timingsChart(timingsCanvas, liveOf(id).timings, performance.timeOrigin + performance.now(), 60);
  }

  const offFrame = onFrame((fid) => {
    if (fid !== id) return;
    target.update();
    const s = liveOf(id).message?.size;
    if (s) sizer.apply();
  });
  const offCams = onCameras((_, changed) => {
    if (changed !== null && changed !== id) return;
    updateStatus();
    settings.update();
    shapes.update();
    target.cameraChanged();
  });
  const ticker = setInterval(() => {
    updateStatus();
    updateEvents();
    updateFaces();
    updateTimings();
  }, 250);
  updateStatus();
  updateEvents();
  updateFaces();
  updateTimings();

  return () => {
    clearInterval(ticker);
    offFrame();
    offCams();
    unview();
    sizer.stop();
    settings.destroy();
    shapes.destroy();
    target.destroy();
    window.removeEventListener('mouseup', onUp);
    window.removeEventListener('mousemove', onMoveWin);
    window.removeEventListener('keydown', onKey);
    if (tool && tool.cancel) tool.cancel();
  };
}

/** A camera id the server does not have: say so (and stream nothing for it). */
function mountMissing(root, id) {
  configure({ cameras: [], fps: 1, height: 120, mask: false });
  const known = hooks.cameras.map((c) => c.id);
  setChildren(root,
    el('div', { class: 'page-head' }, el('a', { href: '#/', class: 'back', title: 'all cameras' }, '←'),
      el('h1', {}, id), el('span', { id: 'camera-status', class: 'badge status-offline' }, 'unknown')),
    el('section', { class: 'panel' },
      el('p', {}, `There is no camera "${id}".`),
      el('p', { class: 'muted' }, known.length ? ['Cameras: ', known.map((k, i) => [i ? ', ' : '', el('a', { href: `#/camera/${encodeURIComponent(k)}` }, k)])] : 'The server has no cameras.')));
  return () => {};
}
