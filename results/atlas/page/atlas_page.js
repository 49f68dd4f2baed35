// The atlas page: reads ATLAS (page/atlas.js: the manifest, curves, per-class
// relMSE) and ATLAS_DATA (page/SCENE.js: the images as data: URIs), both written
// by experiments/atlas_page.py, whose header gives the encoding: a method's pixel
// is one byte, its signed relative difference d = (I - R) / sqrt(R^2 + guard) on
// a log scale; the error map is d^2 = (I - R)^2 / (R^2 + guard), relMSE's per-pixel
// term, and the image I = R + d sqrt(R^2 + guard). Plain canvas and SVG.
"use strict";
const A = ATLAS;
const $ = (id) => document.getElementById(id);
const CLASS_COLOURS = { luminaire: [255, 230, 0], luminaire_edge: [255, 140, 0], beside: [230, 30, 30],
  specular: [0, 220, 255], caustic: [255, 0, 220], rest: [90, 110, 255] };
const CLASS_ORDER = ["luminaire", "luminaire_edge", "beside", "specular", "caustic", "rest"];
// matplotlib's viridis at 10 stops: the false colour of log10 relMSE.
const VIRIDIS = [[68, 1, 84], [72, 40, 120], [62, 74, 137], [49, 104, 142], [38, 130, 142], [31, 158, 137],
  [53, 183, 121], [109, 205, 89], [180, 222, 44], [253, 231, 37]];
const LINE_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
  "#bcbd22", "#17becf", "#000000", "#aec7e8", "#ffbb78"];
const REF = "reference";

const st = { scene: 0, rung: A.shown.length - 1, ev: 0, elo: -6, ehi: 1, a: REF, b: null, mode: "slider",
  flip: false, split: 0.5, err: false, zoom: 1, cx: null, cy: null, overlay: new Set(), px: null };
const dec = {};     // scene name -> { ref: Float32Array, cls: Uint8Array, codes: { label: Uint8Array } }
const cache = new Map();  // "scene|label|rung" -> { I, e }
let loaded = 0, failed = 0;
const expected = A.scenes.reduce((n, s) => n + 1 + s.labels.length, 0);

const scene = () => A.scenes[st.scene];
const budgetText = (i) => `${+A.budgets[i].toPrecision(4)} ${A.unit}`;

// --- decoding ---------------------------------------------------------------------------

function half(u) {  // IEEE 754 binary16 -> number
  const s = u & 0x8000 ? -1 : 1, e = (u >> 10) & 31, f = u & 1023;
  if (e === 0) return s * f * 2 ** -24;
  if (e === 31) return f ? NaN : s * Infinity;
  return s * (1 + f / 1024) * 2 ** (e - 15);
}

function decodeD(c) {  // atlas_page.py's decode_d: d at the centre of its step
  const m = c >= 128 ? c - 128 : c;
  const v = m > 0 ? 10 ** (A.code.lmin + (m - 0.5) * A.code.step) : 0;
  return c >= 128 ? -v : v;
}

function pixelsOf(uri, done) {  // an image's RGBA bytes (a data: URI does not taint the canvas)
  const im = new Image();
  im.onload = () => {
    const c = document.createElement("canvas");
    c.width = im.width, c.height = im.height;
    const g = c.getContext("2d", { willReadFrequently: true });
    g.drawImage(im, 0, 0);
    done(g.getImageData(0, 0, im.width, im.height).data, im.width, im.height);
  };
  im.onerror = () => done(null, 0, 0);
  im.src = uri;
}

function settle(n, ok) {
  if (ok) loaded += n; else failed += n;
  if (loaded + failed === expected) ready();
}

