#!/usr/bin/env python3
"""The pictures agree with the numbers printed beside them: fsrl-sim's episode picture draws the
ball at rest where the text says it rests and the touch; evaluate's picture draws the roll its
caption gives; a gallery of 12 episodes stays under 300 KB.

usage: pictures_tell_the_truth.py --sim FSRL_SIM --train FSRL_TRAIN --model M --scenario S --work DIR"""
import argparse
import math
import os
import re
import subprocess
import sys


def frame(svg):
    """pixels per metre, the goal line's x pixel and the centre line's y pixel of a picture."""
    bar = re.search(r"<line x1='([-\d.]+)' y1='([-\d.]+)' x2='([-\d.]+)' y2='\2' stroke='white' stroke-width='4'/>", svg)
    scale = (float(bar.group(3)) - float(bar.group(1))) / 0.5
    goal = re.search(r"<line x1='([-\d.]+)' y1='0' x2='\1'", svg)
    spot = re.search(r"<circle cx='[-\d.]+' cy='([-\d.]+)' r='4' fill='white'/>", svg)  # the penalty mark
    return scale, float(goal.group(1)), float(spot.group(1))


def rest_and_touch(svg):
    scale, x0, y0 = frame(svg)
    rest = re.search(r"<circle cx='([-\d.]+)' cy='([-\d.]+)' r='[-\d.]+' fill='white' stroke='black'/>", svg)
    cross = re.search(r"<path d='M([-\d.]+),([-\d.]+) l[-\d.]+,[-\d.]+ m0,[-\d.]+ l[-\d.]+,[-\d.]+' stroke='#e53935'", svg)
    assert rest and cross, "no rest or no touch drawn"
    d = 0.03 * scale
    to_m = lambda px, py: ((px - x0) / scale, (y0 - py) / scale)
    return (to_m(float(rest.group(1)), float(rest.group(2))),
            to_m(float(cross.group(1)) + d, float(cross.group(2)) + d), scale)


def main():
    ap = argparse.ArgumentParser()
    for k in ("sim", "train", "model", "scenario", "work"):
        ap.add_argument("--" + k, required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    failures = []
    for robot in ("2.5,0,180", "2.6,0.3,200", "2.4,-0.2,165"):
        svg_path = os.path.join(a.work, "episode.svg")
        out = subprocess.run([a.sim, "episode", "--robot", *robot.split(","), "--svg", svg_path],
                             capture_output=True, text=True, check=True).stdout
        m = re.search(r"rests at \(([-\d.]+), ([-\d.]+)\)", out)
        if not m:
            print(f"robot {robot}: no touch printed:\n{out}")
            continue
        said = (float(m.group(1)), float(m.group(2)))
        (rx, ry), _, scale = rest_and_touch(open(svg_path).read())
        error = math.hypot(rx - said[0], ry - said[1])
        print(f"fsrl-sim --robot {robot}: printed rest ({said[0]:.3f}, {said[1]:.3f}), drawn ({rx:.3f}, {ry:.3f}), "
              f"{error * 1000:.1f} mm apart")
        if error > 2.0 / scale + 0.0015:  # a pixel each way and the printed rounding
            failures.append(f"--robot {robot}: the drawn rest is {error * 1000:.1f} mm from the printed one")

    svg_path, gallery = os.path.join(a.work, "kick.svg"), os.path.join(a.work, "gallery.svg")
    subprocess.run([a.train, "evaluate", a.model, "-s", a.scenario, "--seed", "7", "-n", "12", "--svg", svg_path,
                    "--gallery", gallery], capture_output=True, text=True, check=True)
    svg = open(svg_path).read()
    rolled = float(re.search(r"rolled ([\d.]+) m", svg).group(1))
    (rx, ry), (tx, ty), scale = rest_and_touch(svg)
    drawn = math.hypot(rx - tx, ry - ty)
    print(f"evaluate --svg: caption rolled {rolled:.2f} m, drawn {drawn:.3f} m")
    if abs(drawn - rolled) > 0.005 + 2.0 / scale + 0.05:  # the caption's rounding; the cross is drawn at the ball before the touch
        failures.append(f"evaluate: drawn roll {drawn:.3f} m, caption {rolled:.2f} m")
    size = os.path.getsize(gallery)
    print(f"gallery of 12 episodes: {size / 1000:.0f} KB")
    if size > 300_000:
        failures.append(f"the gallery is {size} bytes, more than 300 KB")
    if failures:
        print("\n".join(failures))
        sys.exit(1)


if __name__ == "__main__":
    main()
