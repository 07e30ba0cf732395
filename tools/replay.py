#!/usr/bin/env python3
"""A 3D replay of a `walk` run in the browser: one self-contained HTML page.

    tools/replay.py runs/quadruped/log.csv              # -> runs/quadruped/replay.html
    tools/replay.py LOG --run RUN.json -o PAGE --rate 100

Reads the run's log.csv and the run.json walk writes beside it (the robot's
geometry: trunk, hips, link lengths; the scenario: pushes, treadmills, the
slippery patch), keeps `--rate` frames a second (100: what the eye needs; a
60 s run stays a few MB) and writes a page that plays the run with three.js
(Debian's libjs-three, inlined: the page opens from disk with no network):
trunk, legs from the logged joint angles, feet coloured by planned stance and
actual contact, ground forces, the push, belts and patch, the CoM trail;
play / pause / speed / time slider; the gait diagram under the view, its
cursor in step. The page's URL may carry #t=SECONDS (start paused there),
camera=fixed|follow, play=1.
"""
import argparse
import csv
import json
import math
import os
import sys

THREE_DEFAULT = "/usr/share/javascript/three/three.min.js"


def read_log(path):
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        return reader.fieldnames or [], rows


def decimate(rows, rate):
    """Every row at or after each multiple of 1/rate (the first and last kept)."""
    if not rows:
        return rows
    kept, next_t = [], float(rows[0]["t"])
    for r in rows:
        t = float(r["t"])
        if t + 1e-9 >= next_t:
            kept.append(r)
            next_t = t + 1.0 / rate
    if kept[-1] is not rows[-1]:
        kept.append(rows[-1])
    return kept


def column(rows, name, digits, default=0.0):
    out = []
    for r in rows:
        v = r.get(name, "")
        try:
            x = float(v) if v not in ("", None) else default
        except ValueError:
            x = default
        if not math.isfinite(x):
            x = default
        out.append(round(x, digits))
    return out


def build_data(fields, rows, run, rate):
    legs = len(run["robot"]["legs"])
    for i in range(legs):
        for c in (f"c{i}", f"q{i}a", f"q{i}h", f"q{i}k", f"p{i}x"):
            if c not in fields:
                sys.exit(f"replay: the log has no column {c} (a log of another robot, or from before joint angles "
                         f"were logged?)")
    data = {"t": column(rows, "t", 4)}
    for c in ("x", "y", "z", "roll", "pitch", "yaw"):
        data[c] = column(rows, c, 4)
    for c in ("vx", "cmd_vx", "cmd_vy", "cmd_yaw_rate"):
        data[c] = column(rows, c, 3)
    for c in ("push_x", "push_y"):
        data[c] = column(rows, c, 1)
    data["legs"] = []
    for i in range(legs):
        leg = {"c": column(rows, f"c{i}", 0), "touch": column(rows, f"touch{i}", 0)}
        for a in "ahk":
            leg["q" + a] = column(rows, f"q{i}{a}", 4)
        for a in "xyz":
            leg["f" + a] = column(rows, f"f{i}{a}", 1)
            leg["p" + a] = column(rows, f"p{i}{a}", 4)
        data["legs"].append(leg)
    # Events, shown for half a second from their frame.
    events = []
    for k, r in enumerate(rows):
        e = (r.get("event") or "").strip().strip('"')
        if e:
            events.append([k, e[:160]])
    data["events"] = events
    data["rate"] = rate
    return data


PAGE = r"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>replay: __TITLE__</title>
<style>
 html, body { margin: 0; height: 100%; overflow: hidden; font: 13px sans-serif; background: #f4f4f4; }
 #view { position: absolute; left: 0; right: 0; top: 0; bottom: 150px; }
 #bar { position: absolute; left: 0; right: 0; bottom: 110px; height: 40px; display: flex; align-items: center;
        gap: 8px; padding: 0 8px; background: #e6e6e6; }
 #slider { flex: 1; }
 #gait { position: absolute; left: 0; right: 0; bottom: 0; height: 110px; width: 100%; background: #fff; }
 #info { position: absolute; left: 8px; top: 8px; padding: 4px 6px; background: rgba(255,255,255,0.85);
         border-radius: 4px; white-space: pre; }
 #legend { position: absolute; right: 8px; top: 8px; padding: 4px 6px; background: rgba(255,255,255,0.85);
           border-radius: 4px; line-height: 1.5; }
 .sw { display: inline-block; width: 10px; height: 10px; margin-right: 4px; vertical-align: middle; }
 #status { display: none; }
