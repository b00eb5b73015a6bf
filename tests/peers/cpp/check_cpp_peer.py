#!/usr/bin/env python3
"""check_cpp_peer.py - pyigtl-side checks of the C++ igtl_peer (OpenIGTLink 1.11).

Client phase (peer already listening):
  check_cpp_peer.py client --port P --n N --mode raw|v2|pyigtl --expect FILE
    raw    : socket + pyigtl's message parser, sees every message: checks all N
             NeedleTipToReference / NeedleBaseToRobot values, header version,
             CRC, timestamps; sends 3 NeedleCommand STRINGs while they stream,
             then a STRING for another device, a TRANSFORM, a CRC-corrupted
             NeedleCommand and a last good one.
    v2     : as raw, then a v1 NeedleCommand and a header-v2 one (with
             metadata): OpenIGTLink 1.11 cannot unpack v2 -> BADHEADER, exit 3.
    pyigtl : pyigtl.OpenIGTLinkClient (what a Python user would use); checks
             every transform it gets (newest per device) and sends 3 commands
             while they stream.
  Writes the lines igtl_peer must print and its exit status to FILE (JSON).
Verify phase (after igtl_peer exited):
  check_cpp_peer.py verify --expect FILE --stdout PEER_STDOUT --rc STATUS
Each check prints PASS/FAIL; the last line is 'N passed, N failed'; exit 1 on failure.
"""
import argparse
import json
import socket
import struct
import sys
import time

import pyigtl
from pyigtl.messages import CRC64, MessageBase

RESULTS = []


def check(name, cond, detail=""):
    RESULTS.append(bool(cond))
    print("%s %s %s" % ("PASS" if cond else "FAIL", name, detail), flush=True)


def done():
    n = sum(RESULTS)
    print("%d passed, %d failed" % (n, len(RESULTS) - n))
    sys.exit(0 if RESULTS and n == len(RESULTS) else 1)


COMMANDS = ["seq=1 speed=2.000 roll=0.000000",
            "seq=2 speed=2.000 roll=3.141593",
            "seq=3 speed=0.000 roll=3.141593"]


def expected_tip(i):
    f = 0.1 * i
    return [[1, 0, 0, 0], [0, 1, 0, f], [0, 0, 1, 5 + f], [0, 0, 0, 1]]


def expected_base(i):
    return [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5 + 0.1 * i], [0, 0, 0, 1]]


def close(m, e, tol=1e-5):
    return all(abs(float(m[r][c]) - e[r][c]) <= tol for r in range(4) for c in range(4))


def recv_exact(sock, n):
    buf = b""
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            raise EOFError("peer closed after %d of %d bytes" % (len(buf), n))
        buf += chunk
    return buf


def S(txt, dev="NeedleCommand", version=1, metadata=None):
    m = pyigtl.StringMessage(txt, device_name=dev)
    m.header_version = version
    if metadata:
        m.metadata = metadata
    return m


