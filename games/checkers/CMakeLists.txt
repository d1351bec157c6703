# English draughts: see games/checkers/checkers.h (issue 4).
