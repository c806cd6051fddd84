// The recorded run of the robots (settings.plant "mujoco") replayed in 3-D: plain WebGL
// (this project's own code, no library), drawn from execution.robots.replay (each geom's
// shape, size and colour once; its world pose per frame) with the floor tiles, the obstacle
// blocks and the cells' labels. Drag to orbit, wheel to zoom, shift-drag (or right-drag) to
// pan; "follow" keeps the object in the centre. The page's time slider sets the instant.

const VS = `
attribute vec3 aPos; attribute vec3 aNormal;
uniform mat4 uProj, uView, uModel; uniform mat3 uNormal;
varying vec3 vNormal; varying vec3 vWorld;
void main() {
  vec4 w = uModel * vec4(aPos, 1.0);
  vWorld = w.xyz; vNormal = normalize(uNormal * aNormal);
  gl_Position = uProj * uView * w;
}`;
const FS = `
precision mediump float;
uniform vec4 uColour; uniform vec3 uLight;
varying vec3 vNormal; varying vec3 vWorld;
void main() {
  float d = max(dot(normalize(vNormal), -uLight), 0.0);
  float up = 0.5 + 0.5 * normalize(vNormal).z;
  gl_FragColor = vec4(uColour.rgb * (0.35 + 0.15 * up + 0.6 * d), uColour.a);
}`;

// ---- small matrix helpers (column-major, as WebGL wants) -------------------------------

function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), nf = 1 / (near - far);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0]);
}

function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
function norm(a) { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; }
function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

function lookAt(eye, target, up) {
  const f = norm(sub(target, eye)), s = norm(cross(f, up)), u = cross(s, f);
  return new Float32Array([s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
    -dot(s, eye), -dot(u, eye), dot(f, eye), 1]);
}

/** Model matrix of position p, unit quaternion q (w, x, y, z) and scale s. */
function model(p, q, s) {
  const [w, x, y, z] = q;
  const r = [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
    2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x),
    2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)];
  return {
    m: new Float32Array([r[0] * s[0], r[1] * s[0], r[2] * s[0], 0, r[3] * s[1], r[4] * s[1], r[5] * s[1], 0,
      r[6] * s[2], r[7] * s[2], r[8] * s[2], 0, p[0], p[1], p[2], 1]),
    // the normals' matrix: R S^-1 (columns)
    n: new Float32Array([r[0] / s[0], r[1] / s[0], r[2] / s[0], r[3] / s[1], r[4] / s[1], r[5] / s[1],
      r[6] / s[2], r[7] / s[2], r[8] / s[2]]),
  };
}

function rotate(q, v) {
  const m = model([0, 0, 0], q, [1, 1, 1]).m;
  return [m[0] * v[0] + m[4] * v[1] + m[8] * v[2], m[1] * v[0] + m[5] * v[1] + m[9] * v[2],
    m[2] * v[0] + m[6] * v[1] + m[10] * v[2]];
}

// ---- unit meshes ------------------------------------------------------------------------

function boxMesh() {
  const pos = [], nrm = [];
  const faces = [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[-1, 0, 0], [0, 0, 1], [0, 1, 0]],
    [[0, 1, 0], [0, 0, 1], [1, 0, 0]], [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
    [[0, 0, 1], [1, 0, 0], [0, 1, 0]], [[0, 0, -1], [0, 1, 0], [1, 0, 0]]];
  for (const [n, a, b] of faces) {
    const c = (i, j) => [n[0] + i * a[0] + j * b[0], n[1] + i * a[1] + j * b[1], n[2] + i * a[2] + j * b[2]];
    for (const v of [c(-1, -1), c(1, -1), c(1, 1), c(-1, -1), c(1, 1), c(-1, 1)]) { pos.push(...v); nrm.push(...n); }
  }
  return { pos, nrm };
}

