// Live updates, behind one interface:
// `startLive({ refresh, recent, onEvents, onState })`.
//
// The page reads the service's event stream (`GET /v1/events` with
// `Accept: text/event-stream`, docs/events.md) with fetch() — EventSource
// cannot send the Authorization header — and hands every batch of events
// to `onEvents`. It starts from the newest event there is (after one full
// `refresh()`, and `recent(newest)` for what the page wants of the events
// before), and after a loss it reconnects with `Last-Event-ID`: the
// service then sends exactly the events it missed, so nothing changed
// while the connection was down goes unseen. Only when the service has no
// stream (404, a build without it) does the page poll: `refresh()` every
// second. `onState` hears 'streaming' | 'polling' | 'lost' (with the error).

import { call, storedToken, ApiError } from './api.js';

const POLL_MS = 1000;
const RECONNECT_MS = 1000;
/** Events arriving within this of each other are handed over as one batch. */
const BATCH_MS = 50;

/** Start live updates; returns a function that stops them. */
export function startLive(page) {
  const control = { stopped: false, abort: new AbortController() };
  run(control, page);
  return () => {
    control.stopped = true;
    control.abort.abort();
  };
}

const delay = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** Stream (reconnecting after a loss), or poll when there is no stream. */
async function run(control, { refresh, recent, onEvents, onState }) {
  let lastId = null;
  while (!control.stopped) {
    try {
      if (lastId === null) {
        const head = await newestEventId();
        if (head === null) return poll(control, refresh, onState);
        await Promise.all([refresh(), recent(head)]);
        lastId = head;
      }
      const r = await openStream(lastId, control.abort.signal);
      if (r.status === 404) return poll(control, refresh, onState);
      if (!r.ok || !r.body) throw new ApiError(r.status, null);
      onState('streaming');
      const batch = batcher(onEvents, (e) => onState('lost', e));
      await readEvents(r.body, (event) => {
        if (event.id !== undefined) lastId = event.id;
        if (event.data !== undefined) batch(JSON.parse(event.data));
      });
      throw new Error('the event stream ended');
    } catch (e) {
      if (control.stopped) return;
      onState('lost', e);
      await delay(RECONNECT_MS);
    }
  }
}

/** The stream of the events after `lastId`. */
function openStream(lastId, signal) {
  return fetch('/v1/events', {
    headers: {
      Authorization: `Bearer ${storedToken()}`,
      Accept: 'text/event-stream',
      'Last-Event-ID': String(lastId),
    },
    signal,
    cache: 'no-store',
  });
}

/** Whether the log holds an event with an id above `after`. */
async function anyAfter(after) {
  const page = await call(`/v1/events?after=${after}&limit=1`);
  return page.events.length > 0;
}

/**
 * The id of the newest event (0: none yet), or null when the service has
 * no event stream (404). Ids increase in commit order, so "an event after
 * x" is true below the newest id and false from it on: doubling x, then
 * bisecting, finds it in O(log n) one-event pages.
 */
async function newestEventId() {
  try {
    if (!(await anyAfter(0))) return 0;
  } catch (e) {
    if (e instanceof ApiError && e.status === 404) return null;
    throw e;
  }
  let lo = 0, hi = 1; // an event after lo; none after hi (once found)
  while (await anyAfter(hi)) [lo, hi] = [hi, hi * 2];
  while (hi - lo > 1) {
    const mid = Math.floor((lo + hi) / 2);
    if (await anyAfter(mid)) lo = mid; else hi = mid;
  }
  return hi;
}

/** Collect events and hand them to `onEvents` as one batch a moment later. */
function batcher(onEvents, onError) {
  let pending = [];
  return (event) => {
    pending.push(event);
    if (pending.length > 1) return;
    setTimeout(() => {
      const events = pending;
      pending = [];
      Promise.resolve().then(() => onEvents(events)).catch(onError);
    }, BATCH_MS);
  };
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

/**
 * Parse `text/event-stream` (WHATWG HTML §9.2.6): events end at a blank
 * line; `id:`, `event:` and `data:` fields; lines starting ':' are comments
 * (the service's heartbeats).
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
