#!/usr/bin/env python3
"""check_rig.py - self-test of pyigtl_rig.py (and fake_needlesteer.py).

Starts the rig on a free port for each scenario and talks to it with a raw
socket client that decodes every message with pyigtl's parser (no per-device
coalescing, CRC checked).  Prints one line per check and a closing
'N passed, N failed' line; exit 1 on any failure.  About 25 s.

Usage: .venv/bin/python check_rig.py [-k NAME]
"""
import argparse
import json
import math
import os
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

import pyigtl
from pyigtl.messages import CRC64, MessageBase

HERE = os.path.dirname(os.path.abspath(__file__))
PY = sys.executable
RESULTS = []


def check(name, cond, detail=""):
    RESULTS.append(bool(cond))
    print("%s %s %s" % ("PASS" if cond else "FAIL", name, detail), flush=True)


class Rig:
    def __init__(self, *extra, tmp):
        self.tmp = tmp
        self.log = os.path.join(tmp, "rig.jsonl")
        pf = os.path.join(tmp, "port")
        if os.path.exists(pf):
            os.remove(pf)
        self.proc = subprocess.Popen(
            [PY, os.path.join(HERE, "pyigtl_rig.py"), "--port", "0", "--port-file", pf,
             "--log", self.log, "--duration", "30", *extra],
            stdout=subprocess.PIPE, stderr=open(os.path.join(tmp, "rig.err"), "w"), text=True)
        for _ in range(100):
            if os.path.exists(pf):
                break
            time.sleep(0.05)
        self.port = int(open(pf).read())

    def finish(self):
        self.proc.send_signal(signal.SIGTERM)
        out, _ = self.proc.communicate(timeout=10)
        self.summary = json.loads(out.strip().splitlines()[-1])
        self.events = [json.loads(line) for line in open(self.log)]
        return self.summary


class RawClient:
    """Raw OpenIGTLink client: records (recv_time, header_fields, crc_ok, message)."""

    def __init__(self, port):
        self.sock = socket.create_connection(("127.0.0.1", port))
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.msgs = []
        self.lock = threading.Lock()
        self.closed = False
        self.t = threading.Thread(target=self._rx, daemon=True)
        self.t.start()

    def _rx(self):
        buf = b""
        H = MessageBase.IGTL_HEADER_SIZE
        while True:
            try:
                chunk = self.sock.recv(65536)
            except OSError:
                break
            if not chunk:
                break
            buf += chunk
            while len(buf) >= H:
                f = MessageBase.parse_header(buf[:H])
                n = f["body_size"]
                if len(buf) < H + n:
                    break
                crc = struct.unpack("> Q", buf[50:58])[0]
                body = buf[H:H + n]
                buf = buf[H + n:]
                m = MessageBase.create_message(f["message_type"])
                m.unpack(f, body)
                f["body_len"] = n
                with self.lock:
                    self.msgs.append((time.time(), f, CRC64(body) == crc, m))
        self.closed = True

    def send(self, msg):
        self.sock.sendall(msg.pack() if hasattr(msg, "pack") else msg)

    def cmd(self, seq, speed, roll):
        self.send(pyigtl.StringMessage("seq=%d speed=%.3f roll=%.6f" % (seq, speed, roll),
                                       device_name="NeedleCommand"))

    def get(self, device):
        with self.lock:
            return [x for x in self.msgs if x[1]["device_name"] == device]

    def close(self):
        self.sock.close()


def stream_cmds(cl, speed, roll, secs, seq0=1, period=0.05):
    seq = seq0
    end = time.time() + secs
    while time.time() < end:
        cl.cmd(seq, speed, roll)
        seq += 1
        time.sleep(period)
    return seq


def theta_of(m):
    return math.atan2(m.matrix[1, 2], m.matrix[2, 2])


def roll_of(m):
    return math.atan2(m.matrix[1, 0], m.matrix[0, 0])


