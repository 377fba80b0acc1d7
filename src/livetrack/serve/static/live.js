// The WebSocket: one per tab. Pairs each JSON frame message with the binary JPEG(s) after it,
// decodes them (newest first: a slow tab skips frames, it never queues them), reconnects
// with backoff.

import { token } from './api.js';
import { nowMs } from './util.js';
import {
  emitFrame, liveOf, patchCamera, setCameras, setConnected, updateCamera, hooks,
} from './state.js';

const TIMINGS_WINDOW_MS = 65000;
const EVENTS_KEPT = 100;
const MASK_WAIT_MS = 120;

let ws = null;
let backoff = 500;
let reconnectTimer = 0;
let started = false;
/** What the page wants the server to send: sent on connect and on every change. */
const wanted = { cameras: [], height: 240, fps: 5, mask: false };

/** Per camera: the job being assembled (JSON seen, waiting for its JPEG(s)), decode state. */
const pipes = new Map();
function pipeOf(id) {
  let p = pipes.get(id);
  if (!p) {
    p = { assembling: null, queued: null, busy: false, skipped: 0 };
    pipes.set(id, p);
  }
  return p;
}

function wsUrl() {
  const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
  const q = new URLSearchParams();
  q.set('cameras', wanted.cameras.join(','));
  q.set('height', String(wanted.height));
  q.set('fps', String(wanted.fps));
  q.set('mask', wanted.mask ? '1' : '0');
  if (token) q.set('token', token);
  return `${proto}//${location.host}/ws?${q.toString()}`;
}

/** Change what is streamed (cameras, height, fps, mask) without reconnecting. */
export function configure(changes) {
  const before = JSON.stringify(wanted);
  Object.assign(wanted, changes);
  if (JSON.stringify(wanted) === before) return;
  sendConfig();
}

function sendConfig() {
  if (ws && ws.readyState === WebSocket.OPEN) {
    ws.send(JSON.stringify({ type: 'config', ...wanted }));
  }
}

/** Open the WebSocket (once); it reconnects by itself. */
export function start() {
  if (started) return;
  started = true;
  connect();
}

function connect() {
  clearTimeout(reconnectTimer);
  let socket;
  try {
    socket = new WebSocket(wsUrl());
  } catch (err) {
    console.warn('livetrack: WebSocket failed', err);
    scheduleReconnect();
    return;
  }
  socket.binaryType = 'arraybuffer';
  ws = socket;
  socket.addEventListener('open', () => {
    if (ws !== socket) return;
    backoff = 500;
    pipes.clear();
    awaitingMask = null;
    setConnected(true, 'live');
    sendConfig(); // in case it changed while connecting
  });
  socket.addEventListener('message', (ev) => {
    if (ws !== socket) return;
    if (typeof ev.data === 'string') onText(ev.data);
    else onBinary(ev.data);
  });
  socket.addEventListener('close', () => {
    if (ws !== socket) return;
    ws = null;
    setConnected(false, 'disconnected');
    scheduleReconnect();
  });
  socket.addEventListener('error', () => { /* close follows */ });
}

function scheduleReconnect() {
  clearTimeout(reconnectTimer);
  const wait = backoff * (0.8 + 0.4 * Math.random());
  backoff = Math.min(backoff * 2, 10000);
  reconnectTimer = setTimeout(connect, wait);
}

// --- messages --------------------------------------------------------------------------------

/**
 * The server sends a frame's JSON, its JPEG and (when asked for) its mask back to back, so
 * any other message means the mask is not coming: paint the frame waiting for it now.
 */
let awaitingMask = null; // {id, job}
function releaseAwaiting(exceptMaskOf) {
  const a = awaitingMask;
  if (!a || (exceptMaskOf && exceptMaskOf.id === a.id && exceptMaskOf.seq === a.job.seq)) return;
  awaitingMask = null;
  const pipe = pipeOf(a.id);
  if (pipe.assembling === a.job) pipe.assembling = null;
  if (!a.job.maskDone) {
    a.job.maskDone = true;
    submit(a.id, a.job);
  }
}

function onText(text) {
  releaseAwaiting(null);
  let msg;
  try { msg = JSON.parse(text); } catch { console.warn('livetrack: bad message', text.slice(0, 200)); return; }
  switch (msg.type) {
    case 'frame': onFrameMessage(msg); break;
    case 'hello': if (Array.isArray(msg.cameras)) setCameras(msg.cameras); break;
    case 'status': onStatus(msg); break;
    case 'camera': if (msg.camera) updateCamera(msg.camera); break;
    case 'error': console.warn('livetrack: server says', msg.detail); break;
    default: break;
  }
}

function onStatus(msg) {
  const id = msg.camera;
  if (id === undefined) return;
  liveOf(id).status = { status: msg.status, error: msg.error ?? null };
  const fields = { status: msg.status, error: msg.error ?? null };
  if (msg.status === 'paused') fields.paused = true;
  else if (msg.status === 'live') fields.paused = false;
  patchCamera(id, fields);
}

