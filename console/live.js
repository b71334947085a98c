// Live updates, behind one interface: `startLive({ refresh, onState })`.
//
// When the service answers `GET /v1/events` (the event stream, SSE), the
// page reads it with fetch() — EventSource cannot send the Authorization
// header — and refreshes on every event, reconnecting with Last-Event-ID
// after a loss. When it answers 404 (no event stream in this build) the
// page polls: `refresh()` every second. Either way `refresh()` re-reads the
// statuses and re-renders only what changed, and `onState` hears
// 'polling' | 'streaming' | 'lost' (with the error).

import { storedToken } from './api.js';

const POLL_MS = 1000;
// With the stream, statuses still change as windows open and close: a
// slower timer re-reads them meanwhile.
const STREAM_TICK_MS = 5000;
const RECONNECT_MS = 1000;

/** Start live updates; returns a function that stops them. */
export function startLive({ refresh, onState }) {
  const control = { stopped: false, abort: new AbortController() };
  probe(control).then((hasStream) => {
    if (control.stopped) return;
    if (hasStream) stream(control, refresh, onState);
    else poll(control, refresh, onState);
  });
  return () => {
    control.stopped = true;
    control.abort.abort();
  };
}

/** Whether the service has the event stream (`GET /v1/events` not 404). */
async function probe(control) {
  try {
    const r = await fetch('/v1/events?limit=1', {
      headers: { Authorization: `Bearer ${storedToken()}`, Accept: 'application/json' },
      signal: control.abort.signal,
      cache: 'no-store',
    });
    return r.ok;
  } catch {
    return false;
  }
}

/** Poll: one refresh a second, never two at once. */
function poll(control, refresh, onState) {
  const tick = async () => {
    if (control.stopped) return;
    try {
      await refresh();
      onState('polling');
    } catch (e) {
      onState('lost', e);
    }
    if (!control.stopped) setTimeout(tick, POLL_MS);
  };
  tick();
}

/** Read the event stream; refresh on each event; reconnect after a loss. */
function stream(control, refresh, onState) {
  let lastId = null;
  const timer = setInterval(() => refresh().catch((e) => onState('lost', e)), STREAM_TICK_MS);
  const connect = async () => {
    while (!control.stopped) {
      try {
        const headers = { Authorization: `Bearer ${storedToken()}`, Accept: 'text/event-stream' };
        if (lastId !== null) headers['Last-Event-ID'] = lastId;
        const r = await fetch('/v1/events', { headers, signal: control.abort.signal, cache: 'no-store' });
        if (!r.ok || !r.body) throw new Error(`event stream: HTTP ${r.status}`);
        onState('streaming');
        await refresh();
        await readEvents(r.body, (event) => {
          if (event.id !== undefined) lastId = event.id;
          refresh().catch((e) => onState('lost', e));
        });
        throw new Error('event stream ended');
      } catch (e) {
        if (control.stopped) break;
        onState('lost', e);
        await new Promise((resolve) => setTimeout(resolve, RECONNECT_MS));
      }
    }
    clearInterval(timer);
  };
  connect();
}

/**
 * Parse `text/event-stream` (WHATWG HTML §9.2.6): events end at a blank
 * line; `id:`, `event:` and `data:` fields; lines starting ':' are comments.
 */
async function readEvents(body, onEvent) {
  const reader = body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = '';
  let event = {};
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += value;
    let nl;
    while ((nl = buffer.search(/\r\n|\r|\n/)) >= 0) {
      const line = buffer.slice(0, nl);
      buffer = buffer.slice(nl + (buffer.startsWith('\r\n', nl) ? 2 : 1));
      if (line === '') {
        if (event.data !== undefined || event.id !== undefined) onEvent(event);
        event = {};
        continue;
      }
      if (line.startsWith(':')) continue;
      const colon = line.indexOf(':');
      const field = colon < 0 ? line : line.slice(0, colon);
      let v = colon < 0 ? '' : line.slice(colon + 1);
      if (v.startsWith(' ')) v = v.slice(1);
      if (field === 'data') event.data = event.data === undefined ? v : `${event.data}\n${v}`;
      else if (field === 'id') event.id = v;
      else if (field === 'event') event.type = v;
    }
  }
}
