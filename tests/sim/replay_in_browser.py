#!/usr/bin/env python3
"""The 3-D replays in a real browser (headless Chromium, offline): fsrl-sim's page and evaluate's
gallery load without a console error and make no network request; the page's frames are the
simulator's samples to float32 (its own frame count, the ball and each foot at several frames,
against fsrl-sim --csv); at the touch the ball's pixels lie next to the kicking foot's; a kick's
episode takes at most 1 MB per simulated minute beside the viewer's fixed part, and a gallery of
12 episodes at most 3 MB in all; train's report.html shows its trials, its curves and the
picked model's validation episodes, also without an error or a request.

usage: replay_in_browser.py --sim FSRL_SIM --train FSRL_TRAIN --model M --scenario S --work DIR
                            [--picture PNG]   (also: a screenshot of the kick for the docs)"""
import argparse
import colorsys
import csv
import os
import subprocess
import sys

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cdp_browser import Browser  # noqa: E402

FAILURES = []


def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what)
    if not ok:
        FAILURES.append(what)


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited with {r.returncode}:\n{r.stdout}\n{r.stderr}")
    return r.stdout


def masks(png, hide):
    """Boolean masks of the ball's (orange) and each foot's (blue, red) pixels, outside `hide`."""
    rgb = np.asarray(Image.open(png).convert("RGB"), dtype=np.float64) / 255
    hsv = np.vectorize(colorsys.rgb_to_hsv, otypes=[float, float, float])(rgb[..., 0], rgb[..., 1], rgb[..., 2])
    h, s, v = hsv[0] * 360, hsv[1], hsv[2]
    shown = np.ones(h.shape, bool)
    for left, top, right, bottom in hide:
        shown[max(0, int(top)):int(bottom) + 1, max(0, int(left)):int(right) + 1] = False
    strong = (s > 0.7) & (v > 0.3) & shown
    return {"ball": strong & (h > 18) & (h < 38), "left_foot": strong & (h > 195) & (h < 215),
            "right_foot": strong & ((h > 354) | (h < 6))}


