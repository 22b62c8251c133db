// pendolo lab: the page. Plain JavaScript, no libraries; the messages are in docs/lab.md.
//
// The server sends a "hello" (what to draw and offer), then a "state" every frame with the
// samples since the last one; the page keeps the last ten seconds of them for the strip
// charts, draws the rig to scale from the newest, and sends the buttons' commands.
"use strict";

(() => {
  const HISTORY_S = 10;                 // the strip charts' window [s] of simulated time
  const $ = (id) => document.getElementById(id);
  const byTest = (name) => document.querySelector(`[data-testid="${name}"]`);

  const lab = {
    ws: null,
    connected: false,
    role: null,
    hello: null,
    geometry: null,
    run: null,
    cascade: false,
    gains: null,
    paused: false,
    spec: null,                // the controller in use
    hanging: false,            // whether RESET leaves the rod hanging (a swing-up)
    state: null,               // the newest "state" message
    t: [], x: [], phi: [], duty: [], sp: [],
    events: [],                // the server's events, oldest first: {t, kind, detail}
    dirty: true,
    lastTap: -Infinity,
    lastTapSign: 1,
    errorTimer: null,
  };
  window.lab = lab;             // for people poking at it from the console

  // ---------------------------------------------------------------- the connection

  function connect() {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    lab.ws = ws;
    ws.onopen = () => setConnected(true);
    ws.onmessage = (event) => {
      let doc;
      try { doc = JSON.parse(event.data); } catch (err) { showError(`bad message from the server: ${err}`); return; }
      const handler = HANDLERS[doc.type];
      if (handler) handler(doc);
    };
    ws.onclose = () => {
      setConnected(false);
      setTimeout(connect, 1000);
    };
  }

  function send(doc) {
    if (!lab.ws || lab.ws.readyState !== WebSocket.OPEN) {
      showError("not connected to the lab's server: is `pendolo lab` still running?");
      return;
    }
    lab.ws.send(JSON.stringify(doc));
  }
  lab.send = send;

  function setConnected(up) {
    lab.connected = up;
    const el = byTest("connection");
    el.textContent = up ? "connected" : "disconnected: retrying…";
    el.className = "connection " + (up ? "up" : "down");
    if (!up) setRole(null);
  }

  // ---------------------------------------------------------------- messages in

  const HANDLERS = {
    hello(doc) {
      lab.hello = doc;
      lab.geometry = doc.geometry;
      buildControllers(doc.controllers);
      buildGains(doc.gain_keys, doc.gain_ranges);
      setRole(doc.role, doc.clients);
      HANDLERS.controller(doc.controller);
      clearSeries();
      lab.run = doc.state.run;                 // the history belongs to this run
      addSamples(doc.history);
      HANDLERS.state(doc.state);
      $("tap-strength").max = String(Math.min(3, doc.impulse_max));
    },
    state(doc) {
      if (doc.run !== lab.run) { lab.run = doc.run; clearSeries(); }
      addSamples(doc.samples);
      lab.state = doc;
      for (const ev of doc.events) logEvent(ev);
      showState(doc);
      lab.dirty = true;
    },
    controller(doc) {
      lab.cascade = doc.cascade;
      lab.spec = doc.spec;
      lab.hanging = doc.hanging;
      const select = $("controller");
      select.value = doc.spec;
      select.disabled = lab.role !== "driver";
      const label = select.selectedOptions.length ? select.selectedOptions[0].textContent : doc.spec;
      byTest("controller-note").textContent = doc.hanging
        ? `${label}: RESET leaves the rod hanging at rest; START swings it up.`
        : `${label}: RESET leaves the rod held upright at rest, the cart centred.`;
      showGains(doc.gains);
    },
    gains(doc) { showGains(doc.gains); },
    role(doc) { setRole(doc.role, doc.clients); },
    error(doc) {
      showError(doc.message);
      if (doc.about === "gains") showGains(lab.gains);           // back to the gains in use
      if (doc.about === "controller" && lab.hello) $("controller").value = lab.spec;
    },
  };

  // ---------------------------------------------------------------- the series

  function clearSeries() {
    lab.t = []; lab.x = []; lab.phi = []; lab.duty = []; lab.sp = [];
    lab.dirty = true;
  }

  function addSamples(samples) {
    for (const [t, x, phi, duty, sp] of samples) {
      lab.t.push(t); lab.x.push(x); lab.phi.push(phi); lab.duty.push(duty); lab.sp.push(sp);
    }
    const keep = lab.t.length ? lab.t[lab.t.length - 1] - HISTORY_S : 0;
    let cut = 0;
    while (cut < lab.t.length && lab.t[cut] < keep) cut++;
    if (cut > 512 || (cut > 0 && cut === lab.t.length)) {
      for (const key of ["t", "x", "phi", "duty", "sp"]) lab[key] = lab[key].slice(cut);
    }
  }

  // ---------------------------------------------------------------- what is shown

  const degrees = (rad) => rad * 180 / Math.PI;

  function showState(doc) {
    byTest("sim-t").textContent = doc.t.toFixed(3);
    byTest("phi-deg").textContent = degrees(doc.phi).toFixed(2);
    byTest("x-cm").textContent = (100 * doc.x).toFixed(2);
    byTest("duty").textContent = doc.duty.toFixed(3);
    byTest("held").textContent = !doc.held ? "free" : lab.hanging ? "hanging at rest"
      : "held by hand";
    const mode = byTest("mode");
    mode.textContent = doc.mode;
    const known = ["IDLE", "CALIBRATE", "RUN", "FAULT"];
    mode.className = "mode " + (known.includes(doc.mode) ? doc.mode : "LAW");
    byTest("detail").textContent = doc.detail || "";
    const rate = doc.paused ? "paused" : doc.rate === null ? "—"
      : `${doc.rate.toFixed(2)} s/s${doc.rate < 0.9 * doc.speed ? " (behind)" : ""}`;
    byTest("rate").textContent = rate;
    lab.paused = doc.paused;
    $("pause").textContent = doc.paused ? "Resume" : "Pause";
    const speed = $("speed");
    if (Number(speed.value) !== doc.speed) {
      const match = [...speed.options].find((o) => Number(o.value) === doc.speed);
      if (match) speed.value = match.value;
    }
  }

  function setRole(role, clients) {
    lab.role = role;
    const el = byTest("role");
    const others = clients > 1 ? ` (${clients} tabs open)` : "";
    el.textContent = role === "driver" ? `driving${others}`
      : role === "watcher" ? `watching: another tab drives the lab${others}` : "";
    el.className = "role " + (role || "");
    const drive = role === "driver";
    for (const name of ["start", "reset", "tap", "tap-strength", "tap-direction", "controller",
                        "pause", "speed"]) {
      byTest(name).disabled = !drive;
    }
    showGains(lab.gains);
  }

  function showError(message) {
    const el = byTest("error");
    el.textContent = message;
    clearTimeout(lab.errorTimer);
    lab.errorTimer = setTimeout(() => { el.textContent = ""; }, 10000);
    logLine(message, "error");
  }

  function logEvent(ev) {
    lab.events.push(ev);
    if (lab.events.length > 500) lab.events.splice(0, 100);
    logLine(`t = ${ev.t.toFixed(3)} s  ${ev.kind}${ev.detail ? ": " + ev.detail : ""}`);
    if (ev.kind === "tap") {
      lab.lastTap = performance.now();
      lab.lastTapSign = ev.detail.startsWith("-") ? -1 : 1;
    }
  }

  function logLine(text, kind) {
    const list = $("log");
    const item = document.createElement("li");
    item.textContent = text;
    if (kind) item.className = kind;
    list.prepend(item);
    while (list.children.length > 60) list.lastChild.remove();
  }

  // ---------------------------------------------------------------- controls

  function buildControllers(controllers) {
    const select = $("controller");
    select.replaceChildren(...controllers.map(({ spec, label }) => {
      const option = document.createElement("option");
      option.value = spec;
      option.textContent = label;
      return option;
    }));
  }

  const GAIN_LABELS = {
    kp_phi: "Kp φ", ki_phi: "Ki φ", kd_phi: "Kd φ", kp_x: "Kp x", ki_x: "Ki x", kd_x: "Kd x",
  };

  function buildGains(keys, ranges) {
    const rows = $("gain-rows");
    rows.replaceChildren();
    for (const key of keys) {
      const { span, unit } = ranges[key];
      const row = document.createElement("div");
      row.className = "gain";
      const label = document.createElement("label");
      label.htmlFor = `gain-${key}`;
      label.textContent = GAIN_LABELS[key] || key;
      const slider = document.createElement("input");
      Object.assign(slider, { type: "range", id: `gain-${key}`, min: -span, max: span,
                              step: span / 1000 });
      slider.dataset.testid = `gain-${key}`;
      slider.setAttribute("aria-label", `${key} [${unit}]`);
      const text = document.createElement("input");
      Object.assign(text, { type: "text", inputMode: "decimal", spellcheck: false });
      text.dataset.testid = `gain-${key}-value`;
      text.setAttribute("aria-label", `${key} [${unit}], typed`);
      const unitEl = document.createElement("span");
      unitEl.className = "unit";
      unitEl.textContent = `[${unit}]`;
      slider.addEventListener("input", () => {
        text.value = formatGain(Number(slider.value));
        queueGain(key, Number(slider.value));
      });
      text.addEventListener("change", () => {
        const typed = text.value.trim();
        const number = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(typed) ? Number(typed) : typed;
        send({ type: "gains", gains: { [key]: number } });
      });
      text.addEventListener("keydown", (event) => { if (event.key === "Enter") text.blur(); });
      row.append(label, slider, text, unitEl);
      rows.append(row);
    }
  }

  let pendingGains = null;
  function queueGain(key, value) {            // at most one gains message per frame
    if (pendingGains === null) {
      pendingGains = {};
      requestAnimationFrame(() => {
        send({ type: "gains", gains: pendingGains });
        pendingGains = null;
      });
    }
    pendingGains[key] = value;
  }

  const formatGain = (g) => (g === 0 ? "0" : Math.abs(g) >= 0.01 ? String(+g.toPrecision(4))
    : g.toExponential(3));

  function showGains(gains) {
    lab.gains = gains;
    const on = gains !== null && gains !== undefined;
    const panel = byTest("gains");
    panel.classList.toggle("off", !on);
    byTest("gains-note").textContent = on
      ? "The two PIDs' gains as the server uses them; type a value and press Enter, or drag."
      : "This controller is not the cascade: it has no PID gains to change.";
    for (const row of $("gain-rows").children) {
      const slider = row.querySelector("input[type=range]");
      const text = row.querySelector("input[type=text]");
      const key = slider.id.slice(5);
      slider.disabled = text.disabled = !on || lab.role !== "driver";
      if (!on) { text.value = ""; continue; }
      if (document.activeElement !== slider) slider.value = gains[key];
      if (document.activeElement !== text) text.value = formatGain(gains[key]);
    }
  }

  function wire() {
    byTest("start").addEventListener("click", () => send({ type: "start" }));
    byTest("reset").addEventListener("click", () => send({ type: "reset" }));
    byTest("tap").addEventListener("click", () => {
      const strength = Number($("tap-strength").value);
      send({ type: "tap", impulse: strength * Number($("tap-direction").value) });
    });
    $("tap-strength").addEventListener("input", () => {
      byTest("tap-strength-value").textContent = Number($("tap-strength").value).toFixed(1);
    });
    $("controller").addEventListener("change", () => {
      send({ type: "controller", spec: $("controller").value });
    });
    $("pause").addEventListener("click", () => send({ type: "pause", paused: !lab.paused }));
    $("speed").addEventListener("change", () => send({ type: "speed", speed: Number($("speed").value) }));
  }

  // ---------------------------------------------------------------- drawing

  function fit(canvas) {                   // the canvas' pixels to its CSS size
    const ratio = window.devicePixelRatio || 1;
    const w = Math.round(canvas.clientWidth * ratio), h = Math.round(canvas.clientHeight * ratio);
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    return [ctx, canvas.clientWidth, canvas.clientHeight];
  }

  // The rig to scale, in metres, as pendolo.viz.animation draws it: the rail over the cart's
  // travel, the end stops where the cart's side meets them, the limit switches, the cart's box
  // centred on x with the pivot at its centre, the rod of length 2L at phi from upright
  // (positive: top to the left), the cascade's angle setpoint as a ghost rod.
  function drawRig() {
    const g = lab.geometry;
    const [ctx, W, H] = fit($("rig"));
    ctx.clearRect(0, 0, W, H);
    if (!g || !lab.state) return;
    const w = g.cart_width, h = g.cart_height, edge = g.x_stop + w / 2;
    const reach = g.rod_length + 0.04;
    const spanX = 2 * (edge + reach), spanY = 2 * reach;
    const scale = Math.min(W / spanX, (H - 22) / spanY);
    const cx = W / 2, cy = (H - 22) / 2;
    const X = (x) => cx + x * scale, Y = (y) => cy - y * scale;

    ctx.strokeStyle = "#eef0f4"; ctx.lineWidth = 1;          // a 10 cm grid
    for (let k = -10; k <= 10; k++) {
      const v = k * 0.1;
      if (Math.abs(v) <= spanX / 2) { ctx.beginPath(); ctx.moveTo(X(v), 0); ctx.lineTo(X(v), H - 22); ctx.stroke(); }
      if (Math.abs(v) <= spanY / 2) { ctx.beginPath(); ctx.moveTo(0, Y(v)); ctx.lineTo(W, Y(v)); ctx.stroke(); }
    }
    const yRail = -h / 2;
    line(ctx, X(-edge), Y(yRail), X(edge), Y(yRail), "#737373", 4);           // the rail
    for (const s of [-1, 1]) {
      line(ctx, X(s * edge), Y(yRail - 0.02), X(s * edge), Y(yRail + h + 0.01), "#000", 3);
    }
    const yDim = yRail - 0.05;                                   // the travel
    arrow(ctx, X(-g.x_stop), Y(yDim), X(g.x_stop), Y(yDim));
    ctx.fillStyle = "#4d4d4d"; ctx.font = "12px system-ui, sans-serif"; ctx.textAlign = "center";
    ctx.fillText(`cart travel ${g.rail_length} m`, X(0), Y(yDim) + 16);

    const s = lab.state;
    const n = lab.sp.length;
    const sp = n ? lab.sp[n - 1] : null;
    const tip = (phi) => [X(s.x - g.rod_length * Math.sin(phi)), Y(g.rod_length * Math.cos(phi))];
    ctx.fillStyle = "#d9d9d9"; ctx.strokeStyle = "#333"; ctx.lineWidth = 1.2;   // the cart
    ctx.fillRect(X(s.x - w / 2), Y(h / 2), w * scale, h * scale);
    ctx.strokeRect(X(s.x - w / 2), Y(h / 2), w * scale, h * scale);
    for (const side of [-1, 1]) {                                // the limit switches
      const pressed = Math.abs(s.x) >= g.switch_x && side * s.x > 0;
      ctx.fillStyle = pressed ? "#ff1744" : "#d62728";
      const sw = pressed ? 9 : 6;
      ctx.fillRect(X(side * (g.switch_x + w / 2)) - sw / 2 - side * 3, Y(yRail + 0.012) - sw / 2,
                   sw, sw);
    }
    if (sp !== null && lab.cascade && s.mode === "RUN") {
      ctx.globalAlpha = 0.35;
      line(ctx, X(s.x), Y(0), ...tip(sp), getCss("--setpoint"), 7);
      ctx.globalAlpha = 1;
    }
    line(ctx, X(s.x), Y(0), ...tip(s.phi), getCss("--rod"), 5);                 // the rod
    ctx.fillStyle = "#000"; ctx.beginPath(); ctx.arc(X(s.x), Y(0), 3.5, 0, 2 * Math.PI); ctx.fill();

    if (s.held && !lab.hanging) {                                // the operator's hand
      const [hx, hy] = tip(s.phi).map((v, i) => (i ? (v + Y(0)) / 2 : (v + X(s.x)) / 2));
      ctx.fillStyle = "rgba(230, 170, 120, 0.75)"; ctx.strokeStyle = "#a0643c";
      ctx.beginPath(); ctx.ellipse(hx, hy, 11, 15, 0, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      ctx.fillStyle = "#7a4a2a"; ctx.textAlign = "left";
      ctx.fillText("held by hand", hx + 16, hy + 4);
    }
    const since = performance.now() - lab.lastTap;               // a tap's arrow, briefly
    if (since < 600) {
      const side = lab.lastTapSign > 0 ? s.x - w / 2 : s.x + w / 2;
      const x1 = X(side) - 4 * lab.lastTapSign, x0 = x1 - 40 * lab.lastTapSign;
      ctx.globalAlpha = 1 - since / 600;
      ctx.strokeStyle = getCss("--setpoint");
      arrow(ctx, x0, Y(0), x1, Y(0), 3);
      ctx.globalAlpha = 1;
    }
    ctx.fillStyle = "#222"; ctx.textAlign = "left"; ctx.font = "13px ui-monospace, monospace";
    ctx.fillText(`t = ${s.t.toFixed(2)} s   ${s.mode}`, 8, 18);
    legend(ctx, W, H);
  }

  function legend(ctx, W, H) {
    const items = [["rail", "#737373"], ["end stop", "#000"], ["limit switch", "#d62728"],
                   ["cart", "#999"], [`rod, 2L = ${lab.geometry.rod_length} m`, getCss("--rod")],
                   ["setpoint (cascade)", getCss("--setpoint")]];
    ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "left";
    let x = 8;
    const y = H - 8;
    for (const [text, color] of items) {
      ctx.fillStyle = color; ctx.fillRect(x, y - 8, 14, 6);
      ctx.fillStyle = "#444"; ctx.fillText(text, x + 18, y - 2);
      x += 26 + ctx.measureText(text).width;
    }
  }

  function line(ctx, x0, y0, x1, y1, color, width) {
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.lineCap = "round";
    ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
  }

  // A line with a head at (x1, y1), and one at (x0, y0) too unless it is a tap's (width > 1).
  function arrow(ctx, x0, y0, x1, y1, width = 1) {
    if (width === 1) ctx.strokeStyle = "#4d4d4d";
    ctx.lineWidth = width;
    ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
    const heads = width > 1 ? [[x1, x0]] : [[x0, x1], [x1, x0]];
    for (const [xa, xb] of heads) {
      const d = Math.sign(xb - xa) * 8;
      ctx.beginPath(); ctx.moveTo(xa + d, y0 - 5); ctx.lineTo(xa, y0); ctx.lineTo(xa + d, y0 + 5);
      ctx.stroke();
    }
  }

  const cssCache = {};
  function getCss(name) {
    if (!(name in cssCache)) cssCache[name] = getComputedStyle(document.documentElement).getPropertyValue(name).trim();
    return cssCache[name];
  }

  // A strip chart of the last HISTORY_S seconds: title, axes with units, the series.
  function drawChart(canvas, spec) {
    const [ctx, W, H] = fit(canvas);
    ctx.clearRect(0, 0, W, H);
    const L = 52, R = 10, T = 20, B = 28;
    const t = lab.t, n = t.length;
    const tEnd = n ? Math.max(t[n - 1], HISTORY_S) : HISTORY_S, tStart = tEnd - HISTORY_S;
    let first = 0;
    while (first < n && t[first] < tStart) first++;
    const [lo, hi] = spec.range(first);
    const X = (v) => L + (v - tStart) / HISTORY_S * (W - L - R);
    const Y = (v) => T + (hi - v) / (hi - lo) * (H - T - B);

    ctx.font = "11px system-ui, sans-serif"; ctx.fillStyle = "#222"; ctx.textAlign = "left";
    ctx.fillText(spec.title, L, 13);
    ctx.strokeStyle = "#e6e8ee"; ctx.lineWidth = 1; ctx.fillStyle = "#555";
    ctx.textAlign = "right";
    for (const v of ticks(lo, hi, 4)) {
      ctx.beginPath(); ctx.moveTo(L, Y(v)); ctx.lineTo(W - R, Y(v)); ctx.stroke();
      ctx.fillText(String(+v.toPrecision(3)), L - 5, Y(v) + 4);
    }
    ctx.textAlign = "center";
    for (let s = Math.ceil(tStart); s <= tEnd + 1e-9; s++) {
      ctx.beginPath(); ctx.moveTo(X(s), T); ctx.lineTo(X(s), H - B); ctx.stroke();
      ctx.fillText(String(s), X(s), H - B + 13);
    }
    ctx.fillText("time t [s]", (L + W - R) / 2, H - 1);
    ctx.save(); ctx.translate(11, (T + H - B) / 2); ctx.rotate(-Math.PI / 2);
    ctx.fillText(spec.unit, 0, 0); ctx.restore();
    ctx.strokeStyle = "#999"; ctx.strokeRect(L, T, W - L - R, H - T - B);
    for (const [v, dash] of spec.marks || []) {
      ctx.setLineDash(dash); ctx.strokeStyle = "#000"; ctx.lineWidth = 0.8;
      ctx.beginPath(); ctx.moveTo(L, Y(v)); ctx.lineTo(W - R, Y(v)); ctx.stroke();
      ctx.setLineDash([]);
    }
    ctx.save(); ctx.beginPath(); ctx.rect(L, T, W - L - R, H - T - B); ctx.clip();
    for (const series of spec.series) {
      ctx.strokeStyle = series.color; ctx.lineWidth = series.width || 1.4;
      ctx.globalAlpha = series.alpha || 1;
      ctx.beginPath();
      let pen = false;
      for (let i = first; i < n; i++) {
        const v = series.value(i);
        if (v === null) { pen = false; continue; }
        if (pen && series.wraps && Math.abs(v - series.value(i - 1)) > 180) pen = false;
        if (pen) ctx.lineTo(X(t[i]), Y(v)); else { ctx.moveTo(X(t[i]), Y(v)); pen = true; }
      }
      ctx.stroke();
      ctx.globalAlpha = 1;
    }
    ctx.restore();
  }

  function ticks(lo, hi, count) {
    const raw = (hi - lo) / count;
    const step = [1, 2, 2.5, 5, 10].map((m) => m * 10 ** Math.floor(Math.log10(raw)))
      .find((s) => s >= raw);
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12; v += step) out.push(Math.abs(v) < 1e-12 ? 0 : v);
    return out;
  }

  function peak(values, first, floor, cap) {
    let m = floor;
    for (let i = first; i < values.length; i++) m = Math.max(m, Math.abs(values[i]) * 1.15);
    return Math.min(m, cap);
  }

  const CHARTS = [
    ["chart-phi", {
      title: "rod angle φ from upright (the cascade's setpoint in orange)", unit: "φ [deg]",
      range(first) { const p = peak(lab.phi.map(degrees), first, 2, 195); return [-p, p]; },
      series: [
        { color: "#ff7f0e", alpha: 0.7, value: (i) => (lab.sp[i] === null ? null : degrees(lab.sp[i])) },
        { color: "#1f77b4", wraps: true, value: (i) => degrees(lab.phi[i]) },
      ],
    }],
    ["chart-x", {
      title: "cart position x (end stops dashed)", unit: "x [cm]",
      range() { const p = 115 * lab.geometry.x_stop; return [-p, p]; },
      marks: [[0, [2, 3]]],
      series: [{ color: "#2ca02c", value: (i) => 100 * lab.x[i] }],
    }],
    ["chart-duty", {
      title: "duty commanded to the H-bridge (limits ±1)", unit: "duty [-]",
      range() { return [-1.1, 1.1]; },
      marks: [[1, [4, 3]], [-1, [4, 3]]],
      series: [{ color: "#9467bd", width: 1.1, value: (i) => lab.duty[i] }],
    }],
  ];

  function frame() {
    if (lab.dirty && lab.geometry) {
      drawRig();
      for (const [id, spec] of CHARTS) {
        if (id === "chart-x") spec.marks = [[100 * lab.geometry.x_stop, [5, 4]],
                                            [-100 * lab.geometry.x_stop, [5, 4]], [0, [2, 3]]];
        drawChart($(id), spec);
      }
      lab.dirty = performance.now() - lab.lastTap < 600;
    }
    requestAnimationFrame(frame);
  }

  window.addEventListener("resize", () => { lab.dirty = true; });
  document.addEventListener("DOMContentLoaded", () => {
    wire();
    setRole(null);
    connect();
    requestAnimationFrame(frame);
  });
})();
