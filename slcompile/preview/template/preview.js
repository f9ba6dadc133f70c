// The preview page's player (written into the page by slcompile/preview/page.py).
//
// Loads the embedded .glb with three.js, lists the signs with their SignWriting (each symbol its
// own SVG element, signs.js) and readings, and plays the clips: play, pause, loop, speed, a timeline to
// scrub, an orbiting camera with front and side views.  The symbols of the segment being played
// are highlighted.  Keyboard as the thesis's interactive controller (4.5.1): left and right go to
// the previous and next sign, space plays and pauses, enter plays the sentence, letters and
// digits fingerspell: the clips `letter:<letter>` one after another, each letter's hold reached
// from the previous letter's by blending the two poses (the page cannot solve a new transition,
// so it skips the letters' own transitions to and from rest between letters).
// The page's state is window.slcompilePreview, for people and for the tests.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/GLTFLoader.js';
import { OrbitControls } from 'three/addons/OrbitControls.js';
import { drawSign, listSigns } from 'slcompile/preview/signs';

const data = JSON.parse(document.getElementById('slcompile-data').textContent);
const $ = (id) => document.getElementById(id);

const state = {
  ready: false, error: null, clip: null, time: 0, duration: 0, playing: false, loop: true,
  speed: 1, segment: -1, segmentKind: null, activeSign: null, activeSymbols: [],
  spelled: '', spelling: [], spellingAt: -1, blending: 0, view: 'front', frames: 0,
};
const clips = new Map();      // name -> THREE.AnimationClip
const rows = new Map();       // name -> {segments, element?, svg?, signs?}
const order = [];             // the clips the arrows step through: the signs, then the sentence
let mixer = null, action = null, scene = null, camera = null, renderer = null, controls = null;
let blend = null;              // between two letters: {from: action, fromTime, length}
let target = new THREE.Vector3(0, 1.3, 0), distance = 2.4;

function buildList() {
  $('title').textContent = data.title;
  $('alphabet-name').textContent = `${data.alphabetName} manual alphabet`;
  const picked = (name) => { select(name); play(); };
  for (const [name, row] of listSigns(data, $('sign-list'), picked)) {
    rows.set(name, row);
    if (!row.letter) order.push(name);
  }
}

function setupScene(gltf) {
  const canvas = $('canvas');
  renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(new THREE.Color(data.background), 1);
  scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
  for (const [x, y, z, intensity] of [[1.5, 3, 4, 1.4], [-3, 2, 1, 0.6]]) {  // key and fill
    const light = new THREE.DirectionalLight(0xffffff, intensity);
    light.position.set(x, y, z);
    scene.add(light);
  }
  scene.add(gltf.scene);
  let meshes = 0;
  // a mesh without a material gets the loader's default, fully metallic (black without an
  // environment map): show it matte instead
  const matte = new THREE.MeshStandardMaterial({ color: 0xc9b8a8, metalness: 0, roughness: 0.8 });
  const noMaterials = !(gltf.parser.json.materials || []).length;
  gltf.scene.traverse((node) => {
    if (!node.isMesh) return;
    meshes += 1;
    if (noMaterials) node.material = matte;
  });
  if (!meshes) {  // --no-mesh: draw the skeleton
    const helper = new THREE.SkeletonHelper(gltf.scene);
    helper.material.linewidth = 2;
    scene.add(helper);
  }
  const box = new THREE.Box3();
  gltf.scene.updateMatrixWorld(true);
  if (meshes) box.setFromObject(gltf.scene, true);
  else gltf.scene.traverse((node) => { box.expandByPoint(node.getWorldPosition(new THREE.Vector3())); });
  const size = box.getSize(new THREE.Vector3());
  if (!isFinite(size.y) || size.y <= 0) box.setFromCenterAndSize(
    new THREE.Vector3(0, 0.9, 0), new THREE.Vector3(0.6, 1.8, 0.4));
  const height = box.max.y - box.min.y;
  // signing space: frame the body from the head to the hips
  target = new THREE.Vector3((box.min.x + box.max.x) / 2, box.min.y + 0.74 * height,
    (box.min.z + box.max.z) / 2);
  distance = 1.0 * height;
  camera = new THREE.PerspectiveCamera(35, 1, 0.05, 50);
  controls = new OrbitControls(camera, canvas);
  controls.enableDamping = false;
  setView('front');
  mixer = new THREE.AnimationMixer(gltf.scene);
  for (const clip of gltf.animations) clips.set(clip.name, clip);
  resize();
  window.addEventListener('resize', resize);
}

function resize() {
  const canvas = $('canvas');
  const width = canvas.clientWidth || 640, height = canvas.clientHeight || 480;
  renderer.setSize(width, height, false);
  camera.aspect = width / height;
  camera.updateProjectionMatrix();
}

function setView(view) {
  // the avatar faces +Z and +X is its left: the side view looks at its right side
  const direction = view === 'side' ? new THREE.Vector3(-1, 0, 0) : new THREE.Vector3(0, 0, 1);
  camera.position.copy(target).addScaledVector(direction, distance);
  controls.target.copy(target);
  controls.update();
  state.view = view;
}

