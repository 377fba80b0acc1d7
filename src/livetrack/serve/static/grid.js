// #/ : every camera as a live tile with its status, fps and object count.

import { configure } from './live.js';
import { hooks, liveOf, onCameras, onFrame } from './state.js';
import { el, nodeText, num, setChildren } from './util.js';
import { addView, autoSize, cameraStatus, redraw } from './views.js';

const TILE_HEIGHT = 240;
const TILE_FPS = 5;

export function mountGrid(root) {
  const grid = el('div', { class: 'grid', id: 'camera-grid' });
  const count = el('span', { class: 'muted' });
  setChildren(root,
    el('div', { class: 'page-head' }, el('h1', {}, 'Cameras'), count),
    grid);

  let tiles = new Map(); // id -> {node, canvas, info, unview, sizer}

  function tileInfo(id) {
    const { status, error } = cameraStatus(id);
    const cam = hooks.cameras.find((c) => c.id === id) || {};
    const m = liveOf(id).latestMessage;
    const fps = m?.fps ?? cam.fps;
    const objects = m && Array.isArray(m.tracks) ? m.tracks.length : cam.objects;
    return { status, error, fps, objects, cam };
  }

  function updateInfo(id) {
    const t = tiles.get(id);
    if (!t) return;
    const { status, error, fps, objects, cam } = tileInfo(id);
    t.badge.textContent = status;
    t.badge.className = `badge status-${status}`;
    t.fps.textContent = status === 'live' ? `${num(fps, 1)} fps` : '';
    t.objects.textContent = status !== 'offline' && objects !== undefined && objects !== null ? `${objects} object${objects === 1 ? '' : 's'}` : '';
    const where = cam.node?.ip ? ` · node ${nodeText(cam.node)}` : '';
    t.foot.textContent = status === 'offline' && error ? error : `${cam.mode || ''}${cam.source ? ` · ${cam.source}` : ''}${where}`;
    t.foot.title = t.foot.textContent;
    t.node.classList.toggle('offline', status === 'offline');
  }

  function build() {
    const ids = hooks.cameras.map((c) => c.id);
    count.textContent = `${ids.length} camera${ids.length === 1 ? '' : 's'}`;
    const same = ids.length === tiles.size && ids.every((id) => tiles.has(id));
    if (!same) {
      for (const t of tiles.values()) { t.unview(); t.sizer.stop(); }
      tiles = new Map();
      grid.replaceChildren();
      if (!ids.length) grid.append(el('p', { class: 'muted' }, 'No cameras.'));
      for (const cam of hooks.cameras) {
        const id = cam.id;
        const canvas = el('canvas', { class: 'cam-tile', dataset: { camera: id } });
        const badge = el('span', { class: 'badge' });
        const fps = el('span', { class: 'stat' });
        const objects = el('span', { class: 'stat' });
        const foot = el('div', { class: 'tile-foot' });
        const node = el('a', { class: 'tile', href: `#/camera/${encodeURIComponent(id)}`, title: `open ${id}` },
          el('div', { class: 'tile-head' }, el('span', { class: 'tile-id' }, id), badge,
            el('span', { class: 'spacer' }), fps, objects),
          el('div', { class: 'tile-canvas' }, canvas),
          foot);
        grid.append(node);
        const aspect = () => {
          const s = liveOf(id).message?.size || cam.size;
          return Array.isArray(s) && s[0] > 0 ? s[1] / s[0] : 0.75;
        };
        const t = { node, canvas, badge, fps, objects, foot, unview: () => {}, sizer: null };
        tiles.set(id, t);
        t.sizer = autoSize(canvas, aspect, null, () => redraw(id));
        t.unview = addView({ camera: id, canvas, kind: 'tile' });
      }
      configure({ cameras: ids, height: TILE_HEIGHT, fps: TILE_FPS, mask: false });
    }
    for (const id of ids) updateInfo(id);
  }

  const offCams = onCameras(() => build());
  let infoPending = new Set();
  let infoTimer = 0;
  const offFrame = onFrame((id) => {
    infoPending.add(id);
    if (!infoTimer) {
      infoTimer = setTimeout(() => {
        infoTimer = 0;
        for (const i of infoPending) updateInfo(i);
        infoPending = new Set();
      }, 250);
    }
    const t = tiles.get(id);
    if (t) t.sizer.apply();
  });
  build();

  return () => {
    offCams();
    offFrame();
    clearTimeout(infoTimer);
    for (const t of tiles.values()) { t.unview(); t.sizer.stop(); }
  };
}
