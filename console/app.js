// The console's entry module: sign-in, the role's capabilities, loading
// the lines, refreshing statuses and vortices (re-rendering only what
// changed), the time slider, the audit verification.

import { api, storedToken, storeToken, forgetToken, ApiError } from './api.js';
import { LineMap, STATUS, marker } from './map.js';
import { SectionTable } from './table.js';
import { SectionPanel } from './panel.js';
import { startLive } from './live.js';

const $ = (id) => document.getElementById(id);
const SVG = 'http://www.w3.org/2000/svg';

/** What each role may do here (operations.md §7). */
const MAY = {
  operator: 'Operator: you may read sections, statuses and decisions.',
  dispatcher: 'Dispatcher: you may read everything operational and release a decision (with a reason, after a confirmation).',
  auditor: 'Auditor: you may read decisions, verify the audit chain and replay a decision.',
  admin: 'Administrator: you may read the lines; statuses and decisions are for operators, dispatchers and auditors.',
};

const state = {
  role: null,
  lines: [],
  features: new Map(),
  shown: new Map(),
  records: new Map(),
  selected: null,
  stopLive: null,
  /** Sections named by events, to be read again. */
  pending: new Set(),
  /** The newest dynamic-check progress per vortex (from the events). */
  checks: new Map(),
  /** The timer that reads the pending sections again after a failure. */
  retry: null,
};

function setLive(mode, error) {
  const live = $('live');
  const text = {
    polling: 'live: polling every second (no event stream)',
    streaming: 'live: event stream',
    lost: `connection lost${error ? ` (${error.message})` : ''} — retrying`,
  }[mode];
  live.textContent = text;
  live.className = `live ${mode}`;
  live.dataset.state = mode;
  $('banner').hidden = mode !== 'lost';
  $('banner').textContent = mode === 'lost' ? `Connection to the service lost: the statuses shown may be out of date. ${error ? error.message : ''}` : '';
  if (error instanceof ApiError && error.status === 401) signOut('The token is no longer accepted.');
  // Back on the stream: read what an event named while a read failed.
  if (mode === 'streaming') readPending().catch(() => {});
}

/** The key of a vortex (anything with `radar_id` and `vortex_id`). */
const vortexKey = (v) => `${v.radar_id}\u0000${v.vortex_id}`;

/** The time the slider shows: null for now, else a Date. */
function shownTime() {
  const minutes = Number($('slider').value);
  return minutes === 0 ? null : new Date(Math.floor(Date.now() / 1000) * 1000 + minutes * 60000);
}

function showSliderTime() {
  const at = shownTime();
  $('slider-time').textContent = at
    ? `now + ${$('slider').value} min (${at.toISOString().slice(11, 19)} UTC)`
    : 'now';
}

/** Tasks that read and draw statuses run one after the other. */
let queue = Promise.resolve();
function serial(task) {
  const run = queue.then(task);
  queue = run.catch(() => {});
  return run;
}

/** Draw `statuses` (SectionStatus answers): only the sections whose status changed. */
async function apply(statuses) {
  const changed = [];
  for (const s of statuses) {
    const key = JSON.stringify([s.recommendation, s.speed_kmh, s.governing, s.covering, s.stale_tracks.map((t) => t.vortex_id)]);
    const before = state.shown.get(s.section_id);
    if (before && before.key === key) continue;
    changed.push({ key, status: s });
  }
  // A section counts as shown only once it is drawn: a failure here is
  // drawn again on the next read.
  for (const { key, status: s } of changed) {
    state.map.setStatus(s.section_id, s, await standingSafe(s));
    state.table.setStatus(s.section_id, s);
    state.shown.set(s.section_id, { key, status: s });
  }
  await showVortices(shownTime());
  if (changed.some((c) => c.status.section_id === state.selected)) await select(state.selected);
}

/** Re-read every line's status at the time shown (`GET /v1/status`). */
function refresh() {
  return serial(async () => {
    const at = shownTime();
    const answers = await Promise.all(state.lines.map((l) => api.lineStatus(l.id, at)));
    await apply(answers.flatMap((a) => a.sections));
  });
}

/**
 * Re-read the sections events named (`GET /v1/sections/{id}/status`); on
 * a failure they stay pending and are read again a second later.
 */
function readPending() {
  return serial(async () => {
    const ids = [...state.pending];
    state.pending.clear();
    if (!ids.length) return;
    const at = shownTime();
    try {
      await apply(await Promise.all(ids.map((id) => api.sectionStatus(id, at))));
    } catch (e) {
      for (const id of ids) state.pending.add(id);
      if (!state.retry) {
        state.retry = setTimeout(() => {
          state.retry = null;
          readPending().catch(() => {});
        }, 1000);
      }
      throw e;
    }
  });
}

/**
 * A batch of events from the stream: shown in the event list; the
 * sections they name are read again (every section when the time shown is
 * not now: a decision may change any prediction); a dynamic check's
 * progress is kept for the panel.
 */
