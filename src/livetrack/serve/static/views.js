// Canvases showing a camera: painted on every decoded frame and on demand (layer toggles,
// drawing, resize). Painting a new frame updates the test hooks (last, latencies, ...).

import { fit, frameSize, render } from './draw.js';
import { allLive, cameraById, hooks, liveOf, onCameras, onFrame } from './state.js';
import { nowMs } from './util.js';

const views = new Set();
const LATENCIES_KEPT = 500;

/** The camera's status word and error: paused / offline / live / ... */
export function cameraStatus(id) {
  const cam = cameraById(id);
  const s = allLive().get(id)?.status;
  const status = s?.status ?? cam?.status ?? 'unknown';
  const error = s ? s.error : cam?.error;
  if (status === 'offline') return { status: 'offline', error: error || null };
  if (cam?.paused || status === 'paused') return { status: 'paused', error: null };
  return { status, error: error || null };
}

/**
 * Register a canvas for a camera. view = {camera, canvas, kind: 'live'|'tile', extra?(ctx, toC)}.
 * Returns an unregister function.
 */
export function addView(view) {
  views.add(view);
  paint(view);
  return () => views.delete(view);
}

function paint(view) {
  if (!view.canvas.isConnected || view.canvas.width === 0) return false;
  const cam = cameraById(view.camera);
  const state = liveOf(view.camera);
  const { status, error } = cameraStatus(view.camera);
  view.geometry = render(view.canvas, cam, state, hooks.layers, {
    status, error, paused: status === 'paused', compact: view.kind === 'tile', extra: view.extra,
  });
  return true;
}

/** Repaint every view (of one camera, or all) without counting a new frame. */
export function redraw(camera) {
  for (const v of views) if (camera === undefined || v.camera === camera) paint(v);
}

let pendingRedraw = false;
/** redraw() on the next animation frame (coalesced). */
export function scheduleRedraw() {
  if (pendingRedraw) return;
  pendingRedraw = true;
  requestAnimationFrame(() => { pendingRedraw = false; redraw(); });
}

onFrame((id, state) => {
  let painted = false;
  for (const v of views) if (v.camera === id && paint(v)) painted = true;
  if (!painted) return;
  const painted_ms = nowMs();
  const m = state.message;
  hooks.last[id] = {
    seq: m.seq, frame: m.frame, capture_ms: m.capture_ms, painted_ms, size: m.size, message: m,
  };
  if (typeof m.capture_ms === 'number') {
    hooks.latencies.push(painted_ms - m.capture_ms);
    if (hooks.latencies.length > LATENCIES_KEPT) hooks.latencies.splice(0, hooks.latencies.length - LATENCIES_KEPT);
  }
  hooks.frames_painted += 1;
});

onCameras(() => scheduleRedraw());

/** The view a coordinate conversion for this camera uses: the big one if shown, else a tile. */
function viewOf(camera) {
  let best = null;
  for (const v of views) {
    if (v.camera !== camera || !v.canvas.isConnected) continue;
    if (!best || (v.kind === 'live' && best.kind !== 'live')) best = v;
  }
  return best;
}

function geometryOf(camera) {
  const v = viewOf(camera);
  if (!v) return null;
  return fit(v.canvas.width, v.canvas.height, frameSize(cameraById(camera), liveOf(camera)));
}

/** Frame pixels -> canvas CSS pixels (relative to the canvas's top-left). */
export function toCanvas(camera, x, y) {
  const g = geometryOf(camera);
  if (!g) return null;
  return [g.ox + x * g.scale, g.oy + y * g.scale];
}

/** Canvas CSS pixels -> frame pixels. */
export function toFrame(camera, cx, cy) {
  const g = geometryOf(camera);
  if (!g) return null;
  return [(cx - g.ox) / g.scale, (cy - g.oy) / g.scale];
}

hooks.toCanvas = toCanvas;
hooks.toFrame = toFrame;

/**
 * Keep a canvas's pixel size equal to its CSS size: width from its box, height from the
 * frame's aspect (capped by maxHeight()). Calls onResize after a change.
 */
export function autoSize(canvas, aspect, maxHeight, onResize) {
  const box = canvas.parentElement;
  const apply = () => {
    const w = Math.max(1, Math.floor(box.clientWidth));
    const a = aspect();
    let h = Math.round(w * a);
    const cap = maxHeight ? Math.floor(maxHeight()) : Infinity;
    if (h > cap) h = Math.max(1, cap);
    if (canvas.width !== w || canvas.height !== h) {
      canvas.style.width = `${w}px`;
      canvas.style.height = `${h}px`;
      canvas.width = w;
      canvas.height = h;
      if (onResize) onResize(w, h);
    }
  };
  const ro = new ResizeObserver(() => apply());
  ro.observe(box);
  const onWin = () => apply();
  window.addEventListener('resize', onWin);
  apply();
  return { apply, stop: () => { ro.disconnect(); window.removeEventListener('resize', onWin); } };
}