function decodeScene(e) {
  const data = ATLAS_DATA[e.name];
  if (!data) return settle(1 + e.labels.length, false);
  const w = e.width, h = e.height, n = w * h, k = A.shown.length;
  const d = { ref: null, cls: null, codes: {} };
  dec[e.name] = d;
  pixelsOf(data.ref, (px, pw, ph) => {
    if (px && pw === w && ph === h) {
      d.ref = new Float32Array(n), d.cls = new Uint8Array(n);
      for (let i = 0; i < n; i++) d.ref[i] = half(px[4 * i] | (px[4 * i + 1] << 8)), d.cls[i] = px[4 * i + 2];
    }
    settle(1, !!d.ref);
  });
  for (const l of e.labels) {
    if (!data.labels[l]) { settle(1, false); continue; }
    pixelsOf(data.labels[l], (px, pw, ph) => {
      const ok = px && pw === w && ph === h * k;
      if (ok) {
        const c = new Uint8Array(n * k);
        for (let i = 0; i < n * k; i++) c[i] = px[4 * i];
        d.codes[l] = c;
      }
      settle(1, ok);
    });
  }
}

// I and e = d^2 of a label at a shown rung (index into A.shown), or the reference's I.
function values(e, label, r) {
  const key = `${e.name}|${label}|${r}`;
  if (cache.has(key)) return cache.get(key);
  const d = dec[e.name], n = e.width * e.height;
  let out = null;
  if (d && d.ref && label === REF) out = { I: d.ref, e: null };
  else if (d && d.ref && d.codes[label]) {
    const I = new Float32Array(n), err = new Float32Array(n), c = d.codes[label];
    for (let i = 0; i < n; i++) {
      const v = decodeD(c[r * n + i]), R = d.ref[i];
      I[i] = R + v * Math.sqrt(R * R + A.guard), err[i] = v * v;
    }
    out = { I, e: err };
  }
  cache.set(key, out);
  return out;
}

// --- drawing ----------------------------------------------------------------------------

function srgb(v) {
  v = Math.min(1, Math.max(0, v));
  return 255 * (v <= 0.0031308 ? 12.92 * v : 1.055 * v ** (1 / 2.4) - 0.055);
}

function falseColour(err) {  // log10 err on [elo, ehi] -> viridis; 0 and below elo: the first stop
  const t = err > 0 ? (Math.log10(err) - st.elo) / (st.ehi - st.elo) : 0;
  const x = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1), i = Math.min(VIRIDIS.length - 2, Math.floor(x)), f = x - i;
  return VIRIDIS[i].map((c, j) => c + f * (VIRIDIS[i + 1][j] - c));
}

// The 1:1 picture (w x h) of one source: tonemapped image or error map (the reference: its image),
// with the class overlays.
function picture(e, label, err) {
  const v = values(e, label, st.rung), n = e.width * e.height;
  const c = document.createElement("canvas");
  c.width = e.width, c.height = e.height;
  const g = c.getContext("2d"), im = g.createImageData(e.width, e.height), p = im.data;
  const scale = 2 ** st.ev, cls = dec[e.name] && dec[e.name].cls;
  for (let i = 0; i < n; i++) {
    let rgb;
    if (!v) rgb = [40, 0, 0];
    else if (err && v.e) rgb = falseColour(v.e[i]);  // the reference has no error map: its image
    else { const y = srgb(v.I[i] * scale); rgb = [y, y, y]; }
    if (cls && st.overlay.has(A.classes[cls[i]])) {
      const k = CLASS_COLOURS[A.classes[cls[i]]];
      rgb = rgb.map((x, j) => 0.45 * x + 0.55 * k[j]);
    }
    p[4 * i] = rgb[0], p[4 * i + 1] = rgb[1], p[4 * i + 2] = rgb[2], p[4 * i + 3] = 255;
  }
  g.putImageData(im, 0, 0);
  return c;
}

function transform(canvas, e) {  // the shared zoom and pan: screen px per image px, offsets
  const s = (canvas.width / e.width) * st.zoom;
  return { s, ox: canvas.width / 2 - st.cx * s, oy: canvas.height / 2 - st.cy * s };
}

