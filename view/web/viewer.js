// cablepath's viewer page (docs/VIEW.md). Bundled with three.js into one script at build time and
// inlined into the pages cablepath writes: `cablepath view --html` (one cable) and the report of
// `cablepath optimize` (every motion). Everything it shows comes from the page itself: a JSON
// block (#cablepath-data) and the motions' .glb files embedded as base64 (#cablepath-glb-N).
// URL parameters: t (s), view (iso, front, side, top), motion (name or index), play (1),
// layout (view: the 3D view alone), focus (cell: the arm and the cable, the default; cable: the
// cable alone, framed at the time shown whenever a view is chosen).
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('cablepath-data').textContent);
const params = new URLSearchParams(window.location.search);
const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v; else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const k of kids) e.append(k);
  return e;
};
const fmt = (v, d = 2) => (Number.isFinite(v) ? v.toFixed(d) : String(v));

// Colours of the cable by curvature radius r against Curvature_th (as in the .glb's materials).
const BINS = [[1.0, 0xe6140f, 'r < th'], [1.5, 0xf2730d, 'r < 1.5 th'], [3.0, 0xe6cc1a, 'r < 3 th'],
  [Infinity, 0x1a8c73, 'r >= 3 th']];
const CONTACT = 0xfff200;
const binColor = (r, th) => { for (const [f, c] of BINS) if (r < f * th) return c; return BINS[3][1]; };

// ---- layout -------------------------------------------------------------------------------
const style = el('style', {}, `
body{margin:0;font:13px/1.35 system-ui,sans-serif;color:#222;background:#f4f4f2}
header{padding:8px 14px;background:#263238;color:#eee}header h1{font-size:16px;margin:0}
header .sub{color:#b0bec5;font-size:12px}
main{display:grid;grid-template-columns:minmax(480px,1.4fr) minmax(380px,1fr);gap:10px;padding:10px}
.card{background:#fff;border:1px solid #ddd;border-radius:4px;padding:8px}
#view{position:relative;height:560px;padding:0;overflow:hidden}#view canvas{display:block}
.bar{display:flex;gap:6px;align-items:center;flex-wrap:wrap;margin:6px 0}
.bar input[type=range]{flex:1;min-width:200px}
button{font:inherit;padding:2px 8px;cursor:pointer}button.on{background:#263238;color:#fff}
table{border-collapse:collapse;width:100%}td,th{border-bottom:1px solid #eee;padding:2px 6px;text-align:right}
td:first-child,th:first-child{text-align:left}code,pre{background:#f0f0f0;padding:2px 4px;font-size:12px}
pre{white-space:pre-wrap;word-break:break-all}.legend span{display:inline-block;width:12px;height:12px;vertical-align:middle;margin:0 3px 0 8px}
.warn{color:#b71c1c}.ok{color:#1b5e20}h2{font-size:14px;margin:4px 0 6px}
#overlay{position:absolute;left:8px;top:6px;background:rgba(255,255,255,.85);padding:3px 6px;border-radius:3px;font-size:12px;pointer-events:none}
`);
document.head.append(style);
const app = document.getElementById('app');
const header = el('header', {}, el('h1', {}, data.title), el('div', { class: 'sub' }, data.subtitle || ''));
const main = el('main');
app.append(header, main);
const left = el('div'), right = el('div');
main.append(left, right);

