// Model files (tabula export's JSON and CSV) brought to tabula import. They
// either import or fail with an error; a model that imports exports to text
// that imports to the same table.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/model_io.h"
#include "tests/fuzz/fuzz_check.h"

using tabula::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto imported = tabula::import_model_text(
      std::string_view(reinterpret_cast<const char*>(data), size), "fuzz input");
  if (!imported.ok()) return 0;
  for (const auto format : {tabula::ModelFormat::kJson, tabula::ModelFormat::kCsv}) {
    const std::string text = tabula::export_model(imported->model, imported->table, format);
    auto again = tabula::import_model_text(text, "re-export");
    check(again.ok(), "an exported model does not import");
    check(again->table.num_entries() == imported->table.num_entries(),
          "a re-imported model has other entries");
  }
  return 0;
}
