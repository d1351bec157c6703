#!/usr/bin/python3
"""Tournament bots that misbehave, for tests/tournament_bots_test.cc. Each
connects with TABULA_URL and TABULA_TOKEN (as `tabula tournament run` gives
them) and plays random legal moves, except:

  silent   never answers: it can only lose on time
  illegal  answers every turn with an illegal move (a taken cell)
  desert   plays one move, then at its next turn leaves for good (exits)
  return   at its fourth turn drops the connection mid-game and says hello
           again 0.1 s later (within the grace period); it writes
           "left GAME PLY" and "back" to the file named by its second argument
"""
import asyncio
import json
import os
import random
import sys

import websockets


async def session(mode, log, state):
    async with websockets.connect(os.environ["TABULA_URL"], max_size=2**22) as socket:
        await socket.send(json.dumps({"type": "hello", "protocol": 1,
                                      "token": os.environ["TABULA_TOKEN"], "id": 1}))
        seats = {}
        async for text in socket:
            message = json.loads(text)
            if message["type"] == "welcome" and state["turns"] > 0 and log:
                log.write("back\n")
                log.flush()
            if message["type"] == "game_started":
                seats[message["game_id"]] = message["you"]
                message = message["state"]
            if message["type"] != "state" or message["status"] != "ongoing":
                continue
            you = seats.get(message["game_id"])
            if you is None or message["to_move"] != you or mode == "silent":
                continue
            state["turns"] += 1
            if mode == "desert" and state["turns"] == 2:
                os._exit(0)  # gone for good, mid-game
            if mode == "return" and state["turns"] == 4 and not state["left"]:
                state["left"] = True
                if log:
                    log.write(f"left {message['game_id']} {len(message['moves'])}\n")
                    log.flush()
                return  # the connection closes; main() reconnects
            move = random.choice(message["legal_moves"])
            if mode == "illegal":
                move = message["moves"][0] if message["moves"] else "9"
            await socket.send(json.dumps({"type": "move", "game_id": message["game_id"],
                                          "move": move}))


async def main():
    mode = sys.argv[1]
    log = open(sys.argv[2], "a") if len(sys.argv) > 2 else None
    state = {"turns": 0, "left": False}
    while True:
        try:
            await session(mode, log, state)
            await asyncio.sleep(0.1)
        except (OSError, websockets.exceptions.WebSocketException):
            await asyncio.sleep(0.1)  # the server is gone or restarting


if __name__ == "__main__":
    asyncio.run(main())