const motionSel = el('select', { id: 'motion' });
data.motions.forEach((m, i) => motionSel.append(el('option', { value: i }, `${m.name} — ${m.cable}`)));
const viewBox = el('div', { id: 'view', class: 'card' });
const overlay = el('div', { id: 'overlay' });
viewBox.append(overlay);
const slider = el('input', { id: 'time', type: 'range', min: 0, max: 1, step: 0.001, value: 0 });
const timeLabel = el('span', { id: 'time-label' }, '0.000 s');
const playBtn = el('button', { id: 'play' }, 'play');
const poseBar = el('div', { class: 'bar', id: 'poses' });
const viewBar = el('div', { class: 'bar' }, 'camera:');
const legend = el('div', { class: 'legend' }, 'cable curvature radius:');
for (const [, c, name] of BINS) legend.append(el('span', { style: `background:#${c.toString(16).padStart(6, '0')}` }), name);
legend.append(el('span', { style: 'background:#fff200' }), 'contact',
  el('span', { style: 'background:#d91ad9;border-radius:6px' }), 'worst stretch',
  el('span', { style: 'background:#f20d0d;border-radius:6px' }), 'tightest bend');
const info = el('div', { id: 'info' });
left.append(el('div', { class: 'bar' }, 'motion ', motionSel), viewBox,
  el('div', { class: 'bar' }, playBtn, slider, timeLabel), poseBar, viewBar, legend, info);

const chartCard = el('div', { class: 'card' }, el('h2', {}, 'The three conditions over time (shown cable)'));
const chart = el('canvas', { id: 'chart', width: 560, height: 330 });
chartCard.append(chart);
right.append(chartCard);

// layout=view: the 3D view alone, filling the window (for pictures).
if (params.get('layout') === 'view') {
  document.head.append(el('style', {}, `header,main>div:not(:first-child){display:none}
main{display:block;padding:0}main>div>*:not(#view){display:none}#view{height:100vh;border:0;border-radius:0}`));
}

