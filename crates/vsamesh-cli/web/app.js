// vsamesh view: the page. Draws the mesh sent once by the server (typed arrays), coloured by
// the labels each update brings (a u32 texture read per face in the shaders: an update is
// one texture upload, not a geometry rebuild), with region boundaries and an optional
// wireframe drawn in the fragment shader; proxies as ellipses; the output mesh; the error
// timeline. Clicks and buttons call the server's operations; updates arrive over a WebSocket.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';

const token = new URLSearchParams(location.search).get('token') || '';
const api = (path, params = {}) => {
  const q = new URLSearchParams({ ...params, token });
  return `${path}?${q}`;
};
const $ = (id) => document.getElementById(id);
const NONE = 0xffffffff;
const TEX_W = 2048;

// Everything the tests and the measurements read.
const vsa = window.vsa = {
  ready: false, colored: false, state: null, labels: null, updates: 0, log: [],
  latencies: [], lastPick: null, lastResult: null, lastError: null, frames: 0,
  timing: { start: performance.now() },
};

// ---- frames: u32 magic, u32 n, n bytes of JSON, then 4-byte aligned arrays
function parseFrame(buf) {
  const dv = new DataView(buf);
  if (dv.getUint32(0, true) !== 0x46415356) throw new Error('not a vsamesh frame');
  const n = dv.getUint32(4, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 8, n)));
  const base = 8 + n;
  const arrays = {};
  for (const [name, a] of Object.entries(header.arrays || {})) {
    const T = a.type === 'f32' ? Float32Array : Uint32Array;
    arrays[name] = new T(buf, base + a.offset, a.length);
  }
  return { header, arrays };
}

// ---- the proxy palette: the same colours as the CLI's PLY output and `vsamesh render`
function proxyColor(id) {
  const h = ((id * 0.618033988749895) % 1) * 6;
  const [s, v] = id % 3 === 0 ? [0.70, 0.95] : id % 3 === 1 ? [0.90, 0.75] : [0.45, 0.90];
  const sector = Math.min(Math.floor(h), 5);
  const f = h - sector;
  const p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const rgb = [[v, t, p], [q, v, p], [p, v, t], [p, q, v], [t, p, v], [v, p, q]][sector];
  return rgb.map((c) => Math.round(c * 255));
}

// ---- renderer, camera, controls
const viewport = $('viewport');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setClearColor(0x1d2024);
viewport.appendChild(renderer.domElement);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(camera);
camera.add(new THREE.DirectionalLight(0xffffff, 2.2));
scene.add(new THREE.AmbientLight(0xffffff, 0.9));
let dirty = true;
controls.addEventListener('change', () => { dirty = true; });

function resize() {
  const w = viewport.clientWidth, h = viewport.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  dirty = true;
}
window.addEventListener('resize', resize);

// ---- the input mesh: non-indexed positions; face = gl_VertexID / 3 indexes the textures
let mesh = null; // { faces, radius, center, neighbors, geometry, object, uniforms }

function dataTexture(data, rows, format, type, internal) {
  const t = new THREE.DataTexture(data, TEX_W, rows, format, type);
  t.internalFormat = internal;
  t.minFilter = t.magFilter = THREE.NearestFilter;
  t.generateMipmaps = false;
  t.needsUpdate = true;
  return t;
}

const faceLookup = /* glsl */`
  precision highp float; precision highp int;
  uniform highp usampler2D labelTex;
  uniform highp usampler2D maskTex;
  uniform highp sampler2D weightTex;
  uniform highp sampler2D paletteTex;
  ivec2 texel(int i) { return ivec2(i % ${TEX_W}, i / ${TEX_W}); }
`;

