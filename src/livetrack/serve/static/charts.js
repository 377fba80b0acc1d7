// Small canvas line charts with axes and a legend (the stage timings and the counts chart).

export const PALETTE = ['#64d2ff', '#ff9f0a', '#30d158', '#bf5af2', '#ff453a', '#ffd60a',
  '#5e5ce6', '#ff375f', '#63e6be', '#ac8e68', '#0a84ff', '#e5e5ea'];

function niceStep(range, ticks) {
  const raw = range / Math.max(1, ticks);
  const mag = 10 ** Math.floor(Math.log10(raw || 1));
  const f = raw / mag;
  return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * mag;
}

/** Size a chart canvas to its box (CSS pixels = canvas pixels). */
export function fitChart(canvas, height) {
  const w = Math.max(50, Math.floor(canvas.parentElement.clientWidth));
  if (canvas.width !== w || canvas.height !== height) {
    canvas.width = w;
    canvas.height = height;
    canvas.style.width = `${w}px`;
    canvas.style.height = `${height}px`;
  }
}

/**
 * Draw a line chart.
 * @param {HTMLCanvasElement} canvas
 * @param {object} o {series: [{name, colour, points: [[x, y], ...], width?}], x0, x1,
 *   xTicks: (x0, x1) => [[x, label]], yUnit, empty: text when there is no data, dots: bool}
 */
export function lineChart(canvas, o) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width;
  const H = canvas.height;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.clearRect(0, 0, W, H);
  ctx.fillStyle = '#12151b';
  ctx.fillRect(0, 0, W, H);
  const font = '11px system-ui, -apple-system, "Segoe UI", sans-serif';
  ctx.font = font;

  // legend first (it takes the top rows)
  const series = o.series.filter((s) => s.points.length);
  const legendItems = o.series;
  let lx = 44; let ly = 8;
  const legendH = 16;
  for (const s of legendItems) {
    const w = ctx.measureText(s.name).width + 26;
    if (lx + w > W - 8) { lx = 44; ly += legendH; }
    ctx.fillStyle = s.colour;
    ctx.fillRect(lx, ly + 4, 12, 3);
    ctx.fillStyle = '#c7ccd6';
    ctx.textBaseline = 'middle';
    ctx.fillText(s.name, lx + 16, ly + 6);
    lx += w;
  }
  const top = ly + legendH + 6;
  const left = 44; const right = W - 10; const bottom = H - 22;
  if (bottom - top < 20) return;

  let ymax = 0;
  for (const s of series) for (const [, y] of s.points) if (Number.isFinite(y) && y > ymax) ymax = y;
  if (o.robust) { // one spike (a method switch) must not flatten the rest: cap at 2 x p95
    const all = [];
    for (const s of series) for (const [, y] of s.points) if (Number.isFinite(y)) all.push(y);
    all.sort((a, b) => a - b);
    if (all.length > 20) ymax = Math.min(ymax, 2 * all[Math.floor(all.length * 0.95)]);
  }
  ymax *= 1.08; // headroom above the highest point
  if (o.yMin && ymax < o.yMin) ymax = o.yMin;
  const step = niceStep(ymax || 1, 4);
  ymax = Math.max(step, Math.ceil((ymax || 1) / step) * step);
  const x0 = o.x0; const x1 = o.x1 === o.x0 ? o.x0 + 1 : o.x1;
  const PX = (x) => left + ((x - x0) / (x1 - x0)) * (right - left);
  const PY = (y) => bottom - (y / ymax) * (bottom - top);

  // grid and y labels
  ctx.strokeStyle = '#262b35';
  ctx.lineWidth = 1;
  ctx.fillStyle = '#8a91a0';
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  for (let y = 0; y <= ymax + 1e-9; y += step) {
    const py = Math.round(PY(y)) + 0.5;
    ctx.beginPath(); ctx.moveTo(left, py); ctx.lineTo(right, py); ctx.stroke();
    const label = step < 1 ? y.toFixed(step < 0.1 ? 2 : 1) : String(Math.round(y));
    ctx.fillText(label, left - 6, py);
  }
  if (o.yUnit) {
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    ctx.fillText(o.yUnit, 6, 14);
  }
  // x labels
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  const ticks = o.xTicks ? o.xTicks(x0, x1, right - left) : [];
  for (const [x, label] of ticks) {
    const px = PX(x);
    if (px < left - 1 || px > right + 1) continue;
    ctx.strokeStyle = '#1f242d';
    ctx.beginPath(); ctx.moveTo(Math.round(px) + 0.5, top); ctx.lineTo(Math.round(px) + 0.5, bottom); ctx.stroke();
    ctx.fillStyle = '#8a91a0';
    ctx.fillText(label, Math.min(Math.max(px, left + 14), right - 14), bottom + 5);
  }
  ctx.textAlign = 'left';

  if (!series.length) {
    ctx.fillStyle = '#8a91a0';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.fillText(o.empty || 'no data', (left + right) / 2, (top + bottom) / 2);
    ctx.textAlign = 'left';
    return;
  }
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top - 2, right - left, bottom - top + 4);
  ctx.clip();
  for (const s of series) {
    ctx.strokeStyle = s.colour;
    ctx.fillStyle = s.colour;
    ctx.lineWidth = s.width || 1.6;
    ctx.lineJoin = 'round';
    ctx.beginPath();
    let started = false;
    for (const [x, y] of s.points) {
      if (!Number.isFinite(y)) { started = false; continue; }
      if (started) ctx.lineTo(PX(x), PY(y)); else { ctx.moveTo(PX(x), PY(y)); started = true; }
    }
    ctx.stroke();
    if (o.dots) {
      for (const [x, y] of s.points) {
        if (!Number.isFinite(y)) continue;
        ctx.beginPath(); ctx.arc(PX(x), PY(y), 2.5, 0, Math.PI * 2); ctx.fill();
      }
    }
  }
  ctx.restore();
  // axis
  ctx.strokeStyle = '#3a4150';
  ctx.beginPath(); ctx.moveTo(left, bottom + 0.5); ctx.lineTo(right, bottom + 0.5); ctx.stroke();
}

