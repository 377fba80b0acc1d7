// Entry point: load the camera list, open the WebSocket, route #/, #/camera/ID, #/events.

import { get } from './api.js';
import { mountCamera } from './camera.js';
import { mountEvents } from './events.js';
import { mountGrid } from './grid.js';
import { start as startLive } from './live.js';
import { hooks, onConnection, setCameras } from './state.js';
import { el, setChildren } from './util.js';
import './views.js';

const main = document.getElementById('main');
const conn = document.getElementById('connection');
let unmount = null;
let currentKey = null;

function parseRoute() {
  const h = location.hash.replace(/^#/, '') || '/';
  const m = h.match(/^\/camera\/(.+?)\/?$/);
  if (m) {
    let id = m[1];
    try { id = decodeURIComponent(id); } catch { /* keep as is */ }
    return { name: 'camera', id, key: `camera:${id}` };
  }
  if (/^\/events\/?$/.test(h)) return { name: 'events', key: 'events' };
  return { name: 'grid', key: 'grid' };
}

function route() {
  const r = parseRoute();
  if (r.key === currentKey) return;
  currentKey = r.key;
  if (unmount) { try { unmount(); } catch (err) { console.error(err); } unmount = null; }
  main.replaceChildren();
  main.dataset.route = r.name;
  for (const a of document.querySelectorAll('.nav a')) {
    a.classList.toggle('active', a.dataset.route === (r.name === 'camera' ? 'grid' : r.name));
  }
  document.title = r.name === 'camera' ? `${r.id} · livetrack` : r.name === 'events' ? 'events · livetrack' : 'livetrack';
  if (r.name === 'camera') unmount = mountCamera(main, r.id);
  else if (r.name === 'events') unmount = mountEvents(main);
  else unmount = mountGrid(main);
  window.scrollTo(0, 0);
}

onConnection((up, text) => {
  conn.textContent = up ? 'live' : (text || 'disconnected');
  conn.className = `conn ${up ? 'conn-on' : 'conn-off'}`;
  document.body.classList.toggle('disconnected', !up);
});

async function boot() {
  let loaded = false;
  for (let attempt = 0; !loaded; attempt += 1) {
    try {
      const data = await get('/api/cameras');
      setCameras(Array.isArray(data?.cameras) ? data.cameras : Array.isArray(data) ? data : []);
      loaded = true;
    } catch (err) {
      if (attempt === 0) {
        setChildren(main, el('div', { class: 'panel' }, el('h2', {}, 'Cannot load the cameras'),
          el('p', { class: 'error-line shown' }, err.message),
          el('p', { class: 'muted' }, err.status === 401 || err.status === 403
            ? 'This server needs a token: open the URL it printed (…/?token=…).' : 'Retrying…')));
      }
      conn.textContent = 'disconnected';
      await new Promise((r) => setTimeout(r, Math.min(5000, 500 * 2 ** attempt)));
    }
  }
  window.addEventListener('hashchange', route);
  route();
  startLive();
}

hooks.version = 1;
boot();
