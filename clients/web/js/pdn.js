// A checkers game as PDN text (Portable Draughts Notation 3.0, English draughts,
// GameType 21), built from what the server sent: its players and its moves in
// their PDN text. Results: "1-0" Black (the first mover) wins, "0-1" White wins,
// "1/2-1/2" a draw, "*" unfinished or aborted.

const quote = (text) => String(text ?? "?").replaceAll("\\", "\\\\").replaceAll('"', '\\"');

export function pdnResult(state) {
  if (state.status === "draw") return "1/2-1/2";
  if (state.status === "win") return state.winner === 0 ? "1-0" : "0-1";
  return "*";
}

// `date` is a Date (the day the file is written, when the game's own is unknown).
export function gamePdn(state, { date = new Date(), event = "Tabula" } = {}) {
  const day = `${date.getFullYear()}.${String(date.getMonth() + 1).padStart(2, "0")}.${String(date.getDate()).padStart(2, "0")}`;
  const result = pdnResult(state);
  const tags = [
    ["Event", event], ["Date", day], ["White", state.players?.[1] ?? "?"], ["Black", state.players?.[0] ?? "?"],
    ["Result", result], ["GameType", "21"],
  ];
  if (state.game_id) tags.push(["Site", `game ${state.game_id}`]);
  if (state.tournament) tags.push(["Round", String(state.round ?? "?")], ["Tournament", state.tournament]);
  // A game from another start (a tournament's opening): SetUp and FEN, and when
  // White moves first the numbers start with "1...".
  const start = state.start ? state.start.split(";")[0] : null;
  if (start) tags.push(["SetUp", "1"], ["FEN", start]);
  const whiteFirst = start?.startsWith("W") ?? false;
  const tokens = [];
  state.moves.forEach((move, ply) => {
    const half = ply + (whiteFirst ? 1 : 0);
    if (half % 2 === 0) tokens.push(`${half / 2 + 1}.`);
    else if (ply === 0) tokens.push("1...");
    tokens.push(move);
  });
  tokens.push(result);
  const lines = [];
  let line = "";
  for (const token of tokens) {
    if (line && line.length + 1 + token.length > 80) { lines.push(line); line = token; } else line = line ? `${line} ${token}` : token;
  }
  if (line) lines.push(line);
  return `${tags.map(([name, value]) => `[${name} "${quote(value)}"]`).join("\n")}\n\n${lines.join("\n")}\n`;
}