/** Stage timings chart: one series per stage over the last windowS seconds. */
export const STAGES = ['detect', 'track', 'analytics', 'sinks', 'total'];
const STAGE_COLOURS = { detect: '#64d2ff', track: '#30d158', analytics: '#bf5af2', sinks: '#ff9f0a', total: '#e5e5ea' };

/** Points with a break (y NaN) wherever x jumps by more than gap: no line across a pause. */
function withGaps(points, gap) {
  const out = [];
  for (let i = 0; i < points.length; i += 1) {
    if (i && points[i][0] - points[i - 1][0] > gap) out.push([points[i][0], NaN]);
    out.push(points[i]);
  }
  return out;
}

export function timingsChart(canvas, history, now, windowS = 60) {
  const series = STAGES.map((stage) => ({
    name: stage,
    colour: STAGE_COLOURS[stage],
    width: stage === 'total' ? 2 : 1.5,
    points: withGaps(history
      .filter((h) => now - h.t <= windowS * 1000 && h.timings[stage] !== undefined && h.timings[stage] !== null)
      .map((h) => [(h.t - now) / 1000, Number(h.timings[stage])]), 2),
  }));
  // legend text with the mean of the last second
  for (const s of series) {
    const recent = s.points.filter(([x, y]) => x > -1 && Number.isFinite(y));
    if (recent.length) s.name = `${s.name} ${(recent.reduce((a, [, y]) => a + y, 0) / recent.length).toFixed(2)} ms`;
  }
  lineChart(canvas, {
    series, x0: -windowS, x1: 0, yUnit: 'ms', yMin: 1, robust: true, empty: 'waiting for frames…',
    xTicks: (a, b) => {
      const out = [];
      for (let x = Math.ceil(a / 10) * 10; x <= b; x += 10) out.push([x, x === 0 ? 'now' : `${x} s`]);
      return out;
    },
  });
}