def client_raw(a):
    """Receives every message; the 3 commands are sent while the transforms stream."""
    sock = socket.create_connection(("127.0.0.1", a.port), timeout=10)
    tips, bases = [], []
    H = MessageBase.IGTL_HEADER_SIZE
    sent = 0
    while len(tips) < a.n or len(bases) < a.n:
        hdr = recv_exact(sock, H)
        f = MessageBase.parse_header(hdr)
        body = recv_exact(sock, f["body_size"])
        crc_ok = CRC64(body) == struct.unpack("> Q", hdr[50:58])[0]
        m = MessageBase.create_message(f["message_type"])
        m.unpack(f, body)
        rec = (time.time(), f, crc_ok, m, len(body))
        (tips if f["device_name"] == "NeedleTipToReference" else bases).append(rec)
        if a.mode == "raw" and sent < 3 and len(tips) >= (sent + 1) * a.n // 4:
            sock.sendall(S(COMMANDS[sent]).pack())
            sent += 1
    for name, recs, exp in (("NeedleTipToReference", tips, expected_tip), ("NeedleBaseToRobot", bases, expected_base)):
        check("%s: %d messages received" % (name, a.n), len(recs) == a.n)
        check("%s: header version 1, TRANSFORM, 48-byte body, CRC ok" % name,
              all(f["header_version"] == 1 and f["message_type"] == "TRANSFORM" and n == 48 and c
                  for _, f, c, _, n in recs),
              "(versions %s)" % sorted({f["header_version"] for _, f, _, _, _ in recs}))
        bad = [i for i, r in enumerate(recs) if not close(r[3].matrix, exp(i))]
        check("%s: values match for every i" % name, not bad, "(first bad i: %s)" % (bad[:1],))
        lat = [rt - m.timestamp for rt, _, _, m, _ in recs]
        check("%s: timestamp = send time (received within 100 ms)" % name,
              all(-0.002 < x < 0.1 for x in lat), "(max %.4f s)" % max(lat))
        dts = [b[3].timestamp - a_[3].timestamp for a_, b in zip(recs, recs[1:])]
        check("%s: 20 Hz" % name, all(abs(d - 0.05) < 0.025 for d in dts)
              and abs(sum(dts) / len(dts) - 0.05) < 0.002,
              "(period min %.4f max %.4f)" % (min(dts), max(dts)))
    if a.mode == "raw":
        sock.sendall(S("hello", "OtherDevice").pack())
        sock.sendall(pyigtl.TransformMessage(device_name="SomeTransform").pack())
        bad = bytearray(S("seq=4 speed=9.000 roll=0.000000").pack())
        bad[-1] ^= 0x01
        sock.sendall(bytes(bad))
        sock.sendall(S("seq=5 speed=1.000 roll=0.000000").pack())
        expect = {"lines": ["NeedleCommand " + c for c in COMMANDS] +
                  ["OTHER STRING OtherDevice", "OTHER TRANSFORM SomeTransform", "CRCFAIL STRING",
                   "NeedleCommand seq=5 speed=1.000 roll=0.000000"], "rc": 0}
    else:  # v2: a v1 command, then the same with header v2 (+ metadata), then v1 again
        sock.sendall(S(COMMANDS[0]).pack())
        sock.sendall(S(COMMANDS[1], version=2, metadata={"key": "value"}).pack())
        try:
            sock.sendall(S(COMMANDS[2]).pack())
        except OSError:
            pass
        expect = {"lines": ["NeedleCommand " + COMMANDS[0], "BADHEADER 2"], "rc": 3}
    time.sleep(0.2)
    sock.close()
    json.dump(expect, open(a.expect, "w"))


def client_pyigtl(a):
    """pyigtl.OpenIGTLinkClient keeps only the newest message per device."""
    cl = pyigtl.OpenIGTLinkClient(host="127.0.0.1", port=a.port)
    seen, bad, sent = 0, [], 0
    last = 5 + 0.1 * (a.n - 1)
    t_end = time.time() + a.n * 0.05 + 5
    tip_done = base_done = False
    while not (tip_done and base_done) and time.time() < t_end:
        for m in cl.get_latest_messages():
            i = round((m.matrix[2, 3] - 5) / 0.1)
            exp = expected_tip(i) if m.device_name == "NeedleTipToReference" else expected_base(i)
            seen += 1
            if not close(m.matrix, exp):
                bad.append((m.device_name, i))
            if abs(m.matrix[2, 3] - last) < 1e-4:
                tip_done |= m.device_name == "NeedleTipToReference"
                base_done |= m.device_name == "NeedleBaseToRobot"
            if sent < 3 and i >= sent * a.n // 3:
                cl.send_message(S(COMMANDS[sent]), wait=False)
                sent += 1
        time.sleep(0.005)
    check("pyigtl client: saw the last transform of both devices", tip_done and base_done, "(%d seen)" % seen)
    check("pyigtl client: every transform seen fits the formula", seen and not bad, str(bad[:3]))
    while sent < 3:
        cl.send_message(S(COMMANDS[sent]), wait=False)
        sent += 1
    time.sleep(0.3)
    cl.stop()
    json.dump({"lines": ["NeedleCommand " + c for c in COMMANDS], "rc": 0}, open(a.expect, "w"))


def verify(a):
    exp = json.load(open(a.expect))
    lines = open(a.stdout).read().splitlines()
    check("igtl_peer stdout is exactly %d expected lines" % len(exp["lines"]), lines == exp["lines"],
          json.dumps(lines))
    check("igtl_peer exit status %d" % exp["rc"], a.rc == exp["rc"], "(got %s)" % a.rc)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("phase", choices=["client", "verify"])
    ap.add_argument("--port", type=int)
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--mode", choices=["raw", "v2", "pyigtl"], default="raw")
    ap.add_argument("--rc", type=int, help="igtl_peer exit status (verify)")
    ap.add_argument("--expect", required=True)
    ap.add_argument("--stdout")
    a = ap.parse_args()
    try:
        if a.phase == "verify":
            verify(a)
        elif a.mode in ("raw", "v2"):
            client_raw(a)
        else:
            client_pyigtl(a)
    except Exception as exp:  # noqa: BLE001
        import traceback
        traceback.print_exc()
        check("%s phase raised" % a.phase, False, repr(exp))
    done()
