// The map: line GeoJSON and vortex corridors drawn as SVG, hand-written
// (no map library is vendored; no tile server is needed).
//
// Projection: equirectangular about the lines' mean latitude φ₀, in metres:
//   x = R·(λ − λ₀)·cos φ₀,  y = −R·(φ − φ₀)   (R = 6 371 008.8 m, angles in rad)
// Over a line's extent (tens of km) its scale error is below 1 %.
// Zoom and pan change the viewBox (wheel, drag, + / − buttons, arrow keys).
//
// Optional map tiles (`--console-tile-url`): XYZ Web Mercator tiles, each
// drawn as an SVG image on the rectangle its corners project to, under
// everything else. Within one tile (at the zoom chosen, a few km) the
// difference between Mercator and this projection is far below a pixel.

const SVG = 'http://www.w3.org/2000/svg';
const R = 6371008.8;
const RAD = Math.PI / 180;

/** Status shapes: a status is never shown by colour alone. */
export const STATUS = {
  STOP: { label: 'STOP', shape: 'square', note: 'no train may run' },
  RESTRICT: { label: 'RESTRICT', shape: 'triangle', note: 'run at most the speed shown' },
  CONTINUE: { label: 'CONTINUE', shape: 'circle', note: 'assessed: may run at line speed' },
  clear: { label: 'clear', shape: 'none', note: 'no decision covers it' },
};

function el(name, attrs = {}, parent) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

/** Points of a marker shape of radius 1 centred on 0,0, or null. */
function shapePoints(shape) {
  const ring = (n, phase) => Array.from({ length: n }, (_, i) => {
    const a = phase + (2 * Math.PI * i) / n;
    return `${Math.cos(a).toFixed(3)},${Math.sin(a).toFixed(3)}`;
  }).join(' ');
  if (shape === 'square') return ring(4, Math.PI / 4);
  if (shape === 'triangle') return ring(3, -Math.PI / 2);
  return null;
}

/** A marker element of `shape` (radius 1) in `parent`. */
export function marker(shape, parent) {
  if (shape === 'circle') return el('circle', { r: 1, class: 'shape' }, parent);
  const points = shapePoints(shape);
  if (points) return el('polygon', { points, class: 'shape' }, parent);
  return el('rect', { x: -0.5, y: -0.5, width: 1, height: 1, class: 'shape none' }, parent);
}

export class LineMap {
  constructor(svg, { onSelect, tileUrl }) {
    this.svg = svg;
    this.onSelect = onSelect;
    this.tileUrl = tileUrl || null;
    this.tileKey = null;
    this.sections = new Map();
    this.bounds = null;
    this.origin = null;
    this.view = [0, 0, 1, 1];
    this.base = el('g', { class: 'sections' }, svg);
    this.vortexLayer = el('g', { class: 'vortices' }, svg);
    svg.insertBefore(this.vortexLayer, this.base);
    if (this.tileUrl) {
      this.tileLayer = el('g', { class: 'tiles' }, svg);
      svg.insertBefore(this.tileLayer, this.vortexLayer);
    }
    this.labels = el('g', { class: 'labels' }, svg);
    this.bindZoom();
  }

  /** x, y in metres of [lon, lat]. */
  project([lon, lat]) {
    const [lon0, lat0] = this.origin;
    return [R * (lon - lon0) * RAD * Math.cos(lat0 * RAD), -R * (lat - lat0) * RAD];
  }

  /** [lon, lat] of x, y in metres (the inverse of `project`). */
  unproject([x, y]) {
    const [lon0, lat0] = this.origin;
    return [lon0 + x / (R * Math.cos(lat0 * RAD)) / RAD, lat0 - y / R / RAD];
  }

