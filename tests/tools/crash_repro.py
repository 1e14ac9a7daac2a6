#!/usr/bin/env python3
"""Makes llvmpipe's scene-list race likely and counts the runs it ends in a crash.

Two loads. `--load pair` (the default) runs the two load tests that met the crash on Mesa
22.3.6, ReliabilityLoad.ThirtyTwoClientsMixingValidAndInvalidRequests and
ReliabilityLoad.SoakKeepsRssAndGlObjectsFlat, side by side as `ctest -j2` does (two servers of
two render workers each on one machine); a run counts as a crash when either server was ended
by a signal. `--load mixed` starts `terrell serve` (port 0) with several render workers, then for a bounded time
drives it from many client threads with a mixed load: the built-in room at random image sizes
(8 to 96 pixels a side: many small frames, a fresh render target on most), a generated textured scene that differs on every
request (a fresh scene upload and texture each time), the corpus's GLB when it is there, every
method, random velocities, and a share of invalid requests. A run counts as a crash when the
server ends before it is told to stop, or ends by a signal. Not part of ctest: it is the
measurement behind docs/known-problems.md.

  tests/tools/crash_repro.py --runs 50 --compare-env /tmp/mesa-22/env --compare-runs 30
  tests/tools/crash_repro.py --runs 20 --load mixed --seconds 20 --env-file /tmp/mesa-22/env

--env-file and --compare-env take the variables tests/tools/mesa-folder.sh writes, so that one
binary runs on another Mesa; with both, their runs alternate. Prints one line per run, each
side's count with a 95 % upper bound on its rate when it is 0, and a one-sided Fisher exact
test of the comparison side crashing more often.
"""
import argparse
import base64
import http.client
import json
import os
import random
import re
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def png_bytes(w, h, rgb):
    raw = b"".join(b"\x00" + bytes(rgb) * w for _ in range(h))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def textured_quads(rng):
    """A wall of textured quads around the eye, one node (one draw) each, whose texture (size
    and colour) is new each call: hundreds of draws per face while earlier ones rasterise."""
    pos = struct.pack("<12f", -1, -1, -3, 1, -1, -3, 1, 1, -3, -1, 1, -3)
    uv = struct.pack("<8f", 0, 0, 1, 0, 1, 1, 0, 1)
    idx = struct.pack("<6H", 0, 1, 2, 0, 2, 3)
    buf = pos + uv + idx
    side = rng.choice([4, 8, 16, 32, 64])
    img = png_bytes(side, side, [rng.randrange(256) for _ in range(3)])
    nodes = [{"mesh": 0, "translation": [rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-8, 8)],
              "scale": [0.3, 0.3, 0.3]} for _ in range(rng.randrange(100, 400))]
    return {
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1},
                                    "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": "data:image/png;base64," + base64.b64encode(img).decode()}],
        "buffers": [{"byteLength": len(buf),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                        {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-1, -1, -3], "max": [1, 1, -3]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    }


def make_request(rng, glb_b64):
    """One request body: (path, body, content type)."""
    if rng.random() < 0.15:  # invalid: the service must refuse it, not render
        return rng.choice([("/v1/render", '{"observer": ', "application/json"),
                           ("/v1/render", '{"observer": {"velocity": [0, 0, 1.5]}}',
                            "application/json")])
    beta = rng.choice([0.0, 0.5, 0.9, 0.99])
    body = {
        "image": {"width": rng.randrange(8, 97), "height": rng.randrange(8, 97)},
        "observer": {"velocity": [0, 0, -beta]},
        "render": {"method": rng.choice(["sphere", "sphere", "cubemap", "exact", "plain"])},
    }
    kind = rng.random()
    if kind < 0.35:
        body["scene"] = {"gltf": textured_quads(rng)}
    elif kind < 0.55 and glb_b64:
        body["scene"] = {"glb_base64": glb_b64}
    return "/v1/render", json.dumps(body), "application/json"


def client(port, stop_at, seed, bodies, counts, lock):
    rng = random.Random(seed)
    while time.time() < stop_at:
        path, body, ctype = rng.choice(bodies)
        try:
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            conn.request("POST", path, body, {"Content-Type": ctype})
            status = conn.getresponse().status
            conn.close()
        except (OSError, http.client.HTTPException):
            status = "error"
        with lock:
            counts[status] = counts.get(status, 0) + 1


def one_run(args, env, glb_b64, run):
    data = tempfile.mkdtemp(prefix="terrell-repro-")
    cmd = [args.binary, "serve", "--port", "0", "--host", "127.0.0.1", "--data-dir", data,
           "--workers", str(args.workers), "--queue", str(4 * args.workers)]
    server = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True)
    port = None
    lines = []
    for line in server.stdout:
        lines.append(line)
        m = re.search(r"listening on [^:]*:(\d+)", line)
        if m:
            port = int(m.group(1))
            break
    if port is None:
        server.wait()
        return "no-start", server.returncode, "".join(lines)
    drain = threading.Thread(target=lambda: lines.extend(server.stdout), daemon=True)
    drain.start()
    rng = random.Random(run)
    bodies = [make_request(rng, glb_b64) for _ in range(args.bodies)]
    counts, lock = {}, threading.Lock()
    stop_at = time.time() + args.seconds
    threads = [threading.Thread(target=client,
                                args=(port, stop_at, run * 1000 + c, bodies, counts, lock))
               for c in range(args.clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    died = server.poll() is not None
    if not died:
        server.send_signal(signal.SIGTERM)
    try:
        code = server.wait(timeout=60)
    except subprocess.TimeoutExpired:
        server.kill()
        code = server.wait()
        return "hang", code, "".join(lines)
    crashed = died or code != 0
    summary = " ".join(f"{k}:{v}" for k, v in sorted(counts.items(), key=str))
    return ("crash" if crashed else "ok"), code, summary if not crashed else "".join(lines[-20:])


PAIR = ["ReliabilityLoad.ThirtyTwoClientsMixingValidAndInvalidRequests",
        "ReliabilityLoad.SoakKeepsRssAndGlObjectsFlat"]


def pair_run(args, env):
    """Both load tests at once; returns (verdict, exit codes, detail)."""
    procs = [subprocess.Popen([args.e2e, "--gtest_filter=" + name], env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT) for name in PAIR]
    outs = [p.communicate()[0] for p in procs]
    codes = [p.returncode for p in procs]
    signals = [line for out in outs for line in out.splitlines() if "ended by signal" in line]
    if signals:
        return "crash", codes, signals[0]
    stats = [line.split("]", 1)[1].strip() for out in outs for line in out.splitlines()
             if line.startswith("[ reliability ] 32 clients")]
    failed = [n for n, c in zip(PAIR, codes) if c != 0]
    return ("ok" if not failed else "failed"), codes, (stats[0] if stats else "") + (
        " failed: " + ", ".join(failed) if failed else "")


def fisher_one_sided(k1, n1, k2, n2):
    """P(at least k1 of the k1 + k2 crashes fall in the first n1 runs) when both rates are equal."""
    from math import comb
    k = k1 + k2
    total = comb(n1 + n2, k)
    return sum(comb(n1, i) * comb(n2, k - i) for i in range(k1, min(k, n1) + 1)) / total


def read_env(path):
    env = dict(os.environ)
    if path:
        with open(path) as f:
            env.update(line.strip().split("=", 1) for line in f if "=" in line)
    return env


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--load", choices=["pair", "mixed"], default="pair")
    p.add_argument("--binary", default=os.path.join(ROOT, "build/service/terrell"))
    p.add_argument("--e2e", default=os.path.join(ROOT, "build/tests/e2e/terrell_e2e_tests"))
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--seconds", type=float, default=20)
    p.add_argument("--workers", type=int, default=4)
    p.add_argument("--clients", type=int, default=12)
    p.add_argument("--bodies", type=int, default=400, help="requests made up per run")
    p.add_argument("--env-file", help="KEY=VALUE lines added to the server's environment")
    p.add_argument("--compare-env", help="a second environment (another Mesa), its runs "
                   "alternating with the first's")
    p.add_argument("--compare-runs", type=int, default=0, help="runs in --compare-env")
    p.add_argument("--scenes", default=os.environ.get("TERRELL_SCENES_DIR",
                                                       os.path.join(ROOT, "../shared/scenes")))
    args = p.parse_args()
    glb = os.path.join(args.scenes, "MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb")
    glb_b64 = base64.b64encode(open(glb, "rb").read()).decode() if os.path.exists(glb) else None
    if glb_b64 is None:
        print(f"crash_repro: no corpus GLB at {glb}: the load has no GLB share", flush=True)
    sides = [{"env": read_env(args.env_file), "runs": args.runs}]
    if args.compare_env:
        sides.append({"env": read_env(args.compare_env), "runs": args.compare_runs})
    what = ("the load-test pair" if args.load == "pair" else
            f"{args.seconds:g} s, {args.workers} workers, {args.clients} clients")
    for side in sides:
        info = subprocess.run([args.binary, "info"], env=side["env"], capture_output=True,
                              text=True).stdout
        version = re.search(r"Mesa: *(.*)", info) or re.search(r"version: *(.*)", info)
        side.update(name=version.group(1) if version else "GL version unknown", done=0,
                    crashes=0, failures=0)
        print(f"crash_repro: {side['name']}: {side['runs']} runs of {what}", flush=True)
    run = 0
    while any(side["done"] < side["runs"] for side in sides):
        for side in sides:  # alternately, so that both meet the same machine
            if side["done"] >= side["runs"]:
                continue
            if args.load == "pair":
                verdict, code, detail = pair_run(args, side["env"])
            else:
                verdict, code, detail = one_run(args, side["env"], glb_b64, run)
            run += 1
            side["done"] += 1
            side["crashes"] += verdict in ("crash", "hang")
            side["failures"] += verdict == "failed"
            print(f"run {run} ({side['name']}): {verdict} (exit {code}) {detail.strip()}",
                  flush=True)
    for side in sides:
        n, k = side["runs"], side["crashes"]
        bound = f" (95 % upper bound on the rate: {100 * (1 - 0.05 ** (1 / n)):.1f} %)" if (
            k == 0 and n > 0) else ""
        failed = f"; {side['failures']} failed otherwise" if side["failures"] else ""
        print(f"crash_repro: {side['name']}: {k} of {n} runs crashed{bound}{failed}")
    if len(sides) == 2 and sides[1]["runs"] > 0:
        a, b = sides[1], sides[0]
        pv = fisher_one_sided(a["crashes"], a["runs"], b["crashes"], b["runs"])
        print(f"crash_repro: one-sided Fisher exact test, {a['name']} crashes more often than "
              f"{b['name']}: p = {pv:.4f}")
    return 1 if sides[0]["crashes"] else 0


if __name__ == "__main__":
    sys.exit(main())
