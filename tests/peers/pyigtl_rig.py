#!/usr/bin/env python3
"""pyigtl_rig.py - simulated tracker + needle robot for needlesteer (pyigtl==0.3.4).

One OpenIGTLink TCP server (needlesteer connects as the client) carries:

  tracker -> client  TRANSFORM "NeedleTipToReference"  at --rate Hz, only while the
                     tip is visible (inserted length d >= --pre-insertion) and until
                     --stop-tracker-after (fault injection).
  robot   -> client  TRANSFORM "NeedleBaseToRobot"     at 50 Hz from connection on.
  client  -> robot   STRING    "NeedleCommand"         "seq=<n> speed=<mm/s> roll=<rad>"

Physics (planar bevel-tip unicycle, all lengths mm, angles rad)
---------------------------------------------------------------
State: z (depth along the insertion axis), y (deflection), theta (heading in the
y-z plane, 0 = along +z), roll (cumulative axial roll of the needle base), d
(inserted length = path length).  Start: all zero.

    z' = v cos(theta),  y' = v sin(theta),  theta' = kappa * bevel * v,  d' = v
    bevel = +1 if cos(roll) >= 0 else -1   (roll 0: bevel toward +y, curves toward +y)

Time is split into substeps of at most 1 ms; in each substep roll first moves
toward the target roll by at most rotation_speed*h (instantaneous for
--rotation-speed inf), then bevel is taken from the new roll and the position is
advanced along the exact circular arc (straight line if kappa == 0):

    s = v h;  theta1 = theta0 + k s  (k = kappa*bevel)
    z += (sin theta1 - sin theta0)/k ;  y += (cos theta0 - cos theta1)/k

Speed is applied instantly (no acceleration), clamped to [0, --max-speed]
(negative -> 0).  Before the first valid command speed is 0.  Dead-man: when no
valid command has arrived for --deadman seconds (measured from the local receive
time of the last valid one), speed is set to 0 and the roll target is set to the
current roll (hold); the next valid command resumes motion.  Malformed commands
do not feed the dead-man.  Integration is event-exact: the physics is advanced
exactly to every tracker/robot sample instant and to the dead-man deadline.

Frames / message contents
-------------------------
Reference frame = robot frame at the entry point: the needle enters at the
origin along +z, deflection is along y, x stays 0.

NeedleTipToReference: translation (0, y + n, z) with n ~ N(0, --noise^2) drawn
from random.Random(--seed), one draw per sent sample (z and rotation exact);
rotation = Rx(-theta) = [[1,0,0],[0,cos th, sin th],[0,-sin th, cos th]], so the
z column is the tip tangent (0, sin th, cos th).  Header timestamp = the
acquisition instant (wall clock, time.time()) the sample was taken at.

Both TRANSFORMs are sent with header version 1 (pyigtl's default, no
metadata), or with --header-version 2: extended header + metadata
{"TransformStatus": "OK"}, message id 0.

NeedleBaseToRobot: translation (0, 0, d), rotation Rz(roll) with the *actual*
(not target) roll: [[cos r,-sin r,0],[sin r,cos r,0],[0,0,1]]. Timestamp = sample
instant.

Command parsing (strict): content must match
    ^seq=(\\d+) speed=(NUM) roll=(NUM)$   NUM = [+-]?(\\d+(\\.\\d*)?|\\.\\d+)
and the STRING encoding must be 3 (US-ASCII); anything else named NeedleCommand
is counted as malformed and logged to stderr (and to --log). Other devices /
types are logged to stderr and counted as "other_messages". Messages whose
header CRC does not match their body are dropped and counted as crc_failures.

--stop-tracker-after S: the clock starts at the first instant the needle moves
(applied speed > 0); tracker samples at or after start+S are not sent.

Log (--log FILE, JSON lines, "t" = wall-clock seconds since 1970 on the local
clock, same clock as the header timestamps):
  {"t","event":"command","seq","speed","roll","raw"}         every valid command
  {"t","event":"malformed","raw","reason"}                   every malformed one
  {"t","event":"state","what":<reason>, "speed","roll_target","z","y","theta","roll","d"}
      what in: listening, connected, disconnected, speed (applied speed changed),
      roll_target (target changed), deadman (dead-man tripped), tracker_visible,
      tracker_stopped, exit
At exit a one-line JSON summary is printed to stdout.
"""

