#include "games/checkers/pdn.h"

#include <algorithm>
#include <array>
#include <cctype>

namespace tabula::checkers {
namespace {

constexpr std::array<std::string_view, 7> kRoster = {"Event", "Site",  "Date",  "Round",
                                                     "White", "Black", "Result"};

// The result a token names ("2-0" etc. are the older English forms), or "".
std::string result_token(std::string_view token) {
  if (token == "1-0" || token == "2-0") return "1-0";
  if (token == "0-1" || token == "0-2") return "0-1";
  if (token == "1/2-1/2" || token == "1-1") return "1/2-1/2";
  if (token == "*") return "*";
  return "";
}

bool is_space(char c) {
  return std::isspace(static_cast<unsigned char>(c)) != 0;
}

class PdnReader {
 public:
  PdnReader(const Checkers& game, std::string_view text) : game_(game), text_(text) {}

  Result<std::vector<PdnGame>> read() {
    while (true) {
      while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
      if (pos_ == text_.size()) break;
      const char c = text_[pos_];
      if (c == '%' && (pos_ == 0 || text_[pos_ - 1] == '\n')) {
        skip_line();
      } else if (c == ';') {
        skip_line();
      } else if (c == '[') {
        if (!current_.moves.empty() || started_) {
          if (auto done = finish(); !done) return make_error(done.error());
        }
        if (auto tag = read_tag(); !tag) return make_error(tag.error());
        in_game_ = true;
      } else if (c == '{') {
        if (auto skipped = skip_comment(); !skipped) return make_error(skipped.error());
      } else if (c == '(') {
        if (auto skipped = skip_variation(); !skipped) return make_error(skipped.error());
      } else if (c == ')') {
        return fail("')' without a matching '('");
      } else if (c == '$') {
        ++pos_;
        while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) ++pos_;
      } else if (auto token = read_token(); !token) {
        return make_error(token.error());
      }
    }
    if (in_game_) {
      if (auto done = finish(); !done) return make_error(done.error());
    }
    return std::move(games_);
  }

 private:
  Error fail(const std::string& why) const {
    const int line = 1 + static_cast<int>(std::count(text_.begin(), text_.begin() + pos_, '\n'));
    std::string where = "PDN game " + std::to_string(games_.size() + 1);
    if (const std::string* event = current_.tag("Event")) where += " (Event \"" + *event + "\")";
    return make_error(where + ", line " + std::to_string(line) + ": " + why);
  }

  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }

  Result<bool> skip_comment() {
    const std::size_t end = text_.find('}', pos_);
    if (end == std::string_view::npos) return fail("comment '{' is never closed");
    pos_ = end + 1;
    return true;
  }

