// The section panel: the status at the time shown, its reasons and window,
// the governing rolling stock with D_HBN and U_cr at line speed and at the
// recommended speed, the decision id and audit hash, the dynamic check of an
// escalation, the section's decision history; release (dispatchers, after a
// confirmation) and replay (auditors).

import { api } from './api.js';
import { STATUS, marker } from './map.js';

const SVG = 'http://www.w3.org/2000/svg';
const $ = (id) => document.getElementById(id);

function node(tag, text, attrs = {}) {
  const e = document.createElement(tag);
  if (text !== undefined && text !== null) e.textContent = text;
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
}

const fixed = (x, digits) => (x === null || x === undefined ? '—' : Number(x).toFixed(digits));
/** A time as UTC, `YYYY-MM-DD HH:MM:SS UTC`. */
export const time = (t) => (t ? `${new Date(t).toISOString().slice(0, 19).replace('T', ' ')} UTC` : 'open');

/** The badge of a status: shape and word, never colour alone. */
export function badge(status) {
  const name = status && status.recommendation ? status.recommendation : 'clear';
  const b = node('span', null, { class: `badge st-${name.toLowerCase()}` });
  const icon = document.createElementNS(SVG, 'svg');
  icon.setAttribute('viewBox', '-1.2 -1.2 2.4 2.4');
  icon.setAttribute('class', 'icon');
  icon.setAttribute('aria-hidden', 'true');
  marker(STATUS[name].shape, icon);
  b.appendChild(icon);
  const speed = name === 'RESTRICT' && status.speed_kmh != null ? ` ${status.speed_kmh} km/h` : '';
  b.appendChild(document.createTextNode(` ${name}${speed}`));
  return b;
}

/** A definition list of [term, value] pairs (values: text or nodes). */
function facts(pairs) {
  const dl = node('dl', null, { class: 'facts' });
  for (const [k, v] of pairs) {
    dl.appendChild(node('dt', k));
    const dd = node('dd');
    if (v instanceof Node) dd.appendChild(v); else dd.textContent = v;
    dl.appendChild(dd);
  }
  return dl;
}

/**
 * The rolling-stock table of a quasi-static evaluation: one column per
 * rolling stock, one row per quantity (narrow enough for the panel).
 */
function stockTable(evaluation) {
  const stock = evaluation.rolling_stock || [];
  const t = node('table', null, { class: 'stock', id: 'stock' });
  t.appendChild(node('caption', 'RTRI detailed equation (D_ops = 0.8)'));
  const head = node('tr');
  head.appendChild(node('th', 'Rolling stock', { scope: 'col' }));
  for (const r of stock) head.appendChild(node('th', r.rolling_stock_id, { scope: 'col' }));
  t.appendChild(node('thead')).appendChild(head);
  const body = t.appendChild(node('tbody'));
  const speed = (r) => (r.speed_kmh != null ? `${r.speed_kmh} km/h` : r.recommendation === 'STOP' ? 'standstill' : 'line speed');
  const rows = [
    ['Verdict', null, (r) => `${r.recommendation}${r.speed_kmh != null ? ` ${r.speed_kmh} km/h` : ''}`],
    ['Line speed, km/h', null, (r) => fixed(r.evaluated_line_speed_kmh, 0)],
    ['D_HBN at line speed', 'd-hbn-line', (r) => fixed(r.d_hbn_line_speed, 3)],
    ['D_HBN at recommended speed', 'd-hbn-rec', (r) => `${fixed(r.d_hbn_recommended, 3)} (${speed(r)})`],
    ['U_cr at line speed, m/s', 'u-cr-line', (r) => fixed(r.u_cr_line_speed_ms, 1)],
    ['U_cr at recommended speed, m/s', 'u-cr-rec', (r) => fixed(r.u_cr_recommended_ms, 1)],
    ['Worst wind direction, °', null, (r) => fixed(r.worst_direction_deg, 0)],
  ];
  for (const [label, cls, value] of rows) {
    const tr = body.appendChild(node('tr'));
    tr.appendChild(node('th', label, { scope: 'row' }));
    for (const r of stock) {
      const td = node('td', value(r), { class: `num ${cls || ''}`.trim() });
      td.dataset.rollingStock = r.rolling_stock_id;
      tr.appendChild(td);
    }
  }
  return t;
}

export class SectionPanel {
  constructor({ role, onChanged, checkOf }) {
    this.role = role;
    this.onChanged = onChanged;
    this.checkOf = checkOf;
    this.sectionId = null;
    this.governing = null;
    $('panel-close').addEventListener('click', () => this.close());
    $('panel').addEventListener('keydown', (e) => { if (e.key === 'Escape') this.close(); });
    $('release').addEventListener('click', () => this.askRelease());
    $('replay').addEventListener('click', () => this.replay());
    $('confirm-cancel').addEventListener('click', () => $('confirm').close('cancel'));
    $('confirm-ok').addEventListener('click', () => $('confirm').close('ok'));
    $('confirm').addEventListener('close', () => {
      if ($('confirm').returnValue === 'ok') this.release();
    });
  }

  /** Close the panel; the focus goes back where it was when it opened. */
  close() {
    this.sectionId = null;
    $('panel').hidden = true;
    if (this.opener && this.opener.isConnected) this.opener.focus();
    this.opener = null;
  }

