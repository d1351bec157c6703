# The Boost.Beast game server (issue 5).