// ---- 3D ---------------------------------------------------------------------------------
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setClearColor(0xe8ecef);
viewBox.append(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(2, 4, 3);
scene.add(sun);
// (focus=cable, below: a narrower view, from farther away, so that the near end of a cable that
// fills the view is not drawn much larger than its far end)
const camera = new THREE.PerspectiveCamera(params.get('focus') === 'cable' ? 20 : 40, 1, 0.01, 50);
const controls = new OrbitControls(camera, renderer.domElement);
controls.addEventListener('change', () => { needsRender = true; });
let needsRender = true;
function resize() {
  const w = viewBox.clientWidth, h = viewBox.clientHeight;
  renderer.setSize(w, h, true);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  needsRender = true;
}
new ResizeObserver(resize).observe(viewBox);

// The views' directions are given in a right-handed frame whose z is the cell's up; the glb's
// root node turns the robot's world so that its up (against the scenario's gravity, the scene
// extras' `up`) is three's +Y, so that frame is (x, y, z) -> three's (x, z, -y) for any cell.
const fromRobot = (x, y, z) => new THREE.Vector3(x, z, -y);
const VIEWS = { iso: [1.5, -1.9, 1.25], front: [2.4, 0, 0.35], side: [0, -2.4, 0.35], top: [0.001, 0, 2.6] };
let target = new THREE.Vector3(0.3, 0.4, 0), radius = 1.0;
// The node's name in the .glb: three.js's loader strips '[', ']', '.', ':' and '/' from
// Object3D.name ('cable:C3:0' becomes 'cableC30') and keeps the original in userData.name.
const gltfName = (o) => o.userData.name ?? o.name;
// ?focus=cable frames the cable alone, for pictures of its shape; else the arm and the cable.
const focusCable = params.get('focus') === 'cable';
// The camera's target and radius: the box about the robot's links (with their children:
// collision geometry, guides) and the cable's sub-segments, as they are now.
function fitBox(root) {
  root.updateMatrixWorld(true);
  const box = new THREE.Box3();
  root.traverse((o) => {
    const n = gltfName(o);
    // (a sub-segment node holds its meshes as children when its mesh has several primitives)
    if (n.startsWith('cable:') || (n.startsWith('link:') && !n.includes('#'))) box.expandByObject(o);
  });
  if (box.isEmpty()) return;
  target = box.getCenter(new THREE.Vector3());
  radius = 0.5 * box.getSize(new THREE.Vector3()).length();
}
// The corners of the cable's sub-segments' boxes as they are now (world frame).
function cablePoints(root) {
  root.updateMatrixWorld(true);
  const pts = [];
  root.traverse((o) => {
    if (!o.isMesh || !o.geometry) return;
    for (let p = o; p; p = p.parent) {
      if (!gltfName(p).startsWith('cable:')) continue;
      if (!o.geometry.boundingBox) o.geometry.computeBoundingBox();
      const { min, max } = o.geometry.boundingBox;
      for (let k = 0; k < 8; ++k)
        pts.push(new THREE.Vector3(k & 1 ? max.x : min.x, k & 2 ? max.y : min.y, k & 4 ? max.z : min.z)
          .applyMatrix4(o.matrixWorld));
      break;
    }
  });
  return pts;
}
function setView(name) {
  const d = VIEWS[name] || VIEWS.iso;
  const dir = fromRobot(d[0], d[1], d[2]).normalize();
  // Far enough that the arm and cable (a sphere of `radius` about the target) fill most of the view.
  let dist = 0.8 * radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) / Math.min(1, camera.aspect);
  const pts = focusCable && current ? cablePoints(current.gltf.scene) : [];
  if (pts.length) {
    // The cable alone, at the time shown: the nearest camera, looking along -dir, that has every
    // point inside 90 % of the view's width and height. Per axis (x across the view, z towards
    // the camera, the camera at a across and D along dir): |x - a| <= tan * (D - z) for all points
    // holds for D >= (U + L) / (2 tan), U = max(x + tan z), L = max(tan z - x); at the larger
    // of the two axes' D, a centres the points (bisection on a).
    const right = new THREE.Vector3().crossVectors(new THREE.Vector3(0, 1, 0), dir);
    if (right.lengthSq() < 1e-9) right.set(1, 0, 0);  // (dir along up)
    right.normalize();
    const camUp = new THREE.Vector3().crossVectors(dir, right);
    const tanV = 0.9 * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)), tanH = tanV * camera.aspect;
    const z = pts.map((p) => p.dot(dir)), across = (axis) => pts.map((p) => p.dot(axis));
    const xs = across(right), ys = across(camUp);
    const nearest = (x, tan) => {
      let U = -Infinity, L = -Infinity;
      x.forEach((v, i) => { U = Math.max(U, v + tan * z[i]); L = Math.max(L, tan * z[i] - v); });
      return (U + L) / (2 * tan);
    };
    const D = Math.max(nearest(xs, tanH), nearest(ys, tanV));
    const centre = (x) => {
      let lo = Math.min(...x), hi = Math.max(...x);
      for (let it = 0; it < 60; ++it) {
        const m = (lo + hi) / 2;
        let pos = -Infinity, neg = -Infinity;
        x.forEach((v, i) => { pos = Math.max(pos, (v - m) / (D - z[i])); neg = Math.max(neg, (m - v) / (D - z[i])); });
        if (pos > neg) lo = m; else hi = m;
      }
      return (lo + hi) / 2;
    };
    const zmid = (Math.min(...z) + Math.max(...z)) / 2;
    // (the orbit target: on the view's axis at the cable's middle depth)
    target = new THREE.Vector3().addScaledVector(right, centre(xs)).addScaledVector(camUp, centre(ys))
      .addScaledVector(dir, zmid);
    dist = D - zmid;
    dist = Math.max(dist, 0.05);
  }
  camera.position.copy(target).add(dir.multiplyScalar(dist));
  camera.up.set(0, 1, 0);
  controls.target.copy(target);
  controls.update();
  for (const b of viewBar.querySelectorAll('button')) b.classList.toggle('on', b.textContent === name);
  needsRender = true;
}
for (const name of Object.keys(VIEWS)) viewBar.append(el('button', { onclick: () => setView(name) }, name));

// ---- one motion's cable -----------------------------------------------------------------
let current = null;  // {gltf, mixer, meta, subs: [{mesh, mat}], duration}
let playing = false, lastFrame = 0;

