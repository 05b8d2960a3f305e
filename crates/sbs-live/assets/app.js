// sbs live page: plain JS, no libraries. Talks to /ws (docs/live.md).
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const SVG = "http://www.w3.org/2000/svg";
  const token = new URLSearchParams(location.search).get("token");
  const q = token ? "?token=" + encodeURIComponent(token) : "";
  $("record").href = "record.toml" + q;
  $("trace").href = "trace.csv" + q;

  let ws = null, geometry = { full: 10, hold: 4.5 }, last = null, paused = false;
  let faults = [], drawnFor = null;
  const trail = [], hist = [];
  const HIST_S = 10;

  function message(text) {
    const m = $("messages");
    m.textContent = (new Date().toLocaleTimeString()) + "  " + text + "\n" + m.textContent.slice(0, 600);
  }
  function send(obj) {
    if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj));
  }

  function connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    ws = new WebSocket(proto + "//" + location.host + "/ws" + q);
    ws.onmessage = (ev) => {
      let f;
      try { f = JSON.parse(ev.data); } catch (e) { return; }
      if (f.type === "hello") hello(f);
      else if (f.type === "state") state(f);
      else if (f.type === "error") message(f.error);
    };
    ws.onclose = () => { $("status").textContent = "disconnected: reload to reconnect"; };
  }

  function hello(f) {
    geometry = f.lever_geometry_mm;
    const sel = $("control");
    sel.textContent = "";
    for (const c of f.controls) {
      const o = document.createElement("option");
      o.value = o.textContent = c;
      if (c === f.control) o.selected = true;
      sel.appendChild(o);
    }
    const lever = $("lever");
    lever.min = -geometry.full; lever.max = geometry.full;
    const dl = $("detents");
    dl.textContent = "";
    for (const v of [-geometry.full, -geometry.hold, 0, geometry.hold, geometry.full]) {
      const o = document.createElement("option");
      o.value = v;
      dl.appendChild(o);
    }
    faults = f.faults;
    const fe = $("fault-element");
    fe.textContent = "";
    faults.forEach((x, i) => {
      const o = document.createElement("option");
      o.value = i; o.textContent = x.circuit + " · " + x.element;
      fe.appendChild(o);
    });
    faultKinds();
    buildSchematics(f.schematics || []);
    drawnFor = f.control;
    trail.length = 0; hist.length = 0;
  }

  function faultKinds() {
    const x = faults[+$("fault-element").value];
    const fk = $("fault-kind");
    fk.textContent = "";
    if (!x) return;
    for (const k of x.kinds) {
      const o = document.createElement("option");
      o.value = o.textContent = k;
      fk.appendChild(o);
    }
  }

  function fmt(x, d) { return x === null || x === undefined ? "–" : x.toFixed(d); }

  function state(f) {
    last = f;
    if (drawnFor !== null && f.control !== drawnFor) {
      // another client changed the control: fetch the new session's drawings
      drawnFor = f.control;
      fetch("schematics.json" + q).then((r) => r.json()).then(buildSchematics).catch(() => {});
    }
    const c = f.columns;
    paused = f.paused;
    $("pause").textContent = paused ? "run" : "pause";
    $("status").textContent = "t = " + f.t_s.toFixed(3) + " s · ×" + f.rate + (paused ? " · paused" : "") +
      (f.lagging ? " · lagging" : "") + (f.stopped ? " · STOPPED: " + f.stopped : "");
    $("wheel-angle").textContent = fmt(c.wheel_angle_deg, 1) + "°";
    $("wheel-left").textContent = fmt(c.wheel_left_deg, 1);
    $("wheel-right").textContent = fmt(c.wheel_right_deg, 1);
    $("speed").textContent = fmt(c.speed_kmh, 1);
    $("heading").textContent = fmt(c.heading_deg, 1);
    $("time").textContent = f.t_s.toFixed(3);
    $("lever-mm").textContent = fmt(c.lever_travel_mm, 2);
    if (!dragging) $("lever").value = -c.lever_travel_mm;
    const lt = trail[trail.length - 1];
    if (!lt || Math.hypot(lt[0] - c.x_m, lt[1] - c.y_m) > 0.05) {
      trail.push([c.x_m, c.y_m]);
      if (trail.length > 4000) trail.shift();
    }
    if (hist.length && f.t_s < hist[hist.length - 1].t) hist.length = 0;
    hist.push({ t: f.t_s, a: c.wheel_angle_deg, l: c.lever_travel_mm, sa: c.sa_a, sb: c.sb_a,
      asa: c.aux_sa_a, asb: c.aux_sb_a, p: c.pump_pressure_bar, pa: c.chamber_a_bar, pb: c.chamber_b_bar });
    while (hist.length && hist[0].t < f.t_s - HIST_S) hist.shift();
    drawWorld(c);
    updateSchematics(f.elements);
    drawEcu(f.ecu);
    drawHydraulics(c, f.hydraulics);
    drawCharts(f.t_s);
  }

  // ---- tractor, top view ----
  function drawWorld(c) {
    const cv = $("world"), g = cv.getContext("2d"), W = cv.width, H = cv.height, s = 18;
    g.clearRect(0, 0, W, H);
    const ox = W / 2, oy = H / 2;
    const X = (x) => ox + (x - c.x_m) * s, Y = (y) => oy - (y - c.y_m) * s;
    g.strokeStyle = "#e4e4dc"; g.lineWidth = 1;
    const step = 5;
    for (let gx = Math.floor((c.x_m - W / 2 / s) / step) * step; gx < c.x_m + W / 2 / s; gx += step) {
      g.beginPath(); g.moveTo(X(gx), 0); g.lineTo(X(gx), H); g.stroke();
    }
    for (let gy = Math.floor((c.y_m - H / 2 / s) / step) * step; gy < c.y_m + H / 2 / s; gy += step) {
      g.beginPath(); g.moveTo(0, Y(gy)); g.lineTo(W, Y(gy)); g.stroke();
    }
    g.strokeStyle = "#D55E00"; g.lineWidth = 2; g.beginPath();
    trail.forEach((p, i) => (i ? g.lineTo(X(p[0]), Y(p[1])) : g.moveTo(X(p[0]), Y(p[1]))));
    g.stroke();
    // body: rear axle at the reference point, heading along +x
    const wb = 2.0, track = 1.4;
    g.save();
    g.translate(ox, oy);
    g.rotate(-c.heading_deg * Math.PI / 180);
    g.fillStyle = "#E69F00";
    g.fillRect(-0.4 * s, -0.45 * s, (wb + 0.8) * s, 0.9 * s);
    g.fillStyle = "#333";
    for (const side of [-1, 1]) g.fillRect(-0.6 * s, side * track / 2 * s - 0.25 * s, 1.2 * s, 0.5 * s);
    for (const [side, ang] of [[1, c.wheel_left_deg], [-1, c.wheel_right_deg]]) {
      g.save();
      g.translate(wb * s, -side * track / 2 * s);
      g.rotate(-ang * Math.PI / 180);
      g.fillStyle = "#111";
      g.fillRect(-0.4 * s, -0.15 * s, 0.8 * s, 0.3 * s);
      g.restore();
    }
    g.restore();
    g.fillStyle = "#555"; g.font = "11px sans-serif";
    g.fillText("grid 5 m · trail in red", 6, H - 6);
  }

  // ---- palette: Okabe–Ito (colour-blind safe; sbs-plot's) ----
  const OI = { black: "#000000", orange: "#E69F00", sky: "#56B4E9", green: "#009E73", yellow: "#F0E442",
    blue: "#0072B2", red: "#D55E00", purple: "#CC79A7", grey: "#8c8c8c", off: "#ffffff" };

  function el(name, attrs, parent) {
    const e = document.createElementNS(SVG, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function text(parent, x, y, str, attrs) {
    const t = el("text", Object.assign({ x: x, y: y, "font-size": 10 }, attrs || {}), parent);
    t.textContent = str;
    return t;
  }

  // ---- control circuits: drawn from the netlists (hello.schematics) ----
  let schem = [];
  function buildSchematics(list) {
    const host = $("circuit-host");
    host.textContent = "";
    schem = [];
    for (const s of list) {
      const svg = el("svg", { viewBox: "0 0 " + s.width + " " + s.height, width: 460,
        height: Math.round(460 * s.height / s.width), id: "schematic-" + s.circuit, class: "schematic",
        role: "img", "aria-label": s.circuit + " circuit " + s.name }, host);
      text(svg, 4, 14, (s.circuit === "aux" ? "auxiliary · " : "main · ") + s.name +
        (s.layout === "grid" ? " (generic layout)" : ""), { "font-size": 12, "font-weight": "bold" });
      for (const b of s.buses) {
        el("line", { x1: b.x0, y1: b.y, x2: b.x1, y2: b.y, stroke: OI.black, "stroke-width": 2.5 }, svg);
        text(svg, b.x1 - 2, b.y - 4, b.node === "0" ? "0 V" : b.node, { "text-anchor": "end", fill: "#555" });
      }
      const ends = {};
      for (const p of s.parts) {
        el("polyline", { points: p.points.map((q) => q.join(",")).join(" "), fill: "none", stroke: "#333",
          "stroke-width": 1.4 }, svg);
        for (const q of [p.points[0], p.points[p.points.length - 1]]) {
          const k = q.join(",");
          ends[k] = (ends[k] || 0) + 1;
        }
      }
      for (const n of s.nodes) {
        if ((ends[n.x + "," + n.y] || 0) >= 3) el("circle", { cx: n.x, cy: n.y, r: 2.8, fill: OI.black }, svg);
      }
      for (const p of s.parts) {
        if (p.symbol === "wire") continue;
        const g = el("g", { transform: "translate(" + p.at[0] + "," + p.at[1] + ") rotate(" + p.angle_deg + ")",
          class: "part", "data-key": s.circuit + ":" + p.key, "data-element": p.element }, svg);
        const tip = el("title", {}, g);
        el("rect", { x: -13, y: -10, width: 26, height: 20, fill: "#fbfbf8", stroke: "none" }, g);
        const part = { circuit: s.circuit, p: p, g: g, tip: tip };
        drawSymbol(part);
        const vertical = Math.abs(Math.abs(p.angle_deg) - 90) < 1;
        const label = p.contact ? p.element + " " + p.contact : p.element;
        if (vertical) text(svg, p.at[0] + 13, p.at[1] + 4, label);
        else text(svg, p.at[0], p.at[1] - 12, label, { "text-anchor": "middle" });
        schem.push(part);
      }
    }
    $("circuit-legend").classList.toggle("hidden", !list.length);
  }
  function drawSymbol(part) {
    const g = part.g, sym = part.p.symbol;
    const line = (x1, y1, x2, y2, w) => el("line", { x1: x1, y1: y1, x2: x2, y2: y2, stroke: OI.black,
      "stroke-width": w || 1.4 }, g);
    if (sym === "contact-no" || sym === "contact-nc" || sym === "sensor") {
      line(-13, 0, -9, 0); line(9, 0, 13, 0);
      el("circle", { cx: -9, cy: 0, r: 1.6, fill: OI.black }, g);
      el("circle", { cx: 9, cy: 0, r: 1.6, fill: OI.black }, g);
      if (sym === "contact-nc") line(9, 0, 9, -7);
      if (sym === "sensor") {
        // light falling on the photo sensor's output contact
        line(-7, -16, -2, -10, 1); line(-2, -10, -4, -10, 1); line(-2, -10, -2, -12, 1);
        line(0, -16, 5, -10, 1); line(5, -10, 3, -10, 1); line(5, -10, 5, -12, 1);
      }
      part.blade = line(-9, 0, 8, -8, 2);
    } else if (sym === "coil") {
      part.body = el("rect", { x: -10, y: -7, width: 20, height: 14, fill: OI.off, stroke: OI.black }, g);
    } else if (sym === "solenoid") {
      part.body = el("rect", { x: -10, y: -7, width: 20, height: 14, fill: OI.off, stroke: OI.black }, g);
      line(-10, 7, 10, -7, 1);
    } else if (sym === "motor" || sym === "lamp") {
      part.body = el("circle", { cx: 0, cy: 0, r: 9, fill: OI.off, stroke: OI.black }, g);
      if (sym === "motor") text(g, 0, 4, "M", { "text-anchor": "middle", "font-size": 10, transform: "rotate(" + (-part.p.angle_deg) + ")" });
      else { line(-6, -6, 6, 6, 1); line(-6, 6, 6, -6, 1); }
    } else if (sym === "diode") {
      part.body = el("polygon", { points: "-6,-7 -6,7 6,0", fill: OI.off, stroke: OI.black }, g);
      line(6, -7, 6, 7, 1.8);
    } else if (sym === "fuse") {
      part.body = el("rect", { x: -10, y: -4, width: 20, height: 8, fill: OI.off, stroke: OI.black }, g);
      line(-10, 0, 10, 0, 1);
    } else if (sym === "supply" || sym === "supply-ac") {
      part.body = el("circle", { cx: 0, cy: 0, r: 9, fill: OI.off, stroke: OI.black }, g);
      text(g, 0, 4, sym === "supply" ? "=" : "~", { "text-anchor": "middle", "font-size": 12, transform: "rotate(" + (-part.p.angle_deg) + ")" });
    }
  }
  function updateSchematics(els) {
    const by = {};
    for (const e of els) by[e.circuit + ":" + e.name] = e;
    for (const part of schem) {
      const e = by[part.circuit + ":" + part.p.element];
      if (!e) continue;
      const sym = part.p.symbol;
      let lit = false, word = "";
      if (sym === "contact-no" || sym === "contact-nc" || sym === "sensor") {
        const k = e.contacts.find((c) => c.label === part.p.contact);
        const closed = sym === "sensor" ? e.on : !!(k && k.closed);
        part.blade.setAttribute("x2", closed ? 9 : 8);
        part.blade.setAttribute("y2", closed ? 0 : -8);
        part.blade.setAttribute("stroke", closed ? OI.green : OI.black);
        lit = closed; word = closed ? "closed" : "open";
      } else if (part.body) {
        let fill = OI.off;
        if (sym === "coil") { lit = e.on; fill = lit ? OI.yellow : OI.off; word = lit ? "picked up" : "dropped out"; }
        else if (sym === "solenoid" || sym === "motor" || sym === "lamp") { lit = e.on; fill = lit ? OI.orange : OI.off; word = lit ? "energised" : "off"; }
        else if (sym === "diode") { lit = e.on; fill = lit ? OI.sky : OI.off; word = lit ? "conducting" : "blocking"; }
        else if (sym === "fuse") { lit = !e.on; fill = lit ? OI.red : OI.off; word = lit ? "BLOWN" : "intact"; }
        else if (sym === "supply" || sym === "supply-ac") { lit = e.on; fill = lit ? OI.off : OI.red; word = lit ? "live" : "OFF"; }
        part.body.setAttribute("fill", fill);
      }
      part.g.setAttribute("data-lit", lit ? "1" : "0");
      part.tip.textContent = part.p.key + " (" + part.circuit + "): " + word + " · " + fmt(e.current_a, 3) + " A";
    }
  }

  // ---- the ECU's inputs and outputs (control = "ecu": no circuit to draw) ----
  function drawEcu(io) {
    const svg = $("ecu-io");
    svg.classList.toggle("hidden", !io);
    if (!io) return;
    svg.textContent = "";
    el("rect", { x: 190, y: 20, width: 120, height: 250, rx: 8, fill: "#f3f3f3", stroke: OI.black }, svg);
    text(svg, 250, 40, "ECU", { "text-anchor": "middle", "font-size": 14, "font-weight": "bold" });
    text(svg, 250, 58, io.mode, { "text-anchor": "middle", "font-size": 11, id: "ecu-mode" });
    text(svg, 250, 76, "diag " + (io.diag.length ? io.diag.join(" ") : "–"), { "text-anchor": "middle", "font-size": 10, fill: io.diag.length ? OI.red : "#555" });
    const g = io.guidance;
    text(svg, 250, 94, "guidance " + g.messages + " msg", { "text-anchor": "middle" });
    text(svg, 250, 106, "seq " + (g.last_seq === null ? "–" : g.last_seq) + " · " + fmt(g.last_target_deg, 1) + "°", { "text-anchor": "middle" });
    // inputs, left
    let y = 30;
    const lamp = (x, yy, on, colour, label, title) => {
      const c = el("circle", { cx: x, cy: yy - 4, r: 5, fill: on ? colour : OI.off, stroke: OI.black, class: "io", "data-on": on ? "1" : "0" }, svg);
      el("title", {}, c).textContent = title || label;
      text(svg, x + 9, yy, label);
      el("line", { x1: x + 100, y1: yy - 4, x2: 190, y2: yy - 4, stroke: "#bbb" }, svg);
    };
    text(svg, 6, 16, "inputs", { "font-weight": "bold" });
    for (const [name, sw] of [["b1", io.inputs.b1], ["b2", io.inputs.b2], ["aux b1", io.inputs.aux_b1], ["aux b2", io.inputs.aux_b2]]) {
      sw.forEach((t, k) => { lamp(10, y, t.closed, OI.green, name + " " + t.kind + " " + (t.closed ? "closed" : "open")); y += 14; });
    }
    for (const p of io.inputs.photo) { lamp(10, y, p.closed, OI.green, p.name + (p.closed ? " conducting" : " ring in front")); y += 14; }
    text(svg, 10, y, "WAS " + (io.inputs.was_deg === null ? "none" : fmt(io.inputs.was_deg, 2) + "°")); y += 14;
    const pr = io.inputs.pressure;
    text(svg, 10, y, "pressure " + (pr === null ? "none" : pr.bar !== undefined ? fmt(pr.bar, 1) + " bar" : pr.switch_closed ? "switch closed" : "switch open")); y += 14;
    text(svg, 10, y, "supply " + fmt(io.inputs.supply_v, 1) + " V · aux " + fmt(io.inputs.aux_supply_v, 1) + " V"); y += 14;
    text(svg, 10, y, "engine " + (io.inputs.engine_running ? "running" : "stopped"));
    // outputs, right
    text(svg, 330, 16, "outputs", { "font-weight": "bold" });
    y = 34;
    for (const c of io.outputs.coils) {
      el("line", { x1: 310, y1: y - 4, x2: 330, y2: y - 4, stroke: "#bbb" }, svg);
      el("rect", { x: 330, y: y - 10, width: 60, height: 10, fill: OI.off, stroke: OI.black }, svg);
      const bar = el("rect", { x: 330, y: y - 10, width: 60 * Math.max(0, Math.min(1, c.duty || 0)), height: 10, fill: OI.orange, class: "io", "data-on": c.duty > 0.05 ? "1" : "0" }, svg);
      el("title", {}, bar).textContent = c.name + ": duty " + fmt(c.duty, 2) + ", " + fmt(c.current_a, 3) + " A";
      text(svg, 396, y, c.name + " " + fmt(c.duty, 2) + " · " + fmt(c.current_a, 2) + " A");
      y += 16;
    }
    const out = (on, label) => {
      el("circle", { cx: 335, cy: y - 4, r: 5, fill: on ? OI.orange : OI.off, stroke: OI.black }, svg);
      text(svg, 345, y, label); y += 16;
    };
    out(io.outputs.aux_motor > 0.05, "motor relay M " + fmt(io.outputs.aux_motor, 2));
    out(io.outputs.warning_lamp, "warning lamp");
    out(io.outputs.buzzer, "buzzer");
  }

  // ---- hydraulics: Fig 9 drawn ----
  function drawHydraulics(c, h) {
    const svg = $("hydraulics");
    svg.textContent = "";
    h = h || {};
    const ln = (pts, colour, w) => el("polyline", { points: pts.map((q) => q.join(",")).join(" "), fill: "none", stroke: colour || OI.black, "stroke-width": w || 1.6 }, svg);
    const tank = (x, y) => { ln([[x - 10, y - 8], [x - 10, y], [x + 10, y], [x + 10, y - 8]]); };
    const pressureColour = (bar) => (bar > 5 ? OI.red : OI.black);
    // cylinder (double rod), + = left: chamber A on the left drives it left
    const cx0 = 200, cx1 = 420, cy = 40;
    el("rect", { x: cx0, y: cy - 14, width: cx1 - cx0, height: 28, fill: OI.off, stroke: OI.black }, svg);
    const rod = Math.max(-1, Math.min(1, (c.cylinder_position_mm || 0) / 150));
    const px = (cx0 + cx1) / 2 - rod * ((cx1 - cx0) / 2 - 10);
    ln([[cx0 - 40, cy], [cx1 + 40, cy]], OI.black, 3);
    el("rect", { x: px - 4, y: cy - 13, width: 8, height: 26, fill: "#444", id: "piston" }, svg);
    text(svg, cx0, cy - 18, "cylinder " + fmt(c.cylinder_position_mm, 1) + " mm · rod " + fmt(h.rod_speed_mm_s, 0) + " mm/s");
    // lines A and B from the valve through V1 and V2
    const ax = 240, bx = 380, vy = 190;
    ln([[ax, cy + 14], [ax, 150], [(ax + bx) / 2 - 13, 150], [(ax + bx) / 2 - 13, vy - 20]], pressureColour(c.chamber_a_bar));
    ln([[bx, cy + 14], [bx, 150], [(ax + bx) / 2 + 13, 150], [(ax + bx) / 2 + 13, vy - 20]], pressureColour(c.chamber_b_bar));
    for (const [x, closure, name, bar, q] of [[ax, c.v1_closure, "V1", c.chamber_a_bar, h.flow_into_a_lpm], [bx, c.v2_closure, "V2", c.chamber_b_bar, h.flow_into_b_lpm]]) {
      const shut = (closure || 0) > 0.5;
      const v = el("rect", { x: x - 9, y: 96, width: 18, height: 18, fill: shut ? OI.purple : OI.off, stroke: OI.black, id: "valve-" + name }, svg);
      el("title", {}, v).textContent = name + " closure " + fmt(closure, 2);
      if (shut) ln([[x - 6, 105], [x + 6, 105]], OI.black, 2); else ln([[x, 98], [x, 112]], OI.black, 1.2);
      text(svg, x + 12, 104, name + (shut ? " shut" : " open"));
      text(svg, x + 12, 80, (name === "V1" ? "A " : "B ") + fmt(bar, 1) + " bar");
      text(svg, x + 12, 130, fmt(q, 2) + " L/min");
    }
    // main valve, 4/3: three boxes; the body moves with the spool (S-A: +1, left box)
    const vw = 46, vx = (ax + bx) / 2, top = vy - 20, spool = Math.max(-1, Math.min(1, c.main_spool || 0));
    // S-A (+1) brings the left box (P→A, B→T) under the ports
    const g = el("g", { transform: "translate(" + (spool * vw) + ",0)", id: "main-spool" }, svg);
    for (let k = -1; k <= 1; k++) {
      const x = vx + k * vw - vw / 2;
      el("rect", { x: x, y: top, width: vw, height: 36, fill: k === -Math.round(spool) ? "#fff7d6" : OI.off, stroke: OI.black }, g);
      const gl = (x1, y1, x2, y2) => el("line", { x1: x1, y1: y1, x2: x2, y2: y2, stroke: OI.black, "stroke-width": 1.2 }, g);
      if (k === -1) { gl(x + 10, top + 36, x + 10, top); gl(x + 36, top, x + 36, top + 36); }
      else if (k === 1) { gl(x + 10, top + 36, x + 36, top); gl(x + 36, top + 36, x + 10, top); }
      else { gl(x + 6, top + 18, x + 40, top + 18); }
    }
    // solenoids S-A (left end), S-B (right end)
    for (const [x, amps, name] of [[vx - 1.5 * vw - 18, c.sa_a, "S-A"], [vx + 1.5 * vw, c.sb_a, "S-B"]]) {
      const on = (amps || 0) > 0.3;
      const r = el("rect", { x: x, y: top + 6, width: 18, height: 24, fill: on ? OI.orange : OI.off, stroke: OI.black }, g);
      el("title", {}, r).textContent = name + " " + fmt(amps, 3) + " A";
      text(g, x + 9, top + 46, name + " " + fmt(amps, 2) + " A", { "text-anchor": "middle" });
    }
    text(svg, 130, top + 20, "main spool " + fmt(c.main_spool, 2), { "text-anchor": "end" });
    // pump from tank to P, relief from P to tank, T to tank
    const py = 262, pxp = 110;
    ln([[vx - 12, top + 36], [vx - 12, 236], [pxp, 236], [pxp, py - 14]], pressureColour(c.pump_pressure_bar));
    ln([[vx + 12, top + 36], [vx + 12, 276]]); tank(vx + 12, 290);
    el("circle", { cx: pxp, cy: py, r: 14, fill: OI.off, stroke: OI.black }, svg);
    el("polygon", { points: (pxp - 6) + "," + (py + 4) + " " + (pxp + 6) + "," + (py + 4) + " " + pxp + "," + (py - 8), fill: OI.black }, svg);
    ln([[pxp, py + 14], [pxp, 282]]); tank(pxp, 296);
    text(svg, pxp + 20, py - 2, "pump " + fmt(c.pump_pressure_bar, 1) + " bar");
    text(svg, pxp + 20, py + 10, fmt(h.pump_flow_lpm, 2) + " L/min");
    const rx = 40, relieving = (h.relief_flow_lpm || 0) > 0.05;
    ln([[pxp, 236], [rx, 236], [rx, 250]]);
    const rv = el("rect", { x: rx - 9, y: 250, width: 18, height: 26, fill: relieving ? OI.red : OI.off, stroke: OI.black, id: "relief" }, svg);
    el("title", {}, rv).textContent = "relief " + fmt(h.relief_flow_lpm, 2) + " L/min, " + fmt(c.relief_power_w, 0) + " W";
    ln([[rx - 5, 272], [rx + 5, 254]], OI.black, 1);
    ln([[rx, 276], [rx, 282]]); tank(rx, 296);
    text(svg, 4, 228, "relief " + fmt(h.relief_flow_lpm, 2) + " L/min");
    text(svg, vx + 18, 270, "T " + fmt(h.tank_return_lpm, 2) + " L/min");
    // auxiliary motor-pump (Fig 8 / Fig 9): its own pump and spool
    const mx = 520, my = 230, run = !!c.aux_motor_on;
    const m = el("circle", { cx: mx, cy: my, r: 14, fill: run ? OI.orange : OI.off, stroke: OI.black, id: "aux-motor" }, svg);
    el("title", {}, m).textContent = "aux motor " + fmt(c.aux_motor_a, 1) + " A";
    text(svg, mx, my + 4, "M", { "text-anchor": "middle", "font-size": 12 });
    el("circle", { cx: mx, cy: my - 40, r: 12, fill: OI.off, stroke: OI.black }, svg);
    el("polygon", { points: (mx - 5) + "," + (my - 37) + " " + (mx + 5) + "," + (my - 37) + " " + mx + "," + (my - 47), fill: OI.black }, svg);
    ln([[mx, my - 14], [mx, my - 28]], OI.black, 2.5);
    ln([[mx, my - 52], [mx, 60], [cx1 + 40, 60], [cx1 + 40, cy]], pressureColour(c.aux_pressure_bar));
    text(svg, mx - 60, my + 30, "aux motor " + (run ? "on " : "off ") + fmt(c.aux_motor_a, 1) + " A");
    text(svg, mx - 60, my + 42, "aux " + fmt(c.aux_pressure_bar, 1) + " bar · " + fmt(h.aux_pump_flow_lpm, 2) + " L/min");
    text(svg, mx - 60, 76, "aux spool " + fmt(h.aux_spool, 2));
    text(svg, 4, 12, "supply " + fmt(c.supply_v, 1) + " V · relief " + fmt(c.relief_power_w, 0) + " W", { fill: "#555" });
    text(svg, 4, 24, "lines above 5 bar in vermillion", { fill: "#555" });
  }

  // ---- strip charts ----
  function chart(id, t1, series, lo, hi, unit) {
    const cv = $(id), g = cv.getContext("2d"), W = cv.width, H = cv.height;
    g.clearRect(0, 0, W, H);
    let mn = lo, mx = hi;
    for (const s of series) for (const p of hist) { const v = p[s.k]; if (v < mn) mn = v; if (v > mx) mx = v; }
    const X = (t) => 30 + (t - (t1 - HIST_S)) / HIST_S * (W - 34);
    const Y = (v) => 6 + (mx - v) / (mx - mn || 1) * (H - 18);
    g.strokeStyle = "#ddd"; g.beginPath(); g.moveTo(30, Y(0)); g.lineTo(W, Y(0)); g.stroke();
    g.fillStyle = "#555"; g.font = "10px sans-serif";
    g.fillText(mx.toFixed(0), 2, 12); g.fillText(mn.toFixed(0), 2, H - 12);
    let lx = 34;
    for (const s of series) {
      g.strokeStyle = s.c; g.lineWidth = 1.5; g.beginPath();
      hist.forEach((p, i) => (i ? g.lineTo(X(p.t), Y(p[s.k])) : g.moveTo(X(p.t), Y(p[s.k]))));
      g.stroke();
      g.fillStyle = s.c; g.fillText(s.n, lx, H - 2); lx += g.measureText(s.n).width + 12;
    }
    g.fillStyle = "#555"; g.fillText(unit, W - 40, 12);
  }
  function drawCharts(t) {
    chart("chart-angle", t, [{ k: "a", n: "wheel angle °", c: OI.red }, { k: "l", n: "lever mm", c: OI.blue }], -5, 5, "deg");
    chart("chart-current", t, [{ k: "sa", n: "S-A", c: OI.blue }, { k: "sb", n: "S-B", c: OI.red },
      { k: "asa", n: "aux S-A", c: OI.green }, { k: "asb", n: "aux S-B", c: OI.purple }], 0, 1, "A");
    chart("chart-pressure", t, [{ k: "p", n: "pump", c: OI.black }, { k: "pa", n: "A", c: OI.blue }, { k: "pb", n: "B", c: OI.red }], 0, 10, "bar");
  }

  // ---- controls ----
  let dragging = false;
  $("lever").addEventListener("input", (e) => { dragging = true; send({ lever_travel_mm: -parseFloat(e.target.value) }); });
  $("lever").addEventListener("change", () => { dragging = false; });
  document.querySelectorAll("[data-lever]").forEach((b) =>
    b.addEventListener("click", () => send({ lever: b.dataset.lever })));
  for (const [id, side] of [["aux-left", "left"], ["aux-right", "right"]]) {
    const b = $(id);
    b.addEventListener("pointerdown", () => { b.classList.add("active"); send({ aux: side }); });
    for (const ev of ["pointerup", "pointerleave"])
      b.addEventListener(ev, () => { if (b.classList.contains("active")) { b.classList.remove("active"); send({ aux: "none" }); } });
  }
  // guidance: one message every 20 ms while ticked; unticking is the stream's end
  let guideSeq = 0, guideTimer = null;
  $("guide").addEventListener("change", (e) => {
    if (guideTimer) { clearInterval(guideTimer); guideTimer = null; }
    if (e.target.checked) {
      guideTimer = setInterval(() => {
        const d = parseFloat($("guide-deg").value);
        send({ guidance: { seq: ++guideSeq, target_deg: isFinite(d) ? Math.max(-60, Math.min(60, d)) : 0 } });
      }, 20);
    }
  });
  $("engine").addEventListener("change", (e) => send({ engine: e.target.checked }));
  $("supply").addEventListener("change", (e) => send({ supply: e.target.checked }));
  $("aux-supply").addEventListener("change", (e) => send({ aux_supply: e.target.checked }));
  $("speed-set").addEventListener("change", (e) => send({ speed_kmh: parseFloat(e.target.value) || 0 }));
  $("rate").addEventListener("change", (e) => send({ rate: parseFloat(e.target.value) }));
  $("pause").addEventListener("click", () => send({ pause: !paused }));
  $("step").addEventListener("click", () => send({ step: 1 }));
  $("step100").addEventListener("click", () => send({ step: 100 }));
  $("reset").addEventListener("click", () => send({ reset: { control: $("control").value } }));
  $("control").addEventListener("change", () => send({ reset: { control: $("control").value } }));
  $("fault-element").addEventListener("change", faultKinds);
  $("fault-go").addEventListener("click", () => {
    const x = faults[+$("fault-element").value];
    if (!x) return;
    const f = { circuit: x.circuit, element: x.element, kind: $("fault-kind").value };
    if (f.kind === "voltage") f.voltage_v = parseFloat($("fault-volt").value) || 0;
    send({ fault: f });
    message("fault: " + x.element + " " + f.kind);
  });

  // keyboard: ← / → full travel, Shift for the hold positions, release = neutral
  let keyHeld = null;
  document.addEventListener("keydown", (e) => {
    if (e.key !== "ArrowLeft" && e.key !== "ArrowRight") return;
    if (e.target && e.target.tagName === "INPUT" && e.target.type !== "checkbox") return;
    e.preventDefault();
    const side = e.key === "ArrowLeft" ? "left" : "right";
    const pos = e.shiftKey ? side + "-hold" : side;
    if (keyHeld !== pos) { keyHeld = pos; send({ lever: pos }); }
  });
  document.addEventListener("keyup", (e) => {
    if (e.key !== "ArrowLeft" && e.key !== "ArrowRight") return;
    e.preventDefault();
    if (keyHeld) { keyHeld = null; send({ lever: "neutral" }); }
  });

  connect();
})();
