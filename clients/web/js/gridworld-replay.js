// Replays a recorded grid-world training run (GET /api/gridworld/trace, see
// games/gridworld/trace.h). Every step of the trace carries the new Q of the
// (field, action) it updated, so applying the steps in order rebuilds the
// learner's table exactly as it was after any step of any episode.
export class Replay {
  constructor(trace) {
    this.trace = trace;
    this.cells = trace.game.rows * trace.game.cols;
    this.episodes = trace.episodes;
    this.reset();
  }

  reset() {
    this.q = Array.from({ length: this.cells }, () => new Array(5).fill(0));
    this.known = new Array(this.cells).fill(false);
    this.episode = 0;  // the episode being shown
    this.step = 0;     // steps of it already made (0 .. its length)
  }

  length(e = this.episode) { return this.episodes[e].actions.length; }
  atEnd() { return this.episode === this.episodes.length - 1 && this.step === this.length(); }

  // The robot's field now, and the fields it has stood on in this episode.
  robot() { return this.episodes[this.episode].cells[this.step]; }
  trail() { return this.episodes[this.episode].cells.slice(0, this.step + 1); }

  // One step forward (into the next episode after the last step); false at the end.
  forward() {
    if (this.step < this.length()) {
      const ep = this.episodes[this.episode];
      const cell = ep.cells[this.step];
      this.q[cell][ep.actions[this.step]] = ep.q[this.step];
      this.known[cell] = true;
      this.step += 1;
      return true;
    }
    if (this.episode + 1 < this.episodes.length) {
      this.episode += 1;
      this.step = 0;
      return true;
    }
    return false;
  }

  // To step `step` of episode `episode` (clamped), replaying from the start when
  // going back.
  seek(episode, step = 0) {
    episode = Math.max(0, Math.min(episode, this.episodes.length - 1));
    step = Math.max(0, Math.min(step, this.length(episode)));
    if (episode < this.episode || (episode === this.episode && step < this.step)) this.reset();
    while (this.episode < episode || this.step < step) {
      if (this.episode < episode && this.step === this.length()) {
        this.episode += 1;
        this.step = 0;
      } else {
        this.forward();
      }
    }
  }

  // To the end of the current episode, or of the next one if already there.
  finishEpisode() {
    if (this.step === this.length()) this.forward();
    this.seek(this.episode, this.length());
  }

  // Greedy action of a field: the highest Q, the lowest action on ties (as the
  // learner's greedy policy); null for a field never visited.
  greedy(cell) {
    if (!this.known[cell]) return null;
    const row = this.q[cell];
    let best = 0;
    for (let a = 1; a < row.length; a++) if (row[a] > row[best]) best = a;
    return best;
  }

  // max over (field, action) of |Q - Q*|, the distance to value iteration's answer.
  errorToOptimum() {
    let worst = 0;
    this.trace.q_star.forEach((row, cell) => {
      if (row) row.forEach((v, a) => { worst = Math.max(worst, Math.abs(this.q[cell][a] - v)); });
    });
    return worst;
  }
}