</style></head>
<body>
<div id="view"></div>
<div id="info"></div>
<div id="legend">
 <div><span class="sw" style="background:#2e9d3a"></span>stance, on the ground</div>
 <div><span class="sw" style="background:#f2a900"></span>stance planned, not yet down</div>
 <div><span class="sw" style="background:#2f6fd6"></span>swing, in the air</div>
 <div><span class="sw" style="background:#d62f2f"></span>swing, touching</div>
 <div><span class="sw" style="background:#7a2fd6"></span>ground force</div>
 <div><span class="sw" style="background:#e0115f"></span>push</div>
</div>
<div id="bar">
 <button id="play">play</button>
 <select id="speed"><option>0.1</option><option>0.25</option><option>0.5</option><option selected>1</option>
  <option>2</option><option>4</option></select>
 <input id="slider" type="range" min="0" max="0" value="0" step="1">
 <span id="time">0.000 s</span>
 <select id="camera"><option value="follow">follow</option><option value="fixed">fixed</option></select>
</div>
<canvas id="gait"></canvas>
<pre id="status">loading</pre>
<script>
// three.js r111 (Debian's libjs-three), inlined so the page opens from disk.
__THREE__
</script>
<script>
"use strict";
const RUN = __RUN__;
const D = __DATA__;
let errors = 0;
const status = document.getElementById("status");
function report(extra) {
  status.textContent = "ready=" + (window.replay && window.replay.ready ? 1 : 0) + " errors=" + errors +
      " frames=" + D.t.length + " legs=" + RUN.robot.legs.length + (extra || "");
}
window.addEventListener("error", (e) => { errors++; report(" last_error=" + e.message); });
const consoleError = console.error.bind(console);
console.error = (...a) => { errors++; report(" last_error=" + a.join(" ")); consoleError(...a); };

const params = new URLSearchParams(location.hash.slice(1));
const N = D.t.length, L = RUN.robot.legs.length, T0 = D.t[0], T1 = D.t[N - 1];
const R = RUN.robot;

// ---- the scene: z up, metres ---------------------------------------------
const view = document.getElementById("view");
const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
renderer.setPixelRatio(1);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdfe8ef);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 200);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 0.9));
const sun = new THREE.DirectionalLight(0xffffff, 0.6);
sun.position.set(3, -4, 8);
scene.add(sun);

// Ground: a grid, the belts (left y > 0, right y <= 0) with stripes that
// travel at their speed, the slippery patch.
let xmin = Math.min(...D.x) - 2, xmax = Math.max(...D.x) + 2, ymin = Math.min(...D.y) - 2, ymax = Math.max(...D.y) + 2;
const groundSize = Math.max(xmax - xmin, ymax - ymin, 6);
const cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
const ground = new THREE.Mesh(new THREE.PlaneGeometry(groundSize, groundSize),
                              new THREE.MeshLambertMaterial({color: 0xc9cfc3}));
ground.position.set(cx, cy, -0.002);
scene.add(ground);
const grid = new THREE.GridHelper(Math.ceil(groundSize), Math.ceil(groundSize), 0x8a9080, 0xa4aa9c);
grid.rotation.x = Math.PI / 2;
grid.position.set(Math.round(cx), Math.round(cy), 0);
scene.add(grid);
const stripes = [];
if (RUN.treadmills) {
  for (const [side, speed, color] of [[1, RUN.treadmills.left, 0x4f7fb0], [-1, RUN.treadmills.right, 0x6f9f5a]]) {
    const belt = new THREE.Mesh(new THREE.PlaneGeometry(groundSize, groundSize / 2),
                                new THREE.MeshLambertMaterial({color: color, transparent: true, opacity: 0.55}));
    belt.position.set(cx, side * groundSize / 4, -0.001);
    scene.add(belt);
    const group = new THREE.Group();
    for (let k = -Math.ceil(groundSize); k <= Math.ceil(groundSize); k++) {
      const s = new THREE.Mesh(new THREE.PlaneGeometry(0.05, groundSize / 2),
                               new THREE.MeshBasicMaterial({color: 0x20303f}));
      s.position.set(cx + k * 0.5, side * groundSize / 4, 0.0005);
      group.add(s);
    }
    scene.add(group);
    stripes.push({group: group, speed: speed});
  }
}
if (RUN.slippery) {
  const s = RUN.slippery;
  const patch = new THREE.Mesh(new THREE.PlaneGeometry(s.x[1] - s.x[0], s.y[1] - s.y[0]),
                               new THREE.MeshBasicMaterial({color: 0xd62f2f, transparent: true, opacity: 0.45}));
  patch.position.set(0.5 * (s.x[0] + s.x[1]), 0.5 * (s.y[0] + s.y[1]), 0.001);
  scene.add(patch);
}

