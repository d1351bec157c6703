// Protocol v1 client (docs/protocol.md): one WebSocket, JSON frames. request()
// sends a message with a fresh "id" and resolves with the reply that echoes it
// (rejecting on an "error" reply); every frame is also passed to the handlers
// registered with on(type), so broadcasts such as "state" reach the page.

export class ProtocolError extends Error {
  constructor(reply) {
    super(`${reply.code}: ${reply.message}`);
    this.code = reply.code;
    this.reply = reply;
  }
}

export class Connection {
  constructor(url = Connection.defaultUrl()) {
    this.url = url;
    this.nextId = 1;
    this.pending = new Map();
    this.handlers = new Map();
    this.socket = null;
  }

  static defaultUrl() {
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    return `${scheme}//${location.host}/ws`;
  }

  on(type, handler) {
    if (!this.handlers.has(type)) this.handlers.set(type, []);
    this.handlers.get(type).push(handler);
  }

  emit(type, message) {
    for (const handler of this.handlers.get(type) ?? []) handler(message);
  }

  open() {
    return new Promise((resolve, reject) => {
      const socket = new WebSocket(this.url);
      this.socket = socket;
      socket.addEventListener("open", () => { this.emit("open", {}); resolve(); });
      socket.addEventListener("error", () => reject(new Error(`cannot connect to ${this.url}`)));
      socket.addEventListener("close", (event) => {
        for (const { reject: fail } of this.pending.values()) fail(new Error("connection closed"));
        this.pending.clear();
        this.emit("close", { code: event.code, reason: event.reason });
      });
      socket.addEventListener("message", (event) => this.receive(event.data));
    });
  }

  receive(text) {
    let message;
    try { message = JSON.parse(text); } catch { return; }
    if (message.id !== undefined && this.pending.has(message.id)) {
      const { resolve, reject } = this.pending.get(message.id);
      this.pending.delete(message.id);
      if (message.type === "error") reject(new ProtocolError(message)); else resolve(message);
    }
    this.emit(message.type, message);
  }

  send(message) { this.socket.send(JSON.stringify(message)); }

  request(message) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.send({ ...message, id });
    });
  }

  // hello, resuming the identity saved in this browser when there is one.
  async hello(name) {
    const token = localStorage.getItem("tabula.token");
    try {
      const welcome = await this.request({ type: "hello", protocol: 1, name, ...(token ? { token } : {}) });
      localStorage.setItem("tabula.token", welcome.token);
      return welcome;
    } catch (error) {
      if (!(error instanceof ProtocolError) || error.code !== "unauthorized") throw error;
      localStorage.removeItem("tabula.token");  // a token the server no longer knows
      const welcome = await this.request({ type: "hello", protocol: 1, name });
      localStorage.setItem("tabula.token", welcome.token);
      return welcome;
    }
  }

  newGame(game, { opponent = "ai", side = "first", model } = {}) {
    return this.request({ type: "new_game", game, opponent, side, ...(model ? { model } : {}) });
  }
  move(gameId, move) { return this.request({ type: "move", game_id: gameId, move }); }
  resign(gameId) { return this.request({ type: "resign", game_id: gameId }); }
  watch(gameId) { return this.request({ type: "watch", game_id: gameId }); }
  join(gameId) { return this.request({ type: "join", game_id: gameId }); }
  listGames() { return this.request({ type: "list_games" }); }
  analyze(game, position, model) {
    return this.request({ type: "analyze", game, position, ...(model ? { model } : {}) });
  }
}