  /**
   * Draw the tiles covering the view (with a margin) at the zoom whose
   * ground resolution, 2πR·cos φ₀ / (256·2^z) m per pixel, is nearest the
   * view's.
   */
  drawTiles() {
    if (!this.tileUrl || !this.origin) return;
    const circumference = 2 * Math.PI * R * Math.cos(this.origin[1] * RAD);
    const z = Math.max(0, Math.min(19, Math.round(Math.log2(circumference / (256 * this.metresPerPixel())))));
    const [x, y, w, h] = this.view;
    const [west, north] = this.unproject([x - w / 2, y - h / 2]);
    const [east, south] = this.unproject([x + 1.5 * w, y + 1.5 * h]);
    const [x0, x1] = [Math.floor(tileX(west, z)), Math.floor(tileX(east, z))];
    const [y0, y1] = [Math.floor(tileY(north, z)), Math.floor(tileY(south, z))];
    const key = `${z}/${x0}/${x1}/${y0}/${y1}`;
    if (key === this.tileKey || (x1 - x0 + 1) * (y1 - y0 + 1) > 200) return;
    this.tileKey = key;
    this.tileLayer.replaceChildren();
    for (let tx = x0; tx <= x1; tx++) {
      for (let ty = y0; ty <= y1; ty++) {
        const [left, top] = this.project([tileLon(tx, z), tileLat(ty, z)]);
        const [right, bottom] = this.project([tileLon(tx + 1, z), tileLat(ty + 1, z)]);
        const href = this.tileUrl.replace('{z}', z).replace('{x}', tx).replace('{y}', ty);
        el('image', { href, x: left, y: top, width: right - left, height: bottom - top, preserveAspectRatio: 'none' }, this.tileLayer);
      }
    }
  }

