#!/usr/bin/env python3
"""Where a shooter's time and first shots go, read from `engine replay --format json` files.

    python3 docs/skill_shooter/first_shot.py POLICY ROWS [FOLDER] [-- ENGINE ARGS]

POLICY is a checkpoint or policy file, ROWS the `engine eval scenarios/eval_200.ron --policy
POLICY --time-limit 30 --out ROWS` file of it; each trial is replayed into FOLDER (default
/tmp/first_shot; about 3 MB per trial, 200 replays take 3-4 minutes on 2 cores) unless its JSON
is there already; ENGINE ARGS go to each `engine replay` (e.g. `--kick FILE`). Prints:
  - the timeouts by where the ball lies at the end and the time they spend in each phase;
  - the first shot's result by the ball's distance to the goal centre when it was struck;
  - the direction the first shot leaves in against the ball's sideways offset from the striking
    foot (the nearer ankle roll link, in the frame of the line from the ball to the goal centre,
    + to the left), when the ball first moves faster than 0.3 m/s.
"""
import collections
import csv
import json
import math
import os
import statistics as st
import subprocess
import sys

GOAL_X = 7.0
LEFT_FOOT, RIGHT_FOOT = 11, 12  # body indices of the ankle roll links in the replay JSON


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def replay(policy, index, folder, extra):
    path = os.path.join(folder, f"trial_{index}.json")
    if not os.path.exists(path):
        subprocess.run(
            ["target/release/engine", "replay", "scenarios/eval_200.ron", "--policy", policy,
             "--time-limit", "30", "--trial", str(index), "--out", path] + extra,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    with open(path) as f:
        return json.load(f)["steps"]


def where(ball):
    x, y = ball[0], ball[1]
    if x > GOAL_X:
        return "past the goal line"
    if abs(y) > 4.5:
        return "out at the side"
    if x > 5.5:
        return "in the field, x > 5.5"
    return "in the field"


def main():
    args, extra = sys.argv[1:], []
    if "--" in args:
        args, extra = args[:args.index("--")], args[args.index("--") + 1:]
    policy, rows = args[0], args[1]
    folder = args[2] if len(args) > 2 else "/tmp/first_shot"
    os.makedirs(folder, exist_ok=True)
    ends, phase_s = collections.Counter(), collections.Counter()
    shots = collections.defaultdict(collections.Counter)
    contacts = []
    for row in csv.DictReader(open(rows)):
        steps = replay(policy, int(row["index"]), folder, extra)
        first_shot_goal = row["outcome"] == "goal" and row["touches"] == "1"
        if row["outcome"] == "timeout":
            ends[where(steps[-1]["ball"])] += 1
            for a, b in zip(steps, steps[1:]):
                phase_s[a["phase"]] += b["t"] - a["t"]
        k = next((k for k, s in enumerate(steps) if s["touches"] >= 1), None)
        if k is None:
            shots["any"]["no touch"] += 1
            continue
        ball = steps[k]["ball"]
        band = min(int(math.hypot(GOAL_X - ball[0], ball[1]) // 3) * 3, 12)
        again = next((s for s in steps[k:] if s["touches"] >= 2), None)
        end = again or steps[-1]
        if first_shot_goal:
            result = "goal"
        elif row["outcome"] == "fall" and row["touches"] == "1":
            result = "fell after it"
        elif end["ball"][0] > GOAL_X:
            result = "past the goal line"
        elif abs(end["ball"][1]) > 4.5:
            result = "out at the side"
        else:
            result = "stayed in the field"
        shots[band][result] += 1
        m = next((m for m, s in enumerate(steps) if math.hypot(*s["ball_vel"][:2]) > 0.3), None)
        if not m:
            continue
        b = steps[m - 1]["ball"]
        shot = math.atan2(-b[1], GOAL_X - b[0])
        feet = [steps[m - 1]["bodies"][LEFT_FOOT], steps[m - 1]["bodies"][RIGHT_FOOT]]
        foot = min(feet, key=lambda f: math.hypot(f[0] - b[0], f[1] - b[1]))
        dx, dy = b[0] - foot[0], b[1] - foot[1]
        lateral = -math.sin(shot) * dx + math.cos(shot) * dy
        v = steps[min(m + 10, len(steps) - 1)]["ball_vel"]
        error = math.degrees(wrap(math.atan2(v[1], v[0]) - shot))
        contacts.append((foot is feet[0], lateral, error, first_shot_goal))
    timeouts = sum(ends.values())
    print(f"timeouts {timeouts}: " + ", ".join(f"{k} {v}" for k, v in ends.most_common()))
    print("seconds per timeout in each phase: " + ", ".join(
        f"{k} {v / max(timeouts, 1):.1f}" for k, v in sorted(phase_s.items())))
    print("first shot by the ball's distance to the goal centre (m):")
    for band in sorted(k for k in shots if k != "any"):
        print(f"  {band}-{band + 3}: " + ", ".join(f"{k} {v}" for k, v in shots[band].most_common()))
    print(f"  no touch: {shots['any']['no touch']}")
    for left in (True, False):
        c = [t for t in contacts if t[0] == left]
        if c:
            print(f"{'left' if left else 'right'} foot strikes {len(c)}: ball offset "
                  f"{st.mean(t[1] for t in c):+.3f} m (sd {st.pstdev(t[1] for t in c):.3f}), "
                  f"direction error {st.mean(t[2] for t in c):+.1f} deg "
                  f"(sd {st.pstdev(t[2] for t in c):.1f}), goals {sum(t[3] for t in c)}")
    for lo, hi in [(-1, -0.1), (-0.1, -0.05), (-0.05, 0), (0, 0.05), (0.05, 0.1), (0.1, 1)]:
        c = [t for t in contacts if lo <= t[1] < hi]
        if c:
            print(f"  offset {lo:+.2f}..{hi:+.2f} m: {len(c)} strikes, direction error mean "
                  f"{st.mean(t[2] for t in c):+.1f}, |mean| {st.mean(abs(t[2]) for t in c):.1f} deg, "
                  f"goals {sum(t[3] for t in c)}")


if __name__ == "__main__":
    main()
