// LearnedModel over a Q-table loaded whole from the store.
//
// Loaded fully, not lazily: reading a model once costs one scan (about 0.2 s per
// million entries, docs/benchmarks.md "Q-learner") and then every query is a hash
// probe (well under a microsecond), while a lazy read is a database query per
// position (10-20 us with SQLite) and keeps the database open for the model's lifetime. Tabula's
// tables are small enough to hold (tic-tac-toe: 2,270 entries), and the server
// queries the same positions over and over.
#include "engine/model.h"

#include "engine/agent.h"
#include "engine/mlp.h"
#include "engine/ntuple.h"
#include "engine/opening_book.h"
#include "engine/qtable.h"
#include "engine/training.h"

namespace tabula {
namespace {

class TableModel final : public LearnedModel {
 public:
  TableModel(std::string name, const DynGame& game, QTable table)
      : name_(std::move(name)), game_(game), table_(std::move(table)) {}

  const std::string& name() const override { return name_; }

  std::vector<MoveValue> move_values(const DynState& state) const override {
    std::vector<MoveValue> values;
    if (game_.is_terminal(state)) return values;
    const Canonical c = game_.canonical(state);
    const int r = table_.find(c.bytes, c.hash);
    for (Move move : game_.legal_moves(state)) {
      MoveValue value{move, 0.0, 0};
      if (r != QTable::kNotFound) {
        const Move canonical_move = game_.to_canonical(move, c.transform);
        for (const QEntry& e : table_.row(r)) {
          if (e.move == canonical_move) value = {move, e.q, e.visits};
        }
      }
      values.push_back(value);
    }
    return values;
  }

  bool knows(const DynState& state) const override {
    const Canonical c = game_.canonical(state);
    return table_.find(c.bytes, c.hash) != QTable::kNotFound;
  }

  // Same rule as greedy_move() in qlearner.h, through the DynGame face.
  Move greedy_move(const DynState& state) const override {
    const Canonical c = game_.canonical(state);
    const int r = table_.find(c.bytes, c.hash);
    if (r != QTable::kNotFound) {
      return game_.from_canonical(table_.row(r)[greedy_index(table_.row(r))].move, c.transform);
    }
    Move best = kNoMove, best_canonical = kNoMove;
    for (Move move : game_.legal_moves(state)) {
      const Move canonical_move = game_.to_canonical(move, c.transform);
      if (best == kNoMove || canonical_move < best_canonical) {
        best = move;
        best_canonical = canonical_move;
      }
    }
    return best;
  }

 private:
  std::string name_;
  const DynGame& game_;
  QTable table_;
};

}  // namespace

Result<std::unique_ptr<LearnedModel>> load_model(const ModelSource& source,
                                                 const std::string& model, const DynGame& game,
                                                 const AgentOptions* options) {
  auto spec = parse_model_spec(model);
  if (!spec) return spec.failure();
  const std::string db = source.where();
  auto found = require_model(source, spec->name);
  if (!found) return found.failure();
  if (auto same = check_model_game(*found, game, db); !same) return same.failure();
  if (is_value_model(*found)) {
    auto checkpoint = source.load_value_checkpoint(found->id, spec->games);
    if (!checkpoint) return checkpoint.failure();
    if (!*checkpoint) {
      return make_error(db + ": model '" + spec->name + "' has " +
                        (spec->games ? "no checkpoint at " + std::to_string(*spec->games) +
                                           " games (tabula models --checkpoints " + spec->name + ")"
                                     : std::string("no weights yet")));
    }
    auto book_bytes = source.load_value_book(found->id, (*checkpoint)->games);
    if (!book_bytes) return book_bytes.failure();
    std::shared_ptr<const OpeningBook> book;
    if (*book_bytes) {
      auto read = OpeningBook::deserialize(**book_bytes);
      if (!read) return make_error(db + ": model '" + model + "': " + read.error());
      book = std::make_shared<const OpeningBook>(std::move(read).value());
    }
    const AgentOptions& search = options ? *options : AgentOptions{};
    const std::string& weights = (*checkpoint)->weights;
    if (Mlp::is_mlp(weights)) {  // --learner mlp
      auto net = Mlp::deserialize(weights);
      if (!net) return make_error(db + ": model '" + model + "': " + net.error());
      return game.make_mlp_model(model, std::make_shared<const Mlp>(std::move(*net)),
                                 std::move(book), search);
    }
    auto net = NTupleNetwork::deserialize(weights);
    if (!net) return make_error(db + ": model '" + model + "': " + net.error());
    return game.make_value_model(model, std::make_shared<const NTupleNetwork>(std::move(*net)),
                                 std::move(book), search);
  }
  if (spec->games) {
    return make_error("model '" + model +
                      "': only value models (--learner ntuple) keep "
                      "checkpoints; '" +
                      spec->name + "' is a Q-table");
  }
  QTable table;
  if (auto loaded = source.load_table(found->id, table); !loaded) return loaded.failure();
  return std::unique_ptr<LearnedModel>(std::make_unique<TableModel>(model, game, std::move(table)));
}

}  // namespace tabula
