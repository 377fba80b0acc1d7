// Drawing one camera view on a canvas: the letterboxed frame, then every overlay layer from
// the frame message's JSON (never server-drawn). Frame coordinates are full-resolution pixels.

import { idColour, num } from './util.js';

const DETECTION_COLOUR = 'rgba(235, 240, 250, 0.8)';
const ZONE_COLOUR = [64, 200, 255];
const LINE_COLOUR = '#ff9f0a';
const MASK_TINT = '#ff2bd6';
const FACE_COLOURS = { real: '#30d158', fake: '#ff453a', unknown: '#ffd60a' };
const TARGET_COLOUR = '#ffffff';

/** The frame size (full resolution) a view of this camera is drawn for. */
export function frameSize(cam, state) {
  const s = state?.message?.size || cam?.size;
  if (Array.isArray(s) && s[0] > 0 && s[1] > 0) return [Number(s[0]), Number(s[1])];
  if (state?.bitmap) return [state.bitmap.width, state.bitmap.height];
  return [640, 480];
}

/** Letterbox of a frame of `size` in a canvas of cw x ch: scale and offset. */
export function fit(cw, ch, size) {
  const [w, h] = size;
  const scale = Math.min(cw / w, ch / h) || 1;
  const dw = w * scale;
  const dh = h * scale;
  return { scale, ox: (cw - dw) / 2, oy: (ch - dh) / 2, dw, dh };
}

function fontPx(canvas) {
  return Math.max(10, Math.min(14, Math.round(canvas.height / 36)));
}

/** A polygon's points in frame pixels (zones may be given in 0-1 fractions). */
function framePoints(points, units, size) {
  if (!Array.isArray(points)) return [];
  if (units === 'fractions') return points.map(([x, y]) => [x * size[0], y * size[1]]);
  return points.map((p) => [Number(p[0]), Number(p[1])]);
}

function labelTag(ctx, text, x, y, bg, fg, font) {
  ctx.font = `600 ${font}px system-ui, -apple-system, "Segoe UI", sans-serif`;
  const w = ctx.measureText(text).width + 8;
  const h = font + 5;
  const tx = Math.max(0, Math.min(x, ctx.canvas.width - w));
  const ty = Math.max(0, Math.min(y - h, ctx.canvas.height - h));
  ctx.fillStyle = bg;
  ctx.fillRect(tx, ty, w, h);
  ctx.fillStyle = fg;
  ctx.textBaseline = 'middle';
  ctx.fillText(text, tx + 4, ty + h / 2 + 0.5);
}

function outlinedText(ctx, text, x, y, colour, font, align = 'left') {
  ctx.font = `600 ${font}px system-ui, -apple-system, "Segoe UI", sans-serif`;
  ctx.textAlign = align;
  ctx.textBaseline = 'top';
  ctx.lineJoin = 'round';
  ctx.lineWidth = 3;
  ctx.strokeStyle = 'rgba(0,0,0,0.75)';
  ctx.strokeText(text, x, y);
  ctx.fillStyle = colour;
  ctx.fillText(text, x, y);
  ctx.textAlign = 'left';
}

let tintCanvas = null;
function drawMask(ctx, mask, g) {
  if (!tintCanvas) tintCanvas = document.createElement('canvas');
  if (tintCanvas.width !== mask.width || tintCanvas.height !== mask.height) {
    tintCanvas.width = mask.width;
    tintCanvas.height = mask.height;
  }
  const t = tintCanvas.getContext('2d');
  t.globalCompositeOperation = 'source-over';
  t.fillStyle = MASK_TINT;
  t.fillRect(0, 0, mask.width, mask.height);
  t.globalCompositeOperation = 'multiply'; // white -> tint, black -> black
  t.drawImage(mask, 0, 0);
  t.globalCompositeOperation = 'source-over';
  ctx.save();
  ctx.globalCompositeOperation = 'screen'; // black adds nothing
  ctx.globalAlpha = 0.75;
  ctx.drawImage(tintCanvas, g.ox, g.oy, g.dw, g.dh);
  ctx.restore();
}

/**
 * Paint a view.
 * @param {HTMLCanvasElement} canvas
 * @param {object} cam CAMERA object (zones, lines, calibration) or null
 * @param {object} state live state of the camera (message, bitmap, mask, status)
 * @param {object} layers which layers are on
 * @param {object} opts {status, error, extra(ctx, toCanvas), compact}
 */