  Result<bool> skip_variation() {
    int depth = 0;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '{') {
        if (auto skipped = skip_comment(); !skipped) return skipped;
        continue;
      }
      ++pos_;
      if (c == '(') ++depth;
      if (c == ')' && --depth == 0) return true;
    }
    return fail("variation '(' is never closed");
  }

  Result<bool> read_tag() {
    ++pos_;  // '['
    std::string name, value;
    while (pos_ < text_.size() &&
           (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) {
      name += text_[pos_++];
    }
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    if (name.empty() || pos_ == text_.size() || text_[pos_] != '"') {
      return fail("a tag is written [Name \"value\"]");
    }
    ++pos_;
    // A value is one line: a backslash escapes the next character, but not a
    // line break (the writer never writes one, so a value always reads back).
    while (pos_ < text_.size() && text_[pos_] != '"' && text_[pos_] != '\n') {
      if (text_[pos_] == '\\' && pos_ + 1 < text_.size() && text_[pos_ + 1] != '\n') ++pos_;
      value += text_[pos_++];
    }
    if (pos_ == text_.size() || text_[pos_] != '"')
      return fail("tag " + name + ": the value's '\"' is never closed");
    ++pos_;
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    if (pos_ == text_.size() || text_[pos_] != ']') return fail("tag " + name + ": ']' expected");
    ++pos_;
    current_.tags.emplace_back(std::move(name), std::move(value));
    return true;
  }

  Result<bool> read_token() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_]) &&
           std::string_view("{([;)").find(text_[pos_]) == std::string_view::npos) {
      ++pos_;
    }
    std::string_view token = text_.substr(start, pos_ - start);
    in_game_ = true;
    if (const std::string result = result_token(token); !result.empty()) {
      current_.result = result;
      return finish();
    }
    // A move number ("12." or "12..."), maybe glued to the move ("1.11-15").
    std::size_t digits = 0;
    while (digits < token.size() && std::isdigit(static_cast<unsigned char>(token[digits])))
      ++digits;
    if (digits > 0 && digits < token.size() && token[digits] == '.') {
      token.remove_prefix(digits);
      while (!token.empty() && token.front() == '.') token.remove_prefix(1);
    }
    while (!token.empty() && (token.back() == '!' || token.back() == '?')) token.remove_suffix(1);
    if (token.empty()) return true;
    if (auto ready = start_position(); !ready) return ready;
    auto move = game_.parse_move(state_, token);
    if (!move) {
      pos_ = start;
      return fail("move " + std::to_string(current_.moves.size() / 2 + 1) + ": " + move.error());
    }
    Rng rng;
    game_.apply(state_, *move, rng);
    current_.moves.push_back(*move);
    return true;
  }

  // Sets up the start position from the tags, once per game.
  Result<bool> start_position() {
    if (started_) return true;
    started_ = true;
    if (const std::string* type = current_.tag("GameType")) {
      if (type->substr(0, type->find(',')) != "21") {
        return fail("GameType " + *type + " is not English draughts (21)");
      }
    }
    state_ = game_.initial_state();
    if (const std::string* fen = current_.tag("FEN")) {
      auto start = game_.parse_state(*fen);
      if (!start) return fail("tag FEN: " + start.error());
      state_ = *start;
      current_.start_fen = game_.to_text(state_);
    }
    return true;
  }

  Result<bool> finish() {
    if (auto ready = start_position(); !ready) return ready;
    if (current_.result == "*") {
      if (const std::string* result = current_.tag("Result");
          result && !result_token(*result).empty()) {
        current_.result = result_token(*result);
      }
    }
    games_.push_back(std::move(current_));
    current_ = PdnGame{};
    started_ = false;
    in_game_ = false;
    return true;
  }

  const Checkers& game_;
  std::string_view text_;
  std::size_t pos_ = 0;
  std::vector<PdnGame> games_;
  PdnGame current_;
  State state_;
  bool started_ = false;  // the current game's start position is set up
  bool in_game_ = false;  // something of the current game has been read
};

// A tag value as a PDN string. PDN strings are one line, so a line break in a
// value set by a program (not read from PDN, which cannot hold one) is written
// as a space.
std::string quoted(const std::string& value) {
  std::string out = "\"";
  for (char c : value) {
    if (c == '"' || c == '\\') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

}  // namespace

const std::string* PdnGame::tag(std::string_view name) const {
  for (const auto& [key, value] : tags)
    if (key == name) return &value;
  return nullptr;
}

Result<std::vector<PdnGame>> read_pdn(const Checkers& game, std::string_view text) {
  return PdnReader(game, text).read();
}

std::string write_pdn(const Checkers& game, const PdnGame& pdn) {
  std::string out;
  for (std::string_view name : kRoster) {
    const std::string* value = pdn.tag(name);
    out += '[';
    out += name;
    out += ' ';
    out += quoted(name == "Result" ? pdn.result : value ? *value : "?");
    out += "]\n";
  }
  if (!pdn.start_fen.empty()) out += "[SetUp \"1\"]\n[FEN " + quoted(pdn.start_fen) + "]\n";
  for (const auto& [name, value] : pdn.tags) {
    if (std::find(kRoster.begin(), kRoster.end(), name) != kRoster.end()) continue;
    if (name == "SetUp" || name == "FEN") continue;
    out += "[" + name + " " + quoted(value) + "]\n";
  }
  out += '\n';

  State state = game.initial_state();
  if (!pdn.start_fen.empty()) {
    auto start = game.parse_state(pdn.start_fen);
    assert(start.ok());
    state = *start;
  }
  std::string line;
  const auto add = [&](const std::string& word) {
    if (!line.empty() && line.size() + 1 + word.size() > 79) {
      out += line + '\n';
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  };
  int number = 1;
  Rng rng;
  for (std::size_t i = 0; i < pdn.moves.size(); ++i) {
    std::string word = game.move_to_text(state, pdn.moves[i]);
    if (game.current_player(state) == kBlack) {
      word = std::to_string(number) + ". " + word;
    } else {
      if (i == 0) word = std::to_string(number) + "... " + word;
      ++number;
    }
    add(word);
    game.apply(state, pdn.moves[i], rng);
  }
  add(pdn.result);
  return out + line + "\n";
}

}  // namespace tabula::checkers
