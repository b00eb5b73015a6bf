#!/usr/bin/env python3
"""fake_needlesteer.py - minimal pyigtl CLIENT standing in for needlesteer.

Connects to pyigtl_rig.py (or any peer speaking the same protocol), reads
NeedleTipToReference and NeedleBaseToRobot, and sends
"seq=<n> speed=<v> roll=<r>" STRINGs (device NeedleCommand) at 20 Hz.
Bang-bang steering: whenever the tracked y passes +band (and the bevel still
points to +y) or -band (bevel to -y) the target roll is advanced by pi.
Stops (speed 0) once the tracked z reaches --target-z, then keeps sending
speed 0 until --linger seconds have passed, then exits.

Fault injection for dead-man tests: --silent-after S stops sending commands
after S s but keeps the connection open (and keeps reading).

Prints a JSON summary line to stdout at exit.
"""
import argparse
import json
import math
import sys
import time

import pyigtl


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=18944)
    p.add_argument("--speed", type=float, default=5.0)
    p.add_argument("--band", type=float, default=0.5)
    p.add_argument("--target-z", type=float, default=30.0)
    p.add_argument("--linger", type=float, default=1.0, help="seconds to keep sending speed 0 after target")
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--silent-after", type=float, default=None)
    p.add_argument("--verbose", action="store_true")
    a = p.parse_args()

    client = pyigtl.OpenIGTLinkClient(host=a.host, port=a.port)
    t0 = time.time()
    while not client.is_connected():
        if time.time() - t0 > 10:
            print("could not connect", file=sys.stderr)
            return 2
        time.sleep(0.01)
    t0 = time.time()
    seq = 0
    roll = 0.0
    speed = a.speed
    tip = None  # (timestamp, y, z)
    base = None  # (timestamp, d, roll)
    n_tip = n_base = 0
    flips = 0
    reached_at = None
    max_abs_y = 0.0
    next_send = time.time()
    last_tip_ts = None
    while True:
        now = time.time()
        if now - t0 > a.timeout:
            print("timeout", file=sys.stderr)
            break
        for m in client.get_latest_messages():
            if m.device_name == "NeedleTipToReference":
                n_tip += 1
                tip = (m.timestamp, float(m.matrix[1, 3]), float(m.matrix[2, 3]))
            elif m.device_name == "NeedleBaseToRobot":
                n_base += 1
                base = (m.timestamp, float(m.matrix[2, 3]), math.atan2(m.matrix[1, 0], m.matrix[0, 0]))
        changed = False
        if tip is not None and tip[0] != last_tip_ts:
            last_tip_ts = tip[0]
            _, y, z = tip
            max_abs_y = max(max_abs_y, abs(y))
            bevel = 1.0 if math.cos(roll) >= 0 else -1.0
            if reached_at is None and ((y > a.band and bevel > 0) or (y < -a.band and bevel < 0)):
                roll += math.pi
                flips += 1
                changed = True
            if reached_at is None and z >= a.target_z:
                reached_at = now
                speed = 0.0
                changed = True
                if a.verbose:
                    print("reached z=%.3f at t=%.3f" % (z, now - t0), file=sys.stderr)
        silent = a.silent_after is not None and now - t0 >= a.silent_after
        if not silent and (changed or now >= next_send):
            seq += 1
            msg = pyigtl.StringMessage("seq=%d speed=%.3f roll=%.6f" % (seq, speed, roll),
                                       device_name="NeedleCommand")
            client.send_message(msg, wait=False)
            next_send = now + 0.05
        if reached_at is not None and now - reached_at >= a.linger:
            break
        time.sleep(0.002)
    client.stop()
    print(json.dumps({"sent": seq, "flips": flips, "tip_msgs": n_tip, "base_msgs": n_base,
                      "reached_after_s": None if reached_at is None else round(reached_at - t0, 3),
                      "last_tip": tip, "last_base": base, "max_abs_tracked_y": round(max_abs_y, 4)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