export function render(canvas, cam, state, layers, opts = {}) {
  const ctx = canvas.getContext('2d');
  const cw = canvas.width;
  const ch = canvas.height;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.globalAlpha = 1;
  ctx.globalCompositeOperation = 'source-over';
  ctx.setLineDash([]);
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, cw, ch);

  const size = frameSize(cam, state);
  const g = fit(cw, ch, size);
  const X = (x) => g.ox + x * g.scale;
  const Y = (y) => g.oy + y * g.scale;
  const toC = (x, y) => [X(x), Y(y)];
  const font = fontPx(canvas);
  const msg = state?.message || null;

  if (opts.status === 'offline') {
    drawOffline(ctx, cw, ch, opts.error, font, state?.bitmap && layers.frame ? state.bitmap : null, g);
    if (opts.extra) opts.extra(ctx, toC, g);
    return g;
  }

  if (layers.frame && state?.bitmap) {
    ctx.imageSmoothingEnabled = true;
    ctx.imageSmoothingQuality = 'medium';
    ctx.drawImage(state.bitmap, g.ox, g.oy, g.dw, g.dh);
  }
  if (layers.motion && state?.mask) drawMask(ctx, state.mask, g);
  if (layers.zones && cam) drawZones(ctx, cam, msg, size, X, Y, font);
  if (layers.lines && cam) drawLines(ctx, cam, msg, size, X, Y, font);
  if (msg) {
    if (layers.detections) drawDetections(ctx, msg.detections, X, Y);
    if (layers.trails) drawTrails(ctx, msg.tracks, X, Y);
    if (layers.tracks) {
      drawTracks(ctx, msg.tracks, X, Y, font);
      drawTarget(ctx, msg.target, X, Y, font);
    }
    if (layers.speed) drawSpeeds(ctx, msg.tracks, X, Y, font);
    if (layers.faces) drawFaces(ctx, msg.faces, X, Y, font, !opts.compact);
  }
  if (opts.extra) opts.extra(ctx, toC, g);
  return g;
}

function drawOffline(ctx, cw, ch, error, font, bitmap, g) {
  if (bitmap) {
    ctx.globalAlpha = 0.25;
    ctx.drawImage(bitmap, g.ox, g.oy, g.dw, g.dh);
    ctx.globalAlpha = 1;
    ctx.fillStyle = 'rgba(60,63,70,0.7)';
  } else {
    ctx.fillStyle = '#3a3d44';
  }
  ctx.fillRect(0, 0, cw, ch);
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillStyle = '#d0d3da';
  ctx.font = `700 ${Math.round(font * 1.8)}px system-ui, sans-serif`;
  ctx.fillText('offline', cw / 2, ch / 2 - (error ? font : 0));
  if (error) {
    ctx.font = `${font}px system-ui, sans-serif`;
    ctx.fillStyle = '#ff9b94';
    const lines = wrap(ctx, String(error), cw - 24).slice(0, 3);
    lines.forEach((line, i) => ctx.fillText(line, cw / 2, ch / 2 + font * 0.8 + i * (font + 3)));
  }
  ctx.textAlign = 'left';
}

function wrap(ctx, text, width) {
  const words = text.split(/\s+/);
  const lines = [];
  let line = '';
  for (const w of words) {
    const test = line ? `${line} ${w}` : w;
    if (ctx.measureText(test).width > width && line) { lines.push(line); line = w; } else line = test;
  }
  if (line) lines.push(line);
  return lines;
}

function drawZones(ctx, cam, msg, size, X, Y, font) {
  const zones = Array.isArray(cam.zones) ? cam.zones : [];
  const [r, g, b] = ZONE_COLOUR;
  for (const zone of zones) {
    const pts = framePoints(zone.polygon, zone.units, size);
    if (pts.length < 2) continue;
    ctx.beginPath();
    pts.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
    ctx.closePath();
    ctx.fillStyle = `rgba(${r},${g},${b},0.16)`;
    ctx.fill();
    ctx.lineWidth = 1.5;
    ctx.setLineDash([]);
    ctx.strokeStyle = `rgba(${r},${g},${b},0.9)`;
    ctx.stroke();
    const info = msg?.zones?.[zone.name];
    const count = Array.isArray(info?.ids) ? info.ids.length : (info?.count ?? 0);
    // label at the top-left-most vertex
    let lx = Infinity; let ly = Infinity;
    for (const [x, y] of pts) { if (y < ly || (y === ly && x < lx)) { lx = x; ly = y; } }
    labelTag(ctx, `${zone.name} ${count}`, X(lx), Y(ly), `rgba(${r},${g},${b},0.85)`, '#041018', font - 1);
  }
}

function drawArrow(ctx, ax, ay, bx, by, colour, width) {
  const angle = Math.atan2(by - ay, bx - ax);
  const head = Math.max(8, width * 4);
  ctx.strokeStyle = colour;
  ctx.fillStyle = colour;
  ctx.lineWidth = width;
  ctx.setLineDash([]);
  ctx.beginPath();
  ctx.moveTo(ax, ay);
  ctx.lineTo(bx - Math.cos(angle) * head * 0.8, by - Math.sin(angle) * head * 0.8);
  ctx.stroke();
  ctx.beginPath();
  ctx.moveTo(bx, by);
  ctx.lineTo(bx - head * Math.cos(angle - 0.45), by - head * Math.sin(angle - 0.45));
  ctx.lineTo(bx - head * Math.cos(angle + 0.45), by - head * Math.sin(angle + 0.45));
  ctx.closePath();
  ctx.fill();
}

