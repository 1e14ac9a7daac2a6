#!/usr/bin/env python3
"""Requests per second against a running `terrell serve` (not run by ctest): GET /healthz and
64x64 renders, over one kept-alive connection (renewed every 90 requests, under the default
per-connection cap) against a new connection per request, three alternating rounds, medians.
Usage: tests/tools/http_throughput.py PORT
"""
import socket, time, statistics, sys
PORT=int(sys.argv[1])
def read_resp(s, buf):
    while b'\r\n\r\n' not in buf:
        buf += s.recv(65536)
    head, rest = buf.split(b'\r\n\r\n', 1)
    n = 0
    for line in head.split(b'\r\n'):
        if line.lower().startswith(b'content-length:'): n = int(line.split(b':')[1])
    while len(rest) < n: rest += s.recv(65536)
    return rest[n:]
def keep(req, count):
    s = socket.create_connection(('127.0.0.1', PORT)); buf=b''
    t=time.perf_counter()
    for i in range(count):
        if i and i % 90 == 0:  # under the per-connection cap of 100
            s.close(); s = socket.create_connection(('127.0.0.1', PORT)); buf=b''
        s.sendall(req); buf = read_resp(s, buf)
    s.close(); return count/(time.perf_counter()-t)
def fresh(req, count):
    req = req.replace(b'Host: x\r\n', b'Host: x\r\nConnection: close\r\n')
    t=time.perf_counter()
    for i in range(count):
        s = socket.create_connection(('127.0.0.1', PORT)); s.sendall(req)
        read_resp(s, b''); s.close()
    return count/(time.perf_counter()-t)
h=b'GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'
body=b'{"image":{"width":64,"height":64}}'
r=b'POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: %d\r\n\r\n' % len(body) + body
res={'health keep':[], 'health fresh':[], 'render keep':[], 'render fresh':[]}
for rnd in range(3):
    res['health keep'].append(keep(h, 3000)); res['health fresh'].append(fresh(h, 3000))
    res['render keep'].append(keep(r, 150)); res['render fresh'].append(fresh(r, 150))
for k,v in res.items(): print(k, 'median %.0f/s' % statistics.median(v), ['%.0f' % x for x in v])
print('keep-alive / fresh: health %.2f, render %.2f' % (statistics.median(res['health keep'])/statistics.median(res['health fresh']), statistics.median(res['render keep'])/statistics.median(res['render fresh'])))