import argparse
import json
import math
import os
import queue
import random
import re
import signal
import socket
import socketserver
import struct
import sys
import threading
import time

import pyigtl
from pyigtl.comm import OpenIGTLinkBase, OpenIGTLinkServer
from pyigtl.messages import CRC64, MessageBase

ROBOT_RATE_HZ = 50.0
MAX_SUBSTEP = 0.001
NUM = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)"
CMD_RE = re.compile(r"^seq=(\d+) speed=(" + NUM + r") roll=(" + NUM + r")$")


def eprint(*a):
    print("[pyigtl_rig]", *a, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------
# pyigtl server with a fixed request handler
# ---------------------------------------------------------------------------
class RigRequestHandler(socketserver.BaseRequestHandler):
    """Replaces pyigtl's TCPRequestHandler (see the report for why):
    - every received message is put on server.rx_queue (pyigtl keeps only the
      newest message per device name, which would merge commands),
    - the CRC in the header is checked (pyigtl never checks it),
    - a header split across a 10 ms recv timeout is not dropped,
    - an unpack error drops the message instead of the connection,
    - EOF from the client ends the connection (pyigtl's handler spins on it
      until a send fails)."""

    def handle(self):
        srv = self.server
        sock = self.request
        sock.settimeout(0.01)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        with srv.lock_outgoing_messages:
            srv.outgoing_messages.clear()  # never send stale messages to a new client
        srv._connected = True
        srv.on_connect(self.client_address)
        buf = b""
        try:
            while not srv.communication_thread_stop_requested:
                try:
                    chunk = sock.recv(65536)
                    if not chunk:
                        break  # EOF
                    buf += chunk
                    buf = self._parse(buf)
                except socket.timeout:
                    pass
                while srv._send_queued_message_from_socket(sock):
                    pass
        except OSError as exp:
            eprint("connection error:", exp)
        finally:
            srv._connected = False
            srv.on_disconnect()

    def _parse(self, buf):
        srv = self.server
        H = MessageBase.IGTL_HEADER_SIZE
        while len(buf) >= H:
            fields = MessageBase.parse_header(buf[:H])
            crc = struct.unpack("> Q", buf[50:58])[0]
            n = fields["body_size"]
            if len(buf) < H + n:
                break
            body = buf[H:H + n]
            buf = buf[H + n:]
            rx_time = time.monotonic()
            if CRC64(body) != crc:
                srv.rx_queue.put(("crcfail", rx_time, fields, None))
                continue
            msg = MessageBase.create_message(fields["message_type"])
            if msg is None:
                srv.rx_queue.put(("unknown", rx_time, fields, None))
                continue
            try:
                msg.unpack(fields, body)
            except Exception as exp:  # noqa: BLE001 - e.g. STRING with an unsupported encoding
                srv.rx_queue.put(("unpackfail", rx_time, fields, repr(exp)))
                continue
            # remember the raw encoding for STRING (pyigtl does not keep it)
            if fields["message_type"] == "STRING":
                ext = 12 if fields["header_version"] > 1 else 0
                msg.rig_encoding = struct.unpack("> H", body[ext:ext + 2])[0]
            srv.rx_queue.put(("msg", rx_time, fields, msg))
        return buf


class RigServer(OpenIGTLinkServer):
    """pyigtl OpenIGTLinkServer bound to an explicit host (pyigtl's own
    non-local host lookup is broken on Python 3) and without pyigtl's
    SIGINT/SIGTERM handlers (we print a summary instead)."""

    def __init__(self, host, port):
        OpenIGTLinkBase.__init__(self)
        self.port = port
        self.host = host
        self.rx_queue = queue.Queue()
        self.events = queue.Queue()
        socketserver.TCPServer.allow_reuse_address = True
        socketserver.TCPServer.__init__(self, (host, port), RigRequestHandler)
        self.port = self.server_address[1]

    def start(self):
        t = threading.Thread(target=self.serve_forever, daemon=True)
        t.start()

    def on_connect(self, addr):
        self.events.put(("connected", time.monotonic(), "%s:%d" % addr))

    def on_disconnect(self):
        self.events.put(("disconnected", time.monotonic(), None))

    def stop(self):
        self._connected = False
        self.communication_thread_stop_requested = True
        self.shutdown()
        self.server_close()


# ---------------------------------------------------------------------------
# needle
# ---------------------------------------------------------------------------
class Needle:
    def __init__(self, curvature, rotation_speed):
        self.kappa = curvature
        self.omega = rotation_speed  # rad/s, may be inf
        self.z = self.y = self.theta = self.roll = self.d = 0.0
        self.speed = 0.0
        self.roll_target = 0.0

    def step(self, dt):
        if dt <= 0:
            return
        n = max(1, int(math.ceil(dt / MAX_SUBSTEP - 1e-9)))
        h = dt / n
        for _ in range(n):
            # roll toward target
            err = self.roll_target - self.roll
            if math.isinf(self.omega):
                self.roll = self.roll_target
            else:
                lim = self.omega * h
                self.roll = self.roll_target if abs(err) <= lim else self.roll + math.copysign(lim, err)
            v = self.speed
            if v <= 0:
                continue
            bevel = 1.0 if math.cos(self.roll) >= 0 else -1.0
            k = self.kappa * bevel
            s = v * h
            th0 = self.theta
            if k == 0.0:
                self.z += s * math.cos(th0)
                self.y += s * math.sin(th0)
            else:
                th1 = th0 + k * s
                self.z += (math.sin(th1) - math.sin(th0)) / k
                self.y += (math.cos(th0) - math.cos(th1)) / k
                self.theta = th1
            self.d += s

    def tip_matrix(self, y_noise):
        c, s = math.cos(self.theta), math.sin(self.theta)
        return [[1, 0, 0, 0],
                [0, c, s, self.y + y_noise],
                [0, -s, c, self.z],
                [0, 0, 0, 1]]

    def base_matrix(self):
        c, s = math.cos(self.roll), math.sin(self.roll)
        return [[c, -s, 0, 0],
                [s, c, 0, 0],
                [0, 0, 1, self.d],
                [0, 0, 0, 1]]


# ---------------------------------------------------------------------------
# rig
# ---------------------------------------------------------------------------
class Rig:
    def __init__(self, args):
        self.a = args
        self.needle = Needle(args.curvature, args.rotation_speed)
        self.rng = random.Random(args.seed)
        self.log = open(args.log, "w", buffering=1) if args.log else None
        self.mono0 = time.monotonic()
        self.wall0 = time.time()
        self.t_phys = self.mono0
        self.connected = False
        self.last_cmd = None  # monotonic time of last valid command
        self.deadman_tripped = False
        self.first_move = None
        self.tracker_visible = False
        self.tracker_stopped = False
        self.next_tracker = None
        self.next_robot = None
        self.stats = dict(commands=0, malformed=0, crc_failures=0, other_messages=0,
                          max_speed=0.0, max_speed_applied=0.0, flips=0, seq_regressions=0,
                          tracker_sent=0, robot_sent=0, connections=0)
        self.last_seq = None
        self.server = RigServer(args.host, args.port)

    def wall(self, mono):
        return self.wall0 + (mono - self.mono0)

    def write(self, rec):
        if self.log:
            self.log.write(json.dumps(rec) + "\n")

    def state(self, what, mono, **extra):
        n = self.needle
        rec = {"t": round(self.wall(mono), 6), "event": "state", "what": what,
               "speed": n.speed, "roll_target": n.roll_target,
               "z": round(n.z, 6), "y": round(n.y, 6), "theta": round(n.theta, 8),
               "roll": round(n.roll, 6), "d": round(n.d, 6)}
        rec.update(extra)
        self.write(rec)

    # -- physics ----------------------------------------------------------
    def advance(self, t):
        if t > self.t_phys:
            self.needle.step(t - self.t_phys)
            self.t_phys = t

    def set_speed(self, v, mono, why="speed"):
        n = self.needle
        if v != n.speed:
            n.speed = v
            if v > 0 and self.first_move is None:
                self.first_move = mono
            self.stats["max_speed_applied"] = max(self.stats["max_speed_applied"], v)
            self.state(why, mono)
            return True
        return False

    def set_roll_target(self, r, mono):
        n = self.needle
        if r != n.roll_target:
            delta = r - n.roll_target
            if abs(abs(delta) - math.pi) < 0.05:
                self.stats["flips"] += 1
            n.roll_target = r
            self.state("roll_target", mono, delta=round(delta, 6))

    # -- messages ---------------------------------------------------------
    def handle_rx(self, kind, mono, fields, msg):
        typ, dev = fields["message_type"], fields["device_name"]
        if kind == "crcfail":
            self.stats["crc_failures"] += 1
            eprint("CRC mismatch, dropped %s %s" % (typ, dev))
            self.write({"t": round(self.wall(mono), 6), "event": "crcfail", "type": typ, "device": dev})
            return
        if dev == "NeedleCommand" and typ == "STRING":
            if kind != "msg":
                self.malformed(mono, None, "unpack failed: %s" % msg)
                return
            self.command(mono, msg)
            return
        if dev == "NeedleCommand":
            self.malformed(mono, None, "NeedleCommand of type %s" % typ)
            return
        self.stats["other_messages"] += 1
        eprint("ignored %s message %r" % (typ, dev))

    def malformed(self, mono, raw, reason):
        self.stats["malformed"] += 1
        eprint("malformed NeedleCommand %r: %s" % (raw, reason))
        self.write({"t": round(self.wall(mono), 6), "event": "malformed", "raw": raw, "reason": reason})

    def command(self, mono, msg):
        raw = msg.string
        enc = getattr(msg, "rig_encoding", None)
        if enc != MessageBase.IANA_CHARACTER_SET_ASCII:
            self.malformed(mono, raw, "encoding %s, expected 3 (US-ASCII)" % enc)
            return
        m = CMD_RE.match(raw)
        if not m:
            self.malformed(mono, raw, "does not match 'seq=<n> speed=<mm/s> roll=<rad>'")
            return
        seq, speed, roll = int(m.group(1)), float(m.group(2)), float(m.group(3))
        if not (math.isfinite(speed) and math.isfinite(roll)):
            self.malformed(mono, raw, "non-finite number")
            return
        self.stats["commands"] += 1
        self.stats["max_speed"] = max(self.stats["max_speed"], speed)
        if self.last_seq is not None and seq <= self.last_seq:
            self.stats["seq_regressions"] += 1
        self.last_seq = seq
        self.write({"t": round(self.wall(mono), 6), "event": "command", "seq": seq,
                    "speed": speed, "roll": roll, "raw": raw, "header_version": msg.header_version})
        self.advance(mono)
        self.last_cmd = mono
        if self.deadman_tripped:
            self.deadman_tripped = False
        self.set_roll_target(roll, mono)
        self.set_speed(min(max(speed, 0.0), self.a.max_speed), mono)

    def send(self, device, matrix, mono):
        msg = pyigtl.TransformMessage(matrix, timestamp=self.wall(mono), device_name=device)
        if self.a.header_version == 2:
            msg.header_version = 2
            msg.metadata = {"TransformStatus": "OK"}  # as PlusServer sends with header v2
        self.server.send_message(msg, wait=False)

    # -- scheduled events ----------------------------------------------------
    def due_events(self, now):
        ev = []
        if self.connected:
            if self.next_robot is not None and self.next_robot <= now:
                ev.append((self.next_robot, 1, "robot"))
            if self.next_tracker is not None and self.next_tracker <= now:
                ev.append((self.next_tracker, 2, "tracker"))
        if self.last_cmd is not None and not self.deadman_tripped:
            dl = self.last_cmd + self.a.deadman
            if dl <= now:
                ev.append((dl, 0, "deadman"))
        ev.sort()
        return ev

    def fire(self, t, what):
        n = self.needle
        if what == "deadman":
            self.deadman_tripped = True
            n.roll_target = n.roll
            n.speed = 0.0
            self.state("deadman", t, since_last_command=round(t - self.last_cmd, 6))
        elif what == "robot":
            self.send("NeedleBaseToRobot", n.base_matrix(), t)
            self.stats["robot_sent"] += 1
            self.next_robot += 1.0 / ROBOT_RATE_HZ
        elif what == "tracker":
            self.next_tracker += 1.0 / self.a.rate
            if n.d < self.a.pre_insertion:
                return
            if not self.tracker_visible:
                self.tracker_visible = True
                self.state("tracker_visible", t)
            if self.a.stop_tracker_after is not None and self.first_move is not None \
                    and t >= self.first_move + self.a.stop_tracker_after:
                if not self.tracker_stopped:
                    self.tracker_stopped = True
                    # logged at the stop instant itself; this sample is the first one withheld
                    self.state("tracker_stopped", self.first_move + self.a.stop_tracker_after,
                               first_withheld_sample=round(self.wall(t), 6))
                return
            noise = self.rng.gauss(0.0, self.a.noise) if self.a.noise > 0 else 0.0
            self.send("NeedleTipToReference", n.tip_matrix(noise), t)
            self.stats["tracker_sent"] += 1

    # -- main loop --------------------------------------------------------
    def run(self):
        self.server.start()
        eprint("pyigtl %s server listening on %s:%d" % (pyigtl.__version__, self.a.host, self.server.port))
        if self.a.port_file:
            tmp = self.a.port_file + ".tmp"
            with open(tmp, "w") as f:
                f.write("%d\n" % self.server.port)
            os.replace(tmp, self.a.port_file)
        self.state("listening", time.monotonic(), port=self.server.port)
        stop = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
        end = self.mono0 + self.a.duration
        try:
            while not stop.is_set():
                now = time.monotonic()
                if now >= end:
                    break
                # connection events and received messages, in arrival order
                while True:
                    try:
                        what, t, info = self.server.events.get_nowait()
                    except queue.Empty:
                        break
                    self.conn_event(what, t, info)
                    if what == "disconnected" and self.a.exit_on_disconnect:
                        stop.set()
                while True:
                    try:
                        item = self.server.rx_queue.get_nowait()
                    except queue.Empty:
                        break
                    for t, _, w in self.due_events(item[1]):
                        self.advance(t)
                        self.fire(t, w)
                    self.handle_rx(*item)
                for t, _, w in self.due_events(now):
                    self.advance(t)
                    self.fire(t, w)
                self.advance(now)
                time.sleep(0.001)
        finally:
            now = time.monotonic()
            self.advance(now)
            self.state("exit", now)
            self.server.stop()
            n = self.needle
            summary = {"z": round(n.z, 4), "y": round(n.y, 4), "roll": round(n.roll, 6),
                       "theta": round(n.theta, 6), "d": round(n.d, 4),
                       "commands_received": self.stats["commands"],
                       "malformed_commands": self.stats["malformed"],
                       "max_speed_seen": self.stats["max_speed"],
                       "max_speed_applied": self.stats["max_speed_applied"],
                       "flips": self.stats["flips"]}
            for k in ("crc_failures", "other_messages", "seq_regressions", "tracker_sent",
                      "robot_sent", "connections"):
                summary[k] = self.stats[k]
            summary["tracker_stopped"] = self.tracker_stopped
            print(json.dumps(summary), flush=True)
            if self.log:
                self.log.close()

    def conn_event(self, what, t, info):
        if what == "connected":
            self.connected = True
            self.stats["connections"] += 1
            self.next_robot = t
            self.next_tracker = t
            self.state("connected", t, peer=info)
            eprint("client connected", info)
        else:
            for tt, _, w in self.due_events(t):
                self.advance(tt)
                self.fire(tt, w)
            self.connected = False
            self.state("disconnected", t)
            eprint("client disconnected")


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--port", type=int, default=18944, help="TCP port (0 = pick a free one, see --port-file)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port-file", help="write the bound port number to this file once listening")
    p.add_argument("--curvature", type=float, default=0.003, help="kappa, 1/mm")
    p.add_argument("--rate", type=float, default=20.0, help="tracker rate, Hz")
    p.add_argument("--noise", type=float, default=0.08, help="tracker y noise std, mm")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--pre-insertion", type=float, default=5.0, help="tip visible from this inserted length, mm")
    p.add_argument("--rotation-speed", type=float, default=15.708, help="rad/s, or inf")
    p.add_argument("--max-speed", type=float, default=10.0, help="mm/s")
    p.add_argument("--deadman", type=float, default=0.5, help="s without a valid command -> stop")
    p.add_argument("--stop-tracker-after", type=float, default=None,
                   help="tracker stops sending S s after the needle first moved")
    p.add_argument("--duration", type=float, default=120.0, help="exit after this many seconds")
    p.add_argument("--exit-on-disconnect", action="store_true", help="exit when the first client disconnects")
    p.add_argument("--header-version", type=int, choices=[1, 2], default=1,
                   help="header version of the TRANSFORMs sent (2 adds metadata TransformStatus=OK)")
    p.add_argument("--log", help="JSON-lines event log")
    a = p.parse_args(argv)
    if a.rate <= 0:
        p.error("--rate must be > 0")
    if not (a.rotation_speed > 0):
        p.error("--rotation-speed must be > 0 (or inf)")
    return a


if __name__ == "__main__":
    Rig(parse_args()).run()
