#include "engine/model_io.h"

#include <charconv>
#include <cstdio>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace tabula {
namespace {

constexpr int kFormatVersion = 1;
constexpr std::string_view kCsvMagic = "# tabula_model 1 ";
// A JSON whole number from 0 to 2^63 - 1: a count read into an int64 without
// overflow (a double such as 2e98 is refused, not converted).
bool is_count(const nlohmann::json& value) {
  if (value.is_number_unsigned()) {
    return value.get<std::uint64_t>() <=
           static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  }
  return value.is_number_integer() && value.get<std::int64_t>() >= 0;
}

constexpr std::string_view kCsvHeader = "state,hash,move,q,visits";

std::string to_hex(std::string_view bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  for (unsigned char byte : bytes) {
    hex += kDigits[byte >> 4];
    hex += kDigits[byte & 15];
  }
  return hex;
}

std::optional<std::string> from_hex(std::string_view hex) {
  if (hex.size() % 2 != 0) return std::nullopt;
  std::string bytes;
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    unsigned value = 0;
    auto [end, ec] = std::from_chars(hex.data() + i, hex.data() + i + 2, value, 16);
    if (ec != std::errc() || end != hex.data() + i + 2) return std::nullopt;
    bytes += static_cast<char>(value);
  }
  return bytes;
}

std::string hash_hex(std::uint64_t hash) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

// A stored JSON object; anything else (damaged or empty) becomes {}.
nlohmann::json object_or_empty(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  return j.is_object() ? j : nlohmann::json::object();
}

nlohmann::json model_json(const ModelInfo& m) {
  return {{"name", m.name},
          {"game", m.game},
          {"game_params", object_or_empty(m.game_params)},
          {"hyperparams", object_or_empty(m.hyperparams)},
          {"episodes", m.episodes}};
}

Result<ModelInfo> model_from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("name") || !j["name"].is_string() || !j.contains("game") ||
      !j["game"].is_string() || !j.contains("game_params") || !j["game_params"].is_object()) {
    return make_error(source + ": the model header needs name, game and game_params");
  }
  ModelInfo m;
  m.name = j["name"];
  m.game = j["game"];
  m.game_params = j["game_params"].dump();
  m.hyperparams = j.value("hyperparams", nlohmann::json::object()).dump();
  const auto episodes = j.find("episodes");
  if (episodes != j.end() && !episodes->is_null()) {
    if (!is_count(*episodes)) {
      return make_error(source + ": the model header's episodes must be a whole number from 0 " +
                        "to 2^63 - 1");
    }
    m.episodes = episodes->get<std::int64_t>();
  }
  return m;
}

// Adds one entry; the entries of a state must be consecutive with ascending moves.
struct TableBuilder {
  QTable table;
  std::string key;
  std::uint64_t hash = 0;
  std::vector<QEntry> entries;

  std::optional<std::string> add(const std::string& state, std::uint64_t h, QEntry entry) {
    if (!entries.empty() && state == key) {
      if (h != hash) return "the hash differs from the state's earlier entries";
      if (entry.move <= entries.back().move) return "moves of a state must ascend";
    } else {
      if (auto flushed = flush()) return flushed;
      key = state;
      hash = h;
    }
    entries.push_back(entry);
    return std::nullopt;
  }
  std::optional<std::string> flush() {
    if (entries.empty()) return std::nullopt;
    if (table.find(key, hash) != QTable::kNotFound) return "a state appears twice, apart";
    table.insert_entries(key, hash, entries);
    entries.clear();
    return std::nullopt;
  }
};

