// SPDX-License-Identifier: Apache-2.0
// The kinematics service over HTTP: POST v1/<Method> relative to the page (/v1/<Method> when the
// page is served at /, /PREFIX/v1/<Method> behind a proxy at /PREFIX/), the request as protobuf
// JSON, the answer as protobuf JSON; an error is a non-2xx status with {code, message} (code: the
// gRPC status code). Answers are normalized to lowerCamelCase keys so that servers printing proto
// field names (snake_case) and canonical ones (lowerCamelCase) read the same.

export class ApiError extends Error {
  constructor(method, httpStatus, code, message) {
    super(`${method}: ${message} (HTTP ${httpStatus}, gRPC code ${code})`);
    this.name = 'ApiError';
    this.method = method;
    this.httpStatus = httpStatus;
    this.code = code;
    this.grpcMessage = message;
  }
}

function camel(key) {
  return key.replace(/_([a-z0-9])/g, (_, c) => c.toUpperCase());
}

// Recursively renames snake_case keys to lowerCamelCase (values untouched).
export function camelize(value) {
  if (Array.isArray(value)) return value.map(camelize);
  if (value && typeof value === 'object') {
    const out = {};
    for (const [k, v] of Object.entries(value)) out[camel(k)] = camelize(v);
    return out;
  }
  return value;
}

// A protobuf JSON double: a number, or "Infinity" / "-Infinity" / "NaN"; absent means 0.
export function num(x, fallback = 0) {
  if (x === undefined || x === null) return fallback;
  return typeof x === 'number' ? x : Number(x);
}

export function nums(list) {
  return (list || []).map((x) => num(x));
}

export const stats = { calls: 0, lastMs: 0, byMethod: {}, countByMethod: {} };

export async function call(method, request = {}, { timeoutMs = 30000 } = {}) {
  const ctl = new AbortController();
  const timer = setTimeout(() => ctl.abort(), timeoutMs);
  const t0 = performance.now();
  let resp;
  let text;
  try {
    // Relative: the API is on the page's own origin, under the same path prefix as the page.
    resp = await fetch(`v1/${method}`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(request),
      signal: ctl.signal,
    });
    text = await resp.text();
  } catch (e) {
    throw new ApiError(method, 0, 14, e.name === 'AbortError' ? `no answer in ${timeoutMs} ms` : String(e));
  } finally {
    clearTimeout(timer);
  }
  const ms = performance.now() - t0;
  stats.calls += 1;
  stats.lastMs = ms;
  stats.byMethod[method] = ms;
  stats.countByMethod[method] = (stats.countByMethod[method] || 0) + 1;
  let body = {};
  try {
    body = text ? JSON.parse(text) : {};
  } catch (e) {
    throw new ApiError(method, resp.status, 13, `answer is not JSON: ${text.slice(0, 200)}`);
  }
  if (!resp.ok) {
    throw new ApiError(method, resp.status, body.code ?? 2, body.message ?? resp.statusText);
  }
  return camelize(body);
}