function cylinderMesh(k = 24) {
  const pos = [], nrm = [];
  for (let i = 0; i < k; i += 1) {
    const a0 = (2 * Math.PI * i) / k, a1 = (2 * Math.PI * (i + 1)) / k;
    const p0 = [Math.cos(a0), Math.sin(a0)], p1 = [Math.cos(a1), Math.sin(a1)];
    const side = [[p0, -1], [p1, -1], [p1, 1], [p0, -1], [p1, 1], [p0, 1]];
    for (const [p, z] of side) { pos.push(p[0], p[1], z); nrm.push(p[0], p[1], 0); }
    for (const z of [1, -1]) {
      for (const p of z > 0 ? [[0, 0], p0, p1] : [[0, 0], p1, p0]) { pos.push(p[0], p[1], z); nrm.push(0, 0, z); }
    }
  }
  return { pos, nrm };
}

function sphereMesh(k = 16) {
  const pos = [], nrm = [];
  const at = (i, j) => {
    const th = (Math.PI * i) / k, ph = (2 * Math.PI * j) / k;
    return [Math.sin(th) * Math.cos(ph), Math.sin(th) * Math.sin(ph), Math.cos(th)];
  };
  for (let i = 0; i < k; i += 1) {
    for (let j = 0; j < k; j += 1) {
      for (const v of [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)]) {
        pos.push(...v); nrm.push(...v);
      }
    }
  }
  return { pos, nrm };
}

// ---- the scene ----------------------------------------------------------------------------

/** Each drawable of a geom: [mesh name, local offset along z, scale]. */
function parts(shape, size) {
  const [a, b, c] = size;
  switch (shape) {
    case "box": return [["box", 0, [a, b, c]]];
    case "cylinder": return [["cylinder", 0, [a, a, b]]];
    case "capsule": return [["cylinder", 0, [a, a, b]], ["sphere", b, [a, a, a]], ["sphere", -b, [a, a, a]]];
    case "sphere": return [["sphere", 0, [a, a, a]]];
    case "ellipsoid": return [["sphere", 0, [a, b, c]]];
    default: return [];
  }
}

export class Replay {
  constructor(canvas, labels, data, samples = null) {
    this.samples = samples; // the object's trail and region (the page's samples)
    this.canvas = canvas;
    this.labels = labels;
    this.data = data;
    const gl = canvas.getContext("webgl", { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error("this browser has no WebGL");
    this.gl = gl;
    this.program = this.compile();
    this.meshes = { box: this.upload(boxMesh()), cylinder: this.upload(cylinderMesh()), sphere: this.upload(sphereMesh()) };
    const xs = data.cells.flatMap((c) => [c.lower[0], c.upper[0]]);
    const ys = data.cells.flatMap((c) => [c.lower[1], c.upper[1]]);
    this.lo = [Math.min(...xs), Math.min(...ys)];
    this.hi = [Math.max(...xs), Math.max(...ys)];
    this.reset();
    this.t = data.t[0];
    this.follow = false;
    this.bind();
  }

  compile() {
    const gl = this.gl;
    const shader = (type, src) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, shader(gl.VERTEX_SHADER, VS));
    gl.attachShader(p, shader(gl.FRAGMENT_SHADER, FS));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    const u = (n) => gl.getUniformLocation(p, n);
    this.loc = { pos: gl.getAttribLocation(p, "aPos"), nrm: gl.getAttribLocation(p, "aNormal"),
      proj: u("uProj"), view: u("uView"), model: u("uModel"), normal: u("uNormal"), colour: u("uColour"), light: u("uLight") };
    return p;
  }

  upload(mesh) {
    const gl = this.gl;
    const buf = (data) => {
      const b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(data), gl.STATIC_DRAW);
      return b;
    };
    return { pos: buf(mesh.pos), nrm: buf(mesh.nrm), n: mesh.pos.length / 3 };
  }

  /** The overview: the whole workspace in view from the south, 55 degrees down. */
  reset() {
    const span = Math.hypot(this.hi[0] - this.lo[0], this.hi[1] - this.lo[1]);
    this.target = [(this.lo[0] + this.hi[0]) / 2, (this.lo[1] + this.hi[1]) / 2, 0];
    this.distance = 0.95 * span;
    this.azimuth = -90;
    this.elevation = 55;
    this.follow = false;
  }

  eye() {
    const az = (this.azimuth * Math.PI) / 180, el = (this.elevation * Math.PI) / 180;
    return [this.target[0] + this.distance * Math.cos(el) * Math.cos(az),
      this.target[1] + this.distance * Math.cos(el) * Math.sin(az),
      this.target[2] + this.distance * Math.sin(el)];
  }