function drawView(canvas, pics, e) {  // pics: [picture] or [left, right] split at st.split
  const g = canvas.getContext("2d"), t = transform(canvas, e);
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.fillStyle = "#333", g.fillRect(0, 0, canvas.width, canvas.height);
  g.imageSmoothingEnabled = false;
  g.setTransform(t.s, 0, 0, t.s, t.ox, t.oy);
  g.drawImage(pics[0], 0, 0);
  if (pics.length > 1) {
    const sx = st.split * canvas.width;
    g.save();
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.beginPath(), g.rect(sx, 0, canvas.width - sx, canvas.height), g.clip();
    g.setTransform(t.s, 0, 0, t.s, t.ox, t.oy);
    g.drawImage(pics[1], 0, 0);
    g.restore();
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.strokeStyle = "#fff", g.lineWidth = 1.5, g.beginPath(), g.moveTo(sx, 0), g.lineTo(sx, canvas.height), g.stroke();
  }
  if (st.px) {  // the picked pixel
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.strokeStyle = "#f0f", g.lineWidth = 1;
    g.strokeRect(t.ox + st.px[0] * t.s - 0.5, t.oy + st.px[1] * t.s - 0.5, t.s + 1, t.s + 1);
  }
}

const views = [];  // { canvas, label, err } of the grid

function buildGrid() {
  const e = scene(), grid = $("grid");
  grid.textContent = "";
  views.length = 0;
  for (const l of [REF].concat(e.labels)) {
    const card = document.createElement("div");
    card.className = "card", card.dataset.label = l;
    const cap = document.createElement("div");
    cap.className = "cap", cap.textContent = l;
    const pair = document.createElement("div");
    pair.className = "pair";
    card.append(cap, pair);
    for (const err of l === REF ? [false] : [false, true]) {
      const c = document.createElement("canvas");
      const k = Math.max(2, Math.ceil(192 / e.width));  // at least 192 px wide, an integer scale
      c.width = k * e.width, c.height = k * e.height, c.title = `${l}${err ? ": relative squared error" : ""} (click: A; shift-click: B)`;
      pair.append(c);
      views.push({ canvas: c, label: l, err });
      interact(c);
      c.addEventListener("click", (ev) => {
        if (ev.detail && moved) return;
        if (ev.shiftKey) st.b = l; else st.a = l;
        syncSelects(), draw();
      });
    }
    grid.append(card);
  }
}

function draw() {
  const e = scene();
  if (st.cx === null) st.cx = e.width / 2, st.cy = e.height / 2;
  const cmp = $("compare");
  const one = st.flip ? st.b : st.a;
  drawView(cmp, st.mode === "flip" ? [picture(e, one, st.err)] : [picture(e, st.a, st.err), picture(e, st.b, st.err)], e);
  $("flipText").textContent = st.mode === "flip" ? `showing ${one}` : `left ${st.a}, right ${st.b}`;
  $("split").disabled = st.mode === "flip";
  for (const v of views) drawView(v.canvas, [picture(e, v.label, v.err)], e);
  for (const c of document.querySelectorAll(".card")) c.classList.toggle("picked", c.dataset.label === st.a || c.dataset.label === st.b);
  $("rungText").textContent = `${budgetText(A.shown[st.rung])} (rung ${A.shown[st.rung] + 1} of ${A.budgets.length})`;
  $("evText").textContent = `${st.ev >= 0 ? "+" : ""}${st.ev} EV`;
  colourbar(), readout(), curves(), table(), saveHash();
}

function colourbar() {
  const c = $("colourbar"), g = c.getContext("2d");
  for (let x = 0; x < c.width; x++) {
    const rgb = falseColour(10 ** (st.elo + (x + 0.5) / c.width * (st.ehi - st.elo)));
    g.fillStyle = `rgb(${rgb.join(",")})`, g.fillRect(x, 0, 1, c.height);
  }
  $("colourbarText").innerHTML = `(I &minus; R)<sup>2</sup> / (R<sup>2</sup> + ${A.guard}) from 10<sup>${st.elo}</sup> (and 0) to ` +
    `10<sup>${st.ehi}</sup> (and above), log scale`;
}

// --- the pixel readout ----------------------------------------------------------------------

const fmt = (v) => (v === null || v === undefined ? "n/a" : Number.isFinite(v) ? (v === 0 ? "0" : v.toPrecision(4)) : String(v));