# --------------------------------------------------------------------------
def t_geometry(tmp):
    """straight insertion at clamped speed, exact-arc geometry, noise statistics, rates"""
    kappa = 0.003
    rig = Rig("--rotation-speed", "inf", "--noise", "0.08", "--seed", "7", "--curvature", str(kappa), tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.3)
    t_cmd = time.time()
    stream_cmds(cl, 25.0, 0.0, 3.0)  # 25 mm/s is clamped to 10
    time.sleep(0.2)
    cl.close()
    s = rig.finish()
    tips = cl.get("NeedleTipToReference")
    bases = cl.get("NeedleBaseToRobot")
    check("geometry: all messages CRC ok, header v1, 48-byte TRANSFORM bodies",
          all(c and f["header_version"] == 1 and f["body_len"] == 48 and f["message_type"] == "TRANSFORM"
              for _, f, c, _ in tips + bases), "(%d tip, %d base)" % (len(tips), len(bases)))
    dts = [b[3].timestamp - a[3].timestamp for a, b in zip(tips, tips[1:])]
    check("geometry: tracker period 0.05 s", dts and all(abs(d - 0.05) < 1e-3 for d in dts),
          "(min %.4f max %.4f)" % (min(dts), max(dts)))
    dbs = [b[3].timestamp - a[3].timestamp for a, b in zip(bases, bases[1:])]
    check("geometry: robot period 0.02 s", all(abs(d - 0.02) < 1e-3 for d in dbs),
          "(min %.4f max %.4f, n=%d)" % (min(dbs), max(dbs), len(bases)))
    lat = [rt - m.timestamp for rt, _, _, m in tips]
    check("geometry: tip timestamp = acquisition, received within 100 ms",
          all(-0.001 < x < 0.1 for x in lat), "(max latency %.4f s)" % max(lat))
    z0 = tips[0][3].matrix[2, 3]
    check("geometry: first tip at depth >= 5 mm (pre-insertion)", 5.0 <= z0 + 1e-3 < 5.0 + 10 * 0.05 + 0.1,
          "(z=%.3f)" % z0)
    # robot: speed clamp from d(t) slope while moving
    mov = [(m.timestamp, m.matrix[2, 3]) for _, _, _, m in bases if 1.0 < m.matrix[2, 3] < 25.0]
    slope = (mov[-1][1] - mov[0][1]) / (mov[-1][0] - mov[0][0])
    check("geometry: speed clamped to max 10 mm/s", abs(slope - 10.0) < 0.01, "(d slope %.4f mm/s)" % slope)
    b = bases[-1][3].matrix
    check("geometry: base transform = (0,0,d), identity rotation at roll 0",
          abs(b[0, 3]) < 1e-6 and abs(b[1, 3]) < 1e-6 and abs(b[0, 0] - 1) < 1e-6 and abs(b[2, 2] - 1) < 1e-6,
          "(d=%.3f)" % b[2, 3])
    res, zerr, orth = [], 0.0, 0.0
    for _, _, _, m in tips:
        th = theta_of(m)
        R = m.matrix[:3, :3]
        orth = max(orth, abs(R[0, 0] - 1), abs(R[0, 1]), abs(R[0, 2]), abs(R[1, 0]), abs(R[2, 0]),
                   abs(R[1, 1] - R[2, 2]), abs(R[1, 2] + R[2, 1]), abs(m.matrix[0, 3]))
        zerr = max(zerr, abs(m.matrix[2, 3] - math.sin(th) / kappa))
        res.append(m.matrix[1, 3] - (1 - math.cos(th)) / kappa)
    mean = sum(res) / len(res)
    std = math.sqrt(sum((r - mean) ** 2 for r in res) / (len(res) - 1))
    check("geometry: tip rotation = Rx(-theta), x = 0", orth < 1e-6, "(max dev %.2e)" % orth)
    check("geometry: z = sin(theta)/kappa (exact arc)", zerr < 2e-3, "(max err %.2e mm)" % zerr)
    check("geometry: y noise ~ N(0, 0.08^2)", abs(mean) < 0.05 and 0.055 < std < 0.105,
          "(n=%d mean %.4f std %.4f)" % (len(res), mean, std))
    th_end = theta_of(tips[-1][3])
    d_end = [m for _, _, _, m in bases if m.timestamp <= tips[-1][3].timestamp + 1e-6][-1].matrix[2, 3]
    check("geometry: theta = kappa * d", abs(th_end - kappa * d_end) < 2e-4,
          "(theta %.5f, kappa*d %.5f)" % (th_end, kappa * d_end))
    check("geometry: summary", s["commands_received"] > 50 and s["max_speed_seen"] == 25.0
          and s["max_speed_applied"] == 10.0 and s["malformed_commands"] == 0, json.dumps(s))
    return t_cmd


