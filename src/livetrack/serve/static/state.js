// The page's shared state: cameras, per-camera live data, layers, and the test hooks.

const LAYER_KEYS = ['frame', 'motion', 'detections', 'tracks', 'trails', 'zones', 'lines', 'speed', 'faces'];
const LAYER_DEFAULTS = {
  frame: true, motion: false, detections: true, tracks: true, trails: true,
  zones: true, lines: true, speed: true, faces: true,
};

function loadLayers() {
  const layers = { ...LAYER_DEFAULTS };
  try {
    const saved = JSON.parse(localStorage.getItem('livetrack.layers') || '{}');
    for (const k of LAYER_KEYS) if (typeof saved[k] === 'boolean') layers[k] = saved[k];
  } catch { /* private mode or bad JSON: defaults */ }
  return layers;
}

export const layerKeys = LAYER_KEYS;

/** Everything the pages share; also exposed as window.livetrack. */
export const hooks = {
  ready: false,
  cameras: [],
  last: {},
  latencies: [],
  frames_painted: 0,
  layers: loadLayers(),
  connected: false,
  // filled in by app.js: toCanvas(camera, x, y), toFrame(camera, cx, cy)
};
window.livetrack = hooks;

export function saveLayers() {
  try { localStorage.setItem('livetrack.layers', JSON.stringify(hooks.layers)); } catch { /* ignore */ }
}

/** Per camera: the newest frame message, decoded images, history for charts and events. */
const live = new Map();

export function liveOf(id) {
  let s = live.get(id);
  if (!s) {
    s = {
      id,
      message: null, // newest painted frame message
      bitmap: null, // its decoded JPEG
      mask: null, // newest decoded motion mask
      maskSeq: -1,
      timings: [], // [{t, timings}] over the last ~60 s
      events: [], // newest first, at most 100
      status: null, // {status, error} from status messages
    };
    live.set(id, s);
  }
  return s;
}

export function allLive() {
  return live;
}

// --- cameras ---------------------------------------------------------------------------------

const cameraListeners = new Set();

/** Call fn(cameras, changedId|null) whenever the camera list or one camera changes. */
export function onCameras(fn) {
  cameraListeners.add(fn);
  return () => cameraListeners.delete(fn);
}

function emitCameras(changed) {
  for (const fn of [...cameraListeners]) {
    try { fn(hooks.cameras, changed); } catch (err) { console.error(err); }
  }
}

function noteStatus(cam) {
  if (cam && cam.id !== undefined && typeof cam.status === 'string') {
    liveOf(cam.id).status = { status: cam.status, error: cam.error ?? null };
  }
}

export function setCameras(list) {
  hooks.cameras = Array.isArray(list) ? list.filter((c) => c && c.id !== undefined) : [];
  for (const cam of hooks.cameras) noteStatus(cam);
  hooks.ready = true;
  emitCameras(null);
}

export function cameraById(id) {
  return hooks.cameras.find((c) => c.id === id) || null;
}

/** Replace (or add) one CAMERA object. */
export function updateCamera(cam) {
  if (!cam || cam.id === undefined) return;
  noteStatus(cam);
  const i = hooks.cameras.findIndex((c) => c.id === cam.id);
  const list = [...hooks.cameras];
  if (i >= 0) list[i] = { ...list[i], ...cam };
  else list.push(cam);
  hooks.cameras = list;
  emitCameras(cam.id);
}

/** Change a few fields of one camera (status, paused, error). */
export function patchCamera(id, fields) {
  const cam = cameraById(id);
  if (!cam) return;
  updateCamera({ ...cam, ...fields, id });
}

// --- frames ----------------------------------------------------------------------------------

const frameListeners = new Set();

/** fn(cameraId, state) after each new decoded frame (before it is painted by views). */
export function onFrame(fn) {
  frameListeners.add(fn);
  return () => frameListeners.delete(fn);
}

export function emitFrame(id, state) {
  for (const fn of [...frameListeners]) {
    try { fn(id, state); } catch (err) { console.error(err); }
  }
}

const connListeners = new Set();
export function onConnection(fn) {
  connListeners.add(fn);
  return () => connListeners.delete(fn);
}
export function setConnected(value, text) {
  hooks.connected = value;
  for (const fn of [...connListeners]) {
    try { fn(value, text); } catch (err) { console.error(err); }
  }
}