def nearest_gap(a, b):
    """The smallest distance in pixels between a pixel of mask a and one of mask b."""
    pa, pb = np.argwhere(a), np.argwhere(b)
    if len(pa) == 0 or len(pb) == 0:
        return float("inf")
    best = float("inf")
    for chunk in np.array_split(pa, max(1, len(pa) // 256)):
        d = np.sqrt(((chunk[:, None, :] - pb[None, :, :]) ** 2).sum(-1)).min()
        best = min(best, d)
    return best


def viewer_size(path):
    """Bytes of the page's fixed part: the compressed viewer (three.js and the page's code)."""
    text = open(path, encoding="utf-8").read()
    start = text.index('<script id="fsrl-viewer" type="application/octet-stream">')
    return text.index("</script>", start) - start


def same_as_float32(page, truth):
    return all(np.float32(p) == np.float32(t) for p, t in zip(page, truth))


def open_page(browser, path):
    url = "file://" + os.path.abspath(path)
    browser.open(url)
    browser.wait_for("typeof window.fsrlReplay !== 'undefined'")
    browser.js("fsrlReplay.ready")
    return url


def main():
    ap = argparse.ArgumentParser()
    for k in ("sim", "train", "model", "scenario", "work"):
        ap.add_argument("--" + k, required=True)
    ap.add_argument("--picture")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    page, samples = os.path.join(a.work, "kick.html"), os.path.join(a.work, "kick.csv")
    run([a.sim, "episode", "--svg", os.path.join(a.work, "kick.svg"), "--html", page, "--csv", samples])
    with open(samples, newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    duration = rows[-1]["time"] - rows[0]["time"]
    size, viewer = os.path.getsize(page), viewer_size(page)
    check(size - viewer <= 1e6 * duration / 60,
          f"fsrl-sim's page: {size / 1e3:.0f} kB for {duration:.2f} s simulated: the viewer (three.js and the page's "
          f"code, compressed) {viewer / 1e3:.0f} kB, the episode {(size - viewer) / 1e3:.0f} kB, "
          f"{(size - viewer) / 1e6 / (duration / 60):.2f} MB per simulated minute (at most 1)")

    browser = Browser()
    try:
        url = open_page(browser, page)
        n = browser.js("fsrlReplay.frameCount()")
        check(n == len(rows), f"the page holds {n} frames, the simulator's samples are {len(rows)}")
        touches = browser.js("fsrlReplay.touches()")
        check(len(touches) == 1, f"one touch in the page ({len(touches)})")
        touch_frame = min(range(len(rows)), key=lambda i: abs(rows[i]["time"] - touches[0]["time"]))
        for i in sorted({0, n // 4, n // 2, touch_frame, n - 1}):
            f, r = browser.js(f"fsrlReplay.frame({i})"), rows[i]
            for name in ("ball", "left_foot", "right_foot"):
                truth = [r[f"{name}_{c}"] for c in "xyz"]
                check(same_as_float32(f[name], truth), f"frame {i}: {name} {f[name]} is the simulator's {truth} in float32")
            check(np.float32(f["time"]) == np.float32(r["time"]), f"frame {i}: time {f['time']} is {r['time']}")

        # At the touch, from above: the ball drawn against the kicking foot.
        browser.js(f"fsrlReplay.seekFrame({touch_frame}); fsrlReplay.camera('above')")
        shot = os.path.join(a.work, "touch_above.png")
        browser.screenshot(shot)
        hide = browser.js("['panel', 'bar'].map((id) => { const r = document.getElementById(id).getBoundingClientRect();"
                          " return [r.left, r.top, r.right, r.bottom]; })")
        m = masks(shot, hide)
        foot = touches[0]["foot"] + "_foot"
        for name in ("ball", "left_foot", "right_foot"):
            check(m[name].sum() > 50, f"the {name} is drawn ({m[name].sum()} pixels)")
        gap = nearest_gap(m["ball"], m[foot])
        check(gap <= 4, f"at the touch the ball's pixels lie next to the {foot}'s ({gap:.1f} px apart)")
        # The page's own projection of the ball's centre falls on the ball's pixels (part of the
        # ball may be hidden behind the foot, so not necessarily at their centroid).
        screen = browser.js("fsrlReplay.screen()")
        ys, xs = np.nonzero(m["ball"])
        x, y = screen["ball"]
        check(xs.min() - 2 <= x <= xs.max() + 2 and ys.min() - 2 <= y <= ys.max() + 2,
              f"the page projects the ball's centre ({x:.1f}, {y:.1f}) onto its pixels "
              f"(x {xs.min()} to {xs.max()}, y {ys.min()} to {ys.max()})")
        if a.picture:
            browser.js("fsrlReplay.camera('behind')")
            browser.screenshot(a.picture)
        errors = browser.errors()
        check(not errors, "no console error: " + "; ".join(errors))
        others = [u for u in browser.requests() if u != url]
        check(not others, f"no network request but the page itself ({others[:5]})")

        # evaluate's gallery: 12 episodes, each selectable.
        gallery = os.path.join(a.work, "gallery.html")
        run([a.train, "evaluate", a.model, "--scenario", a.scenario, "-n", "12", "--seed", "7", "--html", gallery])
        size = os.path.getsize(gallery)
        check(size <= 3e6, f"the gallery of 12 episodes: {size / 1e6:.2f} MB (at most 3)")
        browser.events.clear()
        url = open_page(browser, gallery)
        check(browser.js("fsrlReplay.episodes()") == 12, "the gallery holds 12 episodes")
        browser.js("fsrlReplay.select(11)")
        check(browser.js("fsrlReplay.frameCount()") > 10, "its last episode plays")
        errors = browser.errors()
        check(not errors, "the gallery: no console error: " + "; ".join(errors))
        others = [u for u in browser.requests() if u != url]
        check(not others, f"the gallery: no network request but the page itself ({others[:5]})")

        # train's report.html: the trials, the curves, the picked model's validation replays.
        run_dir = os.path.join(a.work, "train")
        run([a.train, "train", a.scenario, "--trials", "2", "--episodes", "60", "-o", run_dir, "-q", "--overwrite"])
        report = os.path.join(run_dir, "report.html")
        browser.events.clear()
        url = open_page(browser, report)
        check(browser.js("fsrlReplay.episodes()") == 4, "the report replays 4 validation episodes")
        text = browser.js("document.body.innerText")
        check("model.h5" in text and "The scenario" in text and "inwalk_kick_common" in text,
              "the report names the picked trial and shows the scenario")
        check(browser.js("document.querySelector('img') && document.querySelector('img').naturalWidth > 0"),
              "the report shows the learning curves")
        errors = browser.errors()
        check(not errors, "the report: no console error: " + "; ".join(errors))
        others = [u for u in browser.requests() if u != url and not u.startswith("data:")]
        check(not others, f"the report: no network request but the page itself ({others[:5]})")
    finally:
        browser.close()
    if FAILURES:
        sys.exit(f"{len(FAILURES)} checks failed")
    print("all checks passed")


if __name__ == "__main__":
    main()
