// Every table of the current schema (store/migrations.cc) with its columns,
// their kinds and its key, in an order that satisfies the foreign keys: what
// `tabula db copy` moves and `tabula db check` counts, the same on both
// backends. A migration that adds a table or a column adds it here too
// (store/repositories_test.cc checks the two agree).
#pragma once

#include <vector>

#include "store/backend.h"

namespace tabula::store {

struct TableInfo {
  const char* name;
  std::vector<BulkColumn> columns;
  int key_columns;  // the first columns are the key
};

const std::vector<TableInfo>& catalog();

}  // namespace tabula::store