function decode(b64) {
  const bin = atob(b64.trim());
  const u = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) u[i] = bin.charCodeAt(i);
  return u.buffer;
}

function loadMotion(index) {
  const m = data.motions[index];
  const glbEl = document.getElementById(m.glb);
  if (current) { scene.remove(current.gltf.scene); current = null; }
  if (!glbEl) { info.textContent = `no .glb for motion ${m.name}`; return Promise.resolve(); }
  return new Promise((resolve, reject) => {
    new GLTFLoader().parse(decode(glbEl.textContent), '', (gltf) => {
      const meta = gltf.scene.userData.cablepath || gltf.userData.cablepath ||
        (gltf.parser.json.scenes[0].extras || {}).cablepath;
      // The glTF writer stores an empty list as null: read those back as empty lists.
      for (const o of [meta, meta.samples, meta.trace])
        for (const k of Object.keys(o)) if (o[k] === null) o[k] = [];
      const mixer = new THREE.AnimationMixer(gltf.scene);
      for (const clip of gltf.animations) mixer.clipAction(clip).play();
      const subs = [];
      gltf.scene.traverse((o) => {
        if (o.isMesh && (gltfName(o).startsWith('cable:') || (o.parent && gltfName(o.parent) === 'cable'))) {
          o.material = o.material.clone();
          subs.push(o);
        }
      });
      // In the .glb's node order (the order of the per-sample radii and impulses): the loader
      // creates the objects as their materials resolve, so their ids follow the materials.
      const nodeIndex = (o) => {
        for (let p = o; p; p = p.parent) {
          const a = gltf.parser.associations.get(p);
          if (a && a.nodes !== undefined) return a.nodes;
        }
        return Infinity;
      };
      subs.sort((a, b) => nodeIndex(a) - nodeIndex(b) || a.id - b.id);
      scene.add(gltf.scene);
      current = { gltf, mixer, meta, subs, duration: meta.duration_s };
      slider.max = meta.duration_s;
      // Camera target: the middle of the robot's links and the cable at t = 0 (focus=cable: the
      // cable alone, framed again by setView at the time shown).
      mixer.setTime(0);
      fitBox(gltf.scene);
      poseBar.replaceChildren('poses:');
      for (const p of meta.poses || [])
        poseBar.append(el('button', { onclick: () => setTime(p.time_s) }, `${p.name} ${fmt(p.time_s, 2)} s`));
      const rec = meta.record;
      for (const [name, key] of [['worst stretch', 'max_stretch_percent'], ['tightest bend', 'min_curvature_mm'],
        ['max contact', 'max_impulse_ns']])
        if (rec[key].time_s >= 0) poseBar.append(el('button', { onclick: () => setTime(rec[key].time_s) },
          `${name} ${fmt(rec[key].time_s, 3)} s`));
      describe(m, meta);
      resolve();
    }, (err) => { info.textContent = `cannot read the .glb of ${m.name}: ${err}`; reject(err); });
  });
}

function describe(m, meta) {
  const rec = meta.record, th = Object.fromEntries(Object.entries(meta.thresholds).map(([k, v]) => [k, +v.toPrecision(6)]));
  const segs = meta.segments.map((s) => `${s.name} = ${s.sub_segments} (${fmt(s.length_mm, 0)} mm)`).join(', ');
  const guides = meta.guides.map((g) => `${g.name} #${g.candidate} (${g.xyz_mm.map((v) => fmt(v, 0)).join(', ')} mm; `
    + `${g.rpy_deg.map((v) => fmt(v, 0)).join(', ')} deg)`).join(', ');
  info.replaceChildren(
    el('div', {}, el('b', {}, `${meta.cable}`), ` — ${meta.cable_detail}`),
    el('div', {}, `segments: ${segs}`), el('div', {}, `guides: ${guides}`),
    el('div', { class: rec.conditions_met ? 'ok' : 'warn' },
      `over the whole motion: max impulse ${fmt(rec.max_impulse_ns.value, 4)} N s (th ${th.impulse_ns}), `
      + `max stretch ${fmt(rec.max_stretch_percent.value, 3)} % (th ${th.stretch_percent}), `
      + `min radius ${fmt(rec.min_curvature_mm.value, 1)} mm (th ${th.curvature_mm}) — `
      + (rec.conditions_met ? 'all conditions met' : `violated: ${rec.violated}`)
      + (rec.status !== 'ok' ? ` — ${rec.status}: ${rec.message}` : '')));
}

