# Cross-module tests: the conformance suite over every registered game.
tabula_test(conformance_test SOURCES conformance_test.cc LIBS tabula_games)
