#!/usr/bin/env python3
"""Latency of gist serve's ordinary requests while slow clients trickle.

Starts `GIST -q serve MAP --port 0`, opens TRICKLERS connections that send a
request head one byte per second (each from its own loopback address,
127.0.0.2 and up, as that many different clients; one cut off by the server
reconnects), waits for them to settle, then sends REQUESTS ordinary GETs one
after another from 127.0.0.1, each on a new connection, and prints how many
were answered and their latency percentiles. Not part of CI: a measurement,
bounded in time (a request unanswered after --timeout seconds counts as
unanswered; after 5 such in a row the run stops: the server is starved).

  scripts/slow-clients.py GIST MAP [--tricklers 100] [--requests 200]
                          [--path /api/search?q=rice] [-- SERVE FLAGS...]
Traffic goes to 127.0.0.0/8 only.
"""
import argparse
import re
import socket
import statistics
import subprocess
import sys
import threading
import time


def start_server(gist, map_dir, flags):
    proc = subprocess.Popen([gist, "-q", "serve", map_dir, "--port", "0", *flags],
                            stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
    if not m:
        proc.kill()
        sys.exit(f"gist serve printed no address: {line!r}")
    return proc, int(m.group(1))


class Tricklers:
    """`count` connections, each sending one more head byte every second."""

    def __init__(self, port, count):
        self.port = port
        self.sockets = [None] * count
        self.reconnects = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def connect(self, i):
        s = socket.socket()
        s.bind((f"127.0.0.{2 + i}", 0))
        s.settimeout(2)
        s.connect(("127.0.0.1", self.port))
        s.setblocking(False)
        s.send(b"GET /api/map HTTP/1.1\r\nX-Slow: ")
        return s

    def run(self):
        while not self.stop.is_set():
            for i in range(len(self.sockets)):
                try:
                    if self.sockets[i] is None:
                        self.sockets[i] = self.connect(i)
                        continue
                    try:
                        if self.sockets[i].recv(4096) == b"":
                            raise OSError("closed")
                    except BlockingIOError:
                        pass
                    self.sockets[i].send(b"a")
                except OSError:
                    if self.sockets[i] is not None:
                        self.sockets[i].close()
                        self.reconnects += 1
                    self.sockets[i] = None
            self.stop.wait(1.0)
        for s in self.sockets:
            if s is not None:
                s.close()


def one_request(port, path, timeout):
    """Seconds to connect, ask and read the whole answer, or None."""
    start = time.perf_counter()
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
            s.settimeout(timeout)
            s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
                      .encode())
            data = b""
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                data += chunk
                if time.perf_counter() - start > timeout:
                    return None
    except OSError:
        return None
    if not data.startswith(b"HTTP/1.1 200"):
        return None
    return time.perf_counter() - start


def percentile(values, p):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(p / 100 * (len(values) - 1))))]


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gist")
    ap.add_argument("map")
    ap.add_argument("--tricklers", type=int, default=100)
    ap.add_argument("--requests", type=int, default=200)
    ap.add_argument("--path", default="/api/search?q=basmati%20rice")
    ap.add_argument("--timeout", type=float, default=5.0)
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("flags", nargs="*", help="flags passed to gist serve")
    args = ap.parse_args()
    if args.tricklers > 250:
        sys.exit("--tricklers: at most 250 (one loopback address each)")

    proc, port = start_server(args.gist, args.map, args.flags)
    tricklers = Tricklers(port, args.tricklers)
    held = 0
    try:
        baseline = [one_request(port, args.path, args.timeout) for _ in range(20)]
        baseline = [t for t in baseline if t is not None]
        tricklers.thread.start()
        # Every trickler connected and a few bytes in (at most 30 s).
        settle_by = time.monotonic() + 30
        while (time.monotonic() < settle_by and
               not all(s is not None for s in tricklers.sockets)):
            time.sleep(0.1)
        time.sleep(args.settle)
        held = sum(s is not None for s in tricklers.sockets)
        latencies, unanswered, in_a_row = [], 0, 0
        began = time.perf_counter()
        for _ in range(args.requests):
            t = one_request(port, args.path, args.timeout)
            if t is None:
                unanswered += 1
                in_a_row += 1
                if in_a_row >= 5:
                    break
            else:
                in_a_row = 0
                latencies.append(t)
        wall = time.perf_counter() - began
    finally:
        tricklers.stop.set()
        tricklers.thread.join(timeout=10)
        proc.terminate()
        proc.wait(timeout=10)

    def ms(v):
        return f"{v * 1000:.2f} ms"

    if baseline:
        print(f"without tricklers: p50 {ms(statistics.median(baseline))} "
              f"over {len(baseline)} requests")
    asked = len(latencies) + unanswered
    print(f"with {held} of {args.tricklers} tricklers connected: {len(latencies)} of {asked} answered "
          f"in {wall:.1f} s ({unanswered} unanswered after {args.timeout:g} s each; "
          f"{tricklers.reconnects} trickler reconnects after the server cut them off)")
    if latencies:
        print(f"  p50 {ms(percentile(latencies, 50))}, p99 {ms(percentile(latencies, 99))}, "
              f"max {ms(max(latencies))}")


if __name__ == "__main__":
    main()
