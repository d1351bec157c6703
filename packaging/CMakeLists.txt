# Installing Tabula (issue 23): `cmake --install build --prefix P` gives
#   P/bin/tabula
#   P/share/tabula/       the web client, the default checkers model, its
#                         checkpoints and opening book, the three-move openings
#   P/share/doc/tabula/   README, docs, the example bots
# The program finds P/share/tabula from its own path (clients/cli/data_paths.h),
# so a prefix moved elsewhere still works. `cpack -G DEB` (scripts/package) makes
# the Debian package: the same files under /usr, a system user and a service.
include(GNUInstallDirs)

install(TARGETS tabula RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(shipped ${CMAKE_INSTALL_DATADIR}/tabula)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/clients/web/ DESTINATION ${shipped}/web
  PATTERN package.json EXCLUDE)  # for Node's tests of the page, not the page
install(FILES
  ${PROJECT_SOURCE_DIR}/data/checkers-ntuple.weights
  ${PROJECT_SOURCE_DIR}/data/checkers-ntuple.json
  ${PROJECT_SOURCE_DIR}/data/checkers-ntuple.book
  ${PROJECT_SOURCE_DIR}/data/three-move-openings.txt
  DESTINATION ${shipped})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/checkers-ladder DESTINATION ${shipped})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(PROGRAMS
  ${PROJECT_SOURCE_DIR}/clients/bots/example_bot.py
  ${PROJECT_SOURCE_DIR}/clients/bots/tictactoe_bot.py
  DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES ${PROJECT_SOURCE_DIR}/clients/bots/example_bot.cc
  DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
# The service unit: /usr/lib/systemd/system in the Debian package (whose
# postinst makes its user and state folder); P/lib/systemd/system for a prefix
# install (systemd also reads /usr/local/lib/systemd/system).
install(FILES tabula.service DESTINATION lib/systemd/system)

# The Debian package: `cpack -G DEB` in the build folder (scripts/package),
# installing under /usr whatever CMAKE_INSTALL_PREFIX says.
set(CPACK_PACKAGE_NAME tabula)
set(CPACK_PACKAGE_VERSION ${TABULA_VERSION})
set(CPACK_PACKAGE_CONTACT "Tabula maintainers <maintainers@users.noreply.tabula.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "board-game AI engine, self-play learner and tournament server")
# The extended description: CPack starts each of its lines with the space
# that debian/control wants.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "board-game AI engine, self-play learner and tournament server
Tabula plays tic-tac-toe, checkers and a grid world against people and bots.
It learns from self-play (a Q-table in SQLite, an n-tuple evaluation for
checkers), serves a web client and a WebSocket protocol on one port, and runs
bot tournaments with ratings. The package installs the tabula program, its web
client and default checkers model, and a systemd service (tabula.service) that
runs `tabula serve` as the user tabula, with its state in /var/lib/tabula.")
set(CPACK_DEBIAN_FILE_NAME "tabula_${TABULA_VERSION}_amd64.deb")
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
set(CPACK_DEBIAN_PACKAGE_SECTION games)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://example.invalid/tabula")
# The libraries the program links, as dpkg-shlibdeps computes them from the
# binary (libsqlite3, libcrypto, libstdc++, libc): never a hand-kept list.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst
  ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
  ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
include(CPack)
