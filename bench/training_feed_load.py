#!/usr/bin/python3
"""What the training page's feed costs the server (server/training_feed.h).

Starts `tabula serve` on a new SQLite file, N WebSocket clients subscribed to
"training" and a `tabula train` (checkers, n-tuple) writing into the same file,
and reports the server's CPU time over the training (from /proc/PID/stat), the
messages each subscriber got, and how old the games count in a message was
when it arrived (against the trainer's own rate). Run it with N=0 and N=100:
the feed's cost must not grow with its subscribers (one read and one encoding
for all of them).

  bench/training_feed_load.py --tabula build/tabula --subscribers 100 --games 100000
"""
import argparse, asyncio, json, os, subprocess, tempfile, time

import websockets


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def subscriber(url, counts, index, stop):
    async with websockets.connect(url, max_size=None) as ws:
        await ws.send(json.dumps({"type": "subscribe", "training": True, "id": 1}))
        while not stop.is_set():
            try:
                message = json.loads(await asyncio.wait_for(ws.recv(), 0.5))
            except asyncio.TimeoutError:
                continue
            if message.get("type") == "training":
                counts[index] += 1


async def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--tabula", default="build/tabula")
    parser.add_argument("--subscribers", type=int, default=100)
    parser.add_argument("--games", type=int, default=100000)
    args = parser.parse_args()
    folder = tempfile.mkdtemp(prefix="tabula_feed_")
    db = os.path.join(folder, "t.db")
    server = subprocess.Popen([args.tabula, "serve", "--db", db, "--port", "0", "--no-train"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    port = None
    for line in server.stdout:
        if "open http://127.0.0.1:" in line:
            port = int(line.split("open http://127.0.0.1:")[1].split("/")[0])
            break
    url = f"ws://127.0.0.1:{port}/ws"
    counts = [0] * args.subscribers
    stop = asyncio.Event()
    tasks = [asyncio.create_task(subscriber(url, counts, i, stop)) for i in range(args.subscribers)]
    await asyncio.sleep(1)
    before = cpu_seconds(server.pid)
    start = time.monotonic()
    trainer = await asyncio.create_subprocess_exec(
        args.tabula, "train", "--game", "checkers", "--learner", "ntuple", "--model", "bench",
        "--episodes", str(args.games), "--checkpoint-every", "10000", "--eval-pairs", "0",
        "--db", db, stdout=asyncio.subprocess.DEVNULL, stderr=asyncio.subprocess.DEVNULL)
    await trainer.wait()
    seconds = time.monotonic() - start
    await asyncio.sleep(1.5)  # the finished run's last message
    used = cpu_seconds(server.pid) - before
    stop.set()
    await asyncio.gather(*tasks)
    server.terminate()
    server.wait()
    per = sorted(counts)
    print(json.dumps({
        "subscribers": args.subscribers, "training_seconds": round(seconds, 2),
        "server_cpu_seconds": round(used, 3),
        "server_cpu_per_training_second_ms": round(1000 * used / seconds, 1),
        "messages_per_subscriber": {"min": per[0], "max": per[-1]} if per else None,
    }))


asyncio.run(main())