function readout() {
  const e = scene(), box = $("readout");
  if (!st.px) { box.textContent = ""; $("pxText").textContent = "(hover an image)"; return; }
  const [x, y] = st.px, i = y * e.width + x, d = dec[e.name];
  const cls = d && d.cls ? A.classes[d.cls[i]] : "?";
  $("pxText").textContent = `(${x}, ${y}), class ${cls}, at ${budgetText(A.shown[st.rung])}`;
  const rows = [`<tr><th>source</th><th>value</th><th>rel. sq. error</th></tr>`];
  for (const l of [REF].concat(e.labels)) {
    const v = values(e, l, st.rung);
    const I = v ? v.I[i] : NaN, err = v && v.e ? v.e[i] : null;
    rows.push(`<tr data-label="${l}" data-x="${x}" data-y="${y}" data-i="${I}" data-e="${err === null ? "" : err}">` +
      `<td>${l}</td><td>${fmt(I)}</td><td>${l === REF ? "" : fmt(err)}</td></tr>`);
  }
  box.innerHTML = `<table>${rows.join("")}</table><p class="hint">Errors exact to a factor 10^&plusmn;${A.code.step.toFixed(3)} ` +
    `(&plusmn;${(100 * (10 ** A.code.step - 1)).toFixed(0)}%), values to ${(100 * (10 ** (A.code.step / 2) - 1)).toFixed(1)}% of |I &minus; R|; ` +
    `the reference in half precision.</p>`;
}

// --- zoom, pan, hover -------------------------------------------------------------------------

let drag = null, moved = false;

function imagePoint(canvas, ev) {
  const r = canvas.getBoundingClientRect(), t = transform(canvas, scene());
  const X = (ev.clientX - r.left) * (canvas.width / r.width), Y = (ev.clientY - r.top) * (canvas.height / r.height);
  return { X, Y, x: (X - t.ox) / t.s, y: (Y - t.oy) / t.s, t };
}

function clampView() {
  const e = scene();
  st.zoom = Math.min(64, Math.max(1, st.zoom));
  st.cx = Math.min(e.width, Math.max(0, st.cx)), st.cy = Math.min(e.height, Math.max(0, st.cy));
}

function interact(canvas) {
  canvas.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    const p = imagePoint(canvas, ev), z = st.zoom * (ev.deltaY < 0 ? 1.25 : 0.8);
    const s = (canvas.width / scene().width) * Math.min(64, Math.max(1, z));
    st.zoom = z, st.cx = p.x - (p.X - canvas.width / 2) / s, st.cy = p.y - (p.Y - canvas.height / 2) / s;
    clampView(), draw();
  }, { passive: false });
  canvas.addEventListener("mousedown", (ev) => {
    const p = imagePoint(canvas, ev);
    const onSplit = canvas.id === "compare" && st.mode === "slider" && Math.abs(p.X - st.split * canvas.width) < 6;
    drag = { canvas, X: ev.clientX, Y: ev.clientY, cx: st.cx, cy: st.cy, split: onSplit, s: p.t.s };
    moved = false;
  });
  canvas.addEventListener("mousemove", (ev) => {
    if (drag) return;
    const p = imagePoint(canvas, ev), e = scene();
    const x = Math.floor(p.x), y = Math.floor(p.y);
    if (x >= 0 && y >= 0 && x < e.width && y < e.height && (!st.px || st.px[0] !== x || st.px[1] !== y)) {
      st.px = [x, y], draw();
    }
  });
}

window.addEventListener("mousemove", (ev) => {
  if (!drag) return;
  const r = drag.canvas.getBoundingClientRect(), k = drag.canvas.width / r.width;
  const dx = (ev.clientX - drag.X) * k, dy = (ev.clientY - drag.Y) * k;
  if (Math.abs(dx) + Math.abs(dy) > 2) moved = true;
  if (drag.split) st.split = Math.min(1, Math.max(0, (ev.clientX - r.left) * k / drag.canvas.width)), $("split").value = st.split;
  else st.cx = drag.cx - dx / drag.s, st.cy = drag.cy - dy / drag.s, clampView();
  draw();
});
window.addEventListener("mouseup", () => { drag = null; });

