// The report's 3-D replay (three.js, inlined before this script as the global THREE): the arm's
// links as capsules between its joints, the tool, the table, the ink, the virtual position as
// a ghost, the tool's trace in the phase, axes and a 10 cm grid. Drag turns the view, the
// wheel zooms, a right or shift drag pans, a double click resets. report.html#t=S opens it at
// S seconds and scrolls to it; #view=AZ,EL (degrees) sets the view. Without WebGL the 2-D
// replay (replay2d) takes its place. A live view (REPLAY.live, live.rs) calls replay3d() once
// its first frames came, and keeps pushing frames into REPLAY: the view then plays on towards
// the newest at the robot's pace.
function replay3d() {
  const R = REPLAY, F = R.frames;
  const box = document.getElementById('replay3d');
  const flat = document.getElementById('replay');
  const fallback = (why) => {
    box.style.display = 'none';
    flat.style.display = '';
    document.getElementById('replay-note').textContent = 'The 3-D view needs WebGL (' + why + '): a 2-D view instead.';
    replay2d();
  };
  if (!F.length) { document.body.dataset.status = 'empty'; return; }
  if (typeof THREE === 'undefined') return fallback('three.js did not load');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    return fallback(String(e.message || e));
  }
  flat.style.display = 'none';
  const W = 760, H = 560;
  renderer.setSize(W, H);
  renderer.setClearColor(0xffffff, 1);
  box.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, W / H, 0.01, 50);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.AmbientLight(0xffffff, 0.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -1, 3);
  scene.add(sun);
  // the floor's 10 cm grid in the XY plane, and the world axes (x red, y green, z blue, 0.3 m)
  const grid = new THREE.GridHelper(2, 20, 0x999999, 0xdddddd);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  scene.add(new THREE.AxesHelper(0.3));
  const v3 = (p) => new THREE.Vector3(p[0], p[1], p[2]);
  const tz = R.table;
  if (tz !== null) {
    const table = new THREE.Mesh(new THREE.BoxGeometry(0.7, 0.8, 0.01), new THREE.MeshLambertMaterial({ color: 0xefe6d6 }));
    table.position.set(0.55, 0, tz - 0.005);
    scene.add(table);
  }
  // links: a capsule per pair of consecutive points from the base to the tip (coincident
  // joint origins skipped), a sphere per joint
  const linkMat = new THREE.MeshLambertMaterial({ color: 0x8fa9c8 });
  const jointMat = new THREE.MeshLambertMaterial({ color: 0x3d5a80 });
  const toolMat = new THREE.MeshLambertMaterial({ color: 0x333333 });
  const unitY = new THREE.Vector3(0, 1, 0);
  function segment(mat, radius) {
    const m = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, 1, 20), mat);
    scene.add(m);
    return m;
  }
  function place(m, a, b) {
    const d = new THREE.Vector3().subVectors(b, a), len = d.length();
    m.visible = len > 1e-3;
    if (!m.visible) return;
    m.position.copy(a).addScaledVector(d, 0.5);
    m.scale.set(1, len, 1);
    m.quaternion.setFromUnitVectors(unitY, d.multiplyScalar(1 / len));
  }
  const links = [], joints = [];
  for (let i = 0; i < R.tip; i++) links.push(segment(linkMat, 0.045));
  for (let i = 0; i <= R.tip; i++) {
    const s = new THREE.Mesh(new THREE.SphereGeometry(0.055, 20, 14), jointMat);
    scene.add(s);
    joints.push(s);
  }
  // the links' looks (the model's visuals), each body's in a group that follows the body; a
  // body with a look hides its stick-figure segment and joint
  const looks = [], covered = new Set();
  if (R.visuals && R.visuals.length && R.rot && R.rot.length === F.length) {
    const lookMat = new THREE.MeshLambertMaterial({ color: 0xb4c2d4, side: 2 });
    const groups = new Map();
    R.visuals.forEach(v => {
      let g = groups.get(v.body);
      if (!g) { g = new THREE.Group(); scene.add(g); groups.set(v.body, g); looks.push([g, v.body]); }
      let geo;
      if (v.kind === 'box') geo = new THREE.BoxGeometry(v.size[0], v.size[1], v.size[2]);
      else if (v.kind === 'cylinder') { geo = new THREE.CylinderGeometry(v.radius, v.radius, v.length, 24); geo.rotateX(Math.PI / 2); }
      else if (v.kind === 'sphere') geo = new THREE.SphereGeometry(v.radius, 20, 14);
      else { geo = new THREE.BufferGeometry(); geo.setAttribute('position', new THREE.Float32BufferAttribute(v.tri, 3)); geo.computeVertexNormals(); }
      const m = new THREE.Mesh(geo, lookMat);
      m.position.set(v.p[0], v.p[1], v.p[2]);
      m.quaternion.set(v.q[0], v.q[1], v.q[2], v.q[3]);
      g.add(m);
      covered.add(v.body);
    });
  }
  document.body.dataset.looks = String(R.visuals ? R.visuals.length : 0);
  const tool = segment(toolMat, 0.012);
  const tipMark = new THREE.Mesh(new THREE.SphereGeometry(0.008, 12, 8), new THREE.MeshBasicMaterial({ color: 0xd62728 }));
  scene.add(tipMark);
  // the virtual position p0 as a ghost: a translucent sphere with small axes
  const ghost = new THREE.Group();
  const ghostBall = new THREE.Mesh(new THREE.SphereGeometry(0.018, 16, 12), new THREE.MeshBasicMaterial({ color: 0x2ca02c, transparent: true, opacity: 0.35 }));
  ghost.add(ghostBall);
  ghost.add(new THREE.AxesHelper(0.06));
  ghost.visible = false;
  scene.add(ghost);
  // the ink when the phase began, and the tool's trace in the phase so far
  const inkGeo = new THREE.BufferGeometry();
  const ink = new THREE.Points(inkGeo, new THREE.PointsMaterial({ color: 0x1f3f8f, size: 2, sizeAttenuation: false }));
  scene.add(ink);
  const traceGeo = new THREE.BufferGeometry();
  const trace = new THREE.Line(traceGeo, new THREE.LineBasicMaterial({ color: 0xd62728 }));
  scene.add(trace);
  const drawnGeo = new THREE.BufferGeometry();
  const drawn = new THREE.Points(drawnGeo, new THREE.PointsMaterial({ color: 0x1f3f8f, size: 3, sizeAttenuation: false }));
  scene.add(drawn);
  const setPoints = (geo, pts) => geo.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
  // the view: an orbit about the arm's middle
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  F.forEach(f => f.forEach(p => { for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], p[a]); hi[a] = Math.max(hi[a], p[a]); } }));
  const home = { target: new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2), az: 35, el: 25, dist: 2.6 * Math.max(0.4, hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) };
  const view = { target: home.target.clone(), az: home.az, el: home.el, dist: home.dist };
  const asked = /view=(-?[0-9.]+),(-?[0-9.]+)/.exec(location.hash);
  if (asked) { view.az = Number(asked[1]); view.el = Number(asked[2]); }
  function aim() {
    const a = view.az * Math.PI / 180, e = view.el * Math.PI / 180;
    camera.position.set(
      view.target.x + view.dist * Math.cos(e) * Math.cos(a),
      view.target.y + view.dist * Math.cos(e) * Math.sin(a),
      view.target.z + view.dist * Math.sin(e));
    camera.lookAt(view.target);
  }
  const phaseAt = (k) => { let i = 0; R.phases.forEach((p, j) => { if (p.start <= k) i = j; }); return i; };
  const phasesLine = () => 'Phases: ' + R.phases.map(p => p.name + ' from ' + (R.times ? R.times[p.start] : p.start * R.dt).toFixed(2) + ' s' + (p.kind === 'none' ? '' : ' (' + p.kind + ')')).join(', ');
  const toolPoint = (f, ph) => ph.point === null ? f[Math.min(R.tip, f.length - 1)] : f[ph.point];
  const slider = document.getElementById('slider'), button = document.getElementById('play'), label = document.getElementById('time');
  slider.max = String(F.length - 1);
  document.getElementById('phases').textContent = phasesLine();
  const at = /t=([0-9.]+)/.exec(location.hash);
  let k = at ? Math.min(F.length - 1, Math.round(Number(at[1]) / R.dt)) : (R.live ? F.length - 1 : 0), playing = !at, last = null, phaseShown = -1;
  function draw() {
    const f = F[k], i = phaseAt(k), ph = R.phases[i];
    for (let j = 0; j < R.tip; j++) { place(links[j], v3(f[j]), v3(f[j + 1])); if (covered.has(j - 1)) links[j].visible = false; }
    for (let j = 0; j <= R.tip; j++) { joints[j].position.copy(v3(f[j])); joints[j].visible = !covered.has(j - 1) && !(looks.length && j === R.tip); }
    looks.forEach(([g, b]) => {
      if (b < 0) return;
      const p = f[b + 1], q = R.rot[k];
      g.position.set(p[0], p[1], p[2]);
      const x = q[3 * b] / 1000, y = q[3 * b + 1] / 1000, z = q[3 * b + 2] / 1000;
      g.quaternion.set(x, y, z, Math.sqrt(Math.max(0, 1 - x * x - y * y - z * z))).normalize();
    });
    const tp = toolPoint(f, ph);
    place(tool, v3(f[R.tip]), v3(tp));
    tipMark.position.copy(v3(tp));
    if (R.virtual && R.virtual[k]) { ghost.visible = true; ghost.position.copy(v3(R.virtual[k])); }
    if (i !== phaseShown) {
      const before = i > 0 ? R.ink[i - 1] : null;
      setPoints(inkGeo, before && tz !== null ? before.flatMap(p => [p[0], p[1], tz + 0.001]) : []);
      phaseShown = i;
    }
    const path = [], touched = [];
    for (let j = ph.start; j <= k; j++) {
      const p = toolPoint(F[j], ph);
      path.push(p[0], p[1], p[2]);
      if (ph.kind === 'pen' && tz !== null && R.contact[j] === 1) touched.push(p[0], p[1], tz + 0.001);
    }
    setPoints(traceGeo, path);
    setPoints(drawnGeo, touched);
    aim();
    renderer.render(scene, camera);
    slider.value = String(k);
    label.textContent = 't = ' + (R.times ? R.times[k] : k * R.dt).toFixed(2) + ' s, phase "' + ph.name + '"' + (R.contact[k] === 1 ? ', in contact' : '');
    document.body.dataset.frame = String(k);
  }
  // turn, zoom, pan
  let drag = null;
  const el = renderer.domElement;
  el.addEventListener('contextmenu', (e) => e.preventDefault());
  el.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey }; el.setPointerCapture(e.pointerId); });
  el.addEventListener('pointerup', () => { drag = null; });
  el.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
      const s = view.dist / H;
      view.target.addScaledVector(right, -dx * s).addScaledVector(up, dy * s);
    } else {
      view.az -= dx * 0.4;
      view.el = Math.max(-89, Math.min(89, view.el + dy * 0.4));
    }
    draw();
  });
  el.addEventListener('wheel', (e) => { e.preventDefault(); view.dist *= Math.exp(e.deltaY * 0.001); draw(); }, { passive: false });
  el.addEventListener('dblclick', () => { view.target.copy(home.target); view.az = home.az; view.el = home.el; view.dist = home.dist; draw(); });
  // play at the robot's pace: a frame each R.dt of the page's time (a live view stops at the
  // newest frame and goes on as frames come; a replay starts over at its end)
  let owed = 0, phasesListed = R.phases.length;
  function tick(ts) {
    if (R.live) {
      slider.max = String(F.length - 1);
      if (R.phases.length !== phasesListed) { phasesListed = R.phases.length; document.getElementById('phases').textContent = phasesLine(); }
    }
    if (playing && last !== null) {
      owed += ts - last;
      let moved = false;
      while (owed >= R.dt * 1000) {
        owed -= R.dt * 1000;
        if (k < F.length - 1) { k++; moved = true; } else if (!R.live) { k = 0; moved = true; } else { owed = 0; break; }
      }
      if (moved) draw();
    }
    last = ts;
    requestAnimationFrame(tick);
  }
  button.textContent = playing ? 'Pause' : 'Play';
  button.addEventListener('click', () => { playing = !playing; button.textContent = playing ? 'Pause' : 'Play'; });
  slider.addEventListener('input', () => { k = Number(slider.value); draw(); });
  draw();
  // what the browser test reads: pixels not white, and a signature of the image
  const probe = document.createElement('canvas');
  probe.width = W; probe.height = H;
  const ctx = probe.getContext('2d');
  ctx.drawImage(renderer.domElement, 0, 0);
  const img = ctx.getImageData(0, 0, W, H).data;
  let painted = 0, signature = 0;
  for (let p = 0; p < img.length; p += 4) {
    if (img[p] < 250 || img[p + 1] < 250 || img[p + 2] < 250) painted++;
    signature = (signature * 31 + img[p] + 7 * img[p + 1] + 13 * img[p + 2]) % 1000000007;
  }
  document.body.dataset.nonblank = String(painted);
  document.body.dataset.signature = String(signature);
  document.body.dataset.status = 'drawn3d';
  if (at) { box.scrollIntoView({ block: 'center' }); document.body.dataset.scrolled = String(Math.round(window.scrollY)); }
  requestAnimationFrame(tick);
}
if (!REPLAY.live) replay3d();