def t_roll(tmp):
    """roll slews at 15.708 rad/s; bevel flips when cos(roll) < 0"""
    rig = Rig(tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.2)
    t_cmd = time.time()
    stream_cmds(cl, 0.0, math.pi, 0.6)
    cl.close()
    rig.finish()
    bases = [(m.timestamp - t_cmd, roll_of(m), m.matrix[2, 3]) for _, _, _, m in cl.get("NeedleBaseToRobot")]
    mid = [r for t, r, _ in bases if 0.03 < t < 0.17]
    slope_ok = all(abs(r - 15.708 * t) < 0.2 for t, r, _ in bases if 0.03 < t < 0.17)
    done = [t for t, r, _ in bases if abs(abs(r) - math.pi) < 1e-5]
    check("roll: slews at ~15.7 rad/s to pi in ~0.2 s", mid and slope_ok and done and 0.19 < done[0] < 0.3,
          "(reached pi at %.3f s after command)" % (done[0] if done else -1))
    check("roll: no insertion at speed 0", all(d == 0 for _, _, d in bases))


def t_flip_curve(tmp):
    """bevel flip: after roll pi, theta decreases (curves toward -y)"""
    rig = Rig("--rotation-speed", "inf", "--noise", "0", tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.2)
    seq = stream_cmds(cl, 10.0, 0.0, 1.5)
    stream_cmds(cl, 10.0, math.pi, 1.0, seq0=seq)
    cl.close()
    s = rig.finish()
    th = [theta_of(m) for _, _, _, m in cl.get("NeedleTipToReference")]
    peak = max(th)
    check("flip: theta rises then falls after roll=pi",
          th.index(peak) < len(th) - 5 and th[-1] < peak - 0.02 and s["flips"] == 1,
          "(peak %.4f end %.4f flips %d)" % (peak, th[-1], s["flips"]))


def t_malformed(tmp):
    rig = Rig(tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.2)
    S = lambda txt: pyigtl.StringMessage(txt, device_name="NeedleCommand")  # noqa: E731
    for txt in ["seq=x speed=1 roll=0", "seq=1 speed=1", "seq=1 speed=1e3 roll=0",
                "seq=1  speed=1 roll=0", "seq=1 speed=1 roll=0 ", "seq=1 speed=nan roll=0"]:
        cl.send(S(txt))
    utf8 = bytearray(S("seq=2 speed=1 roll=0").pack())  # encoding 106 instead of 3
    body = bytearray(utf8[58:])
    body[0:2] = struct.pack("> H", 106)
    utf8[50:58] = struct.pack("> Q", CRC64(bytes(body)))
    utf8[58:] = body
    cl.send(bytes(utf8))
    bad = bytearray(S("seq=3 speed=9 roll=0").pack())  # CRC broken
    bad[-1] ^= 0x01
    cl.send(bytes(bad))
    cl.send(pyigtl.StringMessage("hello", device_name="SomethingElse"))
    cl.send(pyigtl.TransformMessage(device_name="NeedleCommand"))
    v2 = S("seq=4 speed=2.5 roll=0.5")
    v2.header_version = 2
    v2.metadata = {"k": "v"}
    cl.send(v2)  # header v2 with metadata is accepted
    time.sleep(0.3)
    cl.close()
    s = rig.finish()
    cmds = [e for e in rig.events if e["event"] == "command"]
    check("malformed: 6 bad texts + encoding 106 + TRANSFORM named NeedleCommand counted",
          s["malformed_commands"] == 8, "(%d)" % s["malformed_commands"])
    check("malformed: CRC failure dropped", s["crc_failures"] == 1)
    check("malformed: other device ignored", s["other_messages"] == 1)
    check("malformed: connection survives; v2 STRING with metadata accepted",
          len(cmds) == 1 and cmds[0]["seq"] == 4 and cmds[0]["header_version"] == 2 and s["max_speed_seen"] == 2.5,
          json.dumps(cmds))