// The robot: a trunk box, per leg two links and a foot.
const trunk = new THREE.Mesh(new THREE.BoxGeometry(R.body_size[0], R.body_size[1], R.body_size[2]),
                             new THREE.MeshLambertMaterial({color: 0xe87d1e}));
scene.add(trunk);
const linkMaterial = new THREE.MeshLambertMaterial({color: 0x3b3b3b});
const colors = {down: 0x2e9d3a, late: 0xf2a900, swing: 0x2f6fd6, scuff: 0xd62f2f};
const legs = [];
for (let i = 0; i < L; i++) {
  const upper = new THREE.Mesh(new THREE.CylinderGeometry(0.018, 0.018, 1, 10), linkMaterial);
  const lower = new THREE.Mesh(new THREE.CylinderGeometry(0.014, 0.014, 1, 10), linkMaterial);
  const foot = new THREE.Mesh(new THREE.SphereGeometry(Math.max(R.foot_radius, 0.015), 16, 12),
                              new THREE.MeshLambertMaterial({color: colors.down}));
  const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, 0x7a2fd6, 0.05, 0.03);
  scene.add(upper, lower, foot, arrow);
  legs.push({upper, lower, foot, arrow});
}
const push = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.3, 0xe0115f, 0.08, 0.05);
scene.add(push);
const trailPoints = new Float32Array(3 * N);
for (let k = 0; k < N; k++) { trailPoints[3 * k] = D.x[k]; trailPoints[3 * k + 1] = D.y[k]; trailPoints[3 * k + 2] = 0.003; }
const trailGeometry = new THREE.BufferGeometry();
trailGeometry.setAttribute("position", new THREE.BufferAttribute(trailPoints, 3));
const trail = new THREE.Line(trailGeometry, new THREE.LineBasicMaterial({color: 0xb0206b}));
scene.add(trail);

// ---- kinematics (legged/model/leg_kinematics.hpp) ---------------------------
// Body rotation from the logged roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
function bodyRotation(k) {
  const e = new THREE.Euler(D.roll[k], D.pitch[k], D.yaw[k], "ZYX");
  return new THREE.Matrix4().makeRotationFromEuler(e);
}
// The knee and the foot in the hip frame: q0 about x, q1 and q2 in the leg
// plane (x forward, z down); at q = 0 the leg hangs straight down.
function legPoints(qa, qh, qk) {
  const l1 = R.upper_length, l2 = R.lower_length;
  const knee = new THREE.Vector3(-l1 * Math.sin(qh), 0, -l1 * Math.cos(qh));
  const foot = new THREE.Vector3(-l1 * Math.sin(qh) - l2 * Math.sin(qh + qk), 0, -l1 * Math.cos(qh) - l2 * Math.cos(qh + qk));
  const rx = new THREE.Matrix4().makeRotationX(qa);
  return [knee.applyMatrix4(rx), foot.applyMatrix4(rx)];
}
const Y = new THREE.Vector3(0, 1, 0);
function placeLink(mesh, a, b) {
  const d = new THREE.Vector3().subVectors(b, a);
  const len = Math.max(d.length(), 1e-6);
  mesh.position.copy(a).addScaledVector(d, 0.5);
  mesh.quaternion.setFromUnitVectors(Y, d.clone().divideScalar(len));
  mesh.scale.set(1, len, 1);
}

