#!/usr/bin/env python3
"""Drag-IK round trip of `kinetree view`: one kept-alive connection posts
/api/ik with a target moving a millimetre per request, as a drag does, and
times each answer. usage: view_roundtrip.py KINETREE MODEL FRAME [N]"""
import http.client
import json
import statistics
import subprocess
import sys
import time

binary, model, frame = sys.argv[1:4]
n = int(sys.argv[4]) if len(sys.argv) > 4 else 2000
server = subprocess.Popen([binary, "view", model, "--port", "0"], stdout=subprocess.PIPE, text=True)
try:
    line = server.stdout.readline()
    url = next(w for w in line.split() if w.startswith("http://"))
    hostport, _, query = url[len("http://"):].partition("/")
    token = query.partition("token=")[2]
    conn = http.client.HTTPConnection(hostport)
    headers = {"X-Kinetree-Token": token, "X-Kinetree-Session": "bench", "Content-Type": "application/json"}
    conn.request("GET", "/api/model", headers=headers)
    info = json.loads(conn.getresponse().read())
    q = info["q"]
    conn.request("POST", "/api/fk", json.dumps({"q": q}), headers)
    pose = json.loads(conn.getresponse().read())
    start = pose["frame_points"][info["frames"].index(frame)]
    times = []
    for k in range(n):
        # Back and forth over 5 cm, a millimetre a step.
        d = 0.001 * (k % 100 if (k // 100) % 2 == 0 else 100 - k % 100) * 0.5
        body = json.dumps({"q": q, "frame": frame, "target": [start[0] + d, start[1], start[2] + d]})
        t = time.perf_counter()
        conn.request("POST", "/api/ik", body, headers)
        answer = json.loads(conn.getresponse().read())
        times.append(time.perf_counter() - t)
        q = answer["q"]
    times.sort()
    print(f"{model} {frame}: {n} drags, median {statistics.median(times) * 1e3:.3f} ms, "
          f"p95 {times[int(0.95 * n)] * 1e3:.3f} ms, last status {answer['status']}")
finally:
    server.kill()