window.addEventListener("keydown", (ev) => {
  if (ev.target.tagName === "INPUT" && ev.target.type === "number") return;
  const k = ev.key.toLowerCase();
  if (k === "f") { st.mode = "flip", st.flip = !st.flip; document.querySelector("input[value=flip]").checked = true; }
  else if (k === "e") { st.err = !st.err; $("showErr").checked = st.err; }
  else if (k === "+" || k === "=") st.zoom *= 1.25, clampView();
  else if (k === "-") st.zoom *= 0.8, clampView();
  else if (k === "0") st.zoom = 1, st.cx = scene().width / 2, st.cy = scene().height / 2;
  else return;
  draw();
});

// --- the curves (SVG) and the table ---------------------------------------------------------------

function curves() {
  const e = scene(), W = 620, H = 380, L = 64, R = 150, T = 12, B = 44;
  const pts = Object.values(e.curves).flat().filter((p) => p[1] > 0 && p[2] > 0);
  if (!pts.length) { $("curves").textContent = "no curves"; return; }
  const lx = (v) => Math.log10(v);
  let x0 = Math.floor(Math.min(...pts.map((p) => lx(p[1])))), x1 = Math.ceil(Math.max(...pts.map((p) => lx(p[1]))));
  let y0 = Math.floor(Math.min(...pts.map((p) => lx(Math.max(p[3], 1e-12))))), y1 = Math.ceil(Math.max(...pts.map((p) => lx(p[4]))));
  if (x1 === x0) x1 += 1;
  if (y1 === y0) y1 += 1;
  const X = (v) => L + (lx(v) - x0) / (x1 - x0) * (W - L - R), Y = (v) => T + (y1 - lx(v)) / (y1 - y0) * (H - T - B);
  const s = [`<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}" font-size="11" font-family="sans-serif">`];
  for (let k = x0; k <= x1; k++) {
    s.push(`<line x1="${X(10 ** k)}" y1="${T}" x2="${X(10 ** k)}" y2="${H - B}" stroke="#ddd"/>`,
      `<text x="${X(10 ** k)}" y="${H - B + 14}" text-anchor="middle">1e${k}</text>`);
  }
  for (let k = y0; k <= y1; k++) {
    s.push(`<line x1="${L}" y1="${Y(10 ** k)}" x2="${W - R}" y2="${Y(10 ** k)}" stroke="#ddd"/>`,
      `<text x="${L - 4}" y="${Y(10 ** k) + 4}" text-anchor="end">1e${k}</text>`);
  }
  s.push(`<text x="${(L + W - R) / 2}" y="${H - 8}" text-anchor="middle">time (s), median over ${A.repeats} repeats</text>`,
    `<text x="14" y="${(T + H - B) / 2}" text-anchor="middle" transform="rotate(-90 14 ${(T + H - B) / 2})">relMSE (median; band: min-max)</text>`);
  const b = A.shown[st.rung];
  if (A.unit === "s") {
    const bx = X(A.budgets[b]);
    s.push(`<line id="budgetMark" x1="${bx}" y1="${T}" x2="${bx}" y2="${H - B}" stroke="#f0f" stroke-dasharray="4 3"/>`);
  }
  e.labels.forEach((l, j) => {
    const c = LINE_COLOURS[j % LINE_COLOURS.length], p = (e.curves[l] || []).filter((q) => q[1] > 0 && q[2] > 0);
    if (!p.length) return;
    const band = p.map((q) => `${X(q[1])},${Y(Math.max(q[4], 1e-12))}`).concat(p.slice().reverse().map((q) => `${X(q[1])},${Y(Math.max(q[3], 1e-12))}`));
    s.push(`<polygon points="${band.join(" ")}" fill="${c}" opacity="0.12"/>`,
      `<polyline points="${p.map((q) => `${X(q[1])},${Y(q[2])}`).join(" ")}" fill="none" stroke="${c}" stroke-width="1.5"/>`);
    for (const q of p) {
      const at = q[0] === b;
      s.push(`<circle cx="${X(q[1])}" cy="${Y(q[2])}" r="${at ? 4.5 : 2}" fill="${at ? "#fff" : c}" stroke="${c}" stroke-width="${at ? 2 : 0}"><title>${l}: ${budgetText(q[0])}, ${fmt(q[1])} s, relMSE ${fmt(q[2])}</title></circle>`);
    }
    s.push(`<line x1="${W - R + 10}" y1="${T + 8 + 15 * j}" x2="${W - R + 30}" y2="${T + 8 + 15 * j}" stroke="${c}" stroke-width="2"/>`,
      `<text x="${W - R + 34}" y="${T + 12 + 15 * j}">${l}</text>`);
  });
  s.push(`<text x="${W - R + 10}" y="${T + 20 + 15 * e.labels.length}">open circle: ${budgetText(b)}</text></svg>`);
  $("curves").innerHTML = s.join("");
}