// ---- one frame ------------------------------------------------------------
const weight = R.mass * 9.81;
let frame = 0, playing = false, speed = 1, lastWall = null, cameraMode = params.get("camera") || "follow";
function show(k) {
  frame = Math.max(0, Math.min(N - 1, k));
  const p = new THREE.Vector3(D.x[frame], D.y[frame], D.z[frame]);
  const rot = bodyRotation(frame);
  trunk.position.copy(p);
  trunk.quaternion.setFromRotationMatrix(rot);
  for (let i = 0; i < L; i++) {
    const g = D.legs[i], m = legs[i];
    const hip = new THREE.Vector3(...R.legs[i].hip).applyMatrix4(rot).add(p);
    const [kneeH, footH] = legPoints(g.qa[frame], g.qh[frame], g.qk[frame]);
    const hipV = new THREE.Vector3(...R.legs[i].hip);
    const knee = kneeH.add(hipV).applyMatrix4(rot).add(p);
    const foot = footH.add(new THREE.Vector3(...R.legs[i].hip)).applyMatrix4(rot).add(p);
    placeLink(m.upper, hip, knee);
    placeLink(m.lower, knee, foot);
    m.foot.position.copy(foot);
    const planned = g.c[frame] > 0.5, touching = g.touch[frame] > 0.5;
    m.foot.material.color.setHex(planned ? (touching ? colors.down : colors.late) : (touching ? colors.scuff : colors.swing));
    const f = new THREE.Vector3(g.fx[frame], g.fy[frame], g.fz[frame]);
    const fl = f.length();
    m.arrow.visible = fl > 1;
    if (fl > 1) {
      m.arrow.position.set(g.px[frame], g.py[frame], g.pz[frame]);
      m.arrow.setDirection(f.clone().divideScalar(fl));
      m.arrow.setLength(0.4 * fl / weight + 0.05, 0.05, 0.03);
    }
  }
  const pf = new THREE.Vector3(D.push_x[frame], D.push_y[frame], 0), pl = pf.length();
  push.visible = pl > 0.5;
  if (push.visible) {
    push.setDirection(pf.clone().divideScalar(pl));
    const len = 0.2 + 0.6 * Math.min(pl / weight, 1.5);
    push.position.copy(p).addScaledVector(pf.clone().divideScalar(pl), -len);
    push.setLength(len, 0.08, 0.05);
  }
  trailGeometry.setDrawRange(0, frame + 1);
  const t = D.t[frame];
  for (const s of stripes) s.group.position.x = ((s.speed * (t - T0)) % 0.5 + 0.5) % 0.5;
  if (cameraMode === "fixed") {
    camera.position.set(cx - 0.2 * groundSize, cy - 0.55 * groundSize, 0.35 * groundSize);
    camera.lookAt(cx, cy, 0.1);
  } else {
    camera.position.set(p.x - 1.2, p.y - 2.2, p.z + 1.0);
    camera.lookAt(p.x, p.y, p.z - 0.1);
  }
  renderer.render(scene, camera);
  let event = "";
  for (const [fk, text] of D.events) if (fk <= frame && frame - fk < 0.5 * D.rate) event = text;
  document.getElementById("info").textContent =
      RUN.robot.name + "  gait " + RUN.gait + "  timing " + RUN.timing + "  engine " + (RUN.engine || "ode") + "\nt " + t.toFixed(3) + " s   vx " +
      D.vx[frame].toFixed(2) + " m/s   command " + D.cmd_vx[frame].toFixed(2) + " " + D.cmd_vy[frame].toFixed(2) +
      " m/s " + D.cmd_yaw_rate[frame].toFixed(2) + " rad/s" + (event ? "\n" + event : "");
  document.getElementById("time").textContent = t.toFixed(3) + " s";
  slider.value = String(frame);
  drawCursor();
  if (window.replay) window.replay.frame = frame;
}

// ---- the gait diagram -------------------------------------------------------
const gait = document.getElementById("gait");
const diagram = document.createElement("canvas");
function drawDiagram() {
  gait.width = gait.clientWidth || 800;
  gait.height = gait.clientHeight || 110;
  diagram.width = gait.width;
  diagram.height = gait.height;
  const g = diagram.getContext("2d"), w = diagram.width, h = diagram.height, left = 44, rowH = (h - 16) / L;
  g.fillStyle = "#fff";
  g.fillRect(0, 0, w, h);
  g.font = "11px sans-serif";
  for (let i = 0; i < L; i++) {
    const y = 4 + i * rowH;
    g.fillStyle = "#333";
    g.fillText(R.legs[i].name, 4, y + 0.65 * rowH);
    for (let k = 0; k < N; k++) {
      const x = left + (w - left - 6) * (D.t[k] - T0) / Math.max(T1 - T0, 1e-9);
      const x2 = left + (w - left - 6) * (D.t[Math.min(k + 1, N - 1)] - T0) / Math.max(T1 - T0, 1e-9);
      if (D.legs[i].c[k] > 0.5) { g.fillStyle = "#27466d"; g.fillRect(x, y, Math.max(x2 - x, 1), rowH * 0.55); }
      if (D.legs[i].touch[k] > 0.5) { g.fillStyle = "#2e9d3a"; g.fillRect(x, y + rowH * 0.6, Math.max(x2 - x, 1), rowH * 0.25); }
    }
  }
  g.fillStyle = "#555";
  g.fillText("planned stance (dark), ground contact (green)   " + T0.toFixed(1) + "-" + T1.toFixed(1) + " s", left, h - 3);
}
function drawCursor() {
  const g = gait.getContext("2d");
  g.drawImage(diagram, 0, 0);
  const left = 44, x = left + (gait.width - left - 6) * (D.t[frame] - T0) / Math.max(T1 - T0, 1e-9);
  g.strokeStyle = "#d00";
  g.lineWidth = 2;
  g.beginPath();
  g.moveTo(x, 0);
  g.lineTo(x, gait.height - 12);
  g.stroke();
}