function select(name, { keepSpelling = false, keepAction = false } = {}) {
  const clip = clips.get(name);
  if (!clip) throw new Error(`no clip ${name}`);
  if (!keepSpelling) stopSpelling();
  if (blend) { blend.from.stop(); blend = null; state.blending = 0; }
  if (action && !keepAction) action.stop();
  action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  state.clip = name;
  state.duration = clip.duration;
  state.time = 0;
  for (const [clipName, row] of rows) {
    if (row.element) row.element.classList.toggle('current', clipName === name);
  }
  const row = rows.get(name);
  if (row && row.element) row.element.scrollIntoView({ block: 'nearest' });
  apply();
}

function apply() {
  // pose the avatar at state.time and show where in the clip it is
  if (!action) return;
  action.enabled = true;
  action.paused = false;
  action.time = Math.min(state.time, state.duration);
  action.setEffectiveWeight(blend ? state.blending : 1);
  if (blend) {
    blend.from.enabled = true;
    blend.from.paused = false;
    blend.from.time = blend.fromTime;
    blend.from.setEffectiveWeight(1 - state.blending);
  }
  mixer.update(0);
  const row = rows.get(state.clip);
  const segments = row ? row.segments : [];
  let index = segments.findIndex((s) => s.t0 <= state.time && state.time < s.t1);
  if (index < 0 && segments.length && state.time >= segments[segments.length - 1].t0) {
    index = segments.length - 1;
  }
  const segment = index >= 0 ? segments[index] : null;
  let activeSign = null;
  if (segment) {
    if (row.signs) activeSign = segment.sign === undefined ? null : row.signs[segment.sign];
    else activeSign = state.clip;
  }
  highlight(activeSign, segment ? segment.symbols : []);
  state.segment = index;
  state.segmentKind = segment ? segment.kind : null;
  $('timeline').value = state.duration ? Math.round(1000 * state.time / state.duration) : 0;
  $('clock').textContent = `${state.time.toFixed(2)} / ${state.duration.toFixed(2)} s`;
  const numbers = segment ? segment.symbols.map((i) => `#${i + 1}`).join(' ') : '';
  $('segment').textContent = segment ? segment.kind + (numbers ? ` of ${numbers}` : '') : '';
  $('play').innerHTML = state.playing ? '&#10074;&#10074; pause' : '&#9654; play';
}

function highlight(signName, symbols) {
  const same = state.activeSign === signName
    && state.activeSymbols.length === symbols.length
    && state.activeSymbols.every((value, i) => value === symbols[i]);
  if (same) return;
  for (const row of rows.values()) {
    if (row.svg) for (const group of row.svg.children) group.classList.remove('active');
  }
  const letterSvg = $('letter-drawing');
  for (const group of letterSvg.children) group.classList.remove('active');
  const row = rows.get(signName);
  const svg = row ? (row.letter ? letterSvg : row.svg) : null;
  if (svg) {
    for (const index of symbols) {
      const group = svg.children[index];
      if (group) group.classList.add('active');
    }
  }
  state.activeSign = signName;
  state.activeSymbols = [...symbols];
}

function play() {
  if (!state.clip) return;
  if (state.time >= state.duration) state.time = 0;
  state.playing = true;
  apply();
}

function pause() { state.playing = false; apply(); }
function toggle() { if (state.playing) pause(); else play(); }
function seek(seconds) { state.time = Math.max(0, Math.min(seconds, state.duration)); apply(); }

function step(direction) {
  // as the thesis's state-based controllers (4.5.1): after the last comes the first again
  if (!order.length) return;
  const at = order.indexOf(state.clip);
  const next = at < 0 ? (direction > 0 ? 0 : order.length - 1)
    : (at + direction + order.length) % order.length;
  select(order[next]);
  play();
}

function spell(text) {
  // queue the letters of text (those the alphabet has); they play one after another
  const ended = state.spellingAt >= 0 && !state.playing && !blend;
  if (ended) stopSpelling();  // the last word is done: this is a new one
  const typed = [...text.toLowerCase()].filter((c) => clips.has(`letter:${c}`));
  for (const character of typed) {
    state.spelling.push(`letter:${character}`);
    state.spelled += character;
  }
  if (state.spellingAt < 0 && state.spelling.length) {
    state.spellingAt = 0;
    showLetter(0, false);
    play();
  }
  showSpelling();
}

function holdSpan(name) {
  // the part of a letter's clip between its transitions from and back to rest
  const segments = rows.get(name).segments;
  const first = segments[0], last = segments[segments.length - 1];
  return [first && first.kind === 'transition' ? first.t1 : 0,
    last && last.kind === 'transition' ? last.t0 : clips.get(name).duration];
}

function showLetter(index, keepAction) {
  const name = state.spelling[index];
  select(name, { keepSpelling: true, keepAction });
  const row = rows.get(name);
  if (row.drawing) drawSign(row.drawing, $('letter-drawing'));
  state.activeSign = null;  // a new drawing: highlight afresh
  state.activeSymbols = [];
  showSpelling();
}

