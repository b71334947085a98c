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
  refreshing: null,
};

function setLive(mode, error) {
  const live = $('live');
  const text = {
    polling: 'live: polling every second',
    streaming: 'live: event stream',
    lost: `connection lost${error ? ` (${error.message})` : ''} — retrying`,
  }[mode];
  live.textContent = text;
  live.className = `live ${mode}`;
  $('banner').hidden = mode !== 'lost';
  $('banner').textContent = mode === 'lost' ? `Connection to the service lost: the statuses shown may be out of date. ${error ? error.message : ''}` : '';
  if (error instanceof ApiError && error.status === 401) signOut('The token is no longer accepted.');
}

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

/** Re-read every line's status at the time shown; re-render what changed. */
async function refresh() {
  if (state.refreshing) return state.refreshing;
  state.refreshing = (async () => {
    const at = shownTime();
    const answers = await Promise.all(state.lines.map((l) => api.lineStatus(l.id, at)));
    const changed = [];
    for (const answer of answers) {
      for (const s of answer.sections) {
        const key = JSON.stringify([s.recommendation, s.speed_kmh, s.governing, s.covering, s.stale_tracks.map((t) => t.vortex_id)]);
        const before = state.shown.get(s.section_id);
        if (before && before.key === key) continue;
        changed.push({ key, status: s });
      }
    }
    // A section counts as shown only once it is drawn: a failure here is
    // drawn again on the next refresh.
    for (const { key, status: s } of changed) {
      state.map.setStatus(s.section_id, s, await standingSafe(s));
      state.table.setStatus(s.section_id, s);
      state.shown.set(s.section_id, { key, status: s });
    }
    await showVortices(at);
    if (changed.some((c) => c.status.section_id === state.selected)) await select(state.selected);
  })();
  try { await state.refreshing; } finally { state.refreshing = null; }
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
      const key = `${c.radar_id}\u0000${c.vortex_id}`;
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
  state.map = new LineMap($('map'), { onSelect });
  state.map.draw(state.lines);
  state.table = new SectionTable($('sections'), {
    onSelect, lineFilter: $('filter-line'), statusFilter: $('filter-status'),
  });
  state.table.draw(state.lines);
  state.panel = new SectionPanel({ role: who.role, onChanged: () => refresh().catch(showError) });
  legend();
  showSliderTime();
  if (who.role === 'admin') return;
  state.stopLive = startLive({ refresh, onState: setLive });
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