const vertexShader = faceLookup + /* glsl */`
  uniform float showColors, showWeights, maxWeight;
  uniform int selected;
  flat out vec3 vColor;
  flat out uint vMask;
  out vec3 vBary;
  out vec3 vViewPos;
  void main() {
    int face = gl_VertexID / 3;
    int corner = gl_VertexID - 3 * face;
    uint label = texelFetch(labelTex, texel(face), 0).r;
    vMask = texelFetch(maskTex, texel(face), 0).r;
    vec3 c = vec3(0.78);
    if (showColors > 0.5 && label != 0xffffffffu) c = texelFetch(paletteTex, texel(int(label)), 0).rgb;
    if (showWeights > 0.5) {
      float w = texelFetch(weightTex, texel(face), 0).r;
      float s = clamp(log(max(w, 1.0)) / log(max(maxWeight, 1.0001)), 0.0, 1.0);
      c = mix(c, vec3(0.9, 0.05, 0.6), 0.8 * s);
    }
    if (int(label) == selected) c = mix(c, vec3(1.0), 0.4);
    vColor = c;
    vBary = vec3(corner == 0, corner == 1, corner == 2);
    vec4 mv = modelViewMatrix * vec4(position, 1.0);
    vViewPos = mv.xyz;
    gl_Position = projectionMatrix * mv;
  }
`;

const fragmentShader = /* glsl */`
  precision highp float; precision highp int;
  uniform float showBoundaries, showWireframe;
  flat in vec3 vColor;
  flat in uint vMask;
  in vec3 vBary;
  in vec3 vViewPos;
  out vec4 fragColor;
  void main() {
    vec3 n = normalize(cross(dFdx(vViewPos), dFdy(vViewPos)));
    vec3 toEye = normalize(-vViewPos);
    float shade = 0.3 + 0.7 * abs(dot(n, toEye));
    vec3 col = vColor * shade;
    vec3 d = fwidth(vBary);
    float line = 0.0;
    if (showWireframe > 0.5) {
      vec3 a = smoothstep(vec3(0.0), d * 1.0, vBary);
      line = max(line, 0.45 * (1.0 - min(min(a.x, a.y), a.z)));
    }
    if (showBoundaries > 0.5 && vMask != 0u) {
      // edge i runs from corner i to corner i+1: opposite corner i+2
      vec3 a = smoothstep(d * 0.6, d * 1.6, vBary);
      if ((vMask & 1u) != 0u) line = max(line, 1.0 - a.z);
      if ((vMask & 2u) != 0u) line = max(line, 1.0 - a.x);
      if ((vMask & 4u) != 0u) line = max(line, 1.0 - a.y);
    }
    fragColor = vec4(mix(col, vec3(0.04), line), 1.0);
  }
`;

// face id + 1 in the red, green and blue bytes
const pickVertex = faceLookup + /* glsl */`
  flat out vec4 vId;
  void main() {
    int id = gl_VertexID / 3 + 1;
    vId = vec4(float(id & 255), float((id >> 8) & 255), float((id >> 16) & 255), 255.0) / 255.0;
    gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
  }
`;
const pickFragment = /* glsl */`
  precision highp float;
  flat in vec4 vId;
  out vec4 fragColor;
  void main() { fragColor = vId; }
`;

function buildMesh(header, arrays) {
  const F = header.faces;
  const P = arrays.positions, T = arrays.triangles;
  const pos = new Float32Array(9 * F);
  for (let f = 0; f < F; f++) {
    for (let c = 0; c < 3; c++) {
      const v = T[3 * f + c];
      pos[9 * f + 3 * c] = P[3 * v];
      pos[9 * f + 3 * c + 1] = P[3 * v + 1];
      pos[9 * f + 3 * c + 2] = P[3 * v + 2];
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  geometry.computeBoundingSphere();
  const rows = Math.max(1, Math.ceil(F / TEX_W));
  const labelData = new Uint32Array(TEX_W * rows).fill(NONE);
  const maskData = new Uint8Array(TEX_W * rows);
  const weightData = new Float32Array(TEX_W * rows).fill(1);
  const uniforms = {
    labelTex: { value: dataTexture(labelData, rows, THREE.RedIntegerFormat, THREE.UnsignedIntType, 'R32UI') },
    maskTex: { value: dataTexture(maskData, rows, THREE.RedIntegerFormat, THREE.UnsignedByteType, 'R8UI') },
    weightTex: { value: dataTexture(weightData, rows, THREE.RedFormat, THREE.FloatType, 'R32F') },
    paletteTex: { value: null },
    showColors: { value: 1 }, showWeights: { value: 0 }, maxWeight: { value: 1 },
    showBoundaries: { value: 1 }, showWireframe: { value: 0 }, selected: { value: -1 },
  };
  const material = new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3, uniforms, vertexShader, fragmentShader, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  });
  const object = new THREE.Mesh(geometry, material);
  object.frustumCulled = false;
  scene.add(object);
  const pickMaterial = new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3, uniforms, vertexShader: pickVertex, fragmentShader: pickFragment,
    side: THREE.DoubleSide,
  });
  const pickScene = new THREE.Scene();
  const pickObject = new THREE.Mesh(geometry, pickMaterial);
  pickObject.frustumCulled = false;
  pickScene.add(pickObject);
  mesh = {
    faces: F, header, neighbors: arrays.neighbors, geometry, object, uniforms,
    labelData, maskData, weightData, pickScene, radius: geometry.boundingSphere.radius,
    center: header.center, paletteSize: 0, weightsVersion: 0, outputVersion: 0,
  };
  ensurePalette(64);
  fit();
}

