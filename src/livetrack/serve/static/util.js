// Small DOM and formatting helpers shared by every page.

/** Create an element: el('div', {class: 'x', onclick: f}, child, 'text', ...). */
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key === 'dataset') Object.assign(node.dataset, value);
    else if (key === 'style' && typeof value === 'object') Object.assign(node.style, value);
    else if (key.startsWith('on') && typeof value === 'function') node.addEventListener(key.slice(2), value);
    else if (key in node && typeof value !== 'string') node[key] = value;
    else node.setAttribute(key, value === true ? '' : String(value));
  }
  for (const child of children.flat(Infinity)) {
    if (child === undefined || child === null || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

/** Replace all children of node. */
export function setChildren(node, ...children) {
  node.replaceChildren();
  for (const child of children.flat(Infinity)) {
    if (child === undefined || child === null || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
}

/** Wall-clock milliseconds with sub-ms precision (comparable with the server's capture_ms). */
export function nowMs() {
  return performance.timeOrigin + performance.now();
}

/** "14:03:22" (local time) for an epoch in seconds. */
export function timeOfDay(epochS) {
  const d = new Date(epochS * 1000);
  return d.toLocaleTimeString([], { hour12: false });
}

/** "2025-12-17 14:03:22" (local time) for an epoch in seconds. */
export function dateTime(epochS) {
  const d = new Date(epochS * 1000);
  const pad = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ` +
    `${pad(d.getHours())}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`;
}

/** Where a camera's Ray actor runs: `IP/node-id-prefix`, and its restarts. */
export function nodeText(node) {
  const id = node.id ? `/${String(node.id).slice(0, 6)}` : '';
  const again = node.restarts ? ` (restarted ${node.restarts}×)` : '';
  return `${node.ip}${id}${again}`;
}

/** A number shortened for display: 3 significant-ish decimals, integers as they are. */
export function num(x, digits = 1) {
  if (x === null || x === undefined || Number.isNaN(Number(x))) return '–';
  const v = Number(x);
  return Number.isInteger(v) ? String(v) : v.toFixed(digits);
}

/** A stable, bright colour for a track id (golden-angle hues). */
export function idColour(id, alpha = 1) {
  const hue = (Math.abs(Number(id) || 0) * 137.508) % 360;
  return `hsla(${hue.toFixed(1)}, 85%, 62%, ${alpha})`;
}

/** Text of an event's place: "zone wait", "line gate → eastbound". */
export function eventPlace(e) {
  const data = e.data || {};
  const zone = e.zone ?? data.zone;
  const line = e.line ?? data.line;
  const direction = e.direction ?? data.direction;
  const parts = [];
  if (zone) parts.push(`zone ${zone}`);
  if (line) parts.push(`line ${line}${direction ? ` → ${direction}` : ''}`);
  else if (direction) parts.push(`→ ${direction}`);
  return parts.join(', ');
}

/** Call fn at most once per animation frame. */
export function rafThrottle(fn) {
  let pending = false;
  return (...args) => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; fn(...args); });
  };
}

/** Debounce: fn runs ms after the last call. */
export function debounce(fn, ms) {
  let timer = 0;
  return (...args) => { clearTimeout(timer); timer = setTimeout(() => fn(...args), ms); };
}