  /** Draw every section of the line documents `lines` ({id, line: GeoJSON}). */
  draw(lines) {
    const coords = lines.flatMap((l) => l.line.features.flatMap((f) => f.geometry.coordinates));
    const mean = (i) => coords.reduce((s, c) => s + c[i], 0) / coords.length;
    this.origin = [mean(0), mean(1)];
    const xs = [], ys = [];
    for (const line of lines) {
      for (const f of line.line.features) {
        const pts = f.geometry.coordinates.map((c) => this.project(c));
        pts.forEach(([x, y]) => { xs.push(x); ys.push(y); });
        this.drawSection(line.id, f, pts);
      }
    }
    this.bounds = [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
    this.fit();
  }

  drawSection(lineId, feature, pts) {
    const g = el('g', { class: 'section st-clear', 'data-section': feature.id }, this.base);
    el('polyline', { points: pts.map((p) => p.join(',')).join(' '), class: 'casing' }, g);
    el('polyline', { points: pts.map((p) => p.join(',')).join(' '), class: 'track' }, g);
    const mid = pts[Math.floor(pts.length / 2)];
    const mark = el('g', { class: 'marker' }, g);
    mark.dataset.x = mid[0];
    mark.dataset.y = mid[1];
    const label = el('text', { class: 'label', 'data-section': feature.id }, this.labels);
    label.dataset.x = mid[0];
    label.dataset.y = mid[1];
    const hold = el('text', { class: 'holding', 'data-section': feature.id }, this.labels);
    hold.dataset.x = mid[0];
    hold.dataset.y = mid[1];
    g.addEventListener('click', () => this.onSelect(feature.id));
    this.sections.set(feature.id, { g, mark, label, hold, lineId });
    this.setStatus(feature.id, null, false);
  }

  /** Show `status` (a SectionStatus or null) on section `id`. */
  setStatus(id, status, standingSafe) {
    const s = this.sections.get(id);
    if (!s) return;
    const name = status && status.recommendation ? status.recommendation : 'clear';
    s.g.setAttribute('class', `section st-${name.toLowerCase()}`);
    s.mark.replaceChildren();
    marker(STATUS[name].shape, s.mark);
    const speed = name === 'RESTRICT' && status.speed_kmh != null ? ` ${status.speed_kmh} km/h` : '';
    s.label.textContent = name === 'clear' ? id : `${id} ${name}${speed}`;
    s.label.setAttribute('class', `label st-${name.toLowerCase()}`);
    s.hold.textContent = standingSafe ? 'H' : '';
    this.place();
  }

  /** Draw the vortices: position now, predicted path and corridor at `at`. */
  setVortices(vortices, at) {
    this.vortexLayer.replaceChildren();
    for (const t of this.labels.querySelectorAll('.vortex-label')) t.remove();
    for (const v of vortices) this.drawVortex(v, at);
    this.place();
  }

  drawVortex({ track, corridor }, at) {
    const g = el('g', { class: 'vortex' }, this.vortexLayer);
    const t0 = Date.parse(track.observed_at);
    const along = vortexPath(track, corridor.horizon_s);
    const start = this.project(along[0].lonlat);
    // The corridor: the disc of radius r(τ) = r_wind + r₀ + σ·τ swept along the path.
    const swept = el('g', { class: 'corridor' }, g);
    for (const p of along) {
      const [x, y] = this.project(p.lonlat);
      const r = corridor.wind_radius_m + corridor.position_uncertainty_m + corridor.uncertainty_growth_ms * p.tau;
      el('circle', { cx: x, cy: y, r }, swept);
    }
    el('polyline', { class: 'path', points: along.map((p) => this.project(p.lonlat).join(',')).join(' ') }, g);
    const tau = Math.max(0, Math.min(corridor.horizon_s, ((at ? at.getTime() : Date.now()) - t0) / 1000));
    const [x, y] = this.project(positionAt(along, tau));
    const m = el('g', { class: 'marker vortex-mark' }, g);
    m.dataset.x = x;
    m.dataset.y = y;
    marker('circle', m);
    const label = el('text', { class: 'label vortex-label' }, this.labels);
    label.dataset.x = x;
    label.dataset.y = y;
    label.textContent = `vortex ${track.vortex_id}`;
    el('circle', { cx: start[0], cy: start[1], r: 1, class: 'observed' }, g).dataset.scale = '1';
  }

  /** Size markers and labels for the zoom: constant on screen. */
  place() {
    const px = this.metresPerPixel();
    for (const m of this.svg.querySelectorAll('.marker')) {
      m.setAttribute('transform', `translate(${m.dataset.x},${m.dataset.y}) scale(${7 * px})`);
    }
    for (const t of this.labels.querySelectorAll('text')) {
      const dx = t.classList.contains('holding') ? -26 * px : t.classList.contains('vortex-label') ? -10 * px : 10 * px;
      const dy = t.classList.contains('vortex-label') ? 18 * px : 4 * px;
      t.setAttribute('x', Number(t.dataset.x) + dx);
      t.setAttribute('y', Number(t.dataset.y) + dy);
    }
    this.labels.setAttribute('font-size', 12 * px);
    for (const c of this.svg.querySelectorAll('circle.observed')) c.setAttribute('r', 3 * px);
  }

  metresPerPixel() {
    const width = this.svg.clientWidth || 600;
    const height = this.svg.clientHeight || 600;
    return Math.max(this.view[2] / width, this.view[3] / height);
  }

  setView(x, y, w, h) {
    this.view = [x, y, w, h];
    this.svg.setAttribute('viewBox', this.view.join(' '));
    this.place();
    this.drawTiles();
  }

  /** Fit the lines (and 6 km around them) into the view. */
  fit() {
    const [x0, y0, x1, y1] = this.bounds;
    const m = 6000;
    this.setView(x0 - m, y0 - m, x1 - x0 + 2 * m, y1 - y0 + 2 * m);
  }

  /** Zoom by `k` (> 1 in) about the view point (cx, cy). */
  zoom(k, cx, cy) {
    const [x, y, w, h] = this.view;
    const px = cx ?? x + w / 2, py = cy ?? y + h / 2;
    this.setView(px - (px - x) / k, py - (py - y) / k, w / k, h / k);
  }

  /** Pan by a fraction of the view. */
  pan(fx, fy) {
    const [x, y, w, h] = this.view;
    this.setView(x + fx * w, y + fy * h, w, h);
  }

  bindZoom() {
    const svg = this.svg;
    svg.addEventListener('wheel', (e) => {
      e.preventDefault();
      const p = this.toView(e);
      this.zoom(e.deltaY < 0 ? 1.25 : 0.8, p[0], p[1]);
    }, { passive: false });
    let drag = null;
    svg.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, view: [...this.view], moved: false };
    });
    svg.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const px = this.metresPerPixel();
      const dx = (e.clientX - drag.x) * px, dy = (e.clientY - drag.y) * px;
      if (Math.abs(dx) + Math.abs(dy) > 3 * px) drag.moved = true;
      if (drag.moved) this.setView(drag.view[0] - dx, drag.view[1] - dy, drag.view[2], drag.view[3]);
    });
    const end = () => { drag = null; };
    svg.addEventListener('pointerup', end);
    svg.addEventListener('pointerleave', end);
    svg.addEventListener('keydown', (e) => {
      const keys = {
        ArrowLeft: () => this.pan(-0.1, 0), ArrowRight: () => this.pan(0.1, 0),
        ArrowUp: () => this.pan(0, -0.1), ArrowDown: () => this.pan(0, 0.1),
        '+': () => this.zoom(1.25), '=': () => this.zoom(1.25), '-': () => this.zoom(0.8),
        0: () => this.fit(),
      };
      if (keys[e.key]) { e.preventDefault(); keys[e.key](); }
    });
  }

  /** The view coordinates of a pointer event. */
  toView(e) {
    const rect = this.svg.getBoundingClientRect();
    const px = this.metresPerPixel();
    const [x, y, w, h] = this.view;
    // preserveAspectRatio xMidYMid meet: the view is centred in the element.
    const ox = (rect.width - w / px) / 2, oy = (rect.height - h / px) / 2;
    return [x + (e.clientX - rect.left - ox) * px, y + (e.clientY - rect.top - oy) * px];
  }
}