  bind() {
    const c = this.canvas;
    let drag = null;
    c.addEventListener("contextmenu", (e) => e.preventDefault());
    c.addEventListener("pointerdown", (e) => {
      drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
      c.setPointerCapture(e.pointerId);
    });
    c.addEventListener("pointerup", () => { drag = null; });
    c.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.pan) {
        const az = (this.azimuth * Math.PI) / 180, k = this.distance / 600;
        this.follow = false;
        this.target[0] += k * (dx * Math.sin(az) + dy * Math.cos(az));
        this.target[1] += k * (-dx * Math.cos(az) + dy * Math.sin(az));
      } else {
        this.azimuth -= dx * 0.4;
        this.elevation = Math.max(5, Math.min(89.5, this.elevation + dy * 0.3));
      }
      this.draw();
    });
    c.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.distance = Math.max(0.3, Math.min(200, this.distance * Math.exp(e.deltaY * 0.001)));
      this.draw();
    }, { passive: false });
  }

  /** The frame pair around t and the weight between them. */
  frameAt(t) {
    const ts = this.data.t;
    if (t <= ts[0]) return [0, 0, 0];
    if (t >= ts[ts.length - 1]) return [ts.length - 1, ts.length - 1, 0];
    let lo = 0, hi = ts.length - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid; }
    return [lo, hi, (t - ts[lo]) / (ts[hi] - ts[lo] || 1)];
  }

  /** Geom j's pose at t: positions interpolated, quaternions normalised-lerped. */
  poseAt(j, t) {
    const [a, b, w] = this.frameAt(t);
    const pa = this.data.pos[a][j], pb = this.data.pos[b][j];
    const qa = this.data.quat[a][j];
    let qb = this.data.quat[b][j];
    if (qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3] < 0) qb = qb.map((v) => -v);
    const p = pa.map((v, k) => v + w * (pb[k] - v));
    const q = qa.map((v, k) => v + w * (qb[k] - v));
    const l = Math.hypot(...q) || 1;
    return [p, q.map((v) => v / l)];
  }

  setTime(t) {
    this.t = t;
    this.draw();
  }

  resize() {
    const c = this.canvas, r = c.getBoundingClientRect();
    const w = Math.max(50, Math.round(r.width)), h = Math.max(50, Math.round(r.height));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; this.labels.width = w; this.labels.height = h; }
  }

  drawMesh(name, m, rgba) {
    const gl = this.gl, mesh = this.meshes[name], L = this.loc;
    gl.bindBuffer(gl.ARRAY_BUFFER, mesh.pos);
    gl.vertexAttribPointer(L.pos, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, mesh.nrm);
    gl.vertexAttribPointer(L.nrm, 3, gl.FLOAT, false, 0, 0);
    gl.uniformMatrix4fv(L.model, false, m.m);
    gl.uniformMatrix3fv(L.normal, false, m.n);
    gl.uniform4fv(L.colour, rgba);
    gl.drawArrays(gl.TRIANGLES, 0, mesh.n);
  }

  drawGeom(shape, size, p, q, rgba) {
    for (const [mesh, dz, scale] of parts(shape, size)) {
      const off = dz ? rotate(q, [0, 0, dz]) : [0, 0, 0];
      this.drawMesh(mesh, model([p[0] + off[0], p[1] + off[1], p[2] + off[2]], q, scale), rgba);
    }
  }

  draw() {
    this.resize();
    const gl = this.gl, L = this.loc, c = this.canvas;
    if (this.follow) {
      const [p] = this.poseAt(0, this.t);
      this.target = [p[0], p[1], p[2]];
    }
    gl.viewport(0, 0, c.width, c.height);
    gl.clearColor(0.86, 0.89, 0.92, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(this.program);
    gl.enableVertexAttribArray(L.pos);
    gl.enableVertexAttribArray(L.nrm);
    const proj = perspective(Math.PI / 4, c.width / c.height, 0.02 * this.distance, 50 * this.distance + 50);
    const view = lookAt(this.eye(), this.target, [0, 0, 1]);
    this.proj = proj; this.view = view;
    gl.uniformMatrix4fv(L.proj, false, proj);
    gl.uniformMatrix4fv(L.view, false, view);
    gl.uniform3fv(L.light, norm([0.35, 0.45, -1]));
    const ident = [1, 0, 0, 0];
    // the floor under the tiles, the tiles and the blocks
    const span = Math.hypot(this.hi[0] - this.lo[0], this.hi[1] - this.lo[1]);
    this.drawGeom("box", [3 * span, 3 * span, 0.01], [this.target[0], this.target[1], -0.03], ident, [0.8, 0.84, 0.88, 1]);
    for (const s of this.data.static) this.drawGeom(s.shape, s.size, s.pos, ident, s.rgba);
    this.data.geoms.forEach((g, j) => {
      const [p, q] = this.poseAt(j, this.t);
      this.drawGeom(g.shape, g.size, p, q, g.rgba);
    });
    this.drawLabels();
  }

  /** World point to canvas pixels (null behind the camera). */
  project(p) {
    const v = this.view, m = this.proj;
    const e = [v[0] * p[0] + v[4] * p[1] + v[8] * p[2] + v[12], v[1] * p[0] + v[5] * p[1] + v[9] * p[2] + v[13],
      v[2] * p[0] + v[6] * p[1] + v[10] * p[2] + v[14]];
    if (e[2] > -1e-3) return null;
    const x = (m[0] * e[0]) / -e[2], y = (m[5] * e[1]) / -e[2];
    return [(x + 1) * 0.5 * this.canvas.width, (1 - y) * 0.5 * this.canvas.height];
  }

  drawLabels() {
    const ctx = this.labels.getContext("2d");
    ctx.clearRect(0, 0, this.labels.width, this.labels.height);
    ctx.font = "600 12px system-ui, sans-serif";
    ctx.lineWidth = 3;
    for (const cell of this.data.cells) {
      const z = cell.obstacle ? this.data.block_height : 0;
      // at the tile's near left corner, clear of the robots in its middle
      const w = cell.upper[0] - cell.lower[0], h = cell.upper[1] - cell.lower[1];
      const p = this.project([cell.lower[0] + 0.12 * w, cell.lower[1] + 0.14 * h, z]);
      if (!p) continue;
      // text only: a name is drawn as it is, never parsed
      const text = String(cell.id) + (cell.labels.length ? " " + cell.labels.join(" ") : "");
      ctx.strokeStyle = "rgba(255,255,255,0.85)";
      ctx.fillStyle = cell.obstacle ? "#5d1410" : "#1d2733";
      ctx.strokeText(text, p[0], p[1]);
      ctx.fillText(text, p[0], p[1]);
    }
    this.drawTrail(ctx);
  }

  /** The object's path so far (drawn over the scene) and the instant in the corner. */
  drawTrail(ctx) {
    const s = this.samples;
    let head = `t = ${this.t.toFixed(2)} s`;
    if (s && s.t.length) {
      ctx.beginPath();
      let started = false;
      const stride = Math.max(1, Math.floor(s.t.length / 800));
      let k = 0;
      for (; k < s.t.length && s.t[k] <= this.t; k += stride) {
        const p = s.p_O[k];
        const q = p && p[0] !== null ? this.project([p[0], p[1], p[2]]) : null;
        if (!q) { started = false; continue; }
        if (started) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]);
        started = true;
      }
      ctx.strokeStyle = "rgba(89, 26, 115, 0.85)";
      ctx.lineWidth = 2;
      ctx.stroke();
      const i = Math.max(0, Math.min(s.t.length - 1, k - stride));
      const region = s.region ? s.region[i] : 0;
      head += region ? ` · region ${region}` : "";
    }
    ctx.font = "600 13px system-ui, sans-serif";
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.fillRect(6, 6, ctx.measureText(head).width + 12, 22);
    ctx.fillStyle = "#1d2733";
    ctx.fillText(head, 12, 22);
  }
}

/** A replay in `canvas` (labels drawn on `labels`, a 2-D canvas over it), or the reason none. */
export function makeReplay(canvas, labels, data, samples = null) {
  try {
    const r = new Replay(canvas, labels, data, samples);
    r.draw();
    return [r, null];
  } catch (err) {
    return [null, err.message];
  }
}
