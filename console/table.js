// The section table: one row per section, sortable by any column (header
// buttons), filtered by line and status; a row is selected with a click or
// Enter / Space. Only rows whose status changed are re-rendered.

import { STATUS, marker } from './map.js';

const ORDER = { STOP: 0, RESTRICT: 1, CONTINUE: 2, clear: 3 };
const SVG = 'http://www.w3.org/2000/svg';

export class SectionTable {
  constructor(table, { onSelect, lineFilter, statusFilter }) {
    this.body = table.tBodies[0];
    this.onSelect = onSelect;
    this.rows = new Map();
    this.sort = { key: 'km', dir: 1 };
    this.lineFilter = lineFilter;
    this.statusFilter = statusFilter;
    for (const b of table.querySelectorAll('th button')) {
      b.addEventListener('click', () => {
        const key = b.dataset.sort;
        this.sort = { key, dir: this.sort.key === key ? -this.sort.dir : 1 };
        for (const th of table.querySelectorAll('th')) th.removeAttribute('aria-sort');
        b.parentElement.setAttribute('aria-sort', this.sort.dir > 0 ? 'ascending' : 'descending');
        this.order();
      });
    }
    lineFilter.addEventListener('change', () => this.filter());
    statusFilter.addEventListener('change', () => this.filter());
  }

  /** One row per section of the line documents. */
  draw(lines) {
    for (const line of lines) {
      const opt = document.createElement('option');
      opt.value = line.id;
      opt.textContent = line.id;
      this.lineFilter.appendChild(opt);
      for (const f of line.line.features) this.addRow(line.id, f);
    }
    this.order();
  }

  addRow(lineId, f) {
    const tr = document.createElement('tr');
    tr.tabIndex = 0;
    tr.dataset.section = f.id;
    tr.dataset.line = lineId;
    tr.dataset.km = f.properties.km_start;
    const cells = [f.id, lineId, `${f.properties.km_start}–${f.properties.km_end}`, '', ''];
    for (const text of cells) {
      const td = document.createElement('td');
      td.textContent = text;
      tr.appendChild(td);
    }
    tr.title = f.properties.name || f.id;
    tr.addEventListener('click', () => this.onSelect(f.id));
    tr.addEventListener('keydown', (e) => {
      if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); this.onSelect(f.id); }
    });
    this.rows.set(f.id, tr);
    this.setStatus(f.id, null);
  }

  /** Show `status` (a SectionStatus or null) in the row of `id`. */
  setStatus(id, status) {
    const tr = this.rows.get(id);
    if (!tr) return;
    const name = status && status.recommendation ? status.recommendation : 'clear';
    tr.dataset.status = name;
    // When the row was last drawn (ms since the epoch): the browser test
    // measures the time from a change to the page with it.
    tr.dataset.shownAt = String(Date.now());
    tr.className = `st-${name.toLowerCase()}`;
    const cell = tr.cells[3];
    cell.replaceChildren();
    const icon = document.createElementNS(SVG, 'svg');
    icon.setAttribute('viewBox', '-1.2 -1.2 2.4 2.4');
    icon.setAttribute('class', 'icon');
    icon.setAttribute('aria-hidden', 'true');
    marker(STATUS[name].shape, icon);
    cell.appendChild(icon);
    const speed = name === 'RESTRICT' && status.speed_kmh != null ? ` ${status.speed_kmh} km/h` : '';
    cell.appendChild(document.createTextNode(` ${name}${speed}`));
    const end = status && status.governing && status.governing.window_end;
    tr.dataset.until = end || '';
    tr.cells[4].textContent = end ? new Date(end).toISOString().slice(11, 16) : '';
    this.filterRow(tr);
  }

  order() {
    const { key, dir } = this.sort;
    const value = (tr) => {
      if (key === 'km') return Number(tr.dataset.km);
      if (key === 'status') return ORDER[tr.dataset.status];
      if (key === 'until') return tr.dataset.until || '~';
      return tr.dataset[key];
    };
    const rows = [...this.rows.values()].sort((a, b) => {
      const va = value(a), vb = value(b);
      const c = va < vb ? -1 : va > vb ? 1 : 0;
      return c !== 0 ? c * dir : Number(a.dataset.km) - Number(b.dataset.km);
    });
    this.body.replaceChildren(...rows);
  }

  filter() {
    for (const tr of this.rows.values()) this.filterRow(tr);
  }

  filterRow(tr) {
    const line = this.lineFilter.value, status = this.statusFilter.value;
    tr.hidden = (line && tr.dataset.line !== line) || (status && tr.dataset.status !== status);
  }

  select(id) {
    for (const [sid, tr] of this.rows) tr.setAttribute('aria-selected', sid === id ? 'true' : 'false');
  }
}
