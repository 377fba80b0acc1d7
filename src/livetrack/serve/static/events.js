// #/events : the event store's timeline with filters and snapshot thumbnails, and a chart
// of counts over time per zone and per line (GET /api/counts).

import { get, query, withToken } from './api.js';
import { PALETTE, barChart, fitChart } from './charts.js';
import { configure } from './live.js';
import { hooks, onCameras } from './state.js';
import { dateTime, el, setChildren } from './util.js';

const KINDS = ['track_started', 'track_lost', 'track_recovered', 'track_ended', 'zone_enter', 'zone_exit',
  'line_cross', 'loitering', 'stationary', 'abandoned', 'removed', 'speeding', 'spoof_detected',
  'liveness_confirmed'];
const PHASES = ['start', 'update', 'end', 'instant'];

function epochOf(input) {
  if (!input.value) return '';
  const t = new Date(input.value).getTime();
  return Number.isFinite(t) ? t / 1000 : '';
}

function snapshotUrl(s) {
  if (!s) return null;
  const url = /^(https?:)?\//.test(s) ? s : `/api/snapshots/${s.split('/').map(encodeURIComponent).join('/')}`;
  return withToken(url);
}

export function mountEvents(root) {
  configure({ cameras: [], fps: 1, height: 120, mask: false }); // no live view here

  const camSel = el('select', { id: 'filter-camera' }, el('option', { value: '' }, 'all cameras'));
  const kindSel = el('select', { id: 'filter-kind' }, el('option', { value: '' }, 'all kinds'),
    KINDS.map((k) => el('option', { value: k }, k)));
  const phaseSel = el('select', { id: 'filter-phase' }, el('option', { value: '' }, 'all phases'),
    PHASES.map((k) => el('option', { value: k }, k)));
  const zoneIn = el('input', { id: 'filter-zone', type: 'text', placeholder: 'zone', autocomplete: 'off' });
  const lineIn = el('input', { id: 'filter-line', type: 'text', placeholder: 'line', autocomplete: 'off' });
  const classIn = el('input', { id: 'filter-class', type: 'number', placeholder: 'class id', min: '0', step: '1' });
  const trackIn = el('input', { id: 'filter-track', type: 'number', placeholder: 'track id', min: '0', step: '1' });
  const sinceIn = el('input', { id: 'filter-since', type: 'datetime-local', step: '1' });
  const untilIn = el('input', { id: 'filter-until', type: 'datetime-local', step: '1' });
  const limitIn = el('input', { id: 'filter-limit', type: 'number', value: '200', min: '1', step: '1', title: 'at most this many rows' });
  const applyBtn = el('button', { id: 'apply-filters', class: 'btn primary' }, 'Apply');
  const resetBtn = el('button', { id: 'reset-filters', class: 'btn' }, 'Reset');
  const bySel = el('select', { id: 'counts-by' },
    el('option', { value: '15min' }, '15 min'), el('option', { value: 'hour' }, 'hour'), el('option', { value: 'day' }, 'day'));
  const tbody = el('tbody');
  const table = el('table', { id: 'events-table', class: 'events-table' },
    el('thead', {}, el('tr', {}, ['time', 'camera', 'kind', 'phase', 'track', 'zone / line / direction', 'class', 'snapshot'].map((h) => el('th', {}, h)))),
    tbody);
  const chart = el('canvas', { id: 'counts-chart', class: 'chart' });
  const status = el('div', { id: 'events-status', class: 'muted small' });
  const error = el('div', { id: 'events-error', class: 'error-line', role: 'alert' });
  const countsNote = el('div', { class: 'muted small' });

  const field = (label, input) => el('label', { class: 'field compact' }, el('span', {}, label), input);
  setChildren(root,
    el('div', { class: 'page-head' }, el('h1', {}, 'Events'), status),
    el('section', { class: 'panel filters' },
      el('div', { class: 'filter-grid' },
        field('Camera', camSel), field('Kind', kindSel), field('Phase', phaseSel), field('Zone', zoneIn),
        field('Line', lineIn), field('Class', classIn), field('Track', trackIn), field('Since', sinceIn),
        field('Until', untilIn), field('Limit', limitIn)),
      el('div', { class: 'buttons' }, applyBtn, resetBtn), error),
    el('section', { class: 'panel' },
      el('div', { class: 'panel-head' }, el('h2', {}, 'Counts over time per zone and line'),
        el('span', { class: 'spacer' }), field('Bucket', bySel)),
      el('div', { class: 'chart-box' }, chart), countsNote),
    el('section', { class: 'panel' }, el('h2', {}, 'Timeline (newest first)'),
      el('div', { class: 'table-wrap' }, table)));

  function fillCameras() {
    const keep = camSel.value;
    camSel.replaceChildren(el('option', { value: '' }, 'all cameras'),
      hooks.cameras.map((c) => el('option', { value: c.id }, c.id)));
    camSel.value = keep;
  }
  fillCameras();
  const offCams = onCameras((_, changed) => { if (changed === null) fillCameras(); });

  const filters = () => ({
    camera: camSel.value, kind: kindSel.value, phase: phaseSel.value, zone: zoneIn.value.trim(),
    line: lineIn.value.trim(), class_id: classIn.value, track_id: trackIn.value,
    since: epochOf(sinceIn), until: epochOf(untilIn),
  });

  let seq = 0;
  let counts = [];
  async function load() {
    const my = ++seq;
    error.textContent = '';
    error.classList.remove('shown');
    status.textContent = 'loading…';
    const f = filters();
    const [ev, ct] = await Promise.allSettled([
      get(query('/api/events', { ...f, limit: limitIn.value || 200, order: 'desc' })),
      get(query('/api/counts', { by: bySel.value, camera: f.camera, kind: f.kind, zone: f.zone, line: f.line,
        since: f.since, until: f.until })),
    ]);
    if (my !== seq) return;
    const problems = [];
    if (ev.status === 'fulfilled') {
      const rows = Array.isArray(ev.value?.events) ? ev.value.events : [];
      renderRows(rows);
      status.textContent = `${rows.length} event${rows.length === 1 ? '' : 's'}`;
    } else { problems.push(`events: ${ev.reason.message}`); status.textContent = ''; }
    if (ct.status === 'fulfilled') {
      counts = Array.isArray(ct.value?.buckets) ? ct.value.buckets : [];
      drawCounts();
    } else problems.push(`counts: ${ct.reason.message}`);
    if (problems.length) { error.textContent = problems.join(' · '); error.classList.add('shown'); }
  }

  function renderRows(rows) {
    if (!rows.length) {
      setChildren(tbody, el('tr', { class: 'empty' }, el('td', { colspan: '8', class: 'muted' }, 'No events match.')));
      return;
    }
    setChildren(tbody, rows.map((e) => {
      const place = [];
      if (e.zone) place.push(el('span', { class: 'tag zone' }, e.zone));
      if (e.line) place.push(el('span', { class: 'tag line' }, e.line));
      if (e.direction) place.push(el('span', { class: 'tag dir' }, `→ ${e.direction}`));
      const snap = snapshotUrl(e.snapshot);
      return el('tr', { class: 'event-row', dataset: { kind: e.kind ?? '', id: e.id ?? '' } },
        el('td', { class: 'nowrap', title: e.time !== undefined ? `${e.time}` : '' }, typeof e.time === 'number' ? dateTime(e.time) : (e.time ?? '')),
        el('td', {}, e.camera ?? ''),
        el('td', {}, el('span', { class: `kind kind-${e.kind}` }, e.kind ?? '')),
        el('td', {}, e.phase ?? ''),
        el('td', {}, e.track_id !== undefined && e.track_id !== null && e.track_id >= 0 ? `#${e.track_id}` : ''),
        el('td', {}, place),
        el('td', {}, e.class_id ?? ''),
        el('td', {}, snap ? el('a', { href: snap, target: '_blank', rel: 'noopener' },
          el('img', { class: 'thumb', src: snap, alt: `snapshot of ${e.kind}`, loading: 'lazy' })) : ''));
    }));
  }

  function drawCounts() {
    fitChart(chart, 260);
    // one series per zone and per line: start and instant rows, summed over kinds, directions, classes
    const series = new Map();
    let width = 900;
    const starts = new Set();
    for (const b of counts) {
      if (b.phase !== 'start' && b.phase !== 'instant') continue;
      width = b.width || width;
      starts.add(b.start);
      const keys = [];
      if (b.zone) keys.push(`zone ${b.zone}`);
      if (b.line) keys.push(`line ${b.line}`);
      for (const k of keys) {
        if (!series.has(k)) series.set(k, new Map());
        const m = series.get(k);
        m.set(b.start, (m.get(b.start) || 0) + (Number(b.count) || 0));
      }
    }
    const xs = [...starts].sort((a, b) => a - b);
    // every bucket between the first and the last, zero where nothing happened
    const grid = [];
    if (xs.length) for (let t = xs[0]; t <= xs[xs.length - 1] + 1e-6 && grid.length < 2000; t += width) grid.push(t);
    const names = [...series.keys()].sort((a, b) => (a.startsWith('zone') === b.startsWith('zone') ? a.localeCompare(b) : a.startsWith('zone') ? -1 : 1));
    const multiDay = xs.length && new Date(xs[0] * 1000).toDateString() !== new Date(xs[xs.length - 1] * 1000).toDateString();
    const label = (t) => {
      const d = new Date(t * 1000);
      const hm = d.toLocaleTimeString([], { hour: '2-digit', minute: '2-digit', hour12: false });
      const day = `${d.getMonth() + 1}/${d.getDate()}`;
      return width >= 86400 ? day : multiDay ? `${day} ${hm}` : hm;
    };
    barChart(chart, {
      categories: grid.map(label),
      series: names.map((name, i) => ({
        name, colour: PALETTE[i % PALETTE.length], values: grid.map((t) => series.get(name).get(t) || 0),
      })),
      yUnit: 'count', empty: 'no zone or line events in this range',
    });
    countsNote.textContent = names.length
      ? `${names.length} series · buckets of ${bySel.options[bySel.selectedIndex].text} · occurrences = start and instant events, summed over kinds`
      : '';
  }

  applyBtn.addEventListener('click', () => load());
  resetBtn.addEventListener('click', () => {
    for (const i of [zoneIn, lineIn, classIn, trackIn, sinceIn, untilIn]) i.value = '';
    camSel.value = ''; kindSel.value = ''; phaseSel.value = ''; limitIn.value = '200';
    load();
  });
  bySel.addEventListener('change', () => load());
  for (const i of [zoneIn, lineIn, classIn, trackIn, limitIn]) i.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') load(); });
  const onResize = () => drawCounts();
  window.addEventListener('resize', onResize);
  load();

  return () => {
    offCams();
    window.removeEventListener('resize', onResize);
    seq += 1;
  };
}
