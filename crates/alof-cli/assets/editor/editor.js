// alof edit: the page. Pins and lines live here as the user edits them; every change is sent
// whole to POST /api/solve (the server decides whether the basis can be reused: a drag, or
// must be prepared again: a pin added or removed). Drags ask for ?format=f32: the reply body
// is the new UV of every vertex as little-endian f32 pairs, uploaded to both views as is.
// Written for alof (no third-party code).
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const errors = [];
  window.addEventListener("error", (e) => errors.push(String(e.message)));
  window.addEventListener("unhandledrejection", (e) => errors.push(String(e.reason)));

  const app = {
    ready: false,
    mesh: null, // from GET /api/mesh
    n: 0,
    uv: null, // Float32Array, 2 per cleaned vertex
    tri: null, // Uint32Array, triangles with UVs
    firstCopy: null, // input vertex -> first cleaned vertex
    pins: [], // {vertex (input), uv: [u, v], name?, weight?}
    lines: [], // {vertices (input), normal: [a, b], offset, weight?, name?}
    segments: [], // kept as loaded (not edited here)
    mu: null,
    accepted: null, // the last constraints the server accepted
    mode: "pin",
    selection: [], // cleaned vertices selected in line mode
    revision: 0,
    inFlight: false,
    pending: false,
    lastRoundTrip: NaN,
    lastServer: NaN,
    lastSolve: NaN,
    lastRefine: NaN,
    // The refined map comes in replies of a bounded refinement (alof edit --refine-budget-ms):
    // while the server says it is pending, the same constraints are sent again.
    refinePending: false,
    refineT0: NaN, // when the first of these replies was asked for
    firstRefined: NaN, // ms from then to the first refined map
    refineReplies: 0, // replies of this refinement so far
    refineBody: null, // the request of the pending refinement
    refinedAll: NaN, // ms from then to the converged map
    solves: 0,
    metrics: null,
    hoverPin: -1,
    texture: "checker",
  };
  window.alofEditor = app;

  // ---------- status line ----------
  let statusTimer = 0;
  function status(text, kind) {
    const s = $("status");
    s.textContent = text;
    s.className = kind || "";
    s.title = text;
    clearTimeout(statusTimer);
    if (kind === "ok") statusTimer = setTimeout(() => { s.className = ""; }, 4000);
  }

  // ---------- constraints ----------
  function snapshot() {
    return JSON.parse(JSON.stringify({ pins: app.pins, lines: app.lines }));
  }
  function body() {
    const b = { pins: app.pins, lines: app.lines };
    if (app.segments.length) b.segments = app.segments;
    if (app.mu !== null) b.mu = app.mu;
    return JSON.stringify(b);
  }
  function uvOf(v) {
    return [app.uv[2 * v], app.uv[2 * v + 1]];
  }
  function inputOf(v) {
    return app.mesh.vertex_origin[v];
  }
  function pinIndex(inputVertex) {
    return app.pins.findIndex((p) => p.vertex === inputVertex);
  }

  // ---------- talking to the server ----------
  // A pin or a line being dragged: its solves are the live ones (a pan or a click is not).
  function liveDrag() {
    return !!drag && drag.moved && (drag.kind === "pin" || drag.kind === "line");
  }
  // Sends the current constraints; one request at a time, the latest state wins.
  function solve() {
    if (app.inFlight) { app.pending = true; return; }
    app.inFlight = true;
    app.pending = false;
    const sent = snapshot();
    const t0 = performance.now();
    // During a drag the paper's constrained solve (live, a basis update); otherwise, and when
    // the drag ends, the refined map (fold-free, overlap-free: what Save writes).
    const live = liveDrag();
    const refine = live ? "" : "&refine=1";
    const b = body();
    // A new refinement (not the rest of the pending one): its times count from here.
    if (!live && !(app.refinePending && b === app.refineBody)) {
      app.refineT0 = t0; app.firstRefined = NaN; app.refineReplies = 0; app.refineBody = b;
    }
    fetch("/api/solve?format=f32" + refine, {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: b,
    })
      .then(async (r) => {
        if (!r.ok) {
          let msg = r.status + " " + r.statusText;
          try { msg = (await r.json()).error || msg; } catch (_) { /* not JSON */ }
          throw new Error(msg);
        }
        const buf = await r.arrayBuffer();
        const f = new Float32Array(buf);
        if (f.length !== 2 * app.n) throw new Error("the reply has " + f.length / 2 + " UVs, expected " + app.n);
        app.uv.set(f);
        app.lastRoundTrip = performance.now() - t0;
        const h = (k) => r.headers.get(k);
        app.revision = Number(h("X-Alof-Revision"));
        app.lastServer = Number(h("X-Alof-Server-Ms"));
        app.lastSolve = Number(h("X-Alof-Solve-Ms"));
        app.lastRefine = Number(h("X-Alof-Refine-Ms"));
        app.refinePending = app.lastRefine >= 0 && h("X-Alof-Refine-Pending") === "1";
        if (app.lastRefine >= 0) {
          const since = performance.now() - app.refineT0;
          if (!isFinite(app.firstRefined)) app.firstRefined = since;
          app.refineReplies++;
          app.refinedAll = app.refinePending ? NaN : since;
        }
        app.metrics = {
          l2: Number(h("X-Alof-L2")), linf: Number(h("X-Alof-Linf")),
          flipped: Number(h("X-Alof-Flipped")), zero_area: Number(h("X-Alof-Zero-Area")),
        };
        app.solves++;
        app.accepted = sent;
        app.refusedSelection = null;
        uploadUv();
        if (h("X-Alof-Prepared") === "1") {
          const w = Number(h("X-Alof-Warnings"));
          if (w > 0) showWarnings(); else status(describeConstraints() + " — factorized in " + Number(h("X-Alof-Prepare-Ms")).toFixed(0) + " ms", "ok");
        }
      })
      .catch((e) => {
        // The server changed nothing: go back to what it last accepted.
        if (app.accepted) {
          app.pins = app.accepted.pins;
          app.lines = app.accepted.lines;
          app.accepted = snapshot();
        }
        // A refused line: give its vertices back as the selection, to add pins and retry.
        if (app.refusedSelection) { app.selection = app.refusedSelection; app.refusedSelection = null; }
        app.pending = false;
        app.refinePending = false;
        status(String(e.message || e), "error");
        if (drag) drag = null;
      })
      .finally(() => {
        app.inFlight = false;
        readout();
        redraw();
        // A newer state first; else the rest of the refinement of this one (not during a drag).
        if (app.pending || (app.refinePending && !liveDrag())) solve();
      });
  }

  function showWarnings() {
    fetch("/api/state").then((r) => r.json()).then((s) => {
      if (s.warnings && s.warnings.length) status("warning: " + s.warnings.join("; "), "error");
    });
  }

  function describeConstraints() {
    const p = app.pins.length, l = app.lines.length;
    const rule = p === 0 && l === 0 ? "free map" : l > 0 ? "pins and lines: coupled 2N system"
      : p === 1 ? "1 pin: the free map translated" : p === 2 ? "2 pins: the free map moved by a similarity"
      : p + " pins: soft point constraints";
    return rule;
  }

  // ---------- views ----------
  let model = null, layout = null, ov3d = null, ovuv = null;
  let texXform = [0, 0, 1];
  let framePending = false;
  function redraw() {
    if (framePending) return;
    framePending = true;
    requestAnimationFrame(() => {
      framePending = false;
      model.render();
      layout.render();
      overlays();
    });
  }
  function uploadUv() {
    model.setUv(app.uv);
    layout.setUv(app.uv);
    findFlipped();
  }

  let flipped = [];
  function findFlipped() {
    flipped = [];
    const T = app.tri, U = app.uv;
    for (let t = 0; t < T.length && flipped.length < 20000; t += 3) {
      const a = 2 * T[t], b = 2 * T[t + 1], c = 2 * T[t + 2];
      const d = (U[b] - U[a]) * (U[c + 1] - U[a + 1]) - (U[c] - U[a]) * (U[b + 1] - U[a + 1]);
      if (d < 0) flipped.push(t);
    }
  }

  function fitViews() {
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (let i = 0; i < app.n; i++) {
      const u = app.uv[2 * i], v = app.uv[2 * i + 1];
      if (!isFinite(u) || !isFinite(v)) continue;
      lo = [Math.min(lo[0], u), Math.min(lo[1], v)];
      hi = [Math.max(hi[0], u), Math.max(hi[1], v)];
    }
    const c = layout.canvas;
    layout.center = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2];
    layout.scale = 0.88 * Math.min(c.clientWidth / (hi[0] - lo[0] || 1), c.clientHeight / (hi[1] - lo[1] || 1));
    model.dist = 2.6;
    redraw();
  }

  function setTexture(kind, canvas) {
    app.texture = kind;
    // Checker and grid repeat 2× over the starting layout; an image covers it once.
    const x = kind === "image" ? [texXform[0], texXform[1], texXform[2]] : [texXform[0], texXform[1], texXform[2] * 2];
    const src = canvas || (kind === "grid" ? AlofGL.gridCanvas() : AlofGL.checkerCanvas());
    model.setTexture(src, x);
    layout.setTexture(src, x);
    $("texture").value = kind;
    redraw();
  }

  function circle(g, x, y, r, fill, stroke) {
    g.beginPath();
    g.arc(x, y, r, 0, 2 * Math.PI);
    if (fill) { g.fillStyle = fill; g.fill(); }
    if (stroke) { g.strokeStyle = stroke; g.lineWidth = 2; g.stroke(); }
  }

  function prepOverlay(canvas) {
    AlofGL.fit(canvas);
    const g = canvas.getContext("2d");
    const dpr = window.devicePixelRatio || 1;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, canvas.clientWidth, canvas.clientHeight);
    return g;
  }

  function overlays() {
    // UV view (client coordinates relative to the canvas).
    const g = prepOverlay(ovuv);
    const r = layout.canvas.getBoundingClientRect();
    const local = (u, v) => { const p = layout.toClient(u, v); return [p[0] - r.left, p[1] - r.top]; };
    if (flipped.length) {
      g.fillStyle = "rgba(255, 60, 60, 0.75)";
      g.beginPath();
      for (const t of flipped.slice(0, 5000)) {
        const [a, b, c] = [app.tri[t], app.tri[t + 1], app.tri[t + 2]].map((v) => local(...uvOf(v)));
        g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.lineTo(c[0], c[1]); g.closePath();
      }
      g.fill();
    }
    // Lines: the line itself across the view, and its vertices.
    app.lines.forEach((l, k) => {
      const len = Math.hypot(l.normal[0], l.normal[1]);
      const n = [l.normal[0] / len, l.normal[1] / len], d = l.offset / len;
      const dir = [-n[1], n[0]], base = [n[0] * d, n[1] * d];
      const c = layout.center;
      const t0 = (c[0] - base[0]) * dir[0] + (c[1] - base[1]) * dir[1];
      const span = 4 * Math.max(r.width, r.height) / layout.scale;
      const p = local(base[0] + dir[0] * (t0 - span), base[1] + dir[1] * (t0 - span));
      const q = local(base[0] + dir[0] * (t0 + span), base[1] + dir[1] * (t0 + span));
      g.strokeStyle = k === hoverLine ? "#7fd4ff" : "#35b0ff";
      g.lineWidth = k === hoverLine ? 3 : 2;
      g.setLineDash([8, 5]);
      g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
      g.setLineDash([]);
      g.fillStyle = "#35b0ff";
      for (const iv of l.vertices) {
        const v = app.firstCopy.get(iv);
        if (v === undefined) continue;
        const s = local(...uvOf(v));
        g.fillRect(s[0] - 2.5, s[1] - 2.5, 5, 5);
      }
    });
    for (const s of app.segments) {
      const p = local(...s.from), q = local(...s.to);
      g.strokeStyle = "#c77dff"; g.lineWidth = 2;
      g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
    }
    for (const v of app.selection) {
      const s = local(...uvOf(v));
      circle(g, s[0], s[1], 5, "#35d07f", "#0b2a18");
    }
    app.pins.forEach((p, k) => {
      const s = local(p.uv[0], p.uv[1]);
      const v = app.firstCopy.get(p.vertex);
      if (v !== undefined) {
        // A thin leader from the target to where the (soft) solve put the vertex.
        const w = local(...uvOf(v));
        g.strokeStyle = "rgba(255,176,32,0.8)"; g.lineWidth = 1;
        g.beginPath(); g.moveTo(s[0], s[1]); g.lineTo(w[0], w[1]); g.stroke();
      }
      circle(g, s[0], s[1], k === app.hoverPin ? 9 : 7, "#ffb020", "#3a2600");
      g.fillStyle = "#1b1200";
      g.font = "bold 10px system-ui, sans-serif";
      g.textAlign = "center"; g.textBaseline = "middle";
      g.fillText(String(k + 1), s[0], s[1] + 0.5);
    });
    // 3D view: pins and selection at their vertices.
    const h = prepOverlay(ov3d);
    const r3 = model.canvas.getBoundingClientRect();
    const at = (v) => {
      const P = model.pos;
      const p = model.project(P[3 * v], P[3 * v + 1], P[3 * v + 2]);
      return p && [p[0] - r3.left, p[1] - r3.top];
    };
    for (const v of app.selection) {
      const s = at(v);
      if (s) circle(h, s[0], s[1], 4, "#35d07f", "#0b2a18");
    }
    for (const l of app.lines)
      for (const iv of l.vertices) {
        const v = app.firstCopy.get(iv);
        const s = v === undefined ? null : at(v);
        if (s) { h.fillStyle = "#35b0ff"; h.fillRect(s[0] - 2, s[1] - 2, 4, 4); }
      }
    app.pins.forEach((p, k) => {
      const v = app.firstCopy.get(p.vertex);
      const s = v === undefined ? null : at(v);
      if (!s) return;
      circle(h, s[0], s[1], 7, "#ffb020", "#3a2600");
      h.fillStyle = "#1b1200";
      h.font = "bold 10px system-ui, sans-serif";
      h.textAlign = "center"; h.textBaseline = "middle";
      h.fillText(String(k + 1), s[0], s[1] + 0.5);
    });
  }

  function readout() {
    const m = app.metrics;
    const fmt = (x, d) => (x === null || !isFinite(x) ? "∞" : x.toFixed(d));
    if (m) {
      $("m-l2").textContent = fmt(m.l2, 4);
      $("m-linf").textContent = fmt(m.linf, 3);
      $("m-flipped").textContent = m.flipped + (m.zero_area ? " (+" + m.zero_area + " zero-area)" : "");
      $("m-flipped").className = m.flipped || m.zero_area ? "bad" : "";
    }
    $("m-pins").textContent = app.pins.length;
    $("m-lines").textContent = app.lines.length;
    $("m-time").textContent = isFinite(app.lastRoundTrip)
      ? "round trip " + app.lastRoundTrip.toFixed(1) + " ms (server " + app.lastServer.toFixed(1) + ", solve " + app.lastSolve.toFixed(2)
        + (app.lastRefine < 0 ? ", live: refined when the drag ends"
          : ", refined map in " + app.firstRefined.toFixed(0)
            + (app.refinePending ? ", refining…" : ", converged in " + app.refinedAll.toFixed(0))) + ")"
      : "";
    $("selection-count").textContent = app.selection.length + " selected";
  }

  // ---------- editing ----------
  function addPin(v) {
    const iv = inputOf(v);
    if (pinIndex(iv) >= 0) { status("vertex " + iv + " is already pinned"); return; }
    app.pins.push({ vertex: iv, uv: uvOf(v) });
    status("pinned vertex " + iv);
    solve();
  }
  function removePin(k) {
    const p = app.pins.splice(k, 1)[0];
    app.hoverPin = -1;
    status("removed the pin of vertex " + p.vertex);
    solve();
  }
  function toggleSelected(v) {
    const i = app.selection.indexOf(v);
    if (i >= 0) app.selection.splice(i, 1); else app.selection.push(v);
    readout();
    redraw();
  }
  function commitLine() {
    const sel = [...new Set(app.selection.map(inputOf))];
    if (sel.length < 2) { status("select at least 2 vertices for a line (click them in line mode)", "error"); return; }
    // The line that fits the selected vertices' current UVs best (principal axis).
    const pts = app.selection.map(uvOf);
    const c = [0, 0];
    for (const p of pts) { c[0] += p[0] / pts.length; c[1] += p[1] / pts.length; }
    let sxx = 0, sxy = 0, syy = 0;
    for (const p of pts) {
      const dx = p[0] - c[0], dy = p[1] - c[1];
      sxx += dx * dx; sxy += dx * dy; syy += dy * dy;
    }
    const angle = 0.5 * Math.atan2(2 * sxy, sxx - syy);
    const normal = [-Math.sin(angle), Math.cos(angle)];
    app.lines.push({ vertices: sel, normal, offset: normal[0] * c[0] + normal[1] * c[1] });
    app.refusedSelection = app.selection;
    app.selection = [];
    status("line through " + sel.length + " vertices");
    solve();
  }
  function setMode(m) {
    app.mode = m;
    $("mode-pin").classList.toggle("on", m === "pin");
    $("mode-line").classList.toggle("on", m === "line");
    $("line-tools").hidden = m !== "line";
    if (m === "pin") app.selection = [];
    readout();
    redraw();
  }
  function clickVertex(v) {
    if (v < 0) return;
    if (app.mode === "pin") addPin(v); else toggleSelected(v);
  }

  // Nearest vertex to a client point in the UV view, within `radius` CSS pixels (or -1).
  function nearestUv(cx, cy, radius) {
    const q = layout.toUv(cx, cy);
    const r = radius / layout.scale;
    let best = r * r, bv = -1;
    for (let i = 0; i < app.n; i++) {
      const du = app.uv[2 * i] - q[0], dv = app.uv[2 * i + 1] - q[1];
      const d = du * du + dv * dv;
      if (d < best) { best = d; bv = i; }
    }
    return bv;
  }
  function pinAt(cx, cy) {
    let best = 11 * 11, k = -1;
    app.pins.forEach((p, i) => {
      const s = layout.toClient(p.uv[0], p.uv[1]);
      const d = (s[0] - cx) ** 2 + (s[1] - cy) ** 2;
      if (d < best) { best = d; k = i; }
    });
    return k;
  }
  let hoverLine = -1;
  function lineAt(cx, cy) {
    const q = layout.toUv(cx, cy);
    let best = 7 / layout.scale, k = -1;
    app.lines.forEach((l, i) => {
      const len = Math.hypot(l.normal[0], l.normal[1]);
      const d = Math.abs((l.normal[0] * q[0] + l.normal[1] * q[1] - l.offset) / len);
      if (d < best) { best = d; k = i; }
    });
    return k;
  }

  let drag = null; // {kind: "pin"|"line"|"pan"|"orbit", ...}
  function wireUv() {
    const el = layout.canvas.parentElement;
    el.addEventListener("contextmenu", (e) => {
      e.preventDefault();
      const k = pinAt(e.clientX, e.clientY);
      if (k >= 0) return removePin(k);
      const l = lineAt(e.clientX, e.clientY);
      if (l >= 0) {
        app.lines.splice(l, 1);
        hoverLine = -1;
        status("removed line " + (l + 1));
        solve();
      }
    });
    el.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      el.setPointerCapture(e.pointerId);
      const k = pinAt(e.clientX, e.clientY);
      const l = k < 0 ? lineAt(e.clientX, e.clientY) : -1;
      if (k >= 0) drag = { kind: "pin", k, x: e.clientX, y: e.clientY, moved: false };
      else if (l >= 0) drag = { kind: "line", k: l, x: e.clientX, y: e.clientY, last: layout.toUv(e.clientX, e.clientY), moved: false };
      else drag = { kind: "pan", x: e.clientX, y: e.clientY, c: layout.center.slice(), moved: false };
    });
    el.addEventListener("pointermove", (e) => {
      if (!drag) {
        const k = pinAt(e.clientX, e.clientY);
        const l = k < 0 ? lineAt(e.clientX, e.clientY) : -1;
        if (k !== app.hoverPin || l !== hoverLine) { app.hoverPin = k; hoverLine = l; redraw(); }
        el.style.cursor = k >= 0 || l >= 0 ? "move" : "crosshair";
        return;
      }
      if (Math.hypot(e.clientX - drag.x, e.clientY - drag.y) > 3) drag.moved = true;
      if (!drag.moved) return;
      if (drag.kind === "pin") {
        app.pins[drag.k].uv = layout.toUv(e.clientX, e.clientY);
        solve();
        redraw();
      } else if (drag.kind === "line") {
        const q = layout.toUv(e.clientX, e.clientY), l = app.lines[drag.k];
        l.offset += l.normal[0] * (q[0] - drag.last[0]) + l.normal[1] * (q[1] - drag.last[1]);
        drag.last = q;
        solve();
        redraw();
      } else {
        layout.center = [drag.c[0] - (e.clientX - drag.x) / layout.scale, drag.c[1] + (e.clientY - drag.y) / layout.scale];
        redraw();
      }
    });
    el.addEventListener("pointerup", (e) => {
      const d = drag;
      drag = null;
      // A drag of a pin or a line ended: ask for the refined map.
      if (d && d.moved && d.kind !== "pan") solve();
      if (!d || d.moved) return;
      if (d.kind === "pin" && app.mode === "line") {
        const v = app.firstCopy.get(app.pins[d.k].vertex);
        if (v !== undefined) toggleSelected(v);
        return;
      }
      if (d.kind !== "pan") return;
      const v = nearestUv(e.clientX, e.clientY, 25);
      if (v < 0) status("no vertex near the click: click on the layout");
      clickVertex(v);
    });
    el.addEventListener("wheel", (e) => {
      e.preventDefault();
      const before = layout.toUv(e.clientX, e.clientY);
      layout.scale *= Math.exp(-e.deltaY * 0.0015);
      const after = layout.toUv(e.clientX, e.clientY);
      layout.center = [layout.center[0] + before[0] - after[0], layout.center[1] + before[1] - after[1]];
      redraw();
    }, { passive: false });
  }

  function wire3d() {
    const el = model.canvas.parentElement;
    el.addEventListener("contextmenu", (e) => {
      e.preventDefault();
      const v = model.pick(e.clientX, e.clientY);
      if (v < 0) return;
      const k = pinIndex(inputOf(v));
      if (k >= 0) removePin(k); else status("vertex " + inputOf(v) + " is not pinned");
    });
    let o = null;
    el.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      el.setPointerCapture(e.pointerId);
      o = { x: e.clientX, y: e.clientY, yaw: model.yaw, pitch: model.pitch, moved: false };
      el.style.cursor = "grabbing";
    });
    el.addEventListener("pointermove", (e) => {
      if (!o) return;
      if (Math.hypot(e.clientX - o.x, e.clientY - o.y) > 3) o.moved = true;
      if (!o.moved) return;
      model.yaw = o.yaw + (e.clientX - o.x) * 0.008;
      model.pitch = Math.max(-1.55, Math.min(1.55, o.pitch + (e.clientY - o.y) * 0.008));
      redraw();
    });
    el.addEventListener("pointerup", (e) => {
      el.style.cursor = "grab";
      const s = o;
      o = null;
      if (!s || s.moved) return;
      const v = model.pick(e.clientX, e.clientY);
      if (v < 0) status("no surface under the click");
      clickVertex(v);
    });
    el.addEventListener("wheel", (e) => {
      e.preventDefault();
      model.dist = Math.max(0.3, Math.min(20, model.dist * Math.exp(e.deltaY * 0.0015)));
      redraw();
    }, { passive: false });
  }

  function loadImage(file) {
    if (!file || !file.type.startsWith("image/")) { status("not an image file: " + (file ? file.name : "?"), "error"); return; }
    const url = URL.createObjectURL(file);
    const img = new Image();
    img.onload = () => {
      setTexture("image", AlofGL.imageCanvas(img));
      $("texture").querySelector('option[value="image"]').disabled = false;
      status("texture: " + file.name, "ok");
      URL.revokeObjectURL(url);
    };
    img.onerror = () => status("cannot read the image " + file.name, "error");
    img.src = url;
  }
  let imageCanvas = null;

  function wireUi() {
    $("mode-pin").onclick = () => setMode("pin");
    $("mode-line").onclick = () => setMode("line");
    $("commit-line").onclick = commitLine;
    $("clear-selection").onclick = () => { app.selection = []; readout(); redraw(); };
    $("fit").onclick = fitViews;
    $("wire").onchange = (e) => { layout.wire = e.target.checked; redraw(); };
    $("clear-pins").onclick = () => { app.pins = []; app.lines = []; status("all pins and lines removed"); solve(); };
    $("texture").onchange = (e) => {
      if (e.target.value === "image" && imageCanvas) setTexture("image", imageCanvas);
      else setTexture(e.target.value);
    };
    $("load-image").onclick = () => $("image-file").click();
    $("image-file").onchange = (e) => loadImage(e.target.files[0]);
    $("save").onclick = save;
    const drop = $("drop");
    window.addEventListener("dragover", (e) => { e.preventDefault(); drop.hidden = false; });
    window.addEventListener("dragleave", (e) => { if (!e.relatedTarget) drop.hidden = true; });
    window.addEventListener("drop", (e) => {
      e.preventDefault();
      drop.hidden = true;
      loadImage(e.dataTransfer.files[0]);
    });
    window.addEventListener("keydown", (e) => {
      if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT") return;
      if ((e.ctrlKey || e.metaKey) && e.key === "s") { e.preventDefault(); save(); return; }
      if (e.ctrlKey || e.metaKey || e.altKey) return;
      switch (e.key) {
        case "p": case "P": setMode("pin"); break;
        case "l": case "L": setMode("line"); break;
        case "Enter": if (app.mode === "line") commitLine(); break;
        case "Escape": app.selection = []; readout(); redraw(); break;
        case "f": case "F": fitViews(); break;
        case "w": case "W": $("wire").checked = !$("wire").checked; layout.wire = $("wire").checked; redraw(); break;
        case "Delete": case "Backspace": if (app.hoverPin >= 0) removePin(app.hoverPin); break;
        default: return;
      }
      e.preventDefault();
    });
    window.addEventListener("resize", redraw);
  }

  function save() {
    status("saving…");
    fetch("/api/save", { method: "POST", headers: { "Content-Type": "application/json" }, body: "{}" })
      .then(async (r) => {
        const j = await r.json();
        if (!r.ok) throw new Error(j.error || r.statusText);
        status("saved " + j.obj + " and " + j.constraints, "ok");
      })
      .catch((e) => status("save failed: " + (e.message || e), "error"));
  }

  // ---------- start ----------
  async function start() {
    const r = await fetch("/api/mesh");
    if (!r.ok) throw new Error("GET /api/mesh: " + r.status);
    const m = (app.mesh = await r.json());
    app.n = m.vertices;
    $("mesh-name").textContent = m.name + " · " + m.vertices.toLocaleString() + " vertices";
    document.title = "alof edit — " + m.name;
    const uv = new Float32Array(2 * app.n);
    m.state.uv.forEach((p, i) => { uv[2 * i] = p[0] === null ? NaN : p[0]; uv[2 * i + 1] = p[1] === null ? NaN : p[1]; });
    app.uv = uv;
    // Triangles with UVs only (closed components skipped by the server have none).
    const tri = [];
    for (const t of m.triangles) if (t.every((v) => isFinite(uv[2 * v]))) tri.push(t[0], t[1], t[2]);
    app.tri = new Uint32Array(tri);
    app.firstCopy = new Map();
    m.vertex_origin.forEach((o, v) => { if (!app.firstCopy.has(o)) app.firstCopy.set(o, v); });
    // Model: centred at the bounding box's centre, unit radius.
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const p of m.positions) for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
    const c = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
    const rad = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2 || 1;
    const pos = new Float32Array(3 * app.n);
    m.positions.forEach((p, i) => { for (let k = 0; k < 3; k++) pos[3 * i + k] = (p[k] - c[k]) / rad; });
    // Unique edges for the UV wireframe.
    const seen = new Set(), edges = [];
    for (let t = 0; t < tri.length; t += 3)
      for (let k = 0; k < 3; k++) {
        const a = tri[t + k], b = tri[t + ((k + 1) % 3)];
        const key = a < b ? a * app.n + b : b * app.n + a;
        if (!seen.has(key)) { seen.add(key); edges.push(a, b); }
      }
    model = new AlofGL.ModelView($("gl3d"), pos, app.tri, uv);
    layout = new AlofGL.LayoutView($("gluv"), app.tri, new Uint32Array(edges), uv);
    ov3d = $("ov3d"); ovuv = $("ovuv");
    // Texture coordinates: the starting layout's bounding box mapped onto [0, 1]².
    let ulo = [Infinity, Infinity], uhi = [-Infinity, -Infinity];
    for (let i = 0; i < app.n; i++) {
      const u = uv[2 * i], v = uv[2 * i + 1];
      if (!isFinite(u)) continue;
      ulo = [Math.min(ulo[0], u), Math.min(ulo[1], v)]; uhi = [Math.max(uhi[0], u), Math.max(uhi[1], v)];
    }
    texXform = [ulo[0], ulo[1], 1 / Math.max(uhi[0] - ulo[0], uhi[1] - ulo[1], 1e-12)];
    const cons = m.state.constraints || {};
    app.pins = (cons.points || []).map((p) => p);
    app.lines = cons.lines || [];
    app.segments = cons.segments || [];
    app.mu = typeof cons.mu === "number" ? cons.mu : null;
    app.accepted = snapshot();
    app.metrics = m.state.metrics;
    app.revision = m.state.revision;
    wireUi();
    wireUv();
    wire3d();
    setTexture("checker");
    findFlipped();
    fitViews();
    readout();
    status("click a vertex (in either view) to pin it, then drag pins in the UV view · save writes " + m.save.obj);
    if (m.state.warnings.length) status("warning: " + m.state.warnings.join("; "), "error");
    app.ready = true;
  }

  // ---------- hooks for scripts and tests ----------
  app.errors = errors;
  // Client (CSS pixel) position of cleaned vertex v in the UV view / the 3D view.
  app.uvClientPoint = (v) => layout.toClient(...uvOf(v));
  app.modelClientPoint = (v) => {
    const P = model.pos, p = model.project(P[3 * v], P[3 * v + 1], P[3 * v + 2]);
    return p && [p[0], p[1]];
  };
  // Times `n` drags of pin 1 from the page: fetch to UVs in hand ("net"), then (with
  // `draw`) upload to both views and draw them, waited for by reading a pixel back ("draw");
  // medians in ms. Restores the pin afterwards.
  app.benchDrag = async (n, draw = true) => {
    if (!app.pins.length) throw new Error("no pin to drag");
    const med = (a) => a.slice().sort((x, y) => x - y)[Math.floor(a.length / 2)];
    const p = app.pins[0], base = p.uv.slice(), net = [], drawn = [], total = [], px = new Uint8Array(4);
    const ext = 20 / layout.scale; // 20 pixels
    for (let k = 0; k < n; k++) {
      p.uv = [base[0] + ext * Math.cos(k / 4), base[1] + ext * Math.sin(k / 4)];
      const t0 = performance.now();
      const r = await fetch("/api/solve?format=f32", { method: "POST", headers: { "Content-Type": "application/json" }, body: body() });
      const buf = await r.arrayBuffer();
      const t1 = performance.now();
      if (r.headers.get("X-Alof-Prepared") !== "0") throw new Error("drag " + k + " prepared again");
      app.uv.set(new Float32Array(buf));
      if (draw) {
        uploadUv();
        model.render(); layout.render(); overlays();
        for (const gl of [model.gl, layout.gl]) gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
      }
      const t2 = performance.now();
      net.push(t1 - t0); drawn.push(t2 - t1); total.push(t2 - t0);
    }
    p.uv = base;
    solve();
    return { n, vertices: app.n, net: med(net), draw: med(drawn), total: med(total) };
  };
  app.uvClientPointOfUv = (p) => layout.toClient(p[0], p[1]);
  app.uvScale = () => layout.scale;
  app.idle = () => app.ready && !app.inFlight && !app.pending && !app.refinePending && !framePending;
  app.uvOf = uvOf;

  start().catch((e) => {
    errors.push(String(e.message || e));
    status("cannot start: " + (e.message || e), "error");
  });
})();
