// The remote supervisor's page (issue 8, item 6; docs/serve.md): the labelled cloud of a demolish run in 3D,
// with the wall's face, the fitted tubes, what the supervisor designated and the task's progress, step by
// step. It polls /api/run, so a run that is still being written appears push by push.
//
// Query parameters: step=N|final (the step to show first; following the newest otherwise), poll=ms (1000).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { PCDLoader } from 'three/addons/loaders/PCDLoader.js';

const params = new URLSearchParams(location.search);
const pollMs = Math.max(200, Number(params.get('poll') || 1000));
const $ = id => document.getElementById(id);
const status = $('status');

// Label codes of the scene PCDs (autonomy::SceneSnapshot): the dataset's, plus 4 for readings seen through a
// demolished region.
const LABELS = {
  1: { name: 'wall', color: 0xc9a27e },
  2: { name: 'obstacle', color: 0x32d04a },
  3: { name: 'other (floor, room)', color: 0x5b6570 },
  4: { name: 'seen through a demolished region', color: 0xe63c32 },
};
const COLORS = { tube: 0x2a7bff, designated: 0xff00ff, pushed: 0xffe600, face: 0xffffff, unexplained: 0xff8c00 };

function reportError(msg) {
  if (!window.demosegErrors.includes(msg)) window.demosegErrors.push(msg);  // a poll retries: say it once
}
function refreshErrors() {
  status.dataset.errors = String(window.demosegErrors.length);
  $('errors').textContent = window.demosegErrors.join('\n');
}

// ---- three.js scene ------------------------------------------------------------------------------------
const view = $('view');
let renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
} catch (e) {
  reportError('WebGL is not available: ' + e.message);
  throw e;
}
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15171a);
// The model frame is the survey camera's: x right, y down, z forward. Looking from the survey pose with y
// down keeps the wall upright, as the robot saw it.
const camera = new THREE.PerspectiveCamera(50, 1, 0.01, 50);
camera.up.set(0, -1, 0);
camera.position.set(0, -0.15, -0.2);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, 1);
controls.addEventListener('change', () => render());
scene.add(new THREE.AmbientLight(0xffffff, 0.75));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.5, -2, -1);
scene.add(sun);
let content = new THREE.Group();
scene.add(content);

function resize() {
  const w = view.clientWidth || 800, h = view.clientHeight || 600;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  render();
}
function render() {
  renderer.render(scene, camera);
}
window.addEventListener('resize', resize);

const v3 = a => new THREE.Vector3(a[0], a[1], a[2]);

// A cylinder (or capsule) between a and b.
function rod(a, b, radius, color, opacity, capsule) {
  const axis = new THREE.Vector3().subVectors(b, a);
  const len = Math.max(axis.length(), 1e-4);
  const geom = capsule ? new THREE.CapsuleGeometry(radius, len, 4, 12) : new THREE.CylinderGeometry(radius, radius, len, 20);
  const mat = new THREE.MeshStandardMaterial({ color, transparent: opacity < 1, opacity, roughness: 0.5 });
  const m = new THREE.Mesh(geom, mat);
  m.position.copy(a).add(b).multiplyScalar(0.5);
  m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), axis.normalize());
  return m;
}

function polygon(points, color, fillOpacity) {
  const g = new THREE.Group();
  const line = new THREE.BufferGeometry().setFromPoints(points);
  g.add(new THREE.LineLoop(line, new THREE.LineBasicMaterial({ color })));
  if (fillOpacity > 0 && points.length >= 3) {
    const pos = [];
    for (let i = 1; i + 1 < points.length; ++i) pos.push(...points[0].toArray(), ...points[i].toArray(), ...points[i + 1].toArray());
    const fill = new THREE.BufferGeometry();
    fill.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
    g.add(new THREE.Mesh(fill, new THREE.MeshBasicMaterial({ color, transparent: true, opacity: fillOpacity,
                                                             side: THREE.DoubleSide, depthWrite: false })));
  }
  return g;
}