function ensurePalette(k) {
  if (k <= mesh.paletteSize) return;
  const size = Math.max(64, 1 << Math.ceil(Math.log2(k)));
  const rows = Math.max(1, Math.ceil(size / TEX_W));
  const data = new Uint8Array(4 * TEX_W * rows);
  for (let i = 0; i < size; i++) {
    const [r, g, b] = proxyColor(i);
    data.set([r, g, b, 255], 4 * i);
  }
  const old = mesh.uniforms.paletteTex.value;
  mesh.uniforms.paletteTex.value = dataTexture(data, rows, THREE.RGBAFormat, THREE.UnsignedByteType, 'RGBA8');
  if (old) old.dispose();
  mesh.paletteSize = size;
}

// boundary bits per face: bit i when the face across edge i has another label (or none)
function updateLabels(labels) {
  const { labelData, maskData, neighbors } = mesh;
  labelData.set(labels);
  const F = mesh.faces;
  for (let f = 0; f < F; f++) {
    const l = labels[f];
    let m = 0;
    for (let i = 0; i < 3; i++) {
      const g = neighbors[3 * f + i];
      if (g === NONE || labels[g] !== l) m |= 1 << i;
    }
    maskData[f] = m;
  }
  mesh.uniforms.labelTex.value.needsUpdate = true;
  mesh.uniforms.maskTex.value.needsUpdate = true;
}

function fit() {
  if (!mesh) return;
  const r = mesh.radius || 1;
  const dist = r / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.05;
  const dir = camera.position.clone().sub(controls.target);
  if (dir.lengthSq() < 1e-12) dir.set(-1, 0.75, -1.3);
  dir.normalize();
  controls.target.set(0, 0, 0);
  camera.position.copy(dir.multiplyScalar(dist));
  camera.near = dist / 100;
  camera.far = dist * 10;
  camera.updateProjectionMatrix();
  controls.update();
  dirty = true;
}

// ---- picking: one pixel of a face-id render under the pointer
const pickTarget = new THREE.WebGLRenderTarget(1, 1);
const pickPixel = new Uint8Array(4);
function pickAt(x, y) {
  if (!mesh) return -1;
  const w = renderer.domElement.clientWidth, h = renderer.domElement.clientHeight;
  const dpr = renderer.getPixelRatio();
  camera.setViewOffset(w * dpr, h * dpr, Math.round(x * dpr), Math.round(y * dpr), 1, 1);
  renderer.setRenderTarget(pickTarget);
  renderer.setClearColor(0x000000, 0);
  renderer.clear();
  renderer.render(mesh.pickScene, camera);
  renderer.readRenderTargetPixels(pickTarget, 0, 0, 1, 1, pickPixel);
  renderer.setRenderTarget(null);
  renderer.setClearColor(0x1d2024, 1);
  camera.clearViewOffset();
  const id = pickPixel[0] + 256 * pickPixel[1] + 65536 * pickPixel[2];
  return id - 1;
}
vsa.pickAt = pickAt;

