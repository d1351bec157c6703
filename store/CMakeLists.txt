# The store: every table Tabula keeps and all of its SQL, over two backends
# (SQLite, the embedded default; PostgreSQL through libpq). Above engine/ (it
# stores engine's Q-tables and weights), below server/ and the commands.
add_library(tabula_store STATIC
  backend.cc
  sqlite.cc
  postgres.cc
  url.cc
  migrations.cc
  database.cc
  records.cc
  models.cc
  accounts.cc
  games.cc
  cluster.cc
  tournaments.cc
  game_store.cc
  serve_lock.cc
  catalog.cc
  copy.cc
  distributed_training.cc
  training_live.cc
)
target_include_directories(tabula_store PUBLIC ${PROJECT_SOURCE_DIR})
find_package(OpenSSL REQUIRED)  # libcrypto's SHA-256 for the tables' checksums (db copy)
target_link_libraries(tabula_store PUBLIC tabula_engine PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL
  OpenSSL::Crypto Threads::Threads)

# The store through the real `tabula` binary (tests/process.h): kills, signals,
# bad files and databases, on both backends.
tabula_test(store_test SOURCES store_test.cc
  LIBS tabula_store tabula_test_process nlohmann_json::nlohmann_json SQLite::SQLite3
    PostgreSQL::PostgreSQL
  POSTGRES)
add_dependencies(store_test tabula)

# The server's store and the repositories on both backends (real databases).
tabula_test(game_store_test SOURCES game_store_test.cc LIBS tabula_store POSTGRES)
tabula_test(models_test SOURCES models_test.cc LIBS tabula_store POSTGRES)
# db copy and db check through the real binary.
tabula_test(copy_test SOURCES copy_test.cc LIBS tabula_store tabula_test_process
  nlohmann_json::nlohmann_json POSTGRES)
target_compile_definitions(copy_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(copy_test tabula)
# Opening books through the real binary: book build, the shipped book, the
# upgrade of a file from before the store layer.
tabula_test(books_test SOURCES books_test.cc
  LIBS tabula_store tabula_test_process nlohmann_json::nlohmann_json POSTGRES)
target_compile_definitions(books_test PRIVATE TABULA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(books_test tabula)
# Distributed training's repository on both backends (claims, epochs, versions).
tabula_test(distributed_training_store_test SOURCES distributed_training_test.cc LIBS tabula_store
  POSTGRES)
