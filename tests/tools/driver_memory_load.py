#!/usr/bin/env python3
"""What the driver keeps: a varied render load against a running `terrell serve` (every method,
projection, Doppler/searchlight on and off, PNG and EXR, three sizes, plain and star
backgrounds), then the server's RSS right after and once idle. docs/design/memory.md quotes it.

    tests/tools/driver_memory_load.py PORT PID
"""
import itertools
import json
import sys
import time
import urllib.request


def rss_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) // 1024
    return -1


def post(port, body):
    req = urllib.request.Request(f"http://127.0.0.1:{port}/v1/render",
                                 data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=120) as r:
        r.read()


def main():
    port, pid = int(sys.argv[1]), int(sys.argv[2])
    print("start", rss_mb(pid), "MB")
    t0 = time.monotonic()
    n = 0
    for method, proj, effects, fmt, size, stars in itertools.product(
            ["sphere", "cubemap", "exact", "polygon", "plain"],
            ["perspective", "equirect", "fisheye"], [False, True], ["png", "exr"],
            [64, 256, 700], [False, True]):
        if method == "plain" and (proj != "perspective" or effects):
            continue
        image = {"width": size * 2 if proj == "equirect" else size, "height": size,
                 "projection": proj, "format": fmt}
        body = {"observer": {"velocity": [0, 0, -0.9]}, "image": image,
                "render": {"method": method,
                           "effects": {"doppler": effects, "searchlight": effects}}}
        if stars:
            body["scene"] = {"background": {"stars": {"count": 2000}}}
        post(port, body)
        n += 1
    print(f"{n} renders in {time.monotonic() - t0:.1f} s; right after", rss_mb(pid), "MB")
    for wait in (2, 5):
        time.sleep(wait)
        print(f"idle +{wait} s", rss_mb(pid), "MB")


if __name__ == "__main__":
    main()
