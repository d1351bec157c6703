// Any other game: its position text and a button per legal move, so every game
// the server hosts can be played from the page before it has a board of its own.
export function render(container, state, { interactive = false, onMove = () => {} } = {}) {
  const position = document.createElement("pre");
  position.className = "position-text";
  position.textContent = state.position;
  const buttons = (interactive ? state.legal_moves : []).map((move) => {
    const button = Object.assign(document.createElement("button"), { type: "button", textContent: move, className: "secondary" });
    button.dataset.move = move;
    button.addEventListener("click", () => onMove(move));
    return button;
  });
  const moves = document.createElement("p");
  moves.className = "text-moves";
  moves.append(...buttons);
  container.replaceChildren(position, moves);
}

export const seatNames = ["first player", "second player"];