def t_deadman_silent(tmp):
    rig = Rig("--rotation-speed", "inf", tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.2)
    stream_cmds(cl, 5.0, 0.0, 1.0)
    t_last = time.time()
    time.sleep(1.5)  # connection stays open
    cl.close()
    rig.finish()
    last = [e for e in rig.events if e["event"] == "command"][-1]["t"]
    dm = [e for e in rig.events if e["event"] == "state" and e["what"] == "deadman"]
    check("deadman (silent, connected): tripped 0.5 s after last command",
          len(dm) == 1 and abs(dm[0]["t"] - last - 0.5) < 1e-3, "(%.4f s)" % (dm[0]["t"] - last if dm else -1))
    after = [m.matrix[2, 3] for _, _, _, m in cl.get("NeedleBaseToRobot") if m.timestamp > dm[0]["t"] + 0.001]
    check("deadman (silent, connected): robot depth frozen afterwards",
          after and max(after) - min(after) < 1e-6 and abs(after[0] - dm[0]["d"]) < 1e-4,
          "(d=%.3f, %d samples)" % (after[0], len(after)))
    _ = t_last


def t_stop_tracker(tmp):
    rig = Rig("--stop-tracker-after", "1.5", tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.2)
    stream_cmds(cl, 5.0, 0.0, 2.5)
    cl.close()
    s = rig.finish()
    ev = {e["what"]: e for e in rig.events if e["event"] == "state"}
    first_move = [e for e in rig.events if e["event"] == "state" and e["what"] == "speed"][0]["t"]
    tips = cl.get("NeedleTipToReference")
    last_tip = tips[-1][3].timestamp
    check("stop-tracker: tracker_stopped event 1.5 s after first movement",
          "tracker_stopped" in ev and abs(ev["tracker_stopped"]["t"] - first_move - 1.5) < 1e-6 and s["tracker_stopped"],
          "(%.3f s)" % (ev["tracker_stopped"]["t"] - first_move))
    check("stop-tracker: no tip after that, robot keeps moving",
          last_tip < ev["tracker_stopped"]["t"] and cl.get("NeedleBaseToRobot")[-1][3].matrix[2, 3] > 11.0,
          "(last tip %.3f s after first move, final d %.2f)" % (last_tip - first_move,
                                                               cl.get("NeedleBaseToRobot")[-1][3].matrix[2, 3]))


def t_e2e(tmp):
    """fake_needlesteer end to end, then kill -9 mid-run for the dead-man"""
    rig = Rig("--exit-on-disconnect", tmp=tmp)
    out = subprocess.run([PY, os.path.join(HERE, "fake_needlesteer.py"), "--port", str(rig.port)],
                         capture_output=True, text=True, timeout=30)
    s = rig.finish()
    c = json.loads(out.stdout.strip().splitlines()[-1])
    check("e2e: fake_needlesteer reaches z=30 in ~6 s",
          c["reached_after_s"] is not None and 5.5 < c["reached_after_s"] < 7.0 and 30 <= s["z"] < 31,
          "(reached after %s s; rig z=%.2f y=%.3f flips=%d cmds=%d)" % (c["reached_after_s"], s["z"], s["y"],
                                                                       s["flips"], s["commands_received"]))
    check("e2e: |y| stays small", abs(s["y"]) < 1.2 and c["max_abs_tracked_y"] < 1.5,
          "(final y %.3f, max tracked |y| %.3f)" % (s["y"], c["max_abs_tracked_y"]))