// ---- controls -------------------------------------------------------------
const slider = document.getElementById("slider");
slider.max = String(N - 1);
slider.addEventListener("input", () => { playing = false; playButton.textContent = "play"; show(Number(slider.value)); });
const playButton = document.getElementById("play");
playButton.addEventListener("click", () => {
  playing = !playing;
  playButton.textContent = playing ? "pause" : "play";
  if (playing && frame >= N - 1) show(0);
  lastWall = null;
});
document.getElementById("speed").addEventListener("change", (e) => { speed = Number(e.target.value); });
const cameraSelect = document.getElementById("camera");
cameraSelect.value = cameraMode;
cameraSelect.addEventListener("change", (e) => { cameraMode = e.target.value; show(frame); });
function frameAt(t) {
  let lo = 0, hi = N - 1;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (D.t[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
  return lo;
}
function resize() {
  const w = view.clientWidth || 800, h = view.clientHeight || 450;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  drawDiagram();
  show(frame);
}
window.addEventListener("resize", resize);
function tick(now) {
  if (playing) {
    if (lastWall !== null) {
      const t = Math.min(D.t[frame] + speed * (now - lastWall) / 1000, T1);
      show(frameAt(t));
      if (frame >= N - 1) { playing = false; playButton.textContent = "play"; }
    }
    lastWall = now;
  }
  requestAnimationFrame(tick);
}

window.replay = {
  ready: false, frame: 0, duration: T1 - T0,
  setTime: (t) => { show(frameAt(t)); report(" t=" + D.t[frame].toFixed(3)); },
  errors: () => errors,
};
resize();
if (params.has("t")) show(frameAt(Number(params.get("t"))));
if (params.get("play") === "1") playButton.click();
requestAnimationFrame(tick);
window.replay.ready = true;
report(" t=" + D.t[frame].toFixed(3));
</script>
</body></html>
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("log", help="log.csv written by walk --out")
    ap.add_argument("--run", help="run.json written beside it (default: beside the log)")
    ap.add_argument("-o", "--out", help="the page (default: replay.html beside the log)")
    ap.add_argument("--rate", type=float, default=100.0, help="frames kept per second of the run (default 100)")
    ap.add_argument("--three", default=THREE_DEFAULT, help=f"three.min.js to inline (default {THREE_DEFAULT}, "
                                                         "Debian's libjs-three)")
    a = ap.parse_args()
    if not (a.rate > 0 and a.rate <= 1000):
        sys.exit("replay: --rate must be in (0, 1000] frames per second")
    run_path = a.run or os.path.join(os.path.dirname(os.path.abspath(a.log)), "run.json")
    out = a.out or os.path.join(os.path.dirname(os.path.abspath(a.log)), "replay.html")
    try:
        with open(run_path) as f:
            run = json.load(f)
    except OSError as e:
        sys.exit(f"replay: cannot read {run_path} ({e.strerror}); walk --out writes it beside log.csv")
    except json.JSONDecodeError as e:
        sys.exit(f"replay: {run_path} is not JSON ({e})")
    try:
        with open(a.three) as f:
            three = f.read()
    except OSError as e:
        sys.exit(f"replay: cannot read three.js at {a.three} ({e.strerror}): install libjs-three "
                 "(scripts/install-deps.sh does) or pass --three")
    try:
        fields, rows = read_log(a.log)
    except OSError as e:
        sys.exit(f"replay: cannot read {a.log} ({e.strerror})")
    if not rows:
        sys.exit(f"replay: {a.log} has no rows")
    data = build_data(fields, decimate(rows, a.rate), run, a.rate)
    page = (PAGE.replace("__THREE__", three.replace("</script", "<\\/script"))
            .replace("__RUN__", json.dumps(run).replace("</", "<\\/"))
            .replace("__DATA__", json.dumps(data, separators=(",", ":")).replace("</", "<\\/"))
            .replace("__TITLE__", str(run.get("robot", {}).get("name", "run"))))
    with open(out, "w") as f:
        f.write(page)
    print(f"replay: {len(data['t'])} frames of {len(rows)} rows, {len(page) / 1e6:.1f} MB -> {out}")


if __name__ == "__main__":
    main()
