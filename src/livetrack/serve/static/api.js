// REST calls: every fetch carries the page's ?token= as a Bearer header.

const params = new URLSearchParams(location.search);
/** The access token given in the page URL (?token=T), or null. */
export const token = params.get('token');

/** Error of an API call, with the server's `detail` text and HTTP status. */
export class ApiError extends Error {
  constructor(status, detail) {
    super(status ? `${status}: ${detail}` : detail);
    this.status = status;
    this.detail = detail;
  }
}

/** The text of a FastAPI `detail` (a string, or a list of validation errors). */
export function detailText(detail) {
  if (detail === undefined || detail === null) return '';
  if (typeof detail === 'string') return detail;
  if (Array.isArray(detail)) {
    return detail.map((d) => {
      if (d && typeof d === 'object') {
        const where = Array.isArray(d.loc) ? d.loc.filter((p) => p !== 'body').join('.') : '';
        return where ? `${where}: ${d.msg ?? JSON.stringify(d)}` : (d.msg ?? JSON.stringify(d));
      }
      return String(d);
    }).join('; ');
  }
  if (typeof detail === 'object' && detail.msg) return String(detail.msg);
  return JSON.stringify(detail);
}

/** A URL with the token appended (for <img src> and links that cannot carry a header). */
export function withToken(url) {
  if (!token || !url) return url;
  const sep = url.includes('?') ? '&' : '?';
  return `${url}${sep}token=${encodeURIComponent(token)}`;
}

/** fetch JSON; throws ApiError with the server's detail text on a non-2xx answer. */
export async function api(method, path, body) {
  const headers = { Accept: 'application/json' };
  if (token) headers.Authorization = `Bearer ${token}`;
  const init = { method, headers, credentials: 'same-origin' };
  if (body !== undefined) {
    headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (err) {
    throw new ApiError(0, `network error: ${err.message || err}`);
  }
  const text = await response.text();
  let data = null;
  if (text) {
    try { data = JSON.parse(text); } catch { data = text; }
  }
  if (!response.ok) {
    const detail = data && typeof data === 'object' && 'detail' in data
      ? detailText(data.detail) : (typeof data === 'string' && data ? data : response.statusText);
    throw new ApiError(response.status, detail);
  }
  return data;
}

export const get = (path) => api('GET', path);
export const post = (path, body) => api('POST', path, body);
export const put = (path, body) => api('PUT', path, body);
export const patch = (path, body) => api('PATCH', path, body);
export const del = (path) => api('DELETE', path);

/** Build "path?k=v&..." skipping empty values. */
export function query(path, values) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(values)) {
    if (v === undefined || v === null || v === '') continue;
    q.set(k, String(v));
  }
  const s = q.toString();
  return s ? `${path}?${s}` : path;
}

/** URL path segment of a camera id / shape name. */
export const seg = (s) => encodeURIComponent(String(s));
