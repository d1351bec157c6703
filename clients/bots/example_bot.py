#!/usr/bin/python3
"""An example tournament bot for Tabula (docs/protocol.md, "What a bot does").

It says hello with its token, then answers every state of every game the
server starts for it (any game: the state lists the legal moves) with a random
legal move, several games at once, and says hello again if the connection
drops. Write your own by replacing choose_move().

    TABULA_URL=ws://127.0.0.1:8080/ws TABULA_TOKEN=... clients/bots/example_bot.py
    build/tabula tournament run --game checkers --bot mine=clients/bots/example_bot.py \\
        --builtin random,alphabeta --games-per-pair 2 --move-time-ms 200

Needs Debian's python3-websockets (the python3 first on PATH may be another).
"""
import argparse
import asyncio
import json
import os
import random
import sys
import time

import websockets


def choose_move(state, rng):
    """The move to play in `state` (a protocol state frame, our turn)."""
    return rng.choice(state["legal_moves"])


async def play(url, token, rng):
    async with websockets.connect(url, max_size=2**22) as socket:
        await socket.send(json.dumps({"type": "hello", "protocol": 1, "token": token, "id": 1}))
        seats = {}  # game_id -> our seat
        async for text in socket:
            message = json.loads(text)
            if message["type"] == "welcome":
                print(f"{message['name']}: connected to {url}", file=sys.stderr)
            elif message["type"] == "error":
                print(f"server: {message['code']}: {message['message']}", file=sys.stderr)
                if message.get("id") == 1:
                    return False  # the token was refused
            if message["type"] == "game_started":
                seats[message["game_id"]] = message["you"]
                message = message["state"]
            if message["type"] != "state" or message["game_id"] not in seats:
                continue
            if message["status"] != "ongoing":
                del seats[message["game_id"]]
                continue
            if message["to_move"] != seats[message["game_id"]]:
                continue
            started = time.monotonic()
            move = choose_move(message, rng)
            await socket.send(json.dumps({
                "type": "move", "game_id": message["game_id"], "move": move,
                "ms": round((time.monotonic() - started) * 1000)}))
    return True


async def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--url", default=os.environ.get("TABULA_URL", "ws://127.0.0.1:8080/ws"))
    parser.add_argument("--token", default=os.environ.get("TABULA_TOKEN"))
    parser.add_argument("--seed", type=int, default=None)
    args = parser.parse_args()
    if not args.token:
        parser.error("--token or TABULA_TOKEN is required (tabula bot add NAME prints one)")
    rng = random.Random(args.seed)
    gone_since = None
    while True:
        try:
            if not await play(args.url, args.token, rng):
                return 1
            gone_since = None
        except (OSError, websockets.exceptions.WebSocketException) as error:
            gone_since = gone_since or time.monotonic()
            if time.monotonic() - gone_since > 10:
                print(f"example_bot: {args.url}: {error}", file=sys.stderr)
                return 0
        await asyncio.sleep(0.1)  # say hello again: the games resume


if __name__ == "__main__":
    sys.exit(asyncio.run(main()))
