// A 3D view: rest geometry + scale * displacement of the chosen motion, frame by frame. One call per view;
// the view's elements are named by its id: ID (the plot), ID-data, ID-motion, ID-play, ID-scale, ID-facts, ...
window.vsoptScenes = {};
window.vsoptMachine = function (id) {
  const el = function (name) { return document.getElementById(id + "-" + name); };
  const S = JSON.parse(el("data").textContent);
  const div = document.getElementById(id);
  const select = el("motion");
  const slider = el("scale");
  const button = el("play");
  const FRAMES = S.motions[0].d.length;
  // report.html#paused opens the page with the animation stopped (slow machines, screenshots).
  const state = {motion: 0, frame: 0, scale: S.motions[0].scale, playing: location.hash !== "#paused"};

  function positions(k) {
    const m = S.motions[state.motion], d = m.d[k], u = m.unit * state.scale;
    return S.rest.map(function (r, i) { return [r[0] + u * d[i][0], r[1] + u * d[i][1], r[2] + u * d[i][2]]; });
  }
  function lines(pairs) {
    const out = {x: [], y: [], z: []};
    pairs.forEach(function (ab) {
      ab.forEach(function (p) { out.x.push(p[0]); out.y.push(p[1]); out.z.push(p[2]); });
      out.x.push(null); out.y.push(null); out.z.push(null);
    });
    return out;
  }
  function box(P) { return lines(S.edges.map(function (e) { return [P[S.box[0] + e[0]], P[S.box[0] + e[1]]]; })); }
  function links(P) {
    const pairs = [];
    for (let i = S.attachments[0]; i < S.attachments[1]; i++) pairs.push([P[i], S.anchors[i - S.attachments[0]]]);
    return lines(pairs);
  }
  function sieve(P) {
    const pts = P.slice(S.sieve[0], S.sieve[1]);
    return {x: pts.map(function (p) { return p[0]; }), y: pts.map(function (p) { return p[1]; }),
            z: pts.map(function (p) { return p[2]; })};
  }
  function paths() {
    const m = S.motions[state.motion], u = m.unit * state.scale, out = {x: [], y: [], z: [], c: []};
    for (let j = S.sieve[0]; j < S.sieve[1]; j++) {
      const r = S.rest[j], a = m.along[j - S.sieve[0]];
      for (let k = 0; k <= FRAMES; k++) {
        const d = m.d[k % FRAMES][j];
        out.x.push(r[0] + u * d[0]); out.y.push(r[1] + u * d[1]); out.z.push(r[2] + u * d[2]); out.c.push(a);
      }
      out.x.push(null); out.y.push(null); out.z.push(null); out.c.push(a);
    }
    return out;
  }
  function colours() {
    const m = S.motions[state.motion], a = m.along;
    if (m.crange) return {cmin: m.crange[0], cmax: m.crange[1] + 1e-12};  // shared with a view beside it
    return {cmin: Math.min.apply(null, a), cmax: Math.max.apply(null, a) + 1e-12};
  }

  // Fixed axes: the rest geometry and the anchors with a margin, so the view does not rescale while moving.
  const all = S.rest.concat(S.anchors), ranges = [], margin = 0.15 * S.span;
  for (let i = 0; i < 3; i++) {
    const v = all.map(function (p) { return p[i]; });
    ranges.push([Math.min.apply(null, v) - margin, Math.max.apply(null, v) + margin]);
  }
  const widest = Math.max.apply(null, ranges.map(function (r) { return r[1] - r[0]; }));
  const aspect = ranges.map(function (r) { return (r[1] - r[0]) / widest; });
  const rest = box(S.rest), e = S.excitation, L = 0.35 * S.span;

  function traces() {
    const P = positions(state.frame), b = box(P), l = links(P), s = sieve(P), p = paths(), c = colours();
    const m = S.motions[state.motion];
    const title = m.key === "steady" ? "along amplitude [mm]" : "along amplitude [mm]<br>at the drawn amplitude";
    return [
      {type: "scatter3d", mode: "lines", name: "frame at rest", x: rest.x, y: rest.y, z: rest.z,
       line: {color: "#bbbbbb", width: 2, dash: "dot"}, hoverinfo: "skip"},
      {type: "scatter3d", mode: "lines", name: "frame", x: b.x, y: b.y, z: b.z, line: {color: "#1f3b73", width: 5},
       hoverinfo: "skip"},
      {type: "scatter3d", mode: "lines", name: "leaf springs and coupling", x: l.x, y: l.y, z: l.z,
       line: {color: "#b35900", width: 4}, hoverinfo: "skip"},
      {type: "scatter3d", mode: "lines", name: "sieve point paths", x: p.x, y: p.y, z: p.z,
       line: {color: p.c, colorscale: "Viridis", cmin: c.cmin, cmax: c.cmax, width: 3}, hoverinfo: "skip"},
      {type: "scatter3d", mode: "markers", name: "sieve points", x: s.x, y: s.y, z: s.z, text: m.hover,
       hoverinfo: "text", marker: {size: 4, color: m.along, colorscale: "Viridis", cmin: c.cmin, cmax: c.cmax,
       colorbar: {title: {text: title}, len: 0.6}}},
      {type: "scatter3d", mode: "lines", name: "drive force direction", x: [0, L * e[0]], y: [0, L * e[1]],
       z: [0, L * e[2]], line: {color: "#888888", width: 6}, hoverinfo: "name"},
    ];
  }
  const layout = {
    height: div.clientHeight || 640, margin: {l: 0, r: 0, t: 10, b: 0}, showlegend: true, legend: {x: 0, y: 1},
    uirevision: "keep",
    scene: {aspectmode: "manual", aspectratio: {x: aspect[0], y: aspect[1], z: aspect[2]},
            xaxis: {range: ranges[0], title: {text: "x [m]"}}, yaxis: {range: ranges[1], title: {text: "y [m]"}},
            zaxis: {range: ranges[2], title: {text: "z [m]"}},
            camera: {eye: {x: -1.5, y: 1.2, z: 0.8}}},
  };

  function redraw() { return Plotly.react(div, traces(), layout, {displaylogo: false, showSendToCloud: false, showEditInChartStudio: false}); }
  function moveFrame() {
    const P = positions(state.frame), b = box(P), l = links(P), s = sieve(P);
    return Plotly.restyle(div, {x: [b.x, l.x, s.x], y: [b.y, l.y, s.y], z: [b.z, l.z, s.z]}, [1, 2, 4]);
  }
  function showMotion() {
    const m = S.motions[state.motion];
    el("facts").textContent = m.label + ": " + m.facts;
    el("info").textContent = m.info + "; largest displacement of a drawn point " +
      m.largest_mm.toPrecision(4) + " mm.";
    slider.value = Math.log10(state.scale);
    el("scale-value").textContent = "\u00d7" + state.scale.toPrecision(3);
  }

  select.addEventListener("change", function () {
    state.motion = Number(select.value);
    state.scale = S.motions[state.motion].scale;
    showMotion();
    redraw();
  });
  slider.addEventListener("input", function () {
    state.scale = Math.pow(10, Number(slider.value));
    el("scale-value").textContent = "\u00d7" + state.scale.toPrecision(3);
    redraw();
  });
  button.addEventListener("click", function () {
    state.playing = !state.playing;
    button.textContent = state.playing ? "Pause" : "Play";
  });
  // Driven by requestAnimationFrame, which waits for the previous picture: a slow renderer drops frames
  // instead of queueing them, and the controls stay responsive. One period takes 2 s.
  let last = 0;
  function tick(now) {
    if (state.playing && now - last >= 2000 / FRAMES) {
      last = now;
      state.frame = (state.frame + 1) % FRAMES;
      moveFrame();
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);

  button.textContent = state.playing ? "Pause" : "Play";
  showMotion();
  window.vsoptScenes[id] = {state: state, drawn: redraw()};
};