function drawLines(ctx, cam, msg, size, X, Y, font) {
  const lines = Array.isArray(cam.lines) ? cam.lines : [];
  for (const line of lines) {
    if (!Array.isArray(line.a) || !Array.isArray(line.b)) continue;
    const [a, b] = framePoints([line.a, line.b], line.units, size);
    const ax = X(a[0]); const ay = Y(a[1]); const bx = X(b[0]); const by = Y(b[1]);
    drawArrow(ctx, ax, ay, bx, by, LINE_COLOUR, 2.5);
    ctx.fillStyle = LINE_COLOUR;
    ctx.beginPath();
    ctx.arc(ax, ay, 3, 0, Math.PI * 2);
    ctx.fill();
    const counts = msg?.lines?.[line.name] || {};
    const names = Array.isArray(line.directions) && line.directions.length
      ? line.directions : Object.keys(counts);
    const parts = names.map((d) => `${d} ${counts?.[d]?.total ?? 0}`);
    for (const d of Object.keys(counts)) if (!names.includes(d)) parts.push(`${d} ${counts[d]?.total ?? 0}`);
    const text = parts.length ? `${line.name}: ${parts.join(' · ')}` : line.name;
    labelTag(ctx, text, (ax + bx) / 2 + 6, (ay + by) / 2, 'rgba(255,159,10,0.9)', '#1a0f00', font - 1);
  }
}

function drawDetections(ctx, detections, X, Y) {
  if (!Array.isArray(detections) || !detections.length) return;
  ctx.strokeStyle = DETECTION_COLOUR;
  ctx.lineWidth = 2;
  ctx.setLineDash([]);
  ctx.beginPath();
  for (const d of detections) {
    const x1 = X(d[0]); const y1 = Y(d[1]);
    ctx.rect(x1, y1, X(d[2]) - x1, Y(d[3]) - y1);
  }
  ctx.stroke();
}

function drawTrails(ctx, tracks, X, Y) {
  if (!Array.isArray(tracks)) return;
  ctx.setLineDash([]);
  ctx.lineWidth = 2;
  ctx.lineJoin = 'round';
  for (const t of tracks) {
    const trail = t.trail;
    if (!Array.isArray(trail) || trail.length < 2) continue;
    ctx.strokeStyle = idColour(t.id, 0.85);
    ctx.beginPath();
    trail.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
    ctx.stroke();
  }
}

function drawTracks(ctx, tracks, X, Y, font) {
  if (!Array.isArray(tracks)) return;
  for (const t of tracks) {
    if (!Array.isArray(t.box)) continue;
    const [x1, y1, x2, y2] = t.box;
    const colour = idColour(t.id);
    if (t.state === 'recovery') { ctx.setLineDash([7, 5]); ctx.lineWidth = 2; }
    else if (t.state === 'locking') { ctx.setLineDash([2, 3]); ctx.lineWidth = 1; }
    else { ctx.setLineDash([]); ctx.lineWidth = 2.5; }
    ctx.strokeStyle = colour;
    ctx.strokeRect(X(x1), Y(y1), X(x2) - X(x1), Y(y2) - Y(y1));
    ctx.setLineDash([]);
    if (t.state !== 'locking') labelTag(ctx, `#${t.id}`, X(x1) - 1, Y(y1), colour, '#0b0d10', font - 1);
  }
  ctx.setLineDash([]);
}

function drawTarget(ctx, target, X, Y, font) {
  if (!target || !Array.isArray(target.box) || target.box.length < 4) return;
  const [x1, y1, x2, y2] = target.box;
  const recovering = target.state === 'recovery' || target.state === 'lost';
  ctx.setLineDash(recovering ? [8, 5] : []);
  ctx.lineWidth = 3;
  ctx.strokeStyle = TARGET_COLOUR;
  ctx.strokeRect(X(x1), Y(y1), X(x2) - X(x1), Y(y2) - Y(y1));
  ctx.setLineDash([]);
  // corner ticks
  const len = Math.min(14, (X(x2) - X(x1)) / 3, (Y(y2) - Y(y1)) / 3);
  ctx.strokeStyle = '#64d2ff';
  ctx.lineWidth = 3;
  ctx.beginPath();
  for (const [cx, cy, sx, sy] of [[x1, y1, 1, 1], [x2, y1, -1, 1], [x1, y2, 1, -1], [x2, y2, -1, -1]]) {
    ctx.moveTo(X(cx), Y(cy) + sy * len); ctx.lineTo(X(cx), Y(cy)); ctx.lineTo(X(cx) + sx * len, Y(cy));
  }
  ctx.stroke();
  const score = target.score !== undefined && target.score !== null ? ` ${num(target.score, 2)}` : '';
  labelTag(ctx, `target ${target.state || ''}${score}`, X(x1) - 1, Y(y1), TARGET_COLOUR, '#0b0d10', font - 1);
}