// Index of the last sample at or before t.
function sampleAt(meta, t) {
  const ts = meta.samples.time_s;
  let lo = 0, hi = ts.length - 1;
  if (hi < 0) return -1;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (ts[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
  return lo;
}

function setTime(t) {
  if (!current) return;
  t = Math.max(0, Math.min(current.duration, t));
  slider.value = t;
  current.mixer.setTime(t);
  const meta = current.meta, th = meta.thresholds.curvature_mm;
  const s = sampleAt(meta, t);
  let contacts = 0, rmin = Infinity;
  if (s >= 0) {
    const curv = meta.samples['curvature_0.1mm'][s], imp = meta.samples.impulse_uNs[s];
    current.subs.forEach((o, k) => {
      const r = curv[k] / 10;
      rmin = Math.min(rmin, r);
      const touching = imp[k] > 0;
      contacts += touching;
      o.material.color.setHex(touching ? CONTACT : binColor(r, th));
      o.material.emissive?.setHex(touching ? 0x554400 : 0x000000);
    });
  }
  timeLabel.textContent = `${t.toFixed(3)} s`;
  overlay.textContent = `${meta.motion} · ${meta.cable} · t = ${t.toFixed(3)} s · min radius ${fmt(rmin, 1)} mm`
    + (contacts ? ` · ${contacts} in contact` : '');
  drawChart(t);
  needsRender = true;
  document.body.dataset.time = t.toFixed(4);
}

slider.addEventListener('input', () => { playing = false; playBtn.textContent = 'play'; setTime(+slider.value); });
playBtn.addEventListener('click', () => {
  playing = !playing;
  playBtn.textContent = playing ? 'pause' : 'play';
  if (playing && +slider.value >= current.duration) setTime(0);
  lastFrame = performance.now();
});
function frame(now) {
  if (playing && current) {
    let t = +slider.value + (now - lastFrame) / 1000;
    if (t > current.duration) { t = current.duration; playing = false; playBtn.textContent = 'play'; }
    setTime(t);
  }
  lastFrame = now;
  if (needsRender) { renderer.render(scene, camera); needsRender = false; }
  requestAnimationFrame(frame);
}

// ---- the conditions chart ---------------------------------------------------------------
function drawChart(t) {
  const g = chart.getContext('2d');
  const W = chart.width, H = chart.height;
  g.clearRect(0, 0, W, H);
  if (!current) return;
  const meta = current.meta, tr = meta.trace, th = meta.thresholds, rec = meta.record;
  const T = meta.duration_s;
  const rows = [
    ['max impulse [N s]', tr.max_impulse_ns, th.impulse_ns, rec.max_impulse_ns, (v) => v, false],
    ['max stretch [%]', tr.max_stretch_percent, th.stretch_percent, rec.max_stretch_percent, (v) => v, false],
    ['min curvature radius [mm]', tr.min_curvature_mm, th.curvature_mm, rec.min_curvature_mm,
      (v) => Math.min(v, 4 * th.curvature_mm), true],
  ];
  const x0 = 56, x1 = W - 10, rh = (H - 20) / 3;
  const X = (tt) => x0 + (x1 - x0) * tt / T;
  rows.forEach(([label, ys, thv, ext, clip, lowerIsBad], r) => {
    const top = 6 + r * rh, bot = top + rh - 22;
    const vals = ys.map(clip);
    let lo = Math.min(thv, ...vals), hi = Math.max(thv, ...vals);
    if (!Number.isFinite(lo) || !Number.isFinite(hi)) { lo = thv - 1; hi = thv + 1; }
    if (hi - lo < 1e-12) { hi += 1; lo -= lo > 0 ? 0 : 1; }
    const pad = 0.08 * (hi - lo); lo -= pad; hi += pad;
    const Y = (v) => bot - (bot - top) * (v - lo) / (hi - lo);
    g.fillStyle = '#fafafa'; g.fillRect(x0, top, x1 - x0, bot - top);
    // The forbidden side of the threshold, shaded.
    g.fillStyle = 'rgba(229,57,53,0.10)';
    if (lowerIsBad) g.fillRect(x0, Y(thv), x1 - x0, bot - Y(thv)); else g.fillRect(x0, top, x1 - x0, Y(thv) - top);
    g.strokeStyle = '#e53935'; g.setLineDash([4, 3]); g.beginPath(); g.moveTo(x0, Y(thv)); g.lineTo(x1, Y(thv)); g.stroke();
    g.setLineDash([]); g.strokeStyle = '#1565c0'; g.lineWidth = 1.3; g.beginPath();
    vals.forEach((v, i) => { const px = X(tr.time_s[i]), py = Y(v); if (i) g.lineTo(px, py); else g.moveTo(px, py); });
    g.stroke(); g.lineWidth = 1;
    if (ext.time_s >= 0) {
      g.fillStyle = '#e53935'; g.beginPath(); g.arc(X(ext.time_s), Y(clip(ext.value)), 3.5, 0, 7); g.fill();
    }
    g.fillStyle = '#333'; g.font = '11px sans-serif';
    g.fillText(`${label}: extreme ${fmt(ext.value, 4)} at ${fmt(ext.time_s, 3)} s`, x0 + 4, top + 11);
    g.fillText(fmt(hi, 3), 2, top + 9); g.fillText(fmt(lo, 3), 2, bot);
  });
  g.fillStyle = '#555';
  for (let s = 0; s <= T + 1e-9; s += T > 4 ? 1 : 0.5) g.fillText(`${s}`, X(s) - 4, H - 4);
  g.strokeStyle = '#000'; g.beginPath(); g.moveTo(X(t), 2); g.lineTo(X(t), H - 14); g.stroke();
}
chart.addEventListener('click', (e) => {
  if (!current) return;
  const r = chart.getBoundingClientRect(), x = (e.clientX - r.left) * chart.width / r.width;
  setTime((x - 56) / (chart.width - 66) * current.duration);
});

// ---- the study (report only) --------------------------------------------------------------
if (data.study) {
  const st = data.study;
  const fig = el('div', { class: 'card' }, el('h2', {}, 'Difficulty per motion: |D3| (Fig. 6)'));
  const bars = el('canvas', { id: 'difficulty', width: 560, height: 200 });
  fig.append(bars);
  right.append(fig);
  const g = bars.getContext('2d');
  const max = Math.max(1, ...data.motions.map((m) => m.d3));
  const bw = (bars.width - 40) / data.motions.length;
  g.font = '11px sans-serif';
  data.motions.forEach((m, i) => {
    const h = m.d3 > 0 ? Math.max(2, (bars.height - 50) * Math.log10(1 + m.d3) / Math.log10(1 + max)) : 0;
    g.fillStyle = m.d3 > 0 ? '#1565c0' : '#bbb';
    g.fillRect(30 + i * bw + 3, bars.height - 30 - h, bw - 6, h);
    g.fillStyle = '#333';
    g.fillText(String(m.d3), 30 + i * bw + 4, bars.height - 34 - h);
    g.save(); g.translate(30 + i * bw + bw / 2, bars.height - 4); g.fillText(m.name, -g.measureText(m.name).width / 2, 0);
    g.restore();
  });
  g.fillText('log scale', 2, 12);
  const tables = el('div', { class: 'card', id: 'counts' });
  right.append(tables);
  const picker = el('div', { class: 'card', id: 'picker' });
  right.append(picker);
  const showStudy = (i) => {
    const m = data.motions[i];
    const t = el('table', {}, el('tr', {}, el('th', {}, 'segment'), el('th', {}, '|D0|'), el('th', {}, '|D1|'),
      el('th', {}, '|D2|'), el('th', {}, 'why candidates left D1')));
    for (const s of m.segments)
      t.append(el('tr', {}, el('td', {}, s.name), el('td', {}, s.d0), el('td', {}, s.d1), el('td', {}, s.d2),
        el('td', {}, s.reasons.map((r) => `${r.why} ${r.n}`).join(', ') || '—')));
    tables.replaceChildren(el('h2', {}, `Motion ${m.name}: |D3| = ${m.d3}, d* ${m.has_best ? 'found' : 'none'}`), t);
    const cmd = el('pre', { id: 'command' });
    const segSel = el('select', { id: 'pick-segment' });
    const idx = el('input', { id: 'pick-index', type: 'number', min: 0, value: 0, style: 'width:7em' });
    const update = () => {
      const seg = m.segments[+segSel.value];
      const file = `${m.name}-${seg.name}-${idx.value}`;
      cmd.textContent = `${st.binary} view ${st.scenario} --motion ${m.motion} --pv ${seg.name}:${idx.value} `
        + `--out ${file}.glb --html ${file}.html`;
    };
    m.segments.forEach((s, k) => segSel.append(el('option', { value: k }, s.name)));
    segSel.addEventListener('change', update); idx.addEventListener('input', update);
    const top = el('table', {}, el('tr', {}, el('th', {}, 'closest PVs'), el('th', {}, 'S'), el('th', {}, 'guides'),
      el('th', {}, 'set'), el('th', {}, 'survived [s]'), el('th', {}, 'violated')));
    m.segments.forEach((s, k) => s.top.forEach((p) => top.append(el('tr', {},
      el('td', {}, el('a', { href: '#', onclick: (e) => { e.preventDefault(); segSel.value = k; idx.value = p.index; update(); } },
        `${s.name}:${p.index}`)), el('td', {}, p.s), el('td', {}, p.configs), el('td', {}, p.set),
      el('td', {}, fmt(p.survived, 3)), el('td', {}, p.violated)))));
    picker.replaceChildren(el('h2', {}, 'View any candidate of pvs.csv'),
      el('div', { class: 'bar' }, 'segment ', segSel, ' index (pvs.csv) ', idx), cmd, top);
    update();
  };
  motionSel.addEventListener('change', () => showStudy(+motionSel.value));
  window.cablepathShowStudy = showStudy;
}

// ---- start ------------------------------------------------------------------------------
let start = 0;
if (params.has('motion')) {
  const p = params.get('motion');
  const byName = data.motions.findIndex((m) => m.name === p);
  start = byName >= 0 ? byName : Math.max(0, Math.min(data.motions.length - 1, parseInt(p, 10) || 0));
}
motionSel.value = start;
const select = (i) => loadMotion(i).then(() => {
  setTime(params.has('t') ? +params.get('t') : 0);
  setView(params.get('view') || 'iso');  // (after setTime: focus=cable frames the cable at t)
});
motionSel.addEventListener('change', () => { playing = false; select(+motionSel.value); });
if (window.cablepathShowStudy) window.cablepathShowStudy(start);
resize();
select(start).then(() => {
  renderer.render(scene, camera);
  needsRender = false;
  if (params.get('play') === '1') playBtn.click();
  document.body.dataset.ready = '1';
  window.cablepath = { setTime, setView, select, get current() { return current; } };
});
requestAnimationFrame(frame);