/**
 * Grouped bar chart: one group per x category, one bar per series.
 * @param {object} o {categories: [label], series: [{name, colour, values: [n per category]}],
 *   yUnit, empty, labelEvery?}
 */
export function barChart(canvas, o) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width;
  const H = canvas.height;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = '#12151b';
  ctx.fillRect(0, 0, W, H);
  ctx.font = '11px system-ui, -apple-system, "Segoe UI", sans-serif';
  let lx = 44; let ly = 8;
  const legendH = 16;
  for (const s of o.series) {
    const w = ctx.measureText(s.name).width + 26;
    if (lx + w > W - 8) { lx = 44; ly += legendH; }
    ctx.fillStyle = s.colour;
    ctx.fillRect(lx, ly + 1, 10, 10);
    ctx.fillStyle = '#c7ccd6';
    ctx.textBaseline = 'middle';
    ctx.fillText(s.name, lx + 15, ly + 6);
    lx += w;
  }
  if (o.yUnit) { ctx.fillStyle = '#8a91a0'; ctx.textBaseline = 'middle'; ctx.fillText(o.yUnit, 6, 14); }
  const top = ly + legendH + 6;
  const left = 44; const right = W - 10; const bottom = H - 22;
  if (bottom - top < 20) return;
  const n = o.categories.length;
  let ymax = 0;
  for (const s of o.series) for (const v of s.values) if (v > ymax) ymax = v;
  ymax *= 1.08;
  const step = niceStep(ymax || 1, 4);
  ymax = Math.max(step, Math.ceil((ymax || 1) / step) * step);
  const PY = (y) => bottom - (y / ymax) * (bottom - top);
  ctx.strokeStyle = '#262b35';
  ctx.lineWidth = 1;
  ctx.fillStyle = '#8a91a0';
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  for (let y = 0; y <= ymax + 1e-9; y += step) {
    const py = Math.round(PY(y)) + 0.5;
    ctx.beginPath(); ctx.moveTo(left, py); ctx.lineTo(right, py); ctx.stroke();
    ctx.fillText(step < 1 ? y.toFixed(1) : String(Math.round(y)), left - 6, py);
  }
  ctx.textAlign = 'left';
  if (!n || !o.series.length) {
    ctx.fillStyle = '#8a91a0';
    ctx.textAlign = 'center';
    ctx.fillText(o.empty || 'no data', (left + right) / 2, (top + bottom) / 2);
    ctx.textAlign = 'left';
    return;
  }
  const group = (right - left) / n;
  const inner = group * (n === 1 ? 0.5 : 0.82);
  const bar = Math.max(1, inner / o.series.length);
  o.series.forEach((s, si) => {
    ctx.fillStyle = s.colour;
    for (let i = 0; i < n; i += 1) {
      const v = s.values[i] || 0;
      if (!v) continue;
      const x = left + i * group + (group - inner) / 2 + si * bar;
      const y = PY(v);
      ctx.fillRect(x, y, Math.max(1, bar - (bar > 3 ? 1 : 0)), bottom - y);
    }
  });
  // x labels: as many as fit
  const every = Math.max(1, Math.ceil(70 / group));
  ctx.fillStyle = '#8a91a0';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  for (let i = 0; i < n; i += every) {
    const cx = left + (i + 0.5) * group;
    ctx.fillText(o.categories[i], Math.min(Math.max(cx, left + 18), right - 18), bottom + 5);
  }
  ctx.textAlign = 'left';
  ctx.strokeStyle = '#3a4150';
  ctx.beginPath(); ctx.moveTo(left, bottom + 0.5); ctx.lineTo(right, bottom + 0.5); ctx.stroke();
}
