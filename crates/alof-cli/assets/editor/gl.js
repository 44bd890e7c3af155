// alof edit: WebGL helpers, procedural textures, the 3D view and the UV view's renderer.
// Written for alof (no third-party code). WebGL 1 with OES_element_index_uint, so that it
// runs on software renderers (SwiftShader) as well as on GPUs.
"use strict";

const AlofGL = (() => {
  // ---- 4×4 matrices, column-major like WebGL ----
  const M4 = {
    mul(a, b) {
      const o = new Float32Array(16);
      for (let c = 0; c < 4; c++)
        for (let r = 0; r < 4; r++) {
          let s = 0;
          for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
          o[c * 4 + r] = s;
        }
      return o;
    },
    perspective(fovy, aspect, near, far) {
      const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
      o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1;
      o[14] = (2 * far * near) / (near - far);
      return o;
    },
    // Camera at distance `dist` from the origin, rotated by yaw (about y) and pitch (about x).
    orbit(yaw, pitch, dist) {
      const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
      // Rotation R = Rx(pitch) · Ry(yaw), then translation (0, 0, −dist).
      return new Float32Array([
        cy, sp * sy, -cp * sy, 0,
        0, cp, sp, 0,
        sy, -sp * cy, cp * cy, 0,
        0, 0, -dist, 1,
      ]);
    },
    invert(m) {
      const inv = new Float32Array(16);
      const a = m;
      inv[0] = a[5]*a[10]*a[15]-a[5]*a[11]*a[14]-a[9]*a[6]*a[15]+a[9]*a[7]*a[14]+a[13]*a[6]*a[11]-a[13]*a[7]*a[10];
      inv[4] = -a[4]*a[10]*a[15]+a[4]*a[11]*a[14]+a[8]*a[6]*a[15]-a[8]*a[7]*a[14]-a[12]*a[6]*a[11]+a[12]*a[7]*a[10];
      inv[8] = a[4]*a[9]*a[15]-a[4]*a[11]*a[13]-a[8]*a[5]*a[15]+a[8]*a[7]*a[13]+a[12]*a[5]*a[11]-a[12]*a[7]*a[9];
      inv[12] = -a[4]*a[9]*a[14]+a[4]*a[10]*a[13]+a[8]*a[5]*a[14]-a[8]*a[6]*a[13]-a[12]*a[5]*a[10]+a[12]*a[6]*a[9];
      inv[1] = -a[1]*a[10]*a[15]+a[1]*a[11]*a[14]+a[9]*a[2]*a[15]-a[9]*a[3]*a[14]-a[13]*a[2]*a[11]+a[13]*a[3]*a[10];
      inv[5] = a[0]*a[10]*a[15]-a[0]*a[11]*a[14]-a[8]*a[2]*a[15]+a[8]*a[3]*a[14]+a[12]*a[2]*a[11]-a[12]*a[3]*a[10];
      inv[9] = -a[0]*a[9]*a[15]+a[0]*a[11]*a[13]+a[8]*a[1]*a[15]-a[8]*a[3]*a[13]-a[12]*a[1]*a[11]+a[12]*a[3]*a[9];
      inv[13] = a[0]*a[9]*a[14]-a[0]*a[10]*a[13]-a[8]*a[1]*a[14]+a[8]*a[2]*a[13]+a[12]*a[1]*a[10]-a[12]*a[2]*a[9];
      inv[2] = a[1]*a[6]*a[15]-a[1]*a[7]*a[14]-a[5]*a[2]*a[15]+a[5]*a[3]*a[14]+a[13]*a[2]*a[7]-a[13]*a[3]*a[6];
      inv[6] = -a[0]*a[6]*a[15]+a[0]*a[7]*a[14]+a[4]*a[2]*a[15]-a[4]*a[3]*a[14]-a[12]*a[2]*a[7]+a[12]*a[3]*a[6];
      inv[10] = a[0]*a[5]*a[15]-a[0]*a[7]*a[13]-a[4]*a[1]*a[15]+a[4]*a[3]*a[13]+a[12]*a[1]*a[7]-a[12]*a[3]*a[5];
      inv[14] = -a[0]*a[5]*a[14]+a[0]*a[6]*a[13]+a[4]*a[1]*a[14]-a[4]*a[2]*a[13]-a[12]*a[1]*a[6]+a[12]*a[2]*a[5];
      inv[3] = -a[1]*a[6]*a[11]+a[1]*a[7]*a[10]+a[5]*a[2]*a[11]-a[5]*a[3]*a[10]-a[9]*a[2]*a[7]+a[9]*a[3]*a[6];
      inv[7] = a[0]*a[6]*a[11]-a[0]*a[7]*a[10]-a[4]*a[2]*a[11]+a[4]*a[3]*a[10]+a[8]*a[2]*a[7]-a[8]*a[3]*a[6];
      inv[11] = -a[0]*a[5]*a[11]+a[0]*a[7]*a[9]+a[4]*a[1]*a[11]-a[4]*a[3]*a[9]-a[8]*a[1]*a[7]+a[8]*a[3]*a[5];
      inv[15] = a[0]*a[5]*a[10]-a[0]*a[6]*a[9]-a[4]*a[1]*a[10]+a[4]*a[2]*a[9]+a[8]*a[1]*a[6]-a[8]*a[2]*a[5];
      let det = a[0] * inv[0] + a[1] * inv[4] + a[2] * inv[8] + a[3] * inv[12];
      det = det === 0 ? 0 : 1 / det;
      for (let i = 0; i < 16; i++) inv[i] *= det;
      return inv;
    },
    apply(m, x, y, z, w) {
      return [
        m[0] * x + m[4] * y + m[8] * z + m[12] * w,
        m[1] * x + m[5] * y + m[9] * z + m[13] * w,
        m[2] * x + m[6] * y + m[10] * z + m[14] * w,
        m[3] * x + m[7] * y + m[11] * z + m[15] * w,
      ];
    },
  };

  // A WebGL context on `canvas`, multisampled unless the renderer is a software one
  // (SwiftShader, llvmpipe: there multisampling doubles the cost of a frame). Returns the
  // context and its canvas (a fresh copy of `canvas` when the first context was dropped).
  function context(canvas) {
    const make = (c, antialias) => {
      const opts = { antialias, preserveDrawingBuffer: false, alpha: false };
      return c.getContext("webgl", opts) || c.getContext("experimental-webgl", opts);
    };
    let gl = make(canvas, true);
    if (!gl) throw new Error("WebGL is not available in this browser");
    const info = gl.getExtension("WEBGL_debug_renderer_info");
    const renderer = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
    if (/swiftshader|llvmpipe|softpipe|software/i.test(renderer)) {
      const fresh = canvas.cloneNode(false);
      canvas.replaceWith(fresh);
      canvas = fresh;
      gl = make(canvas, false);
      if (!gl) throw new Error("WebGL is not available in this browser");
    }
    if (!gl.getExtension("OES_element_index_uint"))
      throw new Error("WebGL lacks OES_element_index_uint (32-bit indices)");
    return { gl, canvas, renderer };
  }

  function program(gl, vs, fs) {
    const compile = (type, src) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, compile(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, compile(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    const loc = {};
    const na = gl.getProgramParameter(p, gl.ACTIVE_ATTRIBUTES);
    for (let i = 0; i < na; i++) {
      const n = gl.getActiveAttrib(p, i).name;
      loc[n] = gl.getAttribLocation(p, n);
    }
    const nu = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
    for (let i = 0; i < nu; i++) {
      const n = gl.getActiveUniform(p, i).name;
      loc[n] = gl.getUniformLocation(p, n);
    }
    return { p, loc };
  }

  function buffer(gl, target, data, usage) {
    const b = gl.createBuffer();
    gl.bindBuffer(target, b);
    gl.bufferData(target, data, usage || gl.STATIC_DRAW);
    return b;
  }

  // ---- textures: 512² canvases (power of two, so that they repeat in WebGL 1) ----
  function checkerCanvas() {
    const c = document.createElement("canvas");
    c.width = c.height = 512;
    const g = c.getContext("2d");
    const n = 8, s = 512 / n;
    for (let i = 0; i < n; i++)
      for (let j = 0; j < n; j++) {
        g.fillStyle = (i + j) % 2 ? "#f2f2f2" : "#2a6fd6";
        g.fillRect(i * s, j * s, s, s);
      }
    // A marker in one cell, so that rotations and mirrors show.
    g.fillStyle = "#ff9f1a";
    g.beginPath();
    g.moveTo(s * 0.2, s * 0.2); g.lineTo(s * 0.8, s * 0.2); g.lineTo(s * 0.2, s * 0.8);
    g.fill();
    return c;
  }

  function gridCanvas() {
    const c = document.createElement("canvas");
    c.width = c.height = 512;
    const g = c.getContext("2d");
    g.fillStyle = "#fbfbf7";
    g.fillRect(0, 0, 512, 512);
    for (let i = 0; i <= 32; i++) {
      const major = i % 8 === 0;
      g.strokeStyle = major ? "#c0392b" : i % 4 === 0 ? "#5d7fa8" : "#b8c4d4";
      g.lineWidth = major ? 4 : i % 4 === 0 ? 2 : 1;
      const x = i * 16;
      g.beginPath(); g.moveTo(x, 0); g.lineTo(x, 512); g.stroke();
      g.beginPath(); g.moveTo(0, x); g.lineTo(512, x); g.stroke();
    }
    return c;
  }

  // An image scaled onto a 1024² canvas (power of two).
  function imageCanvas(img) {
    const c = document.createElement("canvas");
    c.width = c.height = 1024;
    c.getContext("2d").drawImage(img, 0, 0, 1024, 1024);
    return c;
  }

  function texture(gl, source) {
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, true);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, source);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.REPEAT);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.REPEAT);
    return t;
  }

  // Fits a canvas's drawing buffer to its CSS size × devicePixelRatio; true if it changed.
  function fit(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
      return true;
    }
    return false;
  }

  const MODEL_VS = `
    attribute vec3 aPos; attribute vec3 aNormal; attribute vec2 aUv;
    uniform mat4 uMvp; uniform mat4 uView; uniform vec3 uTex;
    varying vec2 vTex; varying vec3 vN;
    void main() {
      vTex = (aUv - uTex.xy) * uTex.z;
      vN = (uView * vec4(aNormal, 0.0)).xyz;
      gl_Position = uMvp * vec4(aPos, 1.0);
    }`;
  const MODEL_FS = `
    precision mediump float;
    uniform sampler2D uSampler; varying vec2 vTex; varying vec3 vN;
    void main() {
      vec3 n = normalize(vN);
      float light = 0.38 + 0.62 * abs(dot(n, normalize(vec3(0.35, 0.55, 0.76))));
      vec4 c = texture2D(uSampler, vTex);
      gl_FragColor = vec4(c.rgb * light, 1.0);
    }`;
  const FLAT_VS = `
    attribute vec2 aUv; uniform vec4 uXform; uniform vec3 uTex; varying vec2 vTex;
    void main() {
      vTex = (aUv - uTex.xy) * uTex.z;
      gl_Position = vec4(aUv * uXform.xy + uXform.zw, 0.0, 1.0);
    }`;
  const FLAT_FS = `
    precision mediump float;
    uniform sampler2D uSampler; uniform vec4 uColor; uniform float uTextured; varying vec2 vTex;
    void main() {
      vec4 t = texture2D(uSampler, vTex);
      gl_FragColor = mix(uColor, vec4(t.rgb * 0.92 + 0.04, 1.0), uTextured);
    }`;

  // Per-vertex normals of a triangle mesh (area-weighted face normals).
  function normals(pos, tri) {
    const n = new Float32Array(pos.length);
    for (let t = 0; t < tri.length; t += 3) {
      const a = tri[t] * 3, b = tri[t + 1] * 3, c = tri[t + 2] * 3;
      const ux = pos[b] - pos[a], uy = pos[b + 1] - pos[a + 1], uz = pos[b + 2] - pos[a + 2];
      const vx = pos[c] - pos[a], vy = pos[c + 1] - pos[a + 1], vz = pos[c + 2] - pos[a + 2];
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      for (const i of [a, b, c]) { n[i] += nx; n[i + 1] += ny; n[i + 2] += nz; }
    }
    for (let i = 0; i < n.length; i += 3) {
      const l = Math.hypot(n[i], n[i + 1], n[i + 2]) || 1;
      n[i] /= l; n[i + 1] /= l; n[i + 2] /= l;
    }
    return n;
  }

  // The textured, shaded model with an orbit camera, and picking by ray casting.
  class ModelView {
    constructor(canvas, pos, tri, uv) {
      const ctx = context(canvas);
      this.canvas = ctx.canvas;
      this.renderer = ctx.renderer;
      const gl = (this.gl = ctx.gl);
      this.prog = program(gl, MODEL_VS, MODEL_FS);
      this.pos = pos; // centred, unit radius
      this.tri = tri;
      this.nTri = tri.length / 3;
      this.posBuf = buffer(gl, gl.ARRAY_BUFFER, pos);
      this.nrmBuf = buffer(gl, gl.ARRAY_BUFFER, normals(pos, tri));
      this.uvBuf = buffer(gl, gl.ARRAY_BUFFER, uv, gl.DYNAMIC_DRAW);
      this.idxBuf = buffer(gl, gl.ELEMENT_ARRAY_BUFFER, tri);
      this.yaw = 0.35; this.pitch = 0.35; this.dist = 2.6;
      this.tex = null; this.texXform = [0, 0, 1];
    }
    setUv(uv) {
      const gl = this.gl;
      gl.bindBuffer(gl.ARRAY_BUFFER, this.uvBuf);
      gl.bufferSubData(gl.ARRAY_BUFFER, 0, uv);
    }
    setTexture(source, xform) {
      const gl = this.gl;
      if (this.tex) gl.deleteTexture(this.tex);
      this.tex = texture(gl, source);
      this.texXform = xform;
    }
    matrices() {
      const aspect = this.canvas.width / this.canvas.height;
      const view = M4.orbit(this.yaw, this.pitch, this.dist);
      const proj = M4.perspective(0.75, aspect, 0.05, 50);
      return { view, proj, mvp: M4.mul(proj, view) };
    }
    render() {
      fit(this.canvas);
      const gl = this.gl, { p, loc } = this.prog;
      gl.viewport(0, 0, this.canvas.width, this.canvas.height);
      gl.clearColor(0.085, 0.095, 0.115, 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      gl.enable(gl.DEPTH_TEST);
      gl.useProgram(p);
      const { view, mvp } = this.matrices();
      gl.uniformMatrix4fv(loc.uMvp, false, mvp);
      gl.uniformMatrix4fv(loc.uView, false, view);
      gl.uniform3fv(loc.uTex, this.texXform);
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, this.tex);
      gl.uniform1i(loc.uSampler, 0);
      const attr = (buf, name, size) => {
        gl.bindBuffer(gl.ARRAY_BUFFER, buf);
        gl.enableVertexAttribArray(loc[name]);
        gl.vertexAttribPointer(loc[name], size, gl.FLOAT, false, 0, 0);
      };
      attr(this.posBuf, "aPos", 3);
      attr(this.nrmBuf, "aNormal", 3);
      attr(this.uvBuf, "aUv", 2);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.idxBuf);
      gl.drawElements(gl.TRIANGLES, this.tri.length, gl.UNSIGNED_INT, 0);
    }
    // Client (CSS pixel) position of a model point, or null behind the camera.
    project(x, y, z) {
      const { mvp } = this.matrices();
      const c = M4.apply(mvp, x, y, z, 1);
      if (c[3] <= 0) return null;
      const r = this.canvas.getBoundingClientRect();
      return [r.left + (c[0] / c[3] * 0.5 + 0.5) * r.width, r.top + (0.5 - c[1] / c[3] * 0.5) * r.height, c[2] / c[3]];
    }
    // The vertex nearest to where the ray through client point (cx, cy) first hits the mesh.
    pick(cx, cy) {
      const r = this.canvas.getBoundingClientRect();
      const nx = ((cx - r.left) / r.width) * 2 - 1, ny = 1 - ((cy - r.top) / r.height) * 2;
      const inv = M4.invert(this.matrices().mvp);
      const a = M4.apply(inv, nx, ny, -1, 1), b = M4.apply(inv, nx, ny, 1, 1);
      const o = [a[0] / a[3], a[1] / a[3], a[2] / a[3]];
      const e = [b[0] / b[3], b[1] / b[3], b[2] / b[3]];
      const d = [e[0] - o[0], e[1] - o[1], e[2] - o[2]];
      const P = this.pos, T = this.tri;
      let best = Infinity, hit = -1;
      for (let t = 0; t < T.length; t += 3) {
        const i0 = T[t] * 3, i1 = T[t + 1] * 3, i2 = T[t + 2] * 3;
        const e1x = P[i1] - P[i0], e1y = P[i1 + 1] - P[i0 + 1], e1z = P[i1 + 2] - P[i0 + 2];
        const e2x = P[i2] - P[i0], e2y = P[i2 + 1] - P[i0 + 1], e2z = P[i2 + 2] - P[i0 + 2];
        const px = d[1] * e2z - d[2] * e2y, py = d[2] * e2x - d[0] * e2z, pz = d[0] * e2y - d[1] * e2x;
        const det = e1x * px + e1y * py + e1z * pz;
        if (Math.abs(det) < 1e-14) continue;
        const id = 1 / det;
        const sx = o[0] - P[i0], sy = o[1] - P[i0 + 1], sz = o[2] - P[i0 + 2];
        const u = (sx * px + sy * py + sz * pz) * id;
        if (u < 0 || u > 1) continue;
        const qx = sy * e1z - sz * e1y, qy = sz * e1x - sx * e1z, qz = sx * e1y - sy * e1x;
        const v = (d[0] * qx + d[1] * qy + d[2] * qz) * id;
        if (v < 0 || u + v > 1) continue;
        const s = (e2x * qx + e2y * qy + e2z * qz) * id;
        if (s > 0 && s < best) { best = s; hit = t; }
      }
      if (hit < 0) return -1;
      const h = [o[0] + best * d[0], o[1] + best * d[1], o[2] + best * d[2]];
      let vbest = -1, dbest = Infinity;
      for (let k = 0; k < 3; k++) {
        const v = T[hit + k], q = v * 3;
        const dd = (P[q] - h[0]) ** 2 + (P[q + 1] - h[1]) ** 2 + (P[q + 2] - h[2]) ** 2;
        if (dd < dbest) { dbest = dd; vbest = v; }
      }
      return vbest;
    }
  }

  // The UV layout: textured triangles and their edges, drawn flat.
  class LayoutView {
    constructor(canvas, tri, edges, uv) {
      const ctx = context(canvas);
      this.canvas = ctx.canvas;
      this.renderer = ctx.renderer;
      const gl = (this.gl = ctx.gl);
      this.prog = program(gl, FLAT_VS, FLAT_FS);
      this.uvBuf = buffer(gl, gl.ARRAY_BUFFER, uv, gl.DYNAMIC_DRAW);
      this.triBuf = buffer(gl, gl.ELEMENT_ARRAY_BUFFER, tri);
      this.nTri = tri.length;
      this.edgeBuf = buffer(gl, gl.ELEMENT_ARRAY_BUFFER, edges);
      this.nEdge = edges.length;
      this.tex = null; this.texXform = [0, 0, 1];
      this.wire = true;
      // View: client = (uv − centre) · scale + canvas centre (CSS pixels), v up.
      this.center = [0, 0]; this.scale = 100;
    }
    setUv(uv) {
      const gl = this.gl;
      gl.bindBuffer(gl.ARRAY_BUFFER, this.uvBuf);
      gl.bufferSubData(gl.ARRAY_BUFFER, 0, uv);
    }
    setTexture(source, xform) {
      const gl = this.gl;
      if (this.tex) gl.deleteTexture(this.tex);
      this.tex = texture(gl, source);
      this.texXform = xform;
    }
    toClient(u, v) {
      const r = this.canvas.getBoundingClientRect();
      return [r.left + r.width / 2 + (u - this.center[0]) * this.scale, r.top + r.height / 2 - (v - this.center[1]) * this.scale];
    }
    toUv(cx, cy) {
      const r = this.canvas.getBoundingClientRect();
      return [this.center[0] + (cx - r.left - r.width / 2) / this.scale, this.center[1] - (cy - r.top - r.height / 2) / this.scale];
    }
    render() {
      fit(this.canvas);
      const gl = this.gl, { p, loc } = this.prog;
      const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
      gl.viewport(0, 0, this.canvas.width, this.canvas.height);
      gl.clearColor(0.085, 0.095, 0.115, 1);
      gl.clear(gl.COLOR_BUFFER_BIT);
      gl.useProgram(p);
      // clip = (uv − centre) · scale · 2 / size
      const sx = (2 * this.scale) / w, sy = (2 * this.scale) / h;
      gl.uniform4f(loc.uXform, sx, sy, -this.center[0] * sx, -this.center[1] * sy);
      gl.uniform3fv(loc.uTex, this.texXform);
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, this.tex);
      gl.uniform1i(loc.uSampler, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, this.uvBuf);
      gl.enableVertexAttribArray(loc.aUv);
      gl.vertexAttribPointer(loc.aUv, 2, gl.FLOAT, false, 0, 0);
      gl.uniform1f(loc.uTextured, 1);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.triBuf);
      gl.drawElements(gl.TRIANGLES, this.nTri, gl.UNSIGNED_INT, 0);
      if (this.wire) {
        gl.enable(gl.BLEND);
        gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
        gl.uniform1f(loc.uTextured, 0);
        gl.uniform4f(loc.uColor, 0.05, 0.07, 0.12, this.scale > 400 ? 0.45 : 0.22);
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.edgeBuf);
        gl.drawElements(gl.LINES, this.nEdge, gl.UNSIGNED_INT, 0);
        gl.disable(gl.BLEND);
      }
    }
  }

  return { M4, ModelView, LayoutView, checkerCanvas, gridCanvas, imageCanvas, fit };
})();