// ---- proxies as ellipses (Fig. 1) with their normals
let ellipses = null, normals = null;
const disc = new THREE.CircleGeometry(1, 40);
function updateProxies(proxies) {
  if (ellipses) { scene.remove(ellipses); ellipses.dispose(); ellipses = null; }
  if (normals) { scene.remove(normals); normals.geometry.dispose(); normals = null; }
  if (!proxies || !proxies.length) return;
  const c = mesh.center, k = proxies.length, len = 0.04 * mesh.radius;
  ellipses = new THREE.InstancedMesh(disc, new THREE.MeshBasicMaterial({
    transparent: true, opacity: 0.6, side: THREE.DoubleSide, depthWrite: false,
  }), k);
  const m = new THREE.Matrix4(), color = new THREE.Color();
  const lines = new Float32Array(6 * k);
  proxies.forEach((p, i) => {
    const n = new THREE.Vector3(...p.normal);
    const a0 = new THREE.Vector3(...p.axes[0]).multiplyScalar(Math.max(p.radii[0], 1e-9));
    const a1 = new THREE.Vector3(...p.axes[1]).multiplyScalar(Math.max(p.radii[1], 1e-9));
    const at = new THREE.Vector3(p.center[0] - c[0], p.center[1] - c[1], p.center[2] - c[2])
      .addScaledVector(n, 0.002 * mesh.radius);
    m.makeBasis(a0, a1, n).setPosition(at);
    ellipses.setMatrixAt(i, m);
    const [r, g, b] = proxyColor(i);
    ellipses.setColorAt(i, color.setRGB(r / 255, g / 255, b / 255, THREE.SRGBColorSpace));
    lines.set([at.x, at.y, at.z, at.x + n.x * len, at.y + n.y * len, at.z + n.z * len], 6 * i);
  });
  const lg = new THREE.BufferGeometry();
  lg.setAttribute('position', new THREE.BufferAttribute(lines, 3));
  normals = new THREE.LineSegments(lg, new THREE.LineBasicMaterial({ color: 0xffffff }));
  const show = $('show-proxies').checked;
  ellipses.visible = normals.visible = show;
  scene.add(ellipses, normals);
}

// ---- the output mesh
let output = null;
function clearOutput() {
  if (!output) return;
  scene.remove(output);
  output.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
  output = null;
  dirty = true;
}
async function loadOutput(version) {
  const r = await fetch(api('/api/output'));
  if (!r.ok) return;
  const { header, arrays } = parseFrame(await r.arrayBuffer());
  if (mesh.outputVersion > header.version) return;
  clearOutput();
  mesh.outputVersion = Math.max(version, header.version);
  const P = arrays.positions, T = arrays.triangles, prox = arrays.proxy;
  const nt = T.length / 3;
  const pos = new Float32Array(9 * nt), col = new Float32Array(9 * nt);
  const color = new THREE.Color();
  for (let t = 0; t < nt; t++) {
    const [r, g, b] = proxyColor(prox[t]);
    color.setRGB(r / 255, g / 255, b / 255, THREE.SRGBColorSpace);
    for (let c = 0; c < 3; c++) {
      const v = T[3 * t + c];
      pos.set([P[3 * v], P[3 * v + 1], P[3 * v + 2]], 9 * t + 3 * c);
      col.set([color.r, color.g, color.b], 9 * t + 3 * c);
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.BufferAttribute(col, 3));
  g.computeVertexNormals();
  const faces = new THREE.Mesh(g, new THREE.MeshLambertMaterial({
    vertexColors: true, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  }));
  const eg = new THREE.BufferGeometry();
  eg.setAttribute('position', new THREE.BufferAttribute(P, 3));
  eg.setIndex(new THREE.BufferAttribute(arrays.edges, 1));
  const edges = new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ color: 0x101010 }));
  output = new THREE.Group();
  output.add(faces, edges);
  output.visible = $('show-output').checked;
  scene.add(output);
  dirty = true;
}

async function loadWeights(version) {
  const r = await fetch(api('/api/weights'));
  if (!r.ok) return;
  const w = new Float32Array(await r.arrayBuffer());
  if (w.length !== mesh.faces) return;
  mesh.weightData.set(w);
  let max = 1;
  for (const x of w) if (x > max) max = x;
  mesh.uniforms.maxWeight.value = max;
  mesh.uniforms.weightTex.value.needsUpdate = true;
  mesh.weightsVersion = version;
  vsa.weights = w;
  dirty = true;
}