async function onEvents(events) {
  let all = false;
  let panel = false;
  for (const e of events) {
    showEvent(e);
    if (e.type.startsWith('dynamic_check.')) {
      state.checks.set(vortexKey(e.payload), e.payload);
      const g = state.selected && state.shown.get(state.selected)?.status.governing;
      panel ||= Boolean(g && g.radar_id === e.payload.radar_id && g.vortex_id === e.payload.vortex_id);
    }
    if (e.type === 'vortex.stale') all = true;
    if (!e.section_id) continue;
    if (e.type === 'section.status_changed' || e.type.startsWith('decision.')) {
      if (shownTime() === null) state.pending.add(e.section_id); else all = true;
    }
  }
  if (all) await refresh();
  await readPending();
  // The open panel shows the check's progress.
  if (panel && state.selected) await select(state.selected);
}

/** How far back the page looks for dynamic checks when it starts, in events. */
const RECENT_EVENTS = 1000;

/**
 * The dynamic checks among the last events before `newest` (one page of
 * the log): only an escalation's record names its check, so the page
 * learns of a check that escalated nothing from its events alone.
 */
async function recent(newest) {
  const types = 'dynamic_check.progress,dynamic_check.finished';
  const after = Math.max(0, newest - RECENT_EVENTS);
  const page = await api.events(after, RECENT_EVENTS, types);
  for (const e of page.events) state.checks.set(vortexKey(e.payload), e.payload);
}

/** The event list: newest first, the last 50. */
function showEvent(e) {
  const list = $('events');
  const li = document.createElement('li');
  li.dataset.eventId = e.id;
  li.dataset.type = e.type;
  if (e.section_id) li.dataset.section = e.section_id;
  const p = e.payload;
  const word = (st) => (st.recommendation ? `${st.recommendation}${st.speed_kmh != null ? ` ${st.speed_kmh} km/h` : ''}` : 'clear');
  const what = {
    'section.status_changed': () => `${p.section_id}: ${word(p.old)} → ${word(p.new)}`,
    'track.received': () => `vortex ${p.vortex_id}: ${p.decision_ids.length} decisions`,
    'vortex.stale': () => `vortex ${p.vortex_id}: no scan since ${p.newest_scan_at.slice(11, 19)}`,
    'subscription.failing': () => `webhook ${p.subscription_id}: failing since ${p.failing_since.slice(11, 19)}, stuck at #${p.event_id}`,
    'subscription.recovered': () => `webhook ${p.subscription_id}: delivering again from #${p.event_id}`,
  }[e.type];
  const detail = what ? what()
    : e.type.startsWith('dynamic_check.') ? `vortex ${p.vortex_id}: ${p.state}, ${p.sections_checked} of ${p.sections_total} sections, ${p.escalations} escalations`
      : `${e.section_id || ''} ${p.recommendation || ''}${p.speed_kmh != null ? ` ${p.speed_kmh} km/h` : ''}`;
  li.textContent = `#${e.id} ${e.effective_at.slice(11, 19)} ${e.type} ${detail}`;
  list.prepend(li);
  while (list.children.length > 50) list.lastElementChild.remove();
}

/** A decision record, read once (records never change). */
async function record(id) {
  if (!state.records.has(id)) state.records.set(id, await api.decision(id));
  return state.records.get(id);
}

/** Whether the governing decision says a standing train is safe there. */
async function standingSafe(s) {
  if (!s.governing || s.governing.kind === 'release') return false;
  const r = await record(s.governing.decision_id);
  // Only a quasi-static evaluation says so (a lost-vortex record has none).
  return Boolean(r.record.assessment?.section?.evaluation?.standing_safe);
}

/**
 * The vortices of the decisions covering any section, each drawn from the
 * newest of its decisions whose record has a corridor (a recommendation's;
 * a lost-vortex record has none).
 */
async function showVortices(at) {
  const byVortex = new Map();
  for (const { status } of state.shown.values()) {
    for (const c of status.covering) {
      if (c.kind === 'release') continue;
      const key = vortexKey(c);
      if (!byVortex.has(key)) byVortex.set(key, new Map());
      byVortex.get(key).set(c.decision_id, c);
    }
  }
  const vortices = [];
  for (const decisions of byVortex.values()) {
    const newestFirst = [...decisions.values()].sort((a, b) => (a.observed_at < b.observed_at ? 1 : -1));
    for (const c of newestFirst) {
      const r = await record(c.decision_id);
      const track = r.record.inputs?.track;
      const corridor = r.record.assessment?.corridor;
      if (track && corridor) {
        vortices.push({ track, corridor });
        break;
      }
    }
  }
  // Redrawn when the vortices or the time shown change, and every 10 s
  // while the time shown is now (the vortex moves on).
  const when = at ? at.getTime() : Math.floor(Date.now() / 10000);
  const key = JSON.stringify([vortices.map((v) => [v.track.vortex_id, v.track.observed_at]), when]);
  if (key !== state.vortexKey) {
    state.vortexKey = key;
    state.map.setVortices(vortices, at);
  }
}

