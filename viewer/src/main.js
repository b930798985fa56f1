// fungraph-view's page: reads the scene that fungraph-view embedded into the HTML (a JSON meta
// block and base64 binary point blocks, format in docs/cli/view.md) and draws it with three.js.
// Renders on demand (no animation loop), so headless screenshots and idle tabs cost nothing.
import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';

import {decodeBlock} from './decode.js';
import {buildPanel, nodeHtml, missedHtml} from './panel.js';

const HIGHLIGHT = [255, 230, 0];   // answered elements
const DIMMED = [70, 70, 70];       // everything else while an answer is shown
const EVAL_COLORS = {tp: [40, 200, 70], fp: [230, 40, 40], missed: [40, 120, 255], none: [70, 70, 70]};
const AFFORDANCE_COLORS = {
  rotate: 0xe6194b, key_press: 0x3cb44b, tip_push: 0xffe119, hook_pull: 0x4363d8,
  pinch_pull: 0xf58231, hook_turn: 0x911eb4, foot_push: 0x46f0f0, plug_in: 0xf032e6,
  unplug: 0xbcf60c,
};

function readMeta() {
  const el = document.getElementById('fungraph-meta');
  if (!el) throw new Error('no <script id="fungraph-meta"> block: not a fungraph-view file');
  const meta = JSON.parse(el.textContent);
  if (meta.format !== 'fungraph-view' || meta.version !== 1) {
    throw new Error(`unsupported view format ${meta.format} v${meta.version}`);
  }
  return meta;
}

function srgb(rgb) {
  return new THREE.Color().setRGB(rgb[0] / 255, rgb[1] / 255, rgb[2] / 255, THREE.SRGBColorSpace);
}

function makePoints(positions, colors, size) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
  geometry.computeBoundingSphere();
  const material = new THREE.PointsMaterial({size, vertexColors: true, sizeAttenuation: false});
  return new THREE.Points(geometry, material);
}

// Linear-space float colours from sRGB bytes, as three.js expects for vertex colours; a lookup
// table, since a scan block has hundreds of thousands of points.
function linearColors(rgbBytes, count, dim) {
  const lut = new Float32Array(256);
  const c = new THREE.Color();
  for (let v = 0; v < 256; ++v) lut[v] = c.setRGB(v / 255 * dim, 0, 0, THREE.SRGBColorSpace).r;
  const out = new Float32Array(count * 3);
  for (let i = 0; i < count * 3; ++i) out[i] = lut[rgbBytes[i]];
  return out;
}

function boxLines(bbox, rgb) {
  const min = new THREE.Vector3(...bbox.min), max = new THREE.Vector3(...bbox.max);
  const helper = new THREE.Box3Helper(new THREE.Box3(min, max), srgb(rgb));
  return helper;
}

function segmentLines(pairs, color, dashed) {
  const geometry = new THREE.BufferGeometry().setFromPoints(pairs.flat());
  const material = dashed ? new THREE.LineDashedMaterial({color, dashSize: 0.05, gapSize: 0.04})
                          : new THREE.LineBasicMaterial({color});
  const lines = new THREE.LineSegments(geometry, material);
  if (dashed) lines.computeLineDistances();
  return lines;
}

