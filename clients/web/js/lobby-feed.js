// The lobby's lists of open and running games, kept current. The server pushes
// them when it offers {"type":"subscribe","lobby":true} (a game_list now, and
// one, without an id, whenever a game opens, fills or ends); a server without
// it answers with an error, and then the page asks list_games every 2 s.
// follow() is the one place that chooses.

const POLL_MS = 2000;

export class LobbyFeed {
  constructor(connection, onList, onError) {
    this.connection = connection;
    this.onList = onList;
    this.onError = onError;
    this.timer = null;
    this.mode = null;  // "push" or "poll", once known
    connection.on("game_list", (list) => {
      if (list.id === undefined && this.mode === "push") onList(list.games);
    });
    connection.on("close", () => this.stopPolling());
  }

  // On every (re)connection: subscribe, or poll. Resolves once the first list is
  // shown (so frames the server sent before it have been handled).
  async follow() {
    this.stopPolling();
    try {
      const reply = await this.connection.subscribe({ lobby: true });
      if (reply.type === "game_list") {
        this.mode = "push";
        this.onList(reply.games);
        return;
      }
    } catch (error) {
      if (!error.code) throw error;  // the connection went away, not the feature
    }
    this.mode = "poll";
    await this.poll();
    this.timer = setInterval(() => this.poll().catch((error) => { if (this.connection.connected) this.onError(error); }), POLL_MS);
  }

  async poll() {
    const reply = await this.connection.listGames();
    this.onList(reply.games);
  }

  stopPolling() {
    if (this.timer !== null) clearInterval(this.timer);
    this.timer = null;
  }
}