// ---- updates from the server
let pendingLatency = null; // { t, version }
function applyUpdate(state, labels) {
  vsa.state = state;
  vsa.updates++;
  vsa.log.push({ version: state.version, error: state.error, k: state.k, run: state.run || null,
    best: state.timeline && state.timeline.length ? state.timeline[state.timeline.length - 1][2] : null });
  if (vsa.log.length > 5000) vsa.log.splice(0, 1000);
  if (!mesh) return;
  if (!vsa.settingsShown && state.k) {
    vsa.settingsShown = true;
    $('k').value = state.k; $('metric').value = state.metric; $('seeding').value = state.seeding;
    $('assign').value = state.assign; $('seed').value = state.seed;
  }
  if (labels.length === mesh.faces) {
    vsa.labels = labels.slice();
    ensurePalette(state.k);
    updateLabels(labels);
    vsa.labelsVersion = state.version;
  }
  updateProxies(state.proxies);
  if (state.weights_version !== mesh.weightsVersion) loadWeights(state.weights_version);
  if (state.output && state.output_version !== mesh.outputVersion) loadOutput(state.output_version);
  if (!state.output) { clearOutput(); mesh.outputVersion = -1; }
  $('verdict').innerHTML = state.output
    ? (state.output.valid ? '<span class="ok">valid</span>' : `<span class="bad">invalid: ${state.output.problems.join('; ')}</span>`)
    : '';
  showInfo();
  drawPlot();
  dirty = true;
}

function showInfo() {
  const s = vsa.state;
  if (!s) return;
  const lo = s.last_op && s.last_op.op ? `${s.last_op.op} ${(1000 * s.last_op.seconds).toFixed(0)} ms` : '';
  const run = s.run ? `  iteration ${s.run.iteration}/${s.run.of}` : '';
  const lat = vsa.latencies.length ? `${vsa.latencies[vsa.latencies.length - 1].toFixed(0)} ms` : '-';
  $('info').textContent =
    `${mesh ? mesh.header.file : ''}\n` +
    `faces ${s.faces}  k ${s.k}  ${s.metric}  ${s.assign}\n` +
    `error ${s.error !== undefined ? s.error.toExponential(4) : '-'}${run}\n` +
    `${s.status}  ${lo}\nclick→colours ${lat}` + (s.painted ? '  painted' : '');
}

// the error timeline: every iteration and edit; the dashed line is the best kept by runs
function drawPlot() {
  const cv = $('plot'), g = cv.getContext('2d');
  g.clearRect(0, 0, cv.width, cv.height);
  const tl = (vsa.state && vsa.state.timeline) || [];
  if (!tl.length) return;
  const es = tl.map((p) => p[0]).filter((e) => e > 0);
  let lo = Math.min(...es, Infinity), hi = Math.max(...es, -Infinity);
  if (!isFinite(lo)) { lo = 0; hi = 1; }
  if (hi <= lo) hi = lo * 1.1 + 1e-30;
  const L = 8, R = cv.width - 8, T = 22, B = cv.height - 10;
  const X = (i) => L + (R - L) * (tl.length === 1 ? 0.5 : i / (tl.length - 1));
  const ly = (e) => Math.log(Math.max(e, lo));
  const Y = (e) => B - (B - T) * (ly(e) - Math.log(lo)) / Math.max(Math.log(hi) - Math.log(lo), 1e-12);
  g.strokeStyle = '#fc6'; g.setLineDash([6, 4]); g.lineWidth = 2; g.beginPath();
  tl.forEach((p, i) => { const y = Y(p[2]); i ? g.lineTo(X(i), y) : g.moveTo(X(i), y); });
  g.stroke(); g.setLineDash([]);
  g.strokeStyle = '#6cf'; g.lineWidth = 2; g.beginPath();
  tl.forEach((p, i) => { const y = Y(p[0]); i ? g.lineTo(X(i), y) : g.moveTo(X(i), y); });
  g.stroke();
  g.fillStyle = '#6cf';
  tl.forEach((p, i) => { if (p[1] !== 'iteration') g.fillRect(X(i) - 3, Y(p[0]) - 3, 6, 6); });
  g.fillStyle = '#ccc'; g.font = '20px sans-serif';
  g.fillText(`error ${hi.toExponential(2)} … ${lo.toExponential(2)} (log)`, L, 18);
}

// ---- WebSocket with reconnection
let ws = null;
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => { $('conn').textContent = 'live'; $('conn').className = 'ok'; vsa.connected = true; };
  ws.onmessage = (ev) => {
    const { header, arrays } = parseFrame(ev.data);
    delete header.arrays;
    applyUpdate(header, arrays.labels);
  };
  ws.onclose = () => {
    vsa.connected = false;
    $('conn').textContent = 'reconnecting'; $('conn').className = 'bad';
    setTimeout(connect, 500);
  };
}