function nextLetter() {
  // from the current pose to the next letter's hold, blending the two poses
  const from = action, fromTime = state.time, previous = state.clip;
  const leaving = state.duration - holdSpan(state.clip)[1];  // its own way back to rest
  state.spellingAt += 1;
  const same = state.spelling[state.spellingAt] === previous;  // one action: nothing to blend
  showLetter(state.spellingAt, !same);
  const [reach] = holdSpan(state.clip);
  if (same) {
    state.time = reach;
    apply();
    return;
  }
  // half the shorter of the two letters' transitions: letter to letter is quicker than via rest
  const length = Math.max(0.1, Math.min(Math.max(leaving, 0), reach) / 2);
  blend = { from, fromTime, length };
  state.blending = 0;
  state.time = reach;
  apply();
}

function stopSpelling() {
  state.spelling = [];
  state.spelled = '';
  state.spellingAt = -1;
  showSpelling();
}

function showSpelling() {
  const box = $('spelling');
  box.hidden = !state.spelled;
  const spelled = $('spelled');
  spelled.replaceChildren();
  [...state.spelled].forEach((character, index) => {
    const span = document.createElement('span');
    span.textContent = character.toUpperCase();
    if (index === state.spellingAt) span.className = 'now';
    spelled.appendChild(span);
  });
}

function advance(seconds) {
  if (!state.playing || !action) return;
  const delta = seconds * state.speed;
  if (blend) {
    state.blending = Math.min(1, state.blending + delta / blend.length);
    if (state.blending >= 1) {
      blend.from.stop();
      blend = null;
      state.blending = 0;
    }
    apply();
    return;
  }
  state.time += delta;
  const spelling = state.spellingAt >= 0;
  if (spelling && state.spellingAt + 1 < state.spelling.length
      && state.time >= holdSpan(state.clip)[1]) {
    nextLetter();
    return;
  }
  if (state.time >= state.duration) {
    if (state.loop && !spelling) state.time %= state.duration || 1;
    else { state.time = state.duration; state.playing = false; }
  }
  apply();
}

function onKey(event) {
  if (event.ctrlKey || event.metaKey || event.altKey || !state.ready) return;
  if (event.key === ' ') toggle();
  else if (event.key === 'ArrowRight') step(1);
  else if (event.key === 'ArrowLeft') step(-1);
  else if (event.key === 'Enter' && data.sentence) { select(data.sentence.name); play(); }
  else if (event.key.length === 1 && clips.has(`letter:${event.key.toLowerCase()}`)) {
    spell(event.key);
  } else return;
  event.preventDefault();
  event.stopPropagation();
}

function bindControls() {
  $('play').addEventListener('click', toggle);
  $('loop').addEventListener('change', (e) => { state.loop = e.target.checked; });
  $('speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
  $('timeline').addEventListener('input', (e) => {
    state.playing = false;
    seek(state.duration * Number(e.target.value) / 1000);
  });
  $('front').addEventListener('click', () => setView('front'));
  $('side').addEventListener('click', () => setView('side'));
  window.addEventListener('keydown', onKey, true);
}

function node(name) {
  const found = scene && scene.getObjectByName(name);
  if (!found) throw new Error(`no node ${name}`);
  found.updateWorldMatrix(true, false);
  return found;
}

const rest = {};
function remember(names) {
  for (const name of names) {  // a retargeted foreign rig may name its bones otherwise
    const found = scene.getObjectByName(name);
    if (found) rest[name] = found.getWorldPosition(new THREE.Vector3()).toArray();
  }
}

window.slcompilePreview = {
  state, data, rest,
  clipNames: () => [...clips.keys()],
  select, play, pause, toggle, seek, step, spell, setView,
  bonePosition: (name) => node(name).getWorldPosition(new THREE.Vector3()).toArray(),
  boneQuaternion: (name) => node(name).getWorldQuaternion(new THREE.Quaternion()).toArray(),
};

function start(gltf) {
  setupScene(gltf);
  remember(['r_wrist', 'l_wrist']);  // the rest pose, before any clip is applied
  bindControls();
  const first = order[0] || [...clips.keys()][0];
  if (first) select(first);
  state.ready = true;
  $('status').textContent = '';
  let last = performance.now();
  renderer.setAnimationLoop((now) => {
    advance(Math.min(0.1, (now - last) / 1000));
    last = now;
    renderer.render(scene, camera);
    state.frames += 1;
  });
}

function fail(error) {
  state.error = String(error && error.message || error);
  $('status').textContent = `cannot show the avatar: ${state.error}`;
}

try {
  buildList();
  const base64 = document.getElementById('slcompile-glb').textContent.trim();
  const binary = atob(base64);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
  new GLTFLoader().parse(bytes.buffer, '', (gltf) => {
    try { start(gltf); } catch (error) { fail(error); }
  }, fail);
} catch (error) {
  fail(error);
}
