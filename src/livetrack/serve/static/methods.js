// GET /api/methods, fetched once and normalised to
// {models: [ENTRY], trackers: [ENTRY], single: [ENTRY]}, ENTRY = {name, summary, default, parameters: [{name, default, type, doc}]}.

import { get } from './api.js';

let cached = null;

const KEYS = {
  models: ['models', 'background_models', 'detectors', 'background'],
  trackers: ['trackers', 'multi', 'multi_object_trackers', 'mot', 'multi_trackers'],
  single: ['single', 'single_target_trackers', 'single_target', 'target_trackers',
    'single_object_trackers', 'sot', 'single_trackers'],
};

function normParams(params) {
  if (!params) return [];
  if (Array.isArray(params)) {
    return params.filter(Boolean).map((p) => (typeof p === 'string' ? { name: p } : {
      name: p.name, default: p.default, type: p.type ?? p.annotation ?? '', doc: p.doc ?? p.help ?? '',
    })).filter((p) => p.name);
  }
  if (typeof params === 'object') {
    return Object.entries(params).map(([name, p]) => (p && typeof p === 'object' && !Array.isArray(p)
      ? { name, default: p.default, type: p.type ?? p.annotation ?? '', doc: p.doc ?? p.help ?? '' }
      : { name, default: p, type: '', doc: '' }));
  }
  return [];
}

function normEntry(entry, name) {
  if (typeof entry === 'string') return { name: entry, summary: '', default: false, parameters: [] };
  if (Array.isArray(entry)) return { name, summary: '', default: false, parameters: normParams(entry) };
  return {
    name: entry.name ?? name,
    summary: entry.summary ?? entry.doc ?? '',
    default: !!entry.default,
    parameters: normParams(entry.parameters ?? entry.params),
  };
}

function normFamily(family) {
  if (!family) return [];
  if (Array.isArray(family)) return family.map((e) => normEntry(e)).filter((e) => e.name);
  if (typeof family === 'object') {
    // {entries: [...]} / {methods: [...]} or name -> entry
    for (const k of ['entries', 'methods', 'items']) if (Array.isArray(family[k])) return normFamily(family[k]);
    return Object.entries(family).map(([name, e]) => normEntry(e, name));
  }
  return [];
}

export function normaliseMethods(data) {
  const out = { models: [], trackers: [], single: [] };
  let records = null;
  if (Array.isArray(data)) records = data;
  else if (data && Array.isArray(data.methods)) records = data.methods;
  if (records && records.some((r) => r && r.kind)) {
    for (const r of records) {
      for (const [fam, keys] of Object.entries(KEYS)) {
        if (keys.includes(r.kind)) out[fam].push(normEntry(r));
      }
    }
    return out;
  }
  const src = data && typeof data === 'object' ? (data.methods && typeof data.methods === 'object' ? data.methods : data) : {};
  for (const [fam, keys] of Object.entries(KEYS)) {
    for (const k of keys) if (src[k]) { out[fam] = normFamily(src[k]); break; }
  }
  return out;
}

/** The methods (cached after the first successful call). */
export async function methods() {
  if (!cached) {
    cached = get('/api/methods').then(normaliseMethods).catch((err) => { cached = null; throw err; });
  }
  return cached;
}

/** A form value as the parameter's type: numbers, booleans, null, JSON lists; text otherwise. */
export function parseParam(text, param) {
  const t = String(text).trim();
  const type = String(param?.type || '').toLowerCase();
  const isText = /\bstr\b/.test(type) && !/int|float|bool|tuple|list/.test(type);
  if (isText) return t;
  if (/^(true|false)$/i.test(t)) return t.toLowerCase() === 'true';
  if (/^(none|null)$/i.test(t)) return null;
  if (t !== '' && Number.isFinite(Number(t))) return Number(t);
  try { return JSON.parse(t); } catch { return t; }
}

/** A parameter value as form text. */
export function paramText(v) {
  if (v === undefined) return '';
  if (v === null) return 'None';
  if (typeof v === 'object') return JSON.stringify(v);
  return String(v);
}