// ---- operations
function message(text, bad = false) {
  const m = $('message');
  m.textContent = text;
  m.className = bad ? 'bad' : '';
}
async function op(body) {
  const r = await fetch(api('/api/op'), {
    method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body),
  });
  let j;
  try { j = await r.json(); } catch { j = { error: `${r.status} ${r.statusText}` }; }
  if (!r.ok) {
    vsa.lastError = j.error;
    message(`${body.op}: ${j.error}`, true);
    throw new Error(j.error);
  }
  vsa.lastResult = j;
  return j;
}
vsa.op = op;

async function run(n) {
  const r = await op({ op: 'run', iterations: n });
  message(`ran ${r.iterations} iterations (${r.seconds.toFixed(2)} s), kept error ${r.error.toExponential(4)}`);
  return r;
}
vsa.run = run;

function tool() { return document.querySelector('input[name=tool]:checked').value; }

async function clickAt(x, y) {
  const face = pickAt(x, y);
  const t0 = performance.now();
  vsa.lastPick = { face, x, y, tool: tool() };
  if (face < 0 || !vsa.labels) return null;
  const region = vsa.labels[face];
  pendingLatency = { t: t0, version: vsa.state ? vsa.state.version : 0 };
  let r;
  try {
    switch (tool()) {
      case 'insert': r = await op({ op: 'insert', face }); break;
      case 'delete': r = await op({ op: 'delete', region }); break;
      case 'split': r = await op({ op: 'split', region }); break;
      default: pendingLatency = null; mesh.uniforms.selected.value = region; dirty = true;
        message(`face ${face}, region ${region}`); return null;
    }
  } catch { pendingLatency = null; return null; }
  vsa.lastPick.result = r;
  message(`${tool()} at face ${face}: ${JSON.stringify(r)}`);
  return r;
}
vsa.clickAt = clickAt;

let painting = false, paintBusy = false, paintQueued = null;
async function paintAt(x, y) {
  const face = pickAt(x, y);
  if (face < 0) return;
  if (paintBusy) { paintQueued = [x, y]; return; }
  paintBusy = true;
  try {
    const r = await op({ op: 'paint', face, radius: +$('brush-radius').value,
      strength: +$('brush-strength').value, erase: $('brush-erase').checked });
    vsa.lastPaint = { face, ...r };
  } catch { /* shown */ }
  paintBusy = false;
  if (paintQueued) { const [qx, qy] = paintQueued; paintQueued = null; paintAt(qx, qy); }
}
async function endStroke() {
  while (paintBusy) await new Promise((r) => setTimeout(r, 10));
  if ($('brush-run').checked) await run(+$('run-n').value || 5).catch(() => {});
}

// pointer: a click (little motion) acts with the current tool; paint drags the brush
let down = null;
const canvas = renderer.domElement;
canvas.addEventListener('pointerdown', (e) => {
  down = { x: e.offsetX, y: e.offsetY };
  if (tool() === 'paint') { painting = true; paintAt(e.offsetX, e.offsetY); }
});
canvas.addEventListener('pointermove', (e) => {
  if (painting) paintAt(e.offsetX, e.offsetY);
});
canvas.addEventListener('pointerup', (e) => {
  if (painting) { painting = false; endStroke(); return; }
  if (down && Math.hypot(e.offsetX - down.x, e.offsetY - down.y) < 5) clickAt(e.offsetX, e.offsetY);
  down = null;
});

