#!/usr/bin/python3
"""An example Tabula bot: connects over protocol v1 (docs/protocol.md) and plays
games against the server's AI with random legal moves.

It uses the Python `websockets` library (Debian python3-websockets), written by
no one on this project, so it also checks the protocol against an independent
WebSocket implementation (ctest runs it: server/bot_test.cc).

    clients/bots/tictactoe_bot.py --url ws://127.0.0.1:8080/ws --games 3

Prints one line per game and a summary; exits 0 when every game ended with a
result, 1 on a protocol error.
"""
import argparse
import asyncio
import json
import random
import sys

import websockets


class ProtocolError(Exception):
    pass


class Bot:
    def __init__(self, socket):
        self.socket = socket
        self.next_id = 1

    async def request(self, message):
        """Sends `message` with an id; returns the reply carrying that id."""
        message = dict(message, id=self.next_id)
        self.next_id += 1
        await self.socket.send(json.dumps(message))
        while True:
            reply = json.loads(await self.socket.recv())
            if reply.get("id") == message["id"]:
                if reply["type"] == "error":
                    raise ProtocolError(f"{reply['code']}: {reply['message']}")
                return reply

    async def next_state(self, game_id):
        while True:
            message = json.loads(await self.socket.recv())
            if message.get("type") == "state" and message["game_id"] == game_id:
                return message

    async def play(self, game, side, rng):
        started = await self.request({"type": "new_game", "game": game, "opponent": "ai", "side": side})
        you, state = started["you"], started["state"]
        while state["status"] == "ongoing":
            if state["to_move"] != you:
                raise ProtocolError(f"not our turn in {state}")
            move = rng.choice(state["legal_moves"])
            state = await self.request({"type": "move", "game_id": started["game_id"], "move": move})
            if state["status"] == "ongoing":
                state = await self.next_state(started["game_id"])  # the AI's reply
        if state["status"] == "draw":
            outcome = "draw"
        else:
            outcome = "win" if state["winner"] == you else "loss"
        return started["game_id"], you, outcome, state


async def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--url", default="ws://127.0.0.1:8080/ws")
    parser.add_argument("--game", default="tictactoe")
    parser.add_argument("--games", type=int, default=1)
    parser.add_argument("--side", default="random", choices=["first", "second", "random"])
    parser.add_argument("--name", default="python-bot")
    parser.add_argument("--seed", type=int, default=None)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    try:
        async with websockets.connect(args.url, max_size=2**20) as socket:
            bot = Bot(socket)
            welcome = await bot.request({"type": "hello", "protocol": 1, "name": args.name})
            if args.game not in welcome["games"]:
                raise ProtocolError(f"server does not host {args.game}: {welcome['games']}")
            tally = {"win": 0, "draw": 0, "loss": 0}
            for _ in range(args.games):
                game_id, you, outcome, state = await bot.play(args.game, args.side, rng)
                tally[outcome] += 1
                print(f"game {game_id}: seat {you}, {outcome} after {len(state['moves'])} moves, "
                      f"position {state['position']}")
            print(f"bot {welcome['player']}: {tally['win']} won, {tally['draw']} drawn, "
                  f"{tally['loss']} lost")
    except (ProtocolError, OSError, websockets.exceptions.WebSocketException) as error:
        print(f"tictactoe_bot: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(asyncio.run(main()))