function table() {
  const e = scene(), b = A.shown[st.rung];
  const cols = ["image"].concat(CLASS_ORDER.filter((c) => e.pixels[c] > 0));
  const npx = (c) => (c === "image" ? A.classes.reduce((n, k) => n + e.pixels[k], 0) : e.pixels[c]);
  const best = {};
  for (const c of cols) best[c] = Math.min(...e.labels.map((l) => ((e.table[l][b] || {})[c] || [Infinity])[0] ?? Infinity));
  const rows = [`<tr><th>label</th>${cols.map((c) => `<th>${c}<br><small>${npx(c)} px</small></th>`).join("")}</tr>`];
  for (const l of e.labels) {
    rows.push(`<tr><td>${l}</td>${cols.map((c) => {
      const v = (e.table[l][b] || {})[c];
      return v ? `<td class="${v[0] === best[c] ? "best" : ""}" data-label="${l}" data-class="${c}" data-budget="${A.budgets[b]}" ` +
        `data-median="${v[0]}">${fmt(v[0])} <small>(${fmt(v[1])})</small></td>` : "<td>n/a</td>";
    }).join("")}</tr>`);
  }
  $("table").innerHTML = `<table>${rows.join("")}</table><p class="hint">At ${budgetText(b)}: the median over the ${A.repeats} ` +
    `repeats (runs.csv), in brackets the repeat shown (${A.repeat}); bold: the lowest median.</p>`;
}

// --- controls, state in the URL's hash, the self-check ------------------------------------------------

function syncSelects() { $("selA").value = st.a, $("selB").value = st.b; }

function sceneChanged() {
  const e = scene();
  for (const id of ["selA", "selB"]) {
    $(id).innerHTML = [REF].concat(e.labels).map((l) => `<option>${l}</option>`).join("");
  }
  if (st.a !== REF && !e.labels.includes(st.a)) st.a = REF;
  if (!e.labels.includes(st.b)) st.b = e.labels[0];
  if (st.px && (st.px[0] >= e.width || st.px[1] >= e.height)) st.px = null;
  syncSelects(), buildGrid();
  const ov = $("overlays");
  ov.innerHTML = "overlay classes: " + CLASS_ORDER.map((c) => `<label><input type="checkbox" data-class="${c}"${st.overlay.has(c) ? " checked" : ""}>` +
    ` <span class="swatch" style="background: rgb(${CLASS_COLOURS[c].join(",")})"></span> ${c} (${e.pixels[c]} px)</label>`).join(" ");
  for (const cb of ov.querySelectorAll("input")) {
    cb.addEventListener("change", () => { if (cb.checked) st.overlay.add(cb.dataset.class); else st.overlay.delete(cb.dataset.class); draw(); });
  }
}

function saveHash() {
  const h = `scene=${scene().name}&budget=${A.budgets[A.shown[st.rung]]}&a=${st.a}&b=${st.b}&ev=${st.ev}` + (st.px ? `&px=${st.px[0]},${st.px[1]}` : "");
  history.replaceState(null, "", "#" + h);
}

function loadHash() {
  const q = new URLSearchParams(location.hash.slice(1));
  const si = A.scenes.findIndex((s) => s.name === q.get("scene"));
  if (si >= 0) st.scene = si;
  const ri = A.shown.findIndex((i) => A.budgets[i] === Number(q.get("budget")));
  if (ri >= 0) st.rung = ri;
  if (q.get("a")) st.a = q.get("a");
  if (q.get("b")) st.b = q.get("b");
  if (q.get("ev") !== null && Number.isFinite(Number(q.get("ev")))) st.ev = Number(q.get("ev"));
  const px = (q.get("px") || "").split(",").map(Number);
  if (px.length === 2 && px.every(Number.isInteger)) st.px = px;
}

