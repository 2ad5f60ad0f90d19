"""What the live view costs: ``usv_demo`` with and without ``--foxglove``, side by side, and
the messages a subscribed WebSocket client missed (issue #21's targets: <= 10 % wall time, no
message dropped).

    nice -n 10 .venv/bin/python bench/bench_live.py [--scenario config/encounters/headon_v5.yaml]
        [--pairs 2] [--out out/bench_live]

Each pair runs ``usv_demo`` once without and once with ``--foxglove PORT`` (the order
alternating between pairs, so that a machine getting busier or quieter does not favour one),
the second with a client in this process that speaks the Foxglove WebSocket protocol
(``websockets``), subscribes to every channel the server advertises and counts the message
frames per topic until the server closes. The published counts are the bags' (each topic in
the bag of the node that publishes it; ``/diagnostics`` is both nodes'); "dropped" = published
- received. Prints the wall times (median over pairs and the ratio), the messages dropped in
each run with ``--foxglove`` (the losses come and go from run to run: one run's count says
little), split into those the bridge never served and those served but not received (with
the per-topic losses), and the per-topic counts of the last such run.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import re
import socket
import statistics
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usv_interfaces_py.bag import read_messages  # noqa: E402
from usv_tools.live import BRIDGED_TOPICS  # noqa: E402

SIM_TOPICS = ('/usv/odom', '/obstacles/tracks', '/obstacles/static', '/usv/power',
              '/scene/markers', '/diagnostics')
PLANNER_TOPICS = ('/plan', '/plan/markers', '/diagnostics')


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class Client(threading.Thread):
    """A Foxglove WebSocket client: subscribes to every advertised channel, counts frames."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.port, self.counts, self.error = port, Counter(), None
        self.connected = threading.Event()

    def run(self) -> None:
        try:
            asyncio.run(self._main())
        except Exception as exc:  # reported by the caller
            self.error = exc

    async def _main(self) -> None:
        import websockets

        deadline = time.monotonic() + 120.0
        while True:
            try:
                ws = await websockets.connect(
                    f'ws://127.0.0.1:{self.port}', max_size=None,
                    subprotocols=['foxglove.websocket.v1', 'foxglove.sdk.v1'])
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                await asyncio.sleep(0.05)
        self.connected.set()
        topics, next_id = {}, 1
        async with ws:
            try:
                async for frame in ws:
                    if isinstance(frame, str):
                        data = json.loads(frame)
                        if data.get('op') == 'advertise':
                            subs = []
                            for ch in data['channels']:
                                topics[next_id] = ch['topic']
                                subs.append({'id': next_id, 'channelId': ch['id']})
                                next_id += 1
                            await ws.send(json.dumps({'op': 'subscribe',
                                                      'subscriptions': subs}))
                    elif frame[0] == 0x01:
                        sid = int.from_bytes(frame[1:5], 'little')
                        self.counts[topics.get(sid, '?')] += 1
            except websockets.ConnectionClosed:
                pass


def bag_counts(out: Path) -> Counter:
    counts = Counter()
    for bag, names in ((out / 'simulator', SIM_TOPICS), (out / 'planner', PLANNER_TOPICS)):
        for topic, *_ in read_messages(bag, topics=list(names)):
            counts[topic] += 1
    return counts


def run_demo(scenario: str, out: Path, port: int | None) -> tuple[float, Counter | None, dict]:
    cmd = [str(Path(sys.executable).parent / 'usv_demo'), '--scenario', scenario,
           '--out', str(out)]
    client = None
    if port is not None:
        cmd += ['--foxglove', str(port)]
        client = Client(port)
        client.start()
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.monotonic() - t0
    if proc.returncode not in (0, 1):
        sys.exit(f'usv_demo exited {proc.returncode}:\n{proc.stderr[-2000:]}')
    served = {}
    m = re.search(r'served live: (\{.*\})', proc.stderr)
    if m:
        served = eval(m.group(1), {})  # our own dict repr
    if client is not None:
        client.join(timeout=60)
        if client.error:
            sys.exit(f'client: {client.error!r}')
    return wall, client.counts if client else None, served


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--scenario', default='config/encounters/headon_v5.yaml')
    ap.add_argument('--pairs', type=int, default=2)
    ap.add_argument('--out', default='out/bench_live')
    args = ap.parse_args()
    out = Path(args.out)
    walls = {'without': [], 'with': []}
    last, drops = None, []
    for k in range(args.pairs):
        order = ('without', 'with') if k % 2 == 0 else ('with', 'without')
        for mode in order:
            d = out / f'{k}_{mode}_{time.time_ns()}'
            wall, received, served = run_demo(args.scenario, d, free_port() if mode == 'with'
                                              else None)
            walls[mode].append(wall)
            print(f'pair {k}: {mode:7s} --foxglove: {wall:6.1f} s wall', flush=True)
            if mode == 'with':
                last = (d, received, served)
                published = bag_counts(d)
                drops.append(sum(max(0, published.get(t, 0) - received.get(t, 0))
                                 for t in BRIDGED_TOPICS))
                # where: before the bridge (published, not served) or after it (served, not
                # received: the server's per-client queue, the connection, the client)
                unserved = sum(max(0, published.get(t, 0) - served.get(t, 0))
                               for t in BRIDGED_TOPICS)
                lost = {t: published.get(t, 0) - received.get(t, 0) for t in BRIDGED_TOPICS
                        if published.get(t, 0) != received.get(t, 0)}
                print(f'pair {k}: dropped {drops[-1]} of '
                      f'{sum(published.get(t, 0) for t in BRIDGED_TOPICS)} (not served by the '
                      f'bridge: {unserved}; served, not received: {drops[-1] - unserved})'
                      + (f' {lost}' if lost else ''), flush=True)
    med = {m: statistics.median(v) for m, v in walls.items()}
    print(f'\n{args.scenario}: usv_demo wall time, median of {args.pairs}: without '
          f'{med["without"]:.1f} s, with --foxglove {med["with"]:.1f} s, ratio '
          f'{med["with"] / med["without"]:.3f}')
    print(f'dropped per run with --foxglove: {drops} (median {statistics.median(drops):g}, '
          f'max {max(drops)})')
    d, received, served = last
    published = bag_counts(d)
    print(f'\nlast run with --foxglove ({d}): messages per topic')
    print('| topic | published (bags) | served (bridge) | received (client) | dropped |')
    print('|---|---|---|---|---|')
    total_drop = 0
    for topic in BRIDGED_TOPICS:
        p, s, r = published.get(topic, 0), served.get(topic, 0), received.get(topic, 0)
        total_drop += max(0, p - r)
        print(f'| {topic} | {p} | {s} | {r} | {p - r} |')
    print(f'\ndropped in all: {total_drop} of {sum(published[t] for t in BRIDGED_TOPICS)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