function labelledCloud(geometry) {
  const pos = geometry.getAttribute('position');
  const lab = geometry.getAttribute('label');
  const colors = new Float32Array(pos.count * 3);
  const counts = {};
  const c = new THREE.Color();
  for (let i = 0; i < pos.count; ++i) {
    const l = lab ? lab.getX(i) : 3;
    counts[l] = (counts[l] || 0) + 1;
    c.setHex((LABELS[l] || LABELS[3]).color);
    colors[3 * i] = c.r; colors[3 * i + 1] = c.g; colors[3 * i + 2] = c.b;
  }
  geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
  const pts = new THREE.Points(geometry, new THREE.PointsMaterial({ size: 0.008, vertexColors: true }));
  return { pts, counts };
}

// ---- the run ---------------------------------------------------------------------------------------------
let index = null;        // the latest /api/run
let shown = null;        // key of the step on screen ("0", "1", ..., "final")
let framed = false;      // the camera was placed on the wall once
let loading = false;

function keys() {
  if (!index) return [];
  const k = index.steps.map(s => String(s.step));
  if (index.final) k.push('final');
  return k;
}

async function fetchJson(url) {
  const r = await fetch(url, { cache: 'no-store' });
  if (!r.ok) throw new Error(url + ': HTTP ' + r.status);
  return r.json();
}

function fact(name, value) {
  const tr = document.createElement('tr');
  tr.innerHTML = '<td></td><td></td>';
  tr.children[0].textContent = name;
  tr.children[1].textContent = value;
  $('facts').appendChild(tr);
}

async function show(key) {
  if (loading || key === shown) return;
  loading = true;
  try {
    const isFinal = key === 'final';
    const entry = isFinal ? null : index.steps.find(s => String(s.step) === key);
    const base = isFinal ? '/run/' : '/run/steps/';
    const meta = await fetchJson('/run/' + (isFinal ? index.final : entry.json));
    const buf = await (await fetch(base + meta.cloud, { cache: 'no-store' })).arrayBuffer();
    const geometry = new PCDLoader().parse(buf).geometry;
    const { pts, counts } = labelledCloud(geometry);

    const group = new THREE.Group();
    group.add(pts);
    const corners = meta.wall.corners.map(v3);
    group.add(polygon(corners, COLORS.face, 0.04));
    for (const t of meta.tubes) {
      const p = v3(t.point), d = v3(t.direction).multiplyScalar(0.5 * t.length);
      group.add(rod(p.clone().sub(d), p.clone().add(d), t.radius, COLORS.tube, 0.55, false));
    }
    for (const t of meta.designated.tubes) group.add(rod(v3(t.a), v3(t.b), t.radius, COLORS.designated, 0.6, true));
    for (const poly of meta.designated.no_go) group.add(polygon(poly.map(v3), COLORS.designated, 0.25));
    for (const w of meta.designated.waypoints) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(0.008, 12, 8), new THREE.MeshBasicMaterial({ color: COLORS.designated }));
      s.position.copy(v3(w));
      group.add(s);
    }
    for (const u of meta.unexplained || []) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(u.radius, 10, 6),
                               new THREE.MeshStandardMaterial({ color: COLORS.unexplained, transparent: true, opacity: 0.55 }));
      s.position.copy(v3(u.centre));
      group.add(s);
    }
    if (meta.pushed) {
      const s = new THREE.Mesh(new THREE.SphereGeometry(0.012, 16, 10), new THREE.MeshBasicMaterial({ color: COLORS.pushed }));
      s.position.copy(v3(meta.pushed));
      group.add(s);
    }
    scene.remove(content);
    content.traverse(o => { if (o.geometry) o.geometry.dispose(); if (o.material) o.material.dispose(); });
    content = group;
    scene.add(content);

    if (!framed) {
      // Look at the wall's face from in front of its centre, far enough to see all of it.
      const centre = corners.reduce((a, b) => a.add(b), new THREE.Vector3()).multiplyScalar(0.25);
      const n = v3(meta.wall.normal).normalize();
      const size = Math.max(corners[0].distanceTo(corners[1]), corners[1].distanceTo(corners[2]));
      const dist = 1.3 * size / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * Math.min(1, camera.aspect));
      camera.position.copy(centre).addScaledVector(n, Math.max(0.4, dist)).add(new THREE.Vector3(0, -0.12 * size, 0));
      controls.target.copy(centre);
      controls.update();
      framed = true;
    }

    // The panel: what this step says, from its JSON.
    const p = meta.progress;
    $('progress').textContent = (100 * p).toFixed(1) + ' %';
    $('true-progress').textContent = meta.true_progress == null ? '' : 'true (simulator): ' + (100 * meta.true_progress).toFixed(1) + ' %';
    $('bar-fill').style.width = Math.min(100, 100 * p) + '%';
    $('step-label').textContent = isFinal ? 'final (' + index.steps.length + ' pushes)' : (Number(key) + 1) + ' of ' + index.steps.length;
    $('facts').innerHTML = '';
    if (!isFinal) {
      fact('push', meta.plan_status + (meta.collision ? ', COLLISION' : ''));
      fact('frame', meta.frame_status + (meta.dead_reckoned ? ' (pose from odometry)' : ''));
      fact('area removed', (1e4 * meta.measured_area_m2).toFixed(1) + ' cm²');
      fact('contact height', (100 * meta.contact.height_m).toFixed(1) + ' cm');
    } else if (index.summary) {
      const s = index.summary;
      fact('status', s.status);
      fact('pushes', String(s.steps));
      fact('collisions', String(s.collisions));
      if (s.demolished_bricks != null) fact('bricks (simulator)', s.demolished_bricks + ' / ' + s.removable_bricks);
    }
    fact('points', String(geometry.getAttribute('position').count) + (!meta.labelled ? ' (frame lost: unlabelled)' : meta.labels_from_plane ? ' (pose from odometry: labelled by the wall plane)' : ''));
    fact('fitted tubes', String(meta.tubes.length) + ((meta.unexplained || []).length ? ', ' + meta.unexplained.length + ' unexplained voxels' : ''));
    fact('designated', meta.designated.tubes.length + ' tube segment(s), ' + meta.designated.no_go.length + ' no-go region(s)');
    const png = isFinal ? index.final_png : entry.png;
    if (png) $('front').src = '/run/' + png;
    $('front').style.display = png ? '' : 'none';

    shown = key;
    status.dataset.step = key;
    status.dataset.progress = String(p);
    status.dataset.points = String(geometry.getAttribute('position').count);
    status.dataset.counts = JSON.stringify(counts);
    render();
  } catch (e) {
    reportError('step ' + key + ': ' + e.message);
  } finally {
    loading = false;
    refreshErrors();
  }
}