function selfcheck() {  // what the page shows, written where --dump-dom prints it
  const lines = [`scenes: ${[...$("scene").options].map((o) => o.value).join(" ")}`];
  const keep = st.scene;
  for (let i = 0; i < A.scenes.length; i++) {
    st.scene = i, sceneChanged();
    const shown = [...document.querySelectorAll("#grid .card")].map((c) => c.dataset.label).filter((l) => l !== REF);
    const drawn = shown.filter((l) => values(A.scenes[i], l, st.rung) !== null);
    lines.push(`labels ${A.scenes[i].name}: ${shown.join(" ")} (decoded: ${drawn.length})`);
  }
  st.scene = keep, sceneChanged();
  lines.push(`images loaded ${loaded} of ${expected} (failed ${failed})`);
  lines.push(`rungs shown ${A.shown.map((i) => A.budgets[i]).join(" ")}`);
  return lines;
}

function ready() {
  const sel = $("scene");
  sel.innerHTML = A.scenes.map((s) => `<option>${s.name}</option>`).join("");
  loadHash();
  sel.value = scene().name;
  const all = A.shown.length === A.budgets.length;
  $("title").textContent = `Accuracy atlas: ${A.title}`;
  $("about").textContent = `Repeat ${A.repeat} of ${A.repeats} shown (seed ${A.seeds.join(", ")}), ${A.scenes[0].width} x ${A.scenes[0].height} pixels. ` +
    (all ? `All ${A.budgets.length} rungs of the ladder shown.` :
      `${A.shown.length} of the ${A.budgets.length} rungs shown (${A.shown.map(budgetText).join(", ")}): all of them would exceed the page's size limit; the curves and the table have every rung.`) +
    ` Images are linear (white = 1 at 0 EV), the reference in the first card; written by experiments/atlas_page.py.`;
  const rung = $("rung");
  rung.max = A.shown.length - 1, rung.value = st.rung;
  rung.addEventListener("input", () => { st.rung = Number(rung.value); draw(); });
  sel.addEventListener("change", () => { st.scene = sel.selectedIndex; st.cx = null; st.zoom = 1; sceneChanged(); draw(); });
  $("ev").value = st.ev;
  $("ev").addEventListener("input", () => { st.ev = Number($("ev").value); draw(); });
  for (const id of ["elo", "ehi"]) $(id).addEventListener("change", () => {
    const lo = Number($("elo").value), hi = Number($("ehi").value);
    if (hi > lo) st.elo = lo, st.ehi = hi;
    draw();
  });
  $("selA").addEventListener("change", () => { st.a = $("selA").value; draw(); });
  $("selB").addEventListener("change", () => { st.b = $("selB").value; draw(); });
  for (const r of document.querySelectorAll("input[name=mode]")) r.addEventListener("change", () => { st.mode = r.value; draw(); });
  $("showErr").addEventListener("change", () => { st.err = $("showErr").checked; draw(); });
  $("split").addEventListener("input", () => { st.split = Number($("split").value); draw(); });
  $("zoomReset").addEventListener("click", () => { st.zoom = 1, st.cx = scene().width / 2, st.cy = scene().height / 2; draw(); });
  interact($("compare"));
  $("compare").height = Math.round($("compare").width * A.scenes[0].height / A.scenes[0].width);
  const lines = selfcheck();
  draw();
  lines.push($("readout").querySelector("table") ? `pixel ${st.px.join(",")} shown` : "pixel none");
  lines.push(failed === 0 ? "status ok" : "status FAILED");
  $("selfcheck").textContent = lines.join("\n");
}

for (const e of A.scenes) {  // the data files: <script src> works from file:// (fetch would not)
  const s = document.createElement("script");
  s.src = e.data;
  s.onload = () => decodeScene(e);
  s.onerror = () => settle(1 + e.labels.length, false);
  document.head.append(s);
}
