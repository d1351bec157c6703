// Protocol v1 client (docs/protocol.md): one WebSocket, JSON frames. request()
// sends a message with a fresh "id" and resolves with the reply that echoes it
// (rejecting on an "error" reply); every frame is also passed to the handlers
// registered with on(type), so broadcasts such as "state" reach the page.
//
// keepOpen() makes the connection come back by itself when the server goes away
// (a restart closes with 1012): it reconnects with a growing delay, says hello
// again with the token kept in localStorage, and emits "ready" each time.

export class ProtocolError extends Error {
  constructor(reply) {
    super(`${reply.code}: ${reply.message}`);
    this.code = reply.code;
    this.reply = reply;
  }
}

const TOKEN_KEY = "tabula.token";

export class Connection {
  constructor(url = Connection.defaultUrl()) {
    this.url = url;
    this.nextId = 1;
    this.pending = new Map();
    this.handlers = new Map();
    this.socket = null;
    this.welcome = null;   // the last welcome of this connection, null before hello
    this.helloName = null; // the name to say hello with once asked to
    this.reconnect = false;
    this.attempt = 0;
  }

  static defaultUrl() {
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    return `${scheme}//${location.host}/ws`;
  }

  static hasToken() { return localStorage.getItem(TOKEN_KEY) !== null; }

  get connected() { return this.socket?.readyState === WebSocket.OPEN; }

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
      let opened = false;
      socket.addEventListener("open", () => { opened = true; this.emit("open", {}); resolve(); });
      socket.addEventListener("error", () => { if (!opened) reject(new Error(`cannot connect to ${this.url}`)); });
      socket.addEventListener("close", (event) => {
        for (const { reject: fail } of this.pending.values()) fail(new Error("the connection to the server was lost"));
        this.pending.clear();
        this.welcome = null;
        if (opened) this.emit("close", { code: event.code, reason: event.reason });
        if (this.reconnect) this.retry();
      });
      socket.addEventListener("message", (event) => this.receive(event.data));
    });
  }

  // Opens now and again after every close; onReady(welcome or null) runs after
  // each (re)connection, with the hello done when there is a saved identity.
  async keepOpen() {
    this.reconnect = true;
    try {
      await this.open();
    } catch {
      return;  // the close handler retries
    }
    await this.ready();
  }

  retry() {
    const delay = Math.min(3000, 150 * 2 ** this.attempt++);
    this.emit("retrying", { delay });
    setTimeout(async () => {
      try {
        await this.open();
      } catch {
        return;  // closed again: the close handler schedules the next try
      }
      await this.ready();
    }, delay);
  }

  async ready() {
    this.attempt = 0;
    try {
      if (Connection.hasToken() || this.helloName !== null) await this.hello(this.helloName ?? "guest");
      this.emit("ready", { welcome: this.welcome });
    } catch (error) {
      this.emit("failure", error);
    }
  }

  // Hello once per connection: with the saved token (the same player again) or,
  // the first time, a new player called `name`.
  async ensureHello(name) {
    this.helloName = name;
    if (!this.welcome) await this.hello(name);
    return this.welcome;
  }

  receive(text) {
    let message;
    try {
      message = JSON.parse(text);
    } catch {
      this.emit("server_error", new Error(`the server sent a frame that is not JSON: ${String(text).slice(0, 80)}`));
      return;
    }
    if (message.id !== undefined && this.pending.has(message.id)) {
      const { resolve, reject } = this.pending.get(message.id);
      this.pending.delete(message.id);
      if (message.type === "error") reject(new ProtocolError(message)); else resolve(message);
    } else if (message.type === "error") {
      this.emit("server_error", new ProtocolError(message));
    }
    this.emit(message.type, message);
  }

  send(message) {
    if (!this.connected) throw new Error("not connected to the server (reconnecting…)");
    this.socket.send(JSON.stringify(message));
  }

  request(message) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      try {
        this.send({ ...message, id });
      } catch (error) {
        reject(error);
        return;
      }
      this.pending.set(id, { resolve, reject });
    });
  }

  // hello, resuming the identity saved in this browser when there is one.
  async hello(name) {
    const token = localStorage.getItem(TOKEN_KEY);
    let welcome;
    try {
      welcome = await this.request({ type: "hello", protocol: 1, name, ...(token ? { token } : {}) });
    } catch (error) {
      if (!(error instanceof ProtocolError) || error.code !== "unauthorized") throw error;
      localStorage.removeItem(TOKEN_KEY);  // a token the server no longer knows
      welcome = await this.request({ type: "hello", protocol: 1, name });
    }
    localStorage.setItem(TOKEN_KEY, welcome.token);
    this.welcome = welcome;
    return welcome;
  }

  newGame(game, { opponent = "ai", side = "first", model, position } = {}) {
    return this.request({ type: "new_game", game, opponent, side, ...(model ? { model } : {}), ...(position ? { position } : {}) });
  }
  move(gameId, move) { return this.request({ type: "move", game_id: gameId, move }); }
  resign(gameId) { return this.request({ type: "resign", game_id: gameId }); }
  watch(gameId) { return this.request({ type: "watch", game_id: gameId }); }
  join(gameId) { return this.request({ type: "join", game_id: gameId }); }
  listGames() { return this.request({ type: "list_games" }); }
  subscribe(what) { return this.request({ type: "subscribe", ...what }); }
  analyze(game, position, model) {
    return this.request({ type: "analyze", game, position, ...(model ? { model } : {}) });
  }
}
