"use strict";
// The stylefill report viewer. Reads the JSON in #report-data (lib/include/stylefill/
// report/model.hpp documents its shape), draws the coverage grid, and plays clips as
// stick figures on canvases with one shared orbit camera and one shared clock.
(function () {
  const data = JSON.parse(document.getElementById("report-data").textContent);
  const $ = id => document.getElementById(id);
  const el = (tag, props = {}, ...children) => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(props)) {
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v);
    }
    for (const c of children) e.append(c);
    return e;
  };
  const fmt = (x, digits = 3) =>
    typeof x === "number" && isFinite(x) ? Number(x.toPrecision(digits)).toString() : String(x ?? "");
  const pct = x => (typeof x === "number" ? (100 * x).toFixed(1) + "%" : "");

  // ---- positions: base64 -> inflate -> uint16 deltas -> world positions ----------
  const decoded = new Map();  // clip id -> Promise<Float32Array> of frames*joints*3

  function base64Bytes(text) {
    const bin = atob(text);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
    return out;
  }

  async function inflate(bytes) {
    if (typeof DecompressionStream === "undefined")
      throw new Error("this browser has no DecompressionStream; open the report in a current Chrome, Firefox or Safari");
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }

  // Same algorithm as report::decode_positions: per joint and axis, a running sum of
  // uint16 deltas modulo 2^16 gives the grid level; position = origin + step * level.
  async function decodePositions(p) {
    const raw = await inflate(base64Bytes(p.data));
    const count = p.frames * p.joints * 3;
    if (raw.length !== count * 2) throw new Error("positions inflate to " + raw.length + " bytes, not " + count * 2);
    const view = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
    const level = new Uint16Array(p.joints * 3);
    const out = new Float32Array(count);
    for (let i = 0; i < count; ++i) {
      const slot = i % (p.joints * 3);
      level[slot] = (level[slot] + view.getUint16(2 * i, true)) & 0xffff;
      out[i] = p.origin[i % 3] + p.step * level[slot];
    }
    return out;
  }

  function positionsOf(id) {
    if (!decoded.has(id)) decoded.set(id, decodePositions(data.clips[id].positions));
    return decoded.get(id);
  }

  // ---- coverage grid ----------------------------------------------------------------
  const cellsByKey = new Map(data.cells.map(c => [c.action + "\u0000" + c.style, c]));

  function cellText(c) {
    if (c.status === "missing") return "–";
    if (c.status === "unfillable") return "×";
    return c.captured + "+" + c.generated;
  }

  // Evaluation verdicts per cell (data.eval.cells): the strictest protocol present.
  const evalCells = new Map();
  const evalProtocol = (() => {
    const ps = new Set(((data.eval || {}).cells || []).map(v => v.protocol));
    return ["family", "action", "cell"].find(p => ps.has(p)) || null;
  })();
  for (const v of ((data.eval || {}).cells || []))
    if (v.protocol === evalProtocol) evalCells.set(v.action + "\u0000" + v.style, v);

  function cellTitle(c) {
    const base = c.action + " × " + c.style + ": ";
    if (c.status === "unfillable") return base + "unfillable: " + c.reason;
    if (c.status === "missing") return base + "missing (enhance can fill it)";
    let t = base + c.captured + " captured, " + c.generated + " generated";
    const v = evalCells.get(c.action + "\u0000" + c.style);
    if (v) t += "; eval (" + v.protocol + ", " + v.split + "): " + data.eval.method + " recognized " + v.synth_hit +
      "/" + v.synth + " as " + c.style + " (read as " + v.predicted.join(", ") + ")";
    return t;
  }

  function drawGrid() {
    const grid = $("grid");
    const head = el("tr", {}, el("th", { text: "action \\ style" }));
    for (const s of data.styles) head.append(el("th", { text: s === data.corpus.neutral ? s + " *" : s }));
    const body = el("tbody");
    for (const a of data.actions) {
      const row = el("tr", {}, el("th", { text: a }));
      for (const s of data.styles) {
        const c = cellsByKey.get(a + "\u0000" + s);
        const v = evalCells.get(a + "\u0000" + s);
        const verdict = v ? (2 * v.synth_hit >= v.synth && v.synth > 0 ? "hit" : "miss") : null;
        const td = el("td", {
          class: "cell s-" + c.status + (verdict ? " eval-" + verdict : ""), title: cellTitle(c),
          text: cellText(c) + (verdict ? (verdict === "hit" ? " ✓" : " ✗") : ""),
          "data-action": a, "data-style": s, "data-status": c.status,
          onclick: () => selectCell(a, s),
        });
        if (verdict) td.dataset.eval = verdict;
        row.append(td);
      }
      body.append(row);
    }
    grid.append(el("thead", {}, head), body);
  }

  // ---- camera and drawing -------------------------------------------------------------
  const camera = { yaw: 0.6, pitch: 0.25, zoom: 1.0 };
  const clock = { time: 0, playing: true, speed: 1, last: null };
  let views = [];       // {clip, canvas, positions (Float32Array), label}
  let primary = null;   // the clip whose frames the scrub bar counts

  function frameOf(clip) {
    return Math.floor(clock.time * clip.fps + 1e-6) % Math.max(1, clip.frames);
  }

  function plantedAt(clip, f) {
    const out = new Set();
    for (const c of clip.contacts)
      for (const [a, b] of c.ranges) if (f >= a && f <= b) out.add(c.joint);
    return out;
  }

  function drawView(v) {
    const ctx = v.canvas.getContext("2d");
    const W = v.canvas.width, H = v.canvas.height;
    ctx.clearRect(0, 0, W, H);
    if (!v.positions) return;
    const clip = v.clip, J = clip.positions.joints, P = v.positions;
    const f = frameOf(clip), base = f * J * 3;
    const sk = data.skeletons[clip.skeleton];
    const h = clip.height;
    const ground = clip.positions.origin[1];
    // Target: the figure's centroid this frame (follow) or at the first frame.
    const tf = $("follow").checked ? base : 0;
    let tx = 0, ty = 0, tz = 0;
    for (let j = 0; j < J; ++j) { tx += P[tf + 3 * j]; ty += P[tf + 3 * j + 1]; tz += P[tf + 3 * j + 2]; }
    tx /= J; ty /= J; tz /= J;
    const dist = 2.3 * h * camera.zoom;
    const cp = Math.cos(camera.pitch), sp = Math.sin(camera.pitch);
    const eye = [tx + dist * cp * Math.sin(camera.yaw), ty + dist * sp, tz + dist * cp * Math.cos(camera.yaw)];
    const fw = norm([tx - eye[0], ty - eye[1], tz - eye[2]]);
    const rt = norm(cross(fw, [0, 1, 0]));
    const up = cross(rt, fw);
    const focal = 1.25 * H;
    const project = (x, y, z) => {
      const d = [x - eye[0], y - eye[1], z - eye[2]];
      const zc = dot(d, fw);
      if (zc <= 1e-6 * h) return null;
      return [W / 2 + focal * dot(d, rt) / zc, H / 2 - focal * dot(d, up) / zc];
    };
    // Ground grid: lines every half height around the target.
    ctx.strokeStyle = "#e1e4ea";
    ctx.lineWidth = 1;
    const cell = 0.5 * h, n = 6;
    const gx = Math.round(tx / cell) * cell, gz = Math.round(tz / cell) * cell;
    for (let i = -n; i <= n; ++i) {
      line(ctx, project(gx + i * cell, ground, gz - n * cell), project(gx + i * cell, ground, gz + n * cell));
      line(ctx, project(gx - n * cell, ground, gz + i * cell), project(gx + n * cell, ground, gz + i * cell));
    }
    // Bones, then joints; planted feet larger and orange.
    ctx.strokeStyle = clip.origin === "generated" ? "#1f8a57" : "#2c5fb0";
    ctx.lineWidth = 3;
    ctx.lineCap = "round";
    const pts = [];
    for (let j = 0; j < J; ++j) pts.push(project(P[base + 3 * j], P[base + 3 * j + 1], P[base + 3 * j + 2]));
    for (let j = 0; j < J; ++j) {
      const p = sk.bone_parents[j];
      if (p >= 0) line(ctx, pts[p], pts[j]);
    }
    const planted = plantedAt(clip, f);
    const shown = jointsDrawn(sk);
    for (let j = 0; j < J; ++j) {
      if (!pts[j] || !shown[j]) continue;
      const on = planted.has(j);
      ctx.fillStyle = on ? "#f08c00" : "#334";
      ctx.beginPath();
      ctx.arc(pts[j][0], pts[j][1], on ? 6 : 2.5, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.fillStyle = "#556";
    ctx.font = "12px system-ui, sans-serif";
    ctx.fillText("frame " + (f + 1) + " / " + clip.frames, 8, H - 8);
  }

  // Joints on a drawn bone; the root path above the moving root (Bandai's joint_Root
  // at the world origin) would be a lone dot on the floor.
  function jointsDrawn(sk) {
    if (!sk.drawn) {
      sk.drawn = sk.bone_parents.map(p => p >= 0);
      sk.bone_parents.forEach(p => { if (p >= 0) sk.drawn[p] = true; });
    }
    return sk.drawn;
  }

  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = a => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  function line(ctx, a, b) {
    if (!a || !b) return;
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }

  function drawAll() {
    for (const v of views) drawView(v);
    if (primary) {
      const f = frameOf(primary);
      $("scrub").value = String(f);
      $("frame-label").textContent = "frame " + (f + 1) + " / " + primary.frames + " · " +
        (clock.time % (primary.frames / primary.fps)).toFixed(2) + " s";
    }
  }

  function tick(now) {
    if (clock.last !== null && clock.playing) clock.time += clock.speed * (now - clock.last) / 1000;
    clock.last = now;
    drawAll();
    requestAnimationFrame(tick);
  }

  function setupControls() {
    $("play").addEventListener("click", () => {
      clock.playing = !clock.playing;
      $("play").textContent = clock.playing ? "Pause" : "Play";
    });
    $("scrub").addEventListener("input", e => {
      clock.playing = false;
      $("play").textContent = "Play";
      if (primary) clock.time = Number(e.target.value) / primary.fps;
      drawAll();
    });
    $("speed").addEventListener("change", e => { clock.speed = Number(e.target.value); });
    $("follow").addEventListener("change", drawAll);
    let drag = null;
    window.addEventListener("mousemove", e => {
      if (!drag) return;
      camera.yaw -= (e.clientX - drag[0]) * 0.01;
      camera.pitch = Math.max(-1.2, Math.min(1.4, camera.pitch + (e.clientY - drag[1]) * 0.01));
      drag = [e.clientX, e.clientY];
      drawAll();
    });
    window.addEventListener("mouseup", () => { drag = null; });
    $("views").addEventListener("mousedown", e => {
      if (e.target.tagName === "CANVAS") { drag = [e.clientX, e.clientY]; e.preventDefault(); }
    });
    $("views").addEventListener("wheel", e => {
      if (e.target.tagName !== "CANVAS") return;
      camera.zoom = Math.max(0.3, Math.min(5, camera.zoom * Math.exp(e.deltaY * 0.001)));
      e.preventDefault();
      drawAll();
    }, { passive: false });
  }

  // ---- cells, clips, provenance ---------------------------------------------------------
  function selectCell(action, style) {
    const c = cellsByKey.get(action + "\u0000" + style);
    document.querySelectorAll("td.cell.selected").forEach(td => td.classList.remove("selected"));
    const td = document.querySelector('td.cell[data-action="' + CSS.escape(action) + '"][data-style="' + CSS.escape(style) + '"]');
    if (td) td.classList.add("selected");
    $("cell-panel").hidden = false;
    $("cell-title").textContent = action + " × " + style + " — " + c.status;
    const list = $("clip-list");
    list.replaceChildren();
    $("provenance").replaceChildren();
    $("viewer").hidden = true;
    views = [];
    primary = null;
    if (c.status === "missing" || c.status === "unfillable") {
      $("cell-note").textContent = c.status === "unfillable"
        ? "No clip, and it cannot be filled: " + c.reason
        : "No clip yet; `stylefill enhance` can fill this cell.";
      return;
    }
    const ids = c.clips.map(String);
    $("cell-note").textContent = c.captured + " captured, " + c.generated + " generated clip(s)" +
      (ids.length < c.captured + c.generated ? "; " + ids.length + " embedded in this report" : "") + ".";
    for (const id of ids) {
      const clip = data.clips[id];
      list.append(el("button", { type: "button", "data-clip": id, text: clip.name + " (" + clip.origin + ")",
        onclick: () => showClip(id) }));
    }
    if (ids.length) showClip(ids[0]);
  }

  function comparisonsFor(clip) {
    const out = [[clip, clip.origin === "generated" ? "generated" : "captured"]];
    if (clip.input != null && data.clips[clip.input]) out.push([data.clips[clip.input], "neutral input"]);
    if (clip.example != null && data.clips[clip.example])
      out.push([data.clips[clip.example], "real " + clip.style + " example (largest share)"]);
    return out;
  }

  async function showClip(id) {
    const clip = data.clips[id];
    document.querySelectorAll("#clip-list button").forEach(b => b.classList.toggle("active", b.dataset.clip === id));
    $("viewer").hidden = false;
    const box = $("views");
    box.replaceChildren();
    primary = clip;
    clock.time = 0;
    clock.playing = true;
    $("play").textContent = "Pause";
    $("scrub").max = String(clip.frames - 1);
    views = comparisonsFor(clip).map(([c, role]) => {
      const canvas = el("canvas", { width: "380", height: "320", "data-clip": String(c.id) });
      box.append(el("figure", {}, canvas,
        el("figcaption", { text: role + ": " + c.name + " (" + c.action + ", " + c.style + ", " + c.frames + " frames at " + fmt(c.fps) + " fps)" })));
      return { clip: c, canvas, positions: null };
    });
    showProvenance(clip);
    const mine = views;
    await Promise.all(mine.map(async v => { v.positions = await positionsOf(String(v.clip.id)); }));
    if (mine === views) {
      box.dataset.ready = "1";
      drawAll();
    }
  }

  function kv(rows) {
    const t = el("table");
    for (const [k, v] of rows) t.append(el("tr", {}, el("th", { text: k }), el("td", { text: v })));
    return t;
  }

  function showProvenance(clip) {
    const box = $("provenance");
    box.replaceChildren(el("h3", { text: "Provenance of " + clip.name }));
    const basics = [["origin", clip.origin], ["content hash", clip.hash],
      ["frames", clip.source_frames + " (shown: " + clip.frames + ", every " + clip.step_frames + ")"]];
    const p = clip.provenance;
    if (!p) {
      box.append(kv(basics));
      if (clip.origin === "generated") box.append(el("p", { class: "error", text: "this generated clip has no provenance record" }));
      return;
    }
    const by = p.wasGeneratedBy || {}, tool = by.tool || {}, q = p.quality || {}, from = p.wasDerivedFrom || {};
    box.append(kv(basics.concat([
      ["tool", (tool.name || "") + " " + (tool.version || "") + " (" + (tool.git_commit || "") + ")"],
      ["method", by.method || ""],
      ["stylized from", (from.name || "") + " · " + (from.content_hash || "")],
      ["foot skate (heights/s)", "input " + fmt(q.foot_skate_input) + " → raw " + fmt(q.foot_skate_raw) +
        " → cleaned " + fmt(q.foot_skate_cleaned) +
        (q.max_foot_lift > 0 ? " · feet lifted up to " + fmt(q.max_foot_lift) + " heights" : "")],
      ["contact frames", String(q.contact_frames ?? "")],
      ["created", (p.volatile || {}).created_at || ""],
    ])));
    const used = el("table", {}, el("tr", {}, ...["role", "clip", "action", "style", "share", "content hash"].map(h => el("th", { text: h }))));
    for (const u of p.used || [])
      used.append(el("tr", {}, el("td", { text: u.role }), el("td", { text: u.name }), el("td", { text: u.action }),
        el("td", { text: u.style }), el("td", { class: "num", text: pct(u.share) }), el("td", { text: String(u.content_hash || "").slice(0, 16) + "…" })));
    const pairs = ((p.wasGeneratedBy || {}).style_database || {}).pairs;
    const listed = (p.used || []).length, count = (p.uses || {}).count || listed;
    const clips = listed < count ? "the " + listed + " largest shares of " + count + " clips" : listed + " clips";
    box.append(el("h4", { text: "Clips the style was learned from (" + clips + ", " + pairs + " pairs)" }), used);
    box.append(el("details", {}, el("summary", { text: "parameters and the full document" }),
      el("pre", { text: JSON.stringify(p, null, 2) })));
  }

  // ---- evaluation -------------------------------------------------------------------------
  function drawEval() {
    const ev = data.eval;
    if (!ev) return;
    $("evaluation").hidden = false;
    const body = $("eval-body");
    body.append(el("p", { text: "Held-out evaluation by " + ((ev.tool || {}).version || "") +
      " (" + ((ev.tool || {}).git_commit || "") + "), " + fmt(ev.seconds) + " s. Recognition: share of synthesized clips that the headline judge (ridge, trained without the hidden clips) labels with the target style. Choose settings on dev; read test. " +
      (evalProtocol ? "Grid marks (✓ hit, ✗ miss): " + ev.method + ", " + evalProtocol + " protocol." : "") }));
    const cols = [["protocol", r => r.protocol || ""], ["split", r => r.split || ""], ["method", r => r.method],
      ["k", r => r.restricted_k], ["cells", r => r.cells],
      ["recognition", r => pct(r.recognition)], ["real (ceiling)", r => pct(r.recognition_real)],
      ["identity", r => pct(r.recognition_identity)], ["distance ratio", r => fmt(r.distance_ratio_median)],
      ["jerk out / real", r => fmt(r.jerk_output) + " / " + fmt(r.jerk_real)],
      ["skate out / own contacts / real", r => fmt(r.skate_output) + " / " + fmt(r.skate_own) + " / " + fmt(r.skate_real)], ["NPSS", r => fmt(r.npss)]];
    const t = el("table", { id: "eval-summary" }, el("tr", {}, ...cols.map(([h]) => el("th", { text: h }))));
    for (const r of ev.summary) t.append(el("tr", {}, ...cols.map(([, f]) => el("td", { text: String(f(r) ?? "") }))));
    body.append(t);
    if (ev.recognition_svg) body.append(el("img", { src: ev.recognition_svg, alt: "recognition per style" }));
    const t1 = ev.table1 || {};
    if (Array.isArray(t1.rows) && Array.isArray(t1.columns)) {
      const tt = el("table", {}, el("tr", {}, el("th", { text: "action" }), ...t1.columns.map(c => el("th", { text: c }))));
      for (const row of t1.rows)
        tt.append(el("tr", {}, el("th", { text: row.action }),
          ...row.cells.map(c => el("td", { text: c.top + " " + pct(c.share) }))));
      body.append(el("h3", { text: "Table 1: action classification by skeletal power (Eq. 6)" }), tt);
    }
  }

  // ---- start ----------------------------------------------------------------------------------
  $("corpus-name").textContent = "— " + data.corpus.name;
  $("summary").textContent = data.corpus.clips + " clips (" + data.corpus.captured + " captured, " +
    data.corpus.generated + " generated; " + data.corpus.shown + " embedded), " + data.actions.length +
    " actions × " + data.styles.length + " styles, neutral style '" + data.corpus.neutral + "'.";
  $("footer").textContent = "Written by " + data.tool.name + " " + data.tool.version + " (" + data.tool.git_commit +
    "). Positions are quantized for display to the skeleton height / 2000.";
  drawGrid();
  setupControls();
  drawEval();
  requestAnimationFrame(tick);
  window.stylefillReport = { data, selectCell, showClip, decodePositions, ready: true };
})();