class Viewer {
  constructor(meta) {
    this.meta = meta;
    this.nodeById = new Map(meta.nodes.map((n, i) => [n.id, {...n, index: i}]));
    this.renderer = new THREE.WebGLRenderer({antialias: false, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(1);
    this.renderer.setClearColor(0x111418);
    document.getElementById('canvas-holder').appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.01, 500);
    this.camera.up.set(0, 0, 1);  // world frames here are z-up (SceneFun3D laser scans)
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.mode = {answer: -1, eval: false, selected: null};
    this.addGraphPoints();
    this.addScan();
    this.addBoxes();
    this.addEdges();
    this.addTrajectory();
    this.addMissed();
    this.recolor();
    this.frameCamera();
    this.setupPicking();
    window.addEventListener('resize', () => this.resize());
    this.resize();
  }

  addGraphPoints() {
    const block = this.meta.points;
    if (!block || block.count === 0) return;
    const {positions} = decodeBlock(block);
    this.graphColors = new Float32Array(block.count * 3);
    this.graphPoints = makePoints(positions, this.graphColors, this.meta.style.point_size_px);
    this.scene.add(this.graphPoints);
  }

  addScan() {
    const block = this.meta.scan;
    if (!block || block.count === 0) return;
    const {positions, colors} = decodeBlock(block);
    const dim = this.meta.style.scan_dim;
    this.scanPoints = makePoints(positions, linearColors(colors, block.count, dim),
                                 this.meta.style.scan_point_size_px);
    this.scene.add(this.scanPoints);
  }

  addBoxes() {
    this.boxes = new THREE.Group();
    this.pickBoxes = [];
    for (const node of this.meta.nodes) {
      if (!node.bbox) continue;
      const helper = boxLines(node.bbox, node.color);
      helper.userData.nodeId = node.id;
      this.boxes.add(helper);
      // An invisible solid box per node for picking: hover and click hit the smallest box.
      const size = node.bbox.max.map((v, k) => Math.max(v - node.bbox.min[k], 0.01));
      const mesh = new THREE.Mesh(new THREE.BoxGeometry(...size),
                                  new THREE.MeshBasicMaterial({visible: false}));
      mesh.position.set(...node.bbox.min.map((v, k) => v + size[k] / 2));
      mesh.userData = {nodeId: node.id, volume: size[0] * size[1] * size[2]};
      this.pickBoxes.push(mesh);
      this.scene.add(mesh);
    }
    this.scene.add(this.boxes);
  }

  center(id) { return new THREE.Vector3(...this.nodeById.get(id).center); }

  addEdges() {
    const byAffordance = new Map();
    const spatial = [];
    for (const e of this.meta.edges) {
      if (!this.nodeById.get(e.source).center || !this.nodeById.get(e.target).center) continue;
      const pair = [this.center(e.source), this.center(e.target)];
      if (e.relation === 'has_part') {
        const key = e.affordance || 'none';
        if (!byAffordance.has(key)) byAffordance.set(key, []);
        byAffordance.get(key).push(pair);
      } else {
        spatial.push(pair);
      }
    }
    this.hasPart = new THREE.Group();
    for (const [aff, pairs] of byAffordance) {
      this.hasPart.add(segmentLines(pairs, AFFORDANCE_COLORS[aff] ?? 0xffffff, false));
    }
    this.scene.add(this.hasPart);
    this.spatial = spatial.length ? segmentLines(spatial, 0x9aa4b0, true) : null;
    if (this.spatial) this.scene.add(this.spatial);
  }

  addTrajectory() {
    this.trajectory = new THREE.Group();
    for (const video of this.meta.trajectories) {
      const pts = video.positions.map((p) => new THREE.Vector3(...p));
      if (pts.length < 2) continue;
      const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts),
                                  new THREE.LineBasicMaterial({color: 0xffffff}));
      this.trajectory.add(line);
    }
    this.scene.add(this.trajectory);
  }

  addMissed() {
    this.missed = new THREE.Group();
    for (const m of this.meta.eval ? this.meta.eval.missed : []) {
      if (m.bbox) this.missed.add(boxLines(m.bbox, EVAL_COLORS.missed));
    }
    this.missed.visible = false;
    this.scene.add(this.missed);
  }

  frameCamera() {
    const box = new THREE.Box3();
    for (const n of this.meta.nodes) {
      if (n.bbox) box.union(new THREE.Box3(new THREE.Vector3(...n.bbox.min), new THREE.Vector3(...n.bbox.max)));
    }
    if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
    const center = box.getCenter(new THREE.Vector3());
    const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 0.1);
    const view = this.meta.style.view_from;  // a unit direction from the centre to the camera
    const dir = new THREE.Vector3(...view).normalize();
    const distance = radius / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2));
    this.camera.position.copy(center).addScaledVector(dir, distance);
    this.camera.near = distance / 100;
    this.camera.far = distance * 10;
    this.controls.target.copy(center);
    this.camera.lookAt(center);
    this.controls.update();
  }

  // The colour of each node under the current mode (node colours, answer highlight, eval).
  nodeColor(node) {
    if (this.mode.answer >= 0) {
      const answer = this.meta.answers.answers[this.mode.answer];
      return answer.node_ids.includes(node.id) ? HIGHLIGHT : DIMMED;
    }
    if (this.mode.eval && this.meta.eval) {
      if (node.kind !== 'element') return EVAL_COLORS.none;
      return EVAL_COLORS[this.meta.eval.status[node.id] || 'fp'];
    }
    return node.color;
  }

  recolor() {
    const c = new THREE.Color();
    for (const node of this.meta.nodes) {
      let rgb = this.nodeColor(node);
      if (this.mode.selected === node.id) rgb = rgb.map((v) => Math.min(255, v + 60));
      c.copy(srgb(rgb));
      if (this.graphColors) {
        for (let i = node.point_offset; i < node.point_offset + node.num_points; ++i) {
          this.graphColors[3 * i] = c.r; this.graphColors[3 * i + 1] = c.g; this.graphColors[3 * i + 2] = c.b;
        }
      }
    }
    if (this.graphPoints) this.graphPoints.geometry.attributes.color.needsUpdate = true;
    for (const helper of this.boxes ? this.boxes.children : []) {
      const node = this.nodeById.get(helper.userData.nodeId);
      helper.material.color.copy(srgb(this.nodeColor(node)));
      // Answered or scored elements are small and often inside their object: draw their boxes
      // over everything so they are found at a glance.
      const onTop = (this.mode.answer >= 0 && this.nodeColor(node) === HIGHLIGHT) ||
                    (this.mode.eval && node.kind === 'element');
      helper.material.depthTest = !onTop;
      helper.renderOrder = onTop ? 1 : 0;
    }
    this.missed.visible = this.mode.eval;
  }

  setupPicking() {
    const ray = new THREE.Raycaster();
    const tooltip = document.getElementById('tooltip');
    const pick = (ev) => {
      const rect = this.renderer.domElement.getBoundingClientRect();
      const ndc = new THREE.Vector2((ev.clientX - rect.left) / rect.width * 2 - 1,
                                    -(ev.clientY - rect.top) / rect.height * 2 + 1);
      ray.setFromCamera(ndc, this.camera);
      const hits = ray.intersectObjects(this.pickBoxes, false);
      hits.sort((a, b) => a.object.userData.volume - b.object.userData.volume);
      return hits.length ? this.nodeById.get(hits[0].object.userData.nodeId) : null;
    };
    this.renderer.domElement.addEventListener('pointermove', (ev) => {
      const node = pick(ev);
      tooltip.style.display = node ? 'block' : 'none';
      if (node) {
        tooltip.textContent = `${node.id} ${node.label}`;
        tooltip.style.left = `${ev.clientX + 12}px`;
        tooltip.style.top = `${ev.clientY + 12}px`;
      }
    });
    this.renderer.domElement.addEventListener('click', (ev) => {
      const node = pick(ev);
      if (node) this.select(node.id);
    });
  }

  select(id) {
    this.mode.selected = id;
    document.getElementById('node-info').innerHTML = id ? nodeHtml(this.nodeById.get(id), this.meta) : '';
    this.recolor();
    this.render();
  }

  showAnswer(idx) {
    this.mode.answer = idx;
    if (idx >= 0) this.mode.eval = false;
    this.syncControls();
    this.recolor();
    this.render();
  }

  showEval(on) {
    this.mode.eval = on && !!this.meta.eval;
    if (this.mode.eval) this.mode.answer = -1;
    this.syncControls();
    this.recolor();
    this.render();
  }

  setLayer(name, on) {
    const layer = {spatial: this.spatial, has_part: this.hasPart, boxes: this.boxes,
                   scan: this.scanPoints, trajectory: this.trajectory}[name];
    if (layer) layer.visible = on;
    this.render();
  }

  syncControls() {
    document.querySelectorAll('.answer').forEach((el) =>
      el.classList.toggle('active', Number(el.dataset.idx) === this.mode.answer));
    const evalBox = document.getElementById('toggle-eval');
    if (evalBox) evalBox.checked = this.mode.eval;
  }

  resize() {
    const holder = document.getElementById('canvas-holder');
    const w = Math.max(holder.clientWidth, 1), h = Math.max(holder.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() { this.renderer.render(this.scene, this.camera); }
}

// URL hash: #answer=N (show answer N), #eval (eval colours), #node=ID (select), #hide=spatial,scan
function applyHash(viewer) {
  const params = new URLSearchParams(window.location.hash.slice(1));
  if (params.has('answer') && viewer.meta.answers) {
    const idx = Number(params.get('answer'));
    if (idx >= 0 && idx < viewer.meta.answers.answers.length) viewer.showAnswer(idx);
  }
  if (params.has('eval')) viewer.showEval(true);
  if (params.has('node') && viewer.nodeById.has(params.get('node'))) viewer.select(params.get('node'));
  for (const layer of (params.get('hide') || '').split(',').filter(Boolean)) {
    viewer.setLayer(layer, false);
    const box = document.getElementById(`toggle-${layer}`);
    if (box) box.checked = false;
  }
}

function main() {
  document.body.dataset.scriptStartMs = performance.now().toFixed(0);
  let viewer;
  try {
    const meta = readMeta();
    buildPanel(meta, {
      onAnswer: (idx) => viewer.showAnswer(viewer.mode.answer === idx ? -1 : idx),
      onEval: (on) => viewer.showEval(on),
      onLayer: (name, on) => viewer.setLayer(name, on),
      onNode: (id) => viewer.select(id),
    });
    viewer = new Viewer(meta);
    document.body.dataset.sceneBuiltMs = performance.now().toFixed(0);
    applyHash(viewer);
    window.addEventListener('hashchange', () => applyHash(viewer));
    document.getElementById('missed-list').innerHTML = missedHtml(meta);
    window.fungraphViewer = viewer;
    // Time from navigation start to the first frame finished on the GPU (docs/cli/view.md).
    viewer.render();
    viewer.renderer.getContext().finish();
    document.body.dataset.firstFrameMs = performance.now().toFixed(0);
    // The first frame is drawn: tests and scripts wait for this title.
    requestAnimationFrame(() => {
      viewer.render();
      window.fungraphReady = true;
      document.title = `fungraph-view ready: ${meta.scene_id}`;
    });
  } catch (err) {
    document.title = 'fungraph-view error';
    document.getElementById('node-info').textContent = `fungraph-view: ${err.message}`;
    throw err;
  }
}

main();