// ---- panel
document.querySelectorAll('input[name=tool]').forEach((r) => r.addEventListener('change', () => {
  controls.enabled = tool() !== 'paint';
}));
const layers = {
  'show-input': (v) => { if (mesh) mesh.object.visible = v; },
  'show-colors': (v) => { if (mesh) mesh.uniforms.showColors.value = +v; },
  'show-boundaries': (v) => { if (mesh) mesh.uniforms.showBoundaries.value = +v; },
  'show-wireframe': (v) => { if (mesh) mesh.uniforms.showWireframe.value = +v; },
  'show-proxies': (v) => { if (ellipses) ellipses.visible = normals.visible = v; },
  'show-weights': (v) => { if (mesh) mesh.uniforms.showWeights.value = +v; },
  'show-output': (v) => { if (output) output.visible = v; },
};
for (const [id, f] of Object.entries(layers)) {
  $(id).addEventListener('change', (e) => { f(e.target.checked); dirty = true; });
}
$('fit').onclick = fit;
$('run').onclick = () => run(+$('run-n').value || 10).catch(() => {});
$('pause').onclick = () => fetch(api('/api/pause'), { method: 'POST' });
$('step').onclick = () => op({ op: 'step' }).catch(() => {});
$('teleport').onclick = () => op({ op: 'teleport' }).then((r) => message(r.teleported ? 'teleported' : 'no teleportation passes the test')).catch(() => {});
$('merge-best').onclick = () => op({ op: 'merge_best' }).catch(() => {});
$('add-worst').onclick = () => op({ op: 'add_worst', count: 1 }).catch(() => {});
$('clear-weights').onclick = () => op({ op: 'clear_weights' }).catch(() => {});
$('restart').onclick = () => op({
  op: 'restart', k: +$('k').value, metric: $('metric').value, seeding: $('seeding').value,
  assign: $('assign').value, seed: +$('seed').value,
}).catch(() => {});
$('mesh').onclick = () => op({ op: 'mesh', chord_threshold: +$('chord').value, triangles: $('triangles').checked })
  .then((r) => message(`output: ${r.vertices} vertices, ${r.faces} ${r.polygons ? 'polygons' : 'triangles'}, ${r.valid ? 'valid' : 'INVALID'} (${(1000 * r.seconds).toFixed(0)} ms)`))
  .catch(() => {});
$('export').onclick = () => op({
  op: 'export', path: $('export-path').value, what: $('export-what').value, overwrite: $('export-overwrite').checked,
}).then((r) => message(`wrote ${r.written} (${r.bytes} bytes)`)).catch(() => {});
document.querySelectorAll('#downloads a').forEach((a) => {
  const params = { what: a.dataset.what };
  if (a.dataset.format) params.format = a.dataset.format;
  a.href = api('/api/download', params);
  a.download = a.textContent;
});
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
  if (e.key === 'f') fit();
  if (e.key === 's') op({ op: 'step' }).catch(() => {});
  if (e.key === ' ') {
    e.preventDefault();
    if (vsa.state && vsa.state.run) fetch(api('/api/pause'), { method: 'POST' });
    else run(+$('run-n').value || 10).catch(() => {});
  }
});

// ---- frame loop: draws only when something changed
function loop() {
  requestAnimationFrame(loop);
  if (!dirty) return;
  dirty = false;
  renderer.render(scene, camera);
  vsa.frames++;
  if (mesh && !vsa.ready) { vsa.ready = true; vsa.timing.firstPicture = performance.now(); }
  if (mesh && vsa.labelsVersion && !vsa.colored) { vsa.colored = true; vsa.timing.firstColors = performance.now(); }
  if (pendingLatency && vsa.labelsVersion > pendingLatency.version) {
    vsa.latencies.push(performance.now() - pendingLatency.t);
    pendingLatency = null;
    showInfo();
  }
}

// orbit benchmark for the README: n frames, each rotated and drawn, the GPU waited for
vsa.benchOrbit = (n = 60) => {
  const gl = renderer.getContext();
  const px = new Uint8Array(4);
  const times = [];
  for (let i = 0; i < n; i++) {
    const t = performance.now();
    camera.position.applyAxisAngle(new THREE.Vector3(0, 1, 0), (2 * Math.PI) / n);
    camera.lookAt(controls.target);
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    times.push(performance.now() - t);
  }
  times.sort((a, b) => a - b);
  dirty = true;
  return { mean: times.reduce((a, b) => a + b, 0) / n, median: times[n >> 1], max: times[n - 1] };
};

async function main() {
  resize();
  loop();
  const t = performance.now();
  const r = await fetch(api('/api/mesh'));
  if (!r.ok) { message(`cannot load the mesh: ${r.status} ${await r.text()}`, true); return; }
  const { header, arrays } = parseFrame(await r.arrayBuffer());
  vsa.timing.meshLoaded = performance.now();
  vsa.timing.meshFetch = vsa.timing.meshLoaded - t;
  buildMesh(header, arrays);
  for (const [id, f] of Object.entries(layers)) f($(id).checked);
  connect();
}
main();