async function select(id) {
  state.selected = id;
  state.table.select(id);
  const shown = state.shown.get(id);
  await state.panel.show(id, state.features.get(id), shown ? shown.status : null);
}

function legend() {
  const ul = $('legend');
  for (const [name, s] of Object.entries(STATUS)) {
    const li = document.createElement('li');
    li.className = `st-${name.toLowerCase()}`;
    const icon = document.createElementNS(SVG, 'svg');
    icon.setAttribute('viewBox', '-1.2 -1.2 2.4 2.4');
    icon.setAttribute('class', 'icon');
    icon.setAttribute('aria-hidden', 'true');
    marker(s.shape, icon);
    li.append(icon, ` ${s.label}: ${s.note}`);
    ul.appendChild(li);
  }
  const more = [['H', 'standing train safe (holding place)'], ['◯', 'vortex, its predicted path and corridor']];
  for (const [sym, text] of more) {
    const li = document.createElement('li');
    li.textContent = `${sym} ${text}`;
    ul.appendChild(li);
  }
}

async function startConsole(who) {
  state.role = who.role;
  $('who').textContent = `${who.name} (${who.role})`;
  $('may').textContent = MAY[who.role];
  $('signin').hidden = true;
  $('console').hidden = false;
  $('sign-out').hidden = false;
  $('audit').hidden = who.role !== 'auditor';
  const list = await api.lines();
  state.lines = await Promise.all(list.map((l) => api.line(l.id)));
  for (const l of state.lines) for (const f of l.line.features) state.features.set(f.id, f);
  const onSelect = (id) => select(id).catch(showError);
  const tiles = document.querySelector('meta[name="tg-tile-url"]');
  state.map = new LineMap($('map'), { onSelect, tileUrl: tiles && tiles.content });
  state.map.draw(state.lines);
  state.table = new SectionTable($('sections'), {
    onSelect, lineFilter: $('filter-line'), statusFilter: $('filter-status'),
  });
  state.table.draw(state.lines);
  state.panel = new SectionPanel({
    role: who.role,
    onChanged: () => refresh().catch(showError),
    checkOf: (g) => state.checks.get(vortexKey(g)),
  });
  legend();
  showSliderTime();
  if (who.role === 'admin') return;
  state.stopLive = startLive({ refresh, recent, onEvents, onState: setLive });
  // The vortices move on while the time shown is now (no request: the
  // records are read already).
  setInterval(() => showVortices(shownTime()).catch(showError), 10000);
}

function showError(e) {
  $('banner').hidden = false;
  $('banner').textContent = e.message;
}

async function signIn(token) {
  storeToken(token);
  let who;
  try {
    who = await api.whoami();
  } catch (e) {
    forgetToken();
    $('signin-error').textContent = e instanceof ApiError && e.status === 401
      ? 'This token is not accepted.' : `Sign-in failed: ${e.message}`;
    return;
  }
  $('signin-error').textContent = '';
  await startConsole(who).catch(showError);
}

function signOut(message) {
  forgetToken();
  if (state.stopLive) state.stopLive();
  // A fresh page: nothing of the session stays in memory.
  sessionStorage.setItem('tornado-guard.signout', message || '');
  location.reload();
}

function bind() {
  $('signin-form').addEventListener('submit', (e) => {
    e.preventDefault();
    signIn($('token').value.trim());
    $('token').value = '';
  });
  $('sign-out').addEventListener('click', () => signOut('Signed out.'));
  $('slider').addEventListener('input', () => {
    showSliderTime();
    refresh().catch(showError);
  });
  $('now').addEventListener('click', () => {
    $('slider').value = 0;
    showSliderTime();
    refresh().catch(showError);
  });
  $('zoom-in').addEventListener('click', () => state.map.zoom(1.25));
  $('zoom-out').addEventListener('click', () => state.map.zoom(0.8));
  $('zoom-fit').addEventListener('click', () => state.map.fit());
  $('verify').addEventListener('click', async () => {
    $('verify-result').textContent = 'Verifying…';
    try {
      const v = await api.verify();
      $('verify-result').textContent = `Chain ${v.status}: ${v.verified} links verified, ${v.receipts_checked} receipts and ${v.master_versions_checked} master-data versions checked; last hash ${v.last_hash}.`
        + (v.first_broken ? ` First broken link: ${JSON.stringify(v.first_broken)}.` : '')
        + (v.coverage_faults.length ? ` Faults: ${v.coverage_faults.join('; ')}.` : '');
    } catch (e) {
      $('verify-result').textContent = `Verification failed: ${e.message}`;
    }
  });
}

bind();
const farewell = sessionStorage.getItem('tornado-guard.signout');
if (farewell !== null) {
  sessionStorage.removeItem('tornado-guard.signout');
  $('signin-error').textContent = farewell;
}
if (storedToken()) signIn(storedToken());