  /** Show section `id` (its `feature`) at `status`; reads its decisions. */
  async show(id, feature, status) {
    const first = this.sectionId !== id;
    if (first && !$('panel').contains(document.activeElement)) this.opener = document.activeElement;
    this.sectionId = id;
    this.governing = status && status.governing;
    $('panel').hidden = false;
    $('panel-title').textContent = `${id} ${feature.properties.name || ''}`;
    const [record, history] = await Promise.all([
      this.governing ? api.decision(this.governing.decision_id) : null,
      api.history(id),
    ]);
    if (this.sectionId !== id) return;
    const body = $('panel-body');
    body.replaceChildren(...this.summary(status, record));
    const check = this.checkId(record);
    if (check) body.appendChild(await this.dynamic(check, id));
    this.showHistory(history.decisions);
    const releasable = this.role === 'dispatcher' && this.governing && this.governing.kind !== 'release';
    $('release-box').hidden = !releasable;
    $('replay-box').hidden = !(this.role === 'auditor' && this.governing);
    if (first) {
      $('release-result').textContent = '';
      $('replay-result').textContent = '';
      $('panel').focus({ preventScroll: true });
    }
  }

  summary(status, record) {
    const out = [node('p', null, { class: 'status-line' })];
    out[0].appendChild(badge(status));
    const g = status && status.governing;
    if (!g) {
      out.push(node('p', 'No decision covers this section at this time.'));
      return out;
    }
    const reasons = node('ul', null, { class: 'reasons', id: 'reasons' });
    for (const r of g.reasons) reasons.appendChild(node('li', r));
    out.push(node('h3', 'Reasons'), reasons);
    const assessment = record && record.record.assessment;
    out.push(facts([
      ['Window', `${time(g.window_start)} – ${g.window_end ? time(g.window_end).slice(11) : 'open'}`],
      ['Governing rolling stock', g.governing_rolling_stock || '—'],
      ['Vortex', `${g.vortex_id} (radar ${g.radar_id}), observed ${time(g.observed_at)}`],
      ['Decision', node('code', g.decision_id, { id: 'decision-id' })],
      ['Kind', (record ? record.record.kind : g.kind) + (g.amends ? ` (amends ${g.amends})` : '')],
      ['Audit hash', node('code', record ? record.hash : '—', { id: 'audit-hash', class: 'hash' })],
    ]));
    if (status.stale_tracks && status.stale_tracks.length) {
      const s = status.stale_tracks.map((t) => `${t.vortex_id} (${Math.round(t.age_s)} s old)`).join(', ');
      out.push(node('p', `Stale tracks: ${s}`, { class: 'error' }));
    }
    const evaluation = assessment && assessment.section && assessment.section.evaluation;
    if (evaluation) out.push(stockTable(evaluation));
    return out;
  }

  /**
   * The dynamic check of the governing decision: the one that stored it
   * (an escalation), else the newest the event stream reported for its
   * vortex (a check still running, or one that escalated nothing).
   */
  checkId(record) {
    if (record && record.record.kind === 'escalation') return record.record.dynamic_check_id;
    const reported = this.governing && this.checkOf(this.governing);
    return reported ? reported.check_id : null;
  }

  /** A dynamic check's progress and its results for section `id`. */
  async dynamic(checkId, id) {
    const box = node('section', null, { class: 'dynamic', id: 'dynamic' });
    box.appendChild(node('h3', 'Dynamic check (42-DOF)'));
    try {
      const check = await api.dynamicCheck(checkId);
      const mine = (check.sections || []).find((s) => s.section_id === id);
      box.appendChild(facts([
        ['State', `${check.state}${check.overdue ? ' (overdue)' : ''}`],
        ['Progress', `${(check.sections || []).length} of ${check.sections_total} sections, ${check.simulations} simulations`],
        ['Escalations', `${(check.escalations || []).length}${mine ? (mine.escalated ? ', this section escalated' : ', not this section') : ''}`],
        ['D_max here', mine ? fixed(mine.d_max, 3) : '—'],
        ['DAF here', mine ? fixed(mine.daf, 3) : '—'],
      ]));
    } catch (e) {
      box.appendChild(node('p', `Dynamic check unavailable: ${e.message}`, { class: 'error' }));
    }
    return box;
  }

  showHistory(decisions) {
    const list = $('history');
    list.replaceChildren();
    for (const d of [...decisions].reverse()) {
      const r = d.record;
      const speed = r.speed_kmh != null ? ` ${r.speed_kmh} km/h` : '';
      const what = r.kind === 'release' ? `RELEASE (${r.reason})` : `${r.recommendation || r.kind}${speed}`;
      list.appendChild(node('li', `#${d.seq} ${time(r.created_at)} — ${what} — ${r.kind}, vortex ${r.vortex_id || '—'}`));
    }
    if (!decisions.length) list.appendChild(node('li', 'No decision stored for this section.'));
  }

  askRelease() {
    const reason = $('release-reason').value.trim();
    if (!reason) {
      $('release-result').textContent = 'A release needs a reason.';
      $('release-reason').focus();
      return;
    }
    $('confirm-text').textContent =
      `Release decision ${this.governing.decision_id} (${this.governing.recommendation}) on ${this.sectionId}? Reason: “${reason}”. The release is stored in the audit chain.`;
    $('confirm').showModal();
  }

  async release() {
    const reason = $('release-reason').value.trim();
    try {
      const r = await api.release(this.governing.decision_id, reason);
      $('release-result').textContent = `Released: decision ${r.record.id}, audit hash ${r.hash}.`;
      $('release-reason').value = '';
      this.onChanged();
    } catch (e) {
      $('release-result').textContent = `Not released: ${e.message}`;
    }
  }

  async replay() {
    $('replay-result').textContent = 'Replaying…';
    try {
      const r = await api.replay(this.governing.decision_id);
      $('replay-result').textContent = r.identical
        ? `Replay identical (stored ${r.stored_model.software}, replayed ${r.replay_model.software}).`
        : `Replay differs at ${r.differences.map((d) => d.pointer).join(', ')}.`;
    } catch (e) {
      $('replay-result').textContent = `Replay failed: ${e.message}`;
    }
  }
}
