#!/usr/bin/env python3
"""The README's run command must build on a fresh Debian machine with only the Rust toolchain.

Every crate in the Linux build graph (normal and build dependencies, default features) that
declares `links` (it links a native library) is listed here with how that library is obtained
without a system `-dev` package. A crate that is not listed fails this check: a fresh machine
may need a package for it. Make it optional, use a bundled or pure-Rust alternative, or, once
it is known to build without one, add it with the reason.
"""
import json
import subprocess
import sys

BUILDS_WITHOUT_SYSTEM_PACKAGES = {
    "aws-lc-sys": "bundled C sources compiled with cc (rustls via rerun)",
    "aws-lc-rs": "links aws-lc-sys's bundled build",
    "ring": "bundled C and assembly compiled with cc",
    "lz4-sys": "bundled lz4 sources",
    "zstd-sys": "bundled zstd sources",
    "libsqlite3-sys": "rusqlite's `bundled` feature: SQLite's amalgamation compiled with cc",
    "rayon-core": "no native library: `links` only keeps one copy in the graph",
}

TARGET = "x86_64-unknown-linux-gnu"


def main() -> int:
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--filter-platform", TARGET],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    meta = json.loads(out)
    packages = {p["id"]: p for p in meta["packages"]}
    nodes = {n["id"]: n for n in meta["resolve"]["nodes"]}
    seen, stack = set(), [meta["resolve"]["root"]]
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        for dep in nodes[node]["deps"]:
            if any(k["kind"] in (None, "build") for k in dep["dep_kinds"]):
                stack.append(dep["pkg"])
    native = sorted(
        (packages[i]["name"], packages[i]["version"], packages[i]["links"])
        for i in seen
        if packages[i].get("links")
    )
    unknown = [n for n in native if n[0] not in BUILDS_WITHOUT_SYSTEM_PACKAGES]
    for name, version, links in native:
        reason = BUILDS_WITHOUT_SYSTEM_PACKAGES.get(name, "NOT KNOWN to build without a -dev package")
        print(f"  {name} {version} (links {links}): {reason}")
    if unknown:
        names = ", ".join(f"{n} {v}" for n, v, _ in unknown)
        print(
            f"check-no-system-libs: {names} link a native library that a fresh machine may "
            "not have: `cargo run --release` could fail there (see this script's docstring)",
            file=sys.stderr,
        )
        return 1
    print(f"check-no-system-libs: {len(native)} native-library crates, all build without a system package")
    return 0


if __name__ == "__main__":
    sys.exit(main())