function drawSpeeds(ctx, tracks, X, Y, font) {
  if (!Array.isArray(tracks)) return;
  for (const t of tracks) {
    if (!Array.isArray(t.box) || t.speed_kmh === undefined || t.speed_kmh === null) continue;
    const v = Number(t.speed_kmh);
    if (!Number.isFinite(v)) continue;
    const [x1, , x2, y2] = t.box;
    outlinedText(ctx, `${Math.round(v)} km/h`, (X(x1) + X(x2)) / 2, Y(y2) + 3, idColour(t.id), font, 'center');
  }
}

function drawFaces(ctx, faces, X, Y, font, showCues) {
  if (!Array.isArray(faces)) return;
  for (const f of faces) {
    if (!Array.isArray(f.box)) continue;
    const [x1, y1, x2, y2] = f.box;
    const colour = FACE_COLOURS[f.label] || FACE_COLOURS.unknown;
    ctx.setLineDash([]);
    ctx.lineWidth = 2.5;
    ctx.strokeStyle = colour;
    ctx.strokeRect(X(x1), Y(y1), X(x2) - X(x1), Y(y2) - Y(y1));
    const score = f.score !== undefined && f.score !== null ? ` ${num(f.score, 2)}` : '';
    labelTag(ctx, `${f.label || 'unknown'}${score}`, X(x1) - 1, Y(y1), colour, '#0b0d10', font);
    if (showCues && f.cues && typeof f.cues === 'object') {
      const cues = Object.entries(f.cues).map(([k, v]) => `${k} ${typeof v === 'number' ? num(v, 2) : v}`).join(' · ');
      if (cues) outlinedText(ctx, cues, X(x1), Y(y2) + 3, colour, font - 1);
    }
  }
}

/** Draw the shape being drawn (points in frame pixels) plus an optional rubber-band point. */
export function drawShape(ctx, toC, shape) {
  if (!shape) return;
  const { kind, points = [], hover, box } = shape;
  ctx.save();
  ctx.setLineDash([]);
  const colour = kind === 'zone' ? '#64d2ff' : kind === 'line' ? '#ff9f0a' : kind === 'calibration' ? '#bf5af2' : '#ffffff';
  ctx.strokeStyle = colour;
  ctx.fillStyle = colour;
  ctx.lineWidth = 2;
  if (kind === 'target' && box) {
    const [ax, ay] = toC(box[0], box[1]);
    const [bx, by] = toC(box[2], box[3]);
    ctx.setLineDash([6, 4]);
    ctx.strokeRect(Math.min(ax, bx), Math.min(ay, by), Math.abs(bx - ax), Math.abs(by - ay));
    ctx.fillStyle = 'rgba(255,255,255,0.12)';
    ctx.fillRect(Math.min(ax, bx), Math.min(ay, by), Math.abs(bx - ax), Math.abs(by - ay));
    ctx.restore();
    return;
  }
  const pts = points.map(([x, y]) => toC(x, y));
  const max = kind === 'line' ? 2 : kind === 'calibration' ? 4 : Infinity;
  const withHover = hover && pts.length < max ? [...pts, toC(hover[0], hover[1])] : pts;
  if (kind === 'line' && withHover.length >= 2) {
    drawArrow(ctx, withHover[0][0], withHover[0][1], withHover[1][0], withHover[1][1], colour, 2);
  } else if (withHover.length >= 2) {
    ctx.beginPath();
    withHover.forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
    if (kind === 'zone' || (kind === 'calibration' && withHover.length === 4)) {
      ctx.closePath();
      ctx.fillStyle = kind === 'zone' ? 'rgba(100,210,255,0.18)' : 'rgba(191,90,242,0.15)';
      ctx.fill();
    }
    ctx.setLineDash(hover ? [5, 4] : []);
    ctx.stroke();
    ctx.setLineDash([]);
  }
  const font = 12;
  pts.forEach(([x, y], i) => {
    ctx.fillStyle = colour;
    ctx.beginPath();
    ctx.arc(x, y, 4, 0, Math.PI * 2);
    ctx.fill();
    const label = kind === 'line' ? (i === 0 ? 'A' : 'B') : kind === 'calibration' ? String(i + 1) : '';
    if (label) outlinedText(ctx, label, x + 6, y - 16, colour, font);
  });
  ctx.restore();
}
