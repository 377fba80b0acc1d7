// The Methods panel: background model and tracker with their parameters, the working
// resolution; Apply (PATCH), Save to the deployment file (POST .../save).

import { get, patch, post, seg } from './api.js';
import { methods, paramText, parseParam } from './methods.js';
import { cameraById, updateCamera } from './state.js';
import { el, setChildren } from './util.js';

const FLAGS = ['shadows', 'illumination', 'scene_cut'];

function detectSizeText(v) {
  if (v === undefined || v === null || v === '') return '';
  if (Array.isArray(v)) return `${v[0]}x${v[1]}`;
  return String(v);
}

/** "180" -> 180, "320x240" -> "320x240", "" -> null; anything else is sent as typed (the server says why it is wrong). */
export function parseDetectSize(text) {
  const t = String(text).trim();
  if (!t) return null;
  if (/^\d+$/.test(t)) return Number(t);
  const m = t.match(/^(\d+)\s*[x×X*,]\s*(\d+)$/);
  if (m) return `${m[1]}x${m[2]}`;
  return t;
}

export function mountSettings(box, id) {
  const methodSel = el('select', { id: 'detector-method' });
  const methodParams = el('div', { id: 'detector-params', class: 'params' });
  const flagsBox = el('div', { class: 'flags' });
  const trackerSel = el('select', { id: 'tracker-name' });
  const trackerParams = el('div', { id: 'tracker-params', class: 'params' });
  const sizeInput = el('input', { id: 'detect-size', type: 'text', placeholder: 'full size (e.g. 180 or 320x240)', autocomplete: 'off' });
  const applyBtn = el('button', { id: 'apply-settings', class: 'btn primary' }, 'Apply');
  const saveBtn = el('button', { id: 'save-settings', class: 'btn' }, 'Save to deployment file');
  const error = el('div', { id: 'settings-error', class: 'error-line', role: 'alert' });
  const status = el('div', { id: 'settings-status', class: 'status-line' });
  const current = el('div', { class: 'current muted' });
  const flagBoxes = {};
  for (const f of FLAGS) {
    flagBoxes[f] = el('input', { type: 'checkbox', id: `detector-${f.replace('_', '-')}` });
    flagsBox.append(el('label', { class: 'check' }, flagBoxes[f], f.replace('_', ' ')));
  }

  setChildren(box,
    el('label', { class: 'field' }, el('span', {}, 'Background model'), methodSel),
    methodParams,
    flagsBox,
    el('label', { class: 'field' }, el('span', {}, 'Tracker'), trackerSel),
    trackerParams,
    el('label', { class: 'field' }, el('span', { title: 'detect on a downscaled copy: a height or WxH; empty for full size' }, 'Working resolution'), sizeInput),
    el('div', { class: 'buttons' }, applyBtn, saveBtn),
    error, status, current);

  let catalog = { models: [], trackers: [], single: [] };
  const dirty = { method: false, tracker: false, size: false, flags: false };
  let shownMethod = null;
  let shownTracker = null;

  const settingsOf = () => cameraById(id)?.settings || {};

  function fillSelect(sel, entries, currentName) {
    const names = entries.map((e) => e.name);
    if (currentName && !names.includes(currentName)) names.unshift(currentName);
    const keep = sel.value;
    sel.replaceChildren(...names.map((n) => {
      const entry = entries.find((e) => e.name === n);
      return el('option', { value: n, title: entry?.summary || '' }, entry?.default ? `${n} (default)` : n);
    }));
    if (keep && names.includes(keep)) sel.value = keep;
  }

  function renderParams(container, entry, currentParams, prefix) {
    const params = entry?.parameters || [];
    if (!params.length) { setChildren(container, el('div', { class: 'muted small' }, entry ? 'no parameters' : '')); return; }
    setChildren(container, params.map((p) => {
      const input = el('input', {
        type: 'text', id: `${prefix}-param-${p.name}`, class: 'param-input', autocomplete: 'off',
        placeholder: paramText(p.default), title: p.doc || p.name, dataset: { param: p.name },
      });
      const now = currentParams && p.name in currentParams ? currentParams[p.name] : undefined;
      const nowText = now !== undefined && paramText(now) !== paramText(p.default) ? `now ${paramText(now)}` : '';
      return el('label', { class: 'param', title: p.doc || '' },
        el('span', { class: 'param-name' }, p.name),
        input,
        el('span', { class: 'param-now' }, nowText));
    }));
  }

  function filled(container, entry) {
    const out = {};
    for (const input of container.querySelectorAll('input[data-param]')) {
      if (input.value.trim() === '') continue;
      const p = (entry?.parameters || []).find((q) => q.name === input.dataset.param);
      out[input.dataset.param] = parseParam(input.value, p);
    }
    return out;
  }

  function sync(force = false) {
    const s = settingsOf();
    const det = s.detector || {};
    const trk = s.tracker || {};
    fillSelect(methodSel, catalog.models, det.method);
    fillSelect(trackerSel, catalog.trackers, trk.name);
    if (!dirty.method || force) methodSel.value = det.method ?? methodSel.value;
    if (!dirty.tracker || force) trackerSel.value = trk.name ?? trackerSel.value;
    const mEntry = catalog.models.find((e) => e.name === methodSel.value);
    const tEntry = catalog.trackers.find((e) => e.name === trackerSel.value);
    if (force || shownMethod !== methodSel.value) {
      renderParams(methodParams, mEntry, methodSel.value === det.method ? det.params : null, 'detector');
      shownMethod = methodSel.value;
    } else refreshNow(methodParams, methodSel.value === det.method ? det.params : null, mEntry);
    if (force || shownTracker !== trackerSel.value) {
      renderParams(trackerParams, tEntry, trackerSel.value === trk.name ? trk.params : null, 'tracker');
      shownTracker = trackerSel.value;
    } else refreshNow(trackerParams, trackerSel.value === trk.name ? trk.params : null, tEntry);
    if (!dirty.size || force) sizeInput.value = detectSizeText(s.detect_size);
    if (!dirty.flags || force) for (const f of FLAGS) flagBoxes[f].checked = !!det[f];
    for (const f of FLAGS) flagBoxes[f].parentElement.hidden = !(f in det);
    const pj = (p) => (p && Object.keys(p).length ? ` ${JSON.stringify(p)}` : '');
    current.textContent = s.detector
      ? `running: ${det.method ?? '?'}${pj(det.params)} · ${trk.name ?? 'no tracker'}${pj(trk.params)} · ${s.detect_size ? `detect at ${detectSizeText(s.detect_size)}` : 'detect at full size'}`
      : '';
  }

  function refreshNow(container, currentParams, entry) {
    for (const label of container.querySelectorAll('label.param')) {
      const input = label.querySelector('input[data-param]');
      const p = (entry?.parameters || []).find((q) => q.name === input.dataset.param);
      const now = currentParams && input.dataset.param in currentParams ? currentParams[input.dataset.param] : undefined;
      label.querySelector('.param-now').textContent = now !== undefined && paramText(now) !== paramText(p?.default) ? `now ${paramText(now)}` : '';
    }
  }

  methodSel.addEventListener('change', () => { dirty.method = true; sync(); });
  trackerSel.addEventListener('change', () => { dirty.tracker = true; sync(); });
  sizeInput.addEventListener('input', () => { dirty.size = true; });
  for (const f of FLAGS) flagBoxes[f].addEventListener('change', () => { dirty.flags = true; });

  function body() {
    const s = settingsOf();
    const det = s.detector || {};
    const trk = s.tracker || {};
    const out = {};
    const d = {};
    const mEntry = catalog.models.find((e) => e.name === methodSel.value);
    const dp = filled(methodParams, mEntry);
    if (methodSel.value && methodSel.value !== det.method) d.method = methodSel.value;
    // PATCH replaces the params: on the running method keep the ones not typed here
    if (Object.keys(dp).length) {
      d.method = methodSel.value;
      d.params = methodSel.value === det.method ? { ...(det.params || {}), ...dp } : dp;
    }
    for (const f of FLAGS) {
      if (!flagBoxes[f].parentElement.hidden && flagBoxes[f].checked !== !!det[f]) d[f] = flagBoxes[f].checked;
    }
    if (Object.keys(d).length) { if (methodSel.value) d.method = methodSel.value; out.detector = d; }
    const t = {};
    const tEntry = catalog.trackers.find((e) => e.name === trackerSel.value);
    const tp = filled(trackerParams, tEntry);
    if (trackerSel.value && trackerSel.value !== trk.name) t.name = trackerSel.value;
    if (Object.keys(tp).length) {
      t.name = trackerSel.value;
      t.params = trackerSel.value === trk.name ? { ...(trk.params || {}), ...tp } : tp;
    }
    if (Object.keys(t).length) out.tracker = t;
    const size = parseDetectSize(sizeInput.value);
    if (detectSizeText(size) !== detectSizeText(s.detect_size)) out.detect_size = size;
    return out;
  }

  function say(text, isError) {
    error.textContent = isError ? text : '';
    error.classList.toggle('shown', !!isError);
    status.textContent = isError ? '' : text;
  }

  applyBtn.addEventListener('click', async () => {
    const b = body();
    if (!Object.keys(b).length) { say('nothing to change', false); return; }
    applyBtn.disabled = true;
    say('applying…', false);
    try {
      const res = await patch(`/api/cameras/${seg(id)}`, b);
      if (res && typeof res === 'object' && res.id === id) updateCamera(res);
      else updateCamera(await get(`/api/cameras/${seg(id)}`));
      dirty.method = dirty.tracker = dirty.size = dirty.flags = false;
      sync(true);
      say(`applied ${Object.keys(b).join(', ')}`, false);
    } catch (err) {
      say(err.detail || err.message, true);
    } finally {
      applyBtn.disabled = false;
    }
  });

  saveBtn.addEventListener('click', async () => {
    saveBtn.disabled = true;
    say('saving…', false);
    try {
      const res = await post(`/api/cameras/${seg(id)}/save`);
      say(`saved to ${res?.path ?? res?.saved_to ?? 'the deployment file'}`, false);
    } catch (err) {
      say(err.detail || err.message, true);
    } finally {
      saveBtn.disabled = false;
    }
  });

  let alive = true;
  methods().then((m) => { if (alive) { catalog = m; sync(true); } })
    .catch((err) => { if (alive) say(`methods: ${err.message}`, true); });
  sync(true);

  return {
    update: () => sync(false),
    methods: () => catalog,
    destroy: () => { alive = false; },
  };
}