def t_e2e_kill(tmp):
    rig = Rig(tmp=tmp)
    p = subprocess.Popen([PY, os.path.join(HERE, "fake_needlesteer.py"), "--port", str(rig.port)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(3.0)
    p.kill()
    p.wait()
    time.sleep(1.0)
    rig.finish()
    ev = rig.events
    last = [e for e in ev if e["event"] == "command"][-1]["t"]
    dm = [e for e in ev if e["event"] == "state" and e["what"] == "deadman"]
    disc = [e for e in ev if e["event"] == "state" and e["what"] == "disconnected"]
    check("e2e-kill: client kill -9 -> disconnect seen, speed 0 exactly 0.5 s after last command",
          disc and dm and dm[0]["speed"] == 0 and abs(dm[0]["t"] - last - 0.5) < 1e-3,
          "(disconnect +%.3f s, deadman +%.3f s after last command, d=%.2f)" %
          (disc[0]["t"] - last, dm[0]["t"] - last, dm[0]["d"]))
    ex = [e for e in ev if e["event"] == "state" and e["what"] == "exit"][0]
    check("e2e-kill: needle did not move after the dead-man", abs(ex["d"] - dm[0]["d"]) < 1e-9)


def t_reconnect(tmp):
    rig = Rig(tmp=tmp)
    a = RawClient(rig.port)
    time.sleep(0.3)
    a.close()
    time.sleep(0.2)
    b = RawClient(rig.port)
    time.sleep(0.3)
    b.close()
    s = rig.finish()
    nb = b.get("NeedleBaseToRobot")
    check("reconnect: second client served, no stale backlog",
          s["connections"] == 2 and 10 <= len(nb) <= 17 and nb[0][0] - nb[0][3].timestamp < 0.03,
          "(%d base msgs in 0.3 s)" % len(nb))


def t_header_v2(tmp):
    rig = Rig("--header-version", "2", tmp=tmp)
    cl = RawClient(rig.port)
    time.sleep(0.2)
    stream_cmds(cl, 10.0, 0.0, 0.8)
    cl.close()
    rig.finish()
    ms = cl.get("NeedleTipToReference") + cl.get("NeedleBaseToRobot")
    check("header-v2: TRANSFORMs with header v2 + metadata TransformStatus=OK, CRC ok",
          ms and all(f["header_version"] == 2 and c and m.metadata == {"TransformStatus": "OK"}
                     and f["body_len"] > 60 for _, f, c, m in ms),
          "(%d msgs, body %d bytes)" % (len(ms), ms[0][1]["body_len"] if ms else 0))


TESTS = [t_geometry, t_roll, t_flip_curve, t_malformed, t_deadman_silent, t_stop_tracker, t_e2e, t_e2e_kill,
         t_reconnect, t_header_v2]

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("-k", default="")
    a = ap.parse_args()
    for t in TESTS:
        if a.k in t.__name__:
            with tempfile.TemporaryDirectory() as tmp:
                try:
                    t(tmp)
                except Exception as exp:  # noqa: BLE001
                    import traceback
                    traceback.print_exc()
                    check(t.__name__ + " raised", False, repr(exp))
    n_ok = sum(RESULTS)
    print("%d passed, %d failed" % (n_ok, len(RESULTS) - n_ok))
    sys.exit(0 if n_ok == len(RESULTS) and RESULTS else 1)
