#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""make-sample-walk.py — writes samples/walk_cycle.bvh, a small synthetic walk for examples.

A biped of 18 joints (the root and 17) in centimetres (import with scale 0.01), 30 frames per second, 2 s: the hips
move forward along +z at 1.2 m/s with a small bob, the legs swing with a 1 Hz gait (hip, knee
and ankle angles from sines), the arms counter-swing. Not motion capture: the examples and the
docs use it because it is small, ours and deterministic.

    /usr/bin/python3 scripts/make-sample-walk.py > samples/walk_cycle.bvh
"""
import math

JOINTS = []  # (name, parent, offset, channels)


def joint(name, parent, offset, channels=("Zrotation", "Xrotation", "Yrotation"), end=None):
    JOINTS.append((name, parent, offset, channels, end))


joint("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"))
for side, sx in (("Left", 1), ("Right", -1)):
    joint(side + "UpLeg", "Hips", (sx * 9.0, -5.0, 0.0))
    joint(side + "Leg", side + "UpLeg", (0.0, -42.0, 0.0))
    joint(side + "Foot", side + "Leg", (0.0, -41.0, 0.0))
    joint(side + "ToeBase", side + "Foot", (0.0, -7.0, 12.0), end=(0.0, 0.0, 6.0))
joint("Spine", "Hips", (0.0, 10.0, 0.0))
joint("Neck", "Spine", (0.0, 45.0, 0.0))
joint("Head", "Neck", (0.0, 10.0, 0.0), end=(0.0, 18.0, 0.0))
for side, sx in (("Left", 1), ("Right", -1)):
    joint(side + "Arm", "Spine", (sx * 18.0, 40.0, 0.0))
    joint(side + "ForeArm", side + "Arm", (sx * 0.0, -28.0, 0.0))
    joint(side + "Hand", side + "ForeArm", (0.0, -26.0, 0.0), end=(0.0, -10.0, 0.0))

RATE, SECONDS = 30, 2.0


def frame_values(t):
    phase = 2 * math.pi * 1.0 * t
    values = {}
    values["Hips"] = [0.0, 93.0 + 1.5 * math.cos(2 * phase), 120.0 * t, 0.0, 0.0, 3.0 * math.sin(phase)]
    for side, offset in (("Left", 0.0), ("Right", math.pi)):
        p = phase + offset
        hip = -25.0 * math.sin(p)
        knee = 35.0 * max(0.0, math.sin(p + 0.6))
        ankle = -10.0 * math.sin(p - 0.4)
        values[side + "UpLeg"] = [0.0, hip, 0.0]
        values[side + "Leg"] = [0.0, knee, 0.0]
        values[side + "Foot"] = [0.0, ankle, 0.0]
        values[side + "ToeBase"] = [0.0, 0.0, 0.0]
        values[side + "Arm"] = [0.0, 20.0 * math.sin(p), 0.0]
        values[side + "ForeArm"] = [0.0, -15.0 - 10.0 * math.sin(p), 0.0]
        values[side + "Hand"] = [0.0, 0.0, 0.0]
    values["Spine"] = [0.0, 2.0, -4.0 * math.sin(phase)]
    values["Neck"] = [0.0, 0.0, 0.0]
    values["Head"] = [0.0, -2.0, 4.0 * math.sin(phase)]
    return values


def main():
    out = ["HIERARCHY"]
    children = {}
    for j in JOINTS:
        children.setdefault(j[1], []).append(j)

    def write(j, depth):
        name, _, offset, channels, end = j
        pad = "  " * depth
        out.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {name}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET {offset[0]:.2f} {offset[1]:.2f} {offset[2]:.2f}")
        out.append(f"{pad}  CHANNELS {len(channels)} {' '.join(channels)}")
        for c in children.get(name, []):
            write(c, depth + 1)
        if end is not None:
            out.append(pad + "  End Site")
            out.append(pad + "  {")
            out.append(f"{pad}    OFFSET {end[0]:.2f} {end[1]:.2f} {end[2]:.2f}")
            out.append(pad + "  }")
        out.append(pad + "}")

    write(JOINTS[0], 0)
    frames = int(RATE * SECONDS) + 1
    out.append("MOTION")
    out.append(f"Frames: {frames}")
    out.append(f"Frame Time: {1.0 / RATE:.6f}")
    order = []

    def collect(name):
        order.append(name)
        for c in children.get(name, []):
            collect(c[0])

    collect("Hips")
    for k in range(frames):
        v = frame_values(k / RATE)
        out.append(" ".join(f"{x:.4f}" for name in order for x in v[name]))
    print("\n".join(out))


if __name__ == "__main__":
    main()
