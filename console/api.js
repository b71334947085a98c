// The console's only way to the service: every request goes to the API
// with the session's bearer token (no request bypasses its authorisation).

const KEY = 'tornado-guard.token';

/** An answer other than 2xx: its status and problem+json detail. */
export class ApiError extends Error {
  constructor(status, problem) {
    super(problem && (problem.detail || problem.title) || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

/** The token of this browser tab (sessionStorage only), or null. */
export function storedToken() {
  return sessionStorage.getItem(KEY);
}

export function storeToken(token) {
  sessionStorage.setItem(KEY, token);
}

export function forgetToken() {
  sessionStorage.removeItem(KEY);
}

/** A request not answered within this is failed (the page shows the loss). */
const TIMEOUT_MS = 10000;

/** `fetch` with the bearer token; JSON in and out; throws ApiError. */
export async function call(path, { method = 'GET', body, headers = {}, signal } = {}) {
  const token = storedToken();
  const h = { Accept: 'application/json', ...headers };
  if (token) h.Authorization = `Bearer ${token}`;
  if (body !== undefined) h['Content-Type'] = 'application/json';
  const response = await fetch(path, {
    method,
    headers: h,
    body: body === undefined ? undefined : JSON.stringify(body),
    signal: signal || AbortSignal.timeout(TIMEOUT_MS),
    cache: 'no-store',
  });
  const text = await response.text();
  let value = null;
  if (text) {
    try { value = JSON.parse(text); } catch { value = text; }
  }
  if (!response.ok) throw new ApiError(response.status, value);
  return value;
}

/** An RFC 3339 query value. */
export function rfc3339(date) {
  return encodeURIComponent(date.toISOString());
}

export const api = {
  whoami: () => call('/v1/whoami'),
  lines: () => call('/v1/lines'),
  line: (id) => call(`/v1/lines/${encodeURIComponent(id)}`),
  lineStatus: (id, at) =>
    call(`/v1/status?line=${encodeURIComponent(id)}${at ? `&at=${rfc3339(at)}` : ''}`),
  sectionStatus: (id, at) =>
    call(`/v1/sections/${encodeURIComponent(id)}/status?${at ? `at=${rfc3339(at)}` : ''}`),
  decision: (id) => call(`/v1/decisions/${id}`),
  history: (section) => call(`/v1/decisions?section=${encodeURIComponent(section)}&limit=500`),
  release: (id, reason) => call(`/v1/decisions/${id}/release`, { method: 'POST', body: { reason } }),
  replay: (id) => call(`/v1/decisions/${id}/replay`, { method: 'POST' }),
  verify: () => call('/v1/audit/verify'),
  events: (after, limit, types) => call(`/v1/events?after=${after}&limit=${limit}&types=${types}`),
  dynamicCheck: (id) => call(`/v1/dynamic-checks/${id}`),
};