/**
 * The vortex's predicted positions {tau, lonlat} every 60 s over the
 * horizon: along its path points where it has them (linear between them),
 * else the straight extrapolation of its motion (heading clockwise from
 * north, the direction it moves to).
 */
export function vortexPath(track, horizonS) {
  const t0 = Date.parse(track.observed_at);
  const knots = [{ tau: 0, lonlat: [track.centre.lon_deg, track.centre.lat_deg] }];
  for (const p of track.path || []) {
    const tau = (Date.parse(p.at) - t0) / 1000;
    if (tau > knots[knots.length - 1].tau && tau <= horizonS) knots.push({ tau, lonlat: [p.lon_deg, p.lat_deg] });
  }
  if (knots.length === 1 && track.motion) {
    const h = track.motion.heading_deg * RAD, d = track.motion.speed_ms * horizonS;
    const lat = track.centre.lat_deg + (d * Math.cos(h)) / R / RAD;
    const lon = track.centre.lon_deg + (d * Math.sin(h)) / (R * Math.cos(track.centre.lat_deg * RAD)) / RAD;
    knots.push({ tau: horizonS, lonlat: [lon, lat] });
  }
  const out = [];
  const end = knots[knots.length - 1].tau;
  for (let tau = 0; tau <= end; tau += 60) out.push({ tau, lonlat: positionAt(knots, tau) });
  if (out[out.length - 1].tau < end) out.push(knots[knots.length - 1]);
  return out;
}

/** Web Mercator tile numbers of a longitude / latitude at zoom z (XYZ tiles). */
const tileX = (lon, z) => ((lon + 180) / 360) * 2 ** z;
const tileY = (lat, z) => ((1 - Math.asinh(Math.tan(lat * RAD)) / Math.PI) / 2) * 2 ** z;
/** The longitude / latitude of a tile's north-west corner. */
const tileLon = (x, z) => (x / 2 ** z) * 360 - 180;
const tileLat = (y, z) => Math.atan(Math.sinh(Math.PI * (1 - (2 * y) / 2 ** z))) / RAD;

/** The position at `tau` along the knots (linear between them). */
function positionAt(knots, tau) {
  if (knots.length === 1 || tau <= 0) return knots[0].lonlat;
  for (let i = 1; i < knots.length; i++) {
    const a = knots[i - 1], b = knots[i];
    if (tau <= b.tau) {
      const f = (tau - a.tau) / (b.tau - a.tau);
      return [a.lonlat[0] + f * (b.lonlat[0] - a.lonlat[0]), a.lonlat[1] + f * (b.lonlat[1] - a.lonlat[1])];
    }
  }
  return knots[knots.length - 1].lonlat;
}
