#!/usr/bin/env python3
"""pyigtl_slicer.py - stands in for 3D Slicer on needlesteer's publish connection (pyigtl==0.3.4).

An OpenIGTLink server (needlesteer's `link.publish` connects to it as a client) that waits for
the first POINT message of --device (default "Plan") and for one "Target", decodes them with
pyigtl, prints one JSON line {"plan": {"names": [...], "positions": [[x, y, z], ...]},
"target": {...}} and exits. --port 0 picks a free port, written to --port-file.
"""

import argparse
import json
import sys
import time

import pyigtl


def points(message):
    if message is None:
        return None
    positions = [[float(v) for v in p] for p in message.positions]
    names = list(message.names) if not isinstance(message.names, str) else [message.names]
    return {"type": message._message_type, "names": names, "positions": positions}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, default=0)
    ap.add_argument("--port-file", required=True)
    ap.add_argument("--device", default="Plan")
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()
    server = pyigtl.OpenIGTLinkServer(port=args.port)
    port = server.server_address[1]
    with open(args.port_file, "w") as f:
        f.write(f"{port}\n")
    start = time.time()
    plan = server.wait_for_message(args.device, timeout=args.timeout)
    target = server.wait_for_message("Target", timeout=max(0.0, args.timeout - (time.time() - start)))
    print(json.dumps({"plan": points(plan), "target": points(target)}), flush=True)
    server.stop()
    return 0 if plan is not None else 1


if __name__ == "__main__":
    sys.exit(main())
