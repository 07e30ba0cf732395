#!/usr/bin/env python3
"""The replay page in a real browser (Debian's headless Chromium).

    replay_test.py WALK REPLAY_PY CONFIG_DIR WORK_DIR

For a quadruped, the three-legged and the six-legged robot (and the
quadruped in MuJoCo, where the build has it): a short walk,
its page, then Chromium opens the page from disk (no network) and
  - the page says it is ready with no console error (--dump-dom reads its
    status line, which window.onerror and console.error update);
  - screenshots at two times, with a fixed camera, show the trunk (its
    orange) drawn, and moved between them (the orange's centroid shifts),
    and the legs drawn (dark link pixels near the trunk).
Exits 77 (ctest: skipped) with a message where Chromium is absent.
"""
import os
import re
import shutil
import subprocess
import sys

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    # WebGL without a GPU: Chromium's software renderer.
    "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
    "--window-size=900,650",
]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=180, **kw)
    if r.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {r.returncode}\n{r.stdout}\n{r.stderr}")
    return r


def browser(exe, profile, url, *mode):
    return subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *mode, url], capture_output=True,
                          text=True, timeout=120)


def orange_pixels(png):
    import matplotlib.image as mpimg
    import numpy as np
    img = mpimg.imread(png)[:, :, :3]  # floats in [0, 1]
    # The trunk: 0xe87d1e (0.91, 0.49, 0.12) under the lights: red high, green mid, blue low.
    r, g, b = img[:, :, 0], img[:, :, 1], img[:, :, 2]
    mask = (r > 0.55) & (g > 0.25) & (g < 0.75) & (b < 0.3) & (r - b > 0.4)
    # Leg links: 0x3b3b3b, dark grey.
    dark = (r < 0.35) & (g < 0.35) & (b < 0.35) & (abs(r - g) < 0.05) & (abs(g - b) < 0.05)
    # Only the 3D view (the gait strip and the bar are below it).
    height = img.shape[0] - 150
    mask[height:, :] = False
    dark[height:, :] = False
    ys, xs = np.nonzero(mask)
    return mask.sum(), (xs.mean() if len(xs) else 0.0, ys.mean() if len(ys) else 0.0), dark.sum()


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    walk, replay, config_dir, work = sys.argv[1:5]
    exe = chromium()
    if exe is None:
        print("SKIP: no Chromium on this machine (Debian's chromium; scripts/install-deps.sh installs it)")
        sys.exit(77)
    os.makedirs(work, exist_ok=True)
    # (The tripod on MCTS gaits, a cut budget: a trot does not carry it.)
    # And a MuJoCo run (walk --engine mujoco), where the build has MuJoCo.
    cases = [("quadruped.ini", "trot", 0.8, "ode"), ("tripod.ini", "mcts", 0.5, "ode"), ("hexapod.ini", "walk", 0.5, "ode")]
    if "this build has both" in " ".join(run([walk, "--help"]).stdout.split()):
        cases.append(("quadruped.ini", "trot", 0.8, "mujoco"))
    for robot, gait, vx, engine in cases:
        name = robot.split(".")[0] + ("" if engine == "ode" else "-" + engine)
        out = os.path.join(work, name)
        run([walk, "--robot", os.path.join(config_dir, robot), "--gait", gait, "--vx", str(vx), "--duration", "1.5",
             "--plan-iterations", "10", "--plan-rollouts", "3", "--engine", engine, "--out", out, "-q"])
        page = os.path.join(out, "replay.html")
        run([sys.executable, replay, os.path.join(out, "log.csv"), "-o", page])
        size = os.path.getsize(page)
        if not 0.5e6 < size < 5e6:
            sys.exit(f"FAIL: {name}: the page is {size} bytes")
        profile = os.path.join(work, "profile-" + name)
        url = "file://" + os.path.abspath(page)
        dom = browser(exe, profile, url + "#t=0.5&camera=fixed", "--dump-dom", "--virtual-time-budget=3000").stdout
        status = dom.split('id="status">', 1)[-1].split("<", 1)[0] if 'id="status">' in dom else ""
        legs = re.search(r"^count\s*=\s*(\d+)", open(os.path.join(config_dir, robot)).read(), re.M).group(1)
        if "ready=1" not in status or "errors=0" not in status or f"legs={legs}" not in status:
            sys.exit(f"FAIL: {name}: the page's status is '{status}' (want ready=1 errors=0 and its legs)")
        if f"engine {engine}" not in dom:
            sys.exit(f"FAIL: {name}: the page does not say the run's engine ({engine})")
        shots = []
        for t in (0.3, 1.4):
            png = os.path.join(work, f"{name}-{t}.png")
            r = browser(exe, profile, url + f"#t={t}&camera=fixed", f"--screenshot={png}", "--virtual-time-budget=3000")
            if not os.path.exists(png):
                sys.exit(f"FAIL: {name}: no screenshot at t = {t}\n{r.stderr[-2000:]}")
            shots.append(orange_pixels(png))
        (n0, c0, d0), (n1, c1, d1) = shots
        moved = ((c1[0] - c0[0]) ** 2 + (c1[1] - c0[1]) ** 2) ** 0.5
        print(f"{name}: {size / 1e6:.2f} MB page; trunk pixels {n0} and {n1}, moved {moved:.1f} px; link pixels {d0} and {d1}")
        if n0 < 300 or n1 < 300:
            sys.exit(f"FAIL: {name}: the trunk is not drawn (orange pixels {n0}, {n1})")
        if d0 < 100 or d1 < 100:
            sys.exit(f"FAIL: {name}: the legs are not drawn (link pixels {d0}, {d1})")
        if moved < 3.0:
            sys.exit(f"FAIL: {name}: the robot did not move between t = 0.3 and 1.4 s ({moved:.1f} px)")
    print("replay pages: drawn, moving, no console error")


if __name__ == "__main__":
    main()