Result<ImportedModel> import_json(std::string_view text, const std::string& source) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return make_error(source + ": not valid JSON");
  if (!j.is_object() || j.value("tabula_model", 0) != kFormatVersion || !j.contains("model") ||
      !j.contains("q_values") || !j["q_values"].is_array()) {
    return make_error(source + ": not a Tabula model export (format " +
                      std::to_string(kFormatVersion) + ")");
  }
  auto model = model_from_json(j["model"], source);
  if (!model) return make_error(model.error());
  TableBuilder builder;
  std::size_t index = 0;
  for (const auto& e : j["q_values"]) {
    const std::string where = source + ": q_values[" + std::to_string(index++) + "]: ";
    if (!e.is_object() || !e.contains("state") || !e["state"].is_string() || !e.contains("hash") ||
        !e["hash"].is_string() || !e.contains("move") || !e["move"].is_number_integer() ||
        !e.contains("q") || !e["q"].is_number() || !e.contains("visits") ||
        !is_count(e["visits"]) || !is_count(e["move"]) ||
        e["move"].get<std::int64_t>() > std::numeric_limits<Move>::max()) {
      return make_error(where + "needs state, hash (hex strings), move, q and visits");
    }
    auto state = from_hex(e["state"].get<std::string>());
    const std::string hash_text = e["hash"];
    std::uint64_t hash = 0;
    auto [end, ec] =
        std::from_chars(hash_text.data(), hash_text.data() + hash_text.size(), hash, 16);
    if (!state || ec != std::errc() || end != hash_text.data() + hash_text.size()) {
      return make_error(where + "state and hash must be hex");
    }
    if (auto bad = builder.add(
            *state, hash,
            {e["move"].get<Move>(), e["visits"].get<std::int64_t>(), e["q"].get<double>()})) {
      return make_error(where + *bad);
    }
  }
  if (auto bad = builder.flush()) return make_error(source + ": " + *bad);
  return ImportedModel{*model, std::move(builder.table)};
}

Result<ImportedModel> import_csv(std::string_view text, const std::string& source) {
  std::istringstream in{std::string(text)};
  std::string line;
  std::getline(in, line);
  if (line.rfind(kCsvMagic, 0) != 0) return make_error(source + ": not a Tabula model export");
  const auto header = nlohmann::json::parse(line.substr(kCsvMagic.size()), nullptr, false);
  auto model = model_from_json(header, source + ": line 1");
  if (!model) return make_error(model.error());
  std::getline(in, line);
  if (line != kCsvHeader) {
    return make_error(source + ": line 2: expected the header '" + std::string(kCsvHeader) + "'");
  }
  TableBuilder builder;
  for (int number = 3; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::string where = source + ": line " + std::to_string(number) + ": ";
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    if (fields.size() != 5)
      return make_error(where + "expected 5 fields (" + std::string(kCsvHeader) + ")");
    auto state = from_hex(fields[0]);
    std::uint64_t hash = 0;
    Move move = 0;
    std::int64_t visits = 0;
    const auto whole = [](const std::string& f, auto& value, int base) {
      auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), value, base);
      return ec == std::errc() && end == f.data() + f.size();
    };
    char* q_end = nullptr;
    const double q = std::strtod(fields[3].c_str(), &q_end);
    if (!state || !whole(fields[1], hash, 16) || !whole(fields[2], move, 10) ||
        !whole(fields[4], visits, 10) || fields[3].empty() || *q_end != '\0') {
      return make_error(where + "bad number or hex field");
    }
    if (auto bad = builder.add(*state, hash, {move, visits, q})) return make_error(where + *bad);
  }
  if (auto bad = builder.flush()) return make_error(source + ": " + *bad);
  return ImportedModel{*model, std::move(builder.table)};
}

}  // namespace

std::string export_model(const ModelInfo& model, const QTable& table, ModelFormat format) {
  if (format == ModelFormat::kJson) {
    nlohmann::json values = nlohmann::json::array();
    for (int r = 0; r < table.num_rows(); ++r) {
      const std::string state = to_hex(table.key_of(r)), hash = hash_hex(table.hash_of(r));
      for (const QEntry& e : table.row(r)) {
        values.push_back(
            {{"state", state}, {"hash", hash}, {"move", e.move}, {"q", e.q}, {"visits", e.visits}});
      }
    }
    return nlohmann::json{
               {"tabula_model", kFormatVersion}, {"model", model_json(model)}, {"q_values", values}}
               .dump() +
           "\n";
  }
  std::string out =
      std::string(kCsvMagic) + model_json(model).dump() + "\n" + std::string(kCsvHeader) + "\n";
  char q[32];
  for (int r = 0; r < table.num_rows(); ++r) {
    const std::string prefix = to_hex(table.key_of(r)) + "," + hash_hex(table.hash_of(r)) + ",";
    for (const QEntry& e : table.row(r)) {
      std::snprintf(q, sizeof q, "%.17g", e.q);
      out += prefix + std::to_string(e.move) + "," + q + "," + std::to_string(e.visits) + "\n";
    }
  }
  return out;
}

Result<ImportedModel> import_model_text(std::string_view text, const std::string& source) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && text[first] == '{') return import_json(text, source);
  return import_csv(text, source);
}

}  // namespace tabula