function onFrameMessage(msg) {
  const id = msg.camera;
  const state = liveOf(id);
  const arrived = nowMs();
  // status from frames: a camera that sends frames is not offline
  if (msg.status) {
    const prev = state.status;
    state.status = { status: msg.status, error: msg.status === 'offline' ? (msg.error ?? prev?.error ?? null) : null };
  }
  // events and timings are kept at arrival, so none is lost when this tab skips a frame
  if (Array.isArray(msg.events) && msg.events.length) {
    for (const e of msg.events) state.events.unshift({ ...e, received_ms: arrived });
    if (state.events.length > EVENTS_KEPT) state.events.length = EVENTS_KEPT;
    state.eventsVersion = (state.eventsVersion || 0) + 1;
  }
  if (msg.timings && typeof msg.timings === 'object') {
    state.timings.push({ t: arrived, timings: msg.timings });
    while (state.timings.length && arrived - state.timings[0].t > TIMINGS_WINDOW_MS) state.timings.shift();
  }
  state.latestMessage = msg;
  const pipe = pipeOf(id);
  // "mask": true says the frame has a mask; its JPEG follows only when this tab asked for masks
  const maskExpected = msg.mask === true && wanted.mask;
  const job = { msg, seq: msg.seq, frameBytes: null, maskBytes: null, maskExpected, maskDone: !maskExpected };
  pipe.assembling = job;
}

/** Binary: u32 BE seq, u8 kind (0 frame, 1 mask), u8 L, L bytes camera id, JPEG. */
function onBinary(buffer) {
  if (!(buffer instanceof ArrayBuffer) || buffer.byteLength < 6) return;
  const view = new DataView(buffer);
  const seq = view.getUint32(0, false);
  const kind = view.getUint8(4);
  const len = view.getUint8(5);
  if (buffer.byteLength < 6 + len) return;
  const id = new TextDecoder().decode(new Uint8Array(buffer, 6, len));
  const bytes = new Uint8Array(buffer, 6 + len);
  releaseAwaiting(kind === 1 ? { id, seq } : null);
  const pipe = pipeOf(id);
  const job = pipe.assembling;
  if (!job || (job.seq >>> 0) !== seq) {
    if (kind === 1) { decodeLooseMask(id, seq, bytes); } // a mask without its frame: keep it for the overlay
    return;
  }
  if (kind === 0) {
    job.frameBytes = bytes;
  } else if (kind === 1) {
    job.maskBytes = bytes;
    job.maskDone = true;
  }
  if (job.frameBytes && job.maskDone) {
    pipe.assembling = null;
    if (awaitingMask && awaitingMask.job === job) awaitingMask = null;
    submit(id, job);
  } else if (job.frameBytes && !job.maskDone) {
    awaitingMask = { id, job };
    if (!job.timer) {
      job.timer = setTimeout(() => {
        if (awaitingMask && awaitingMask.job === job) releaseAwaiting(null);
      }, MASK_WAIT_MS);
    }
  }
}

function decodeLooseMask(id, seq, bytes) {
  decode(bytes).then((bmp) => {
    const state = liveOf(id);
    if (!bmp) return;
    if (state.mask && state.mask.close) state.mask.close();
    state.mask = bmp;
    state.maskSeq = seq;
  });
}

function submit(id, job) {
  clearTimeout(job.timer);
  const pipe = pipeOf(id);
  if (pipe.busy) {
    if (pipe.queued) pipe.skipped += 1;
    pipe.queued = job; // only the newest waits
    return;
  }
  process(id, job);
}

async function decode(bytes) {
  try {
    return await createImageBitmap(new Blob([bytes], { type: 'image/jpeg' }));
  } catch (err) {
    console.warn('livetrack: JPEG decode failed', err);
    return null;
  }
}

async function process(id, job) {
  const pipe = pipeOf(id);
  pipe.busy = true;
  try {
    const [bitmap, mask] = await Promise.all([
      decode(job.frameBytes),
      job.maskBytes ? decode(job.maskBytes) : Promise.resolve(null),
    ]);
    const state = liveOf(id);
    if (bitmap) {
      if (state.bitmap && state.bitmap.close) state.bitmap.close();
      state.bitmap = bitmap;
    }
    if (mask) {
      if (state.mask && state.mask.close) state.mask.close();
      state.mask = mask;
      state.maskSeq = job.seq;
    }
    state.message = job.msg;
    emitFrame(id, state);
  } finally {
    pipe.busy = false;
    const next = pipe.queued;
    pipe.queued = null;
    if (next) process(id, next);
  }
}

/** Debug counters, e.g. for the console. */
hooks.ws = { wanted, pipes };
