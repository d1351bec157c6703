# Robot football grid world: see games/gridworld/gridworld.h (issue 6).