function legend() {
  const rows = Object.values(LABELS).map(l => [l.color, l.name]);
  rows.push([COLORS.tube, 'fitted tube'], [COLORS.designated, 'designated (walled-in tube, no-go region, way-points)'],
            [COLORS.unexplained, 'unexplained obstacle (no primitive): avoided'], [COLORS.pushed, 'the contact pushed']);
  $('legend').innerHTML = '';
  for (const [c, name] of rows) {
    const d = document.createElement('div');
    d.innerHTML = '<i></i>';
    d.firstChild.style.background = '#' + c.toString(16).padStart(6, '0');
    d.appendChild(document.createTextNode(name));
    $('legend').appendChild(d);
  }
}

async function poll() {
  try {
    index = await fetchJson('/api/run');
  } catch (e) {
    // The server went away (the run is over, or the network): keep what is on screen and say so.
    $('run-state').textContent = 'no answer from the server (' + e.message + '); retrying';
    setTimeout(poll, pollMs);
    return;
  }
  $('folder').textContent = index.folder;
  const k = keys();
  const slider = $('step');
  slider.max = String(Math.max(0, k.length - 1));
  slider.disabled = k.length === 0;
  const state = index.finished ? 'finished' : k.length ? 'live' : 'empty';
  status.dataset.state = state;
  status.dataset.steps = String(index.steps.length);
  $('run-state').textContent = index.finished
      ? 'run finished: ' + index.summary.status + ', ' + index.steps.length + ' pushes'
      : k.length ? 'run in progress: ' + index.steps.length + ' pushes so far (updating)' : 'waiting for the first push…';
  let want = null;
  const asked = params.get('step');
  if (asked !== null && shown === null && k.includes(asked)) want = asked;
  else if ($('follow').checked && k.length) want = k[k.length - 1];
  if (want !== null) {
    slider.value = String(k.indexOf(want));
    await show(want);
  }
  refreshErrors();
  setTimeout(poll, pollMs);
}

$('step').addEventListener('input', () => {
  const k = keys();
  $('follow').checked = Number($('step').value) === k.length - 1;
  show(k[Number($('step').value)]);
});
if (params.get('step') !== null) $('follow').checked = false;
legend();
resize();
poll();
