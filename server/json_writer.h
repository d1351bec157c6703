// The JSON text writer behind protocol.cc and protocol_tournaments.cc (internal
// to the codec: everything else goes through protocol.h).
#pragma once

#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/protocol.h"

namespace tabula::server::protocol {

// Writes one JSON message front to back into a string: replies are built on
// every move, and a DOM (a map node per key, then a dump) cost more than the
// rest of a move. Strings that need escaping go through nlohmann's serializer,
// so there is still one authority on JSON text.
class Writer {
 public:
  // A tic-tac-toe state is 250-300 bytes: one allocation for most messages.
  Writer() { out_.reserve(512); }

  Writer& begin_object() { return open('{'); }
  Writer& end_object() { return close('}'); }
  Writer& begin_array() { return open('['); }
  Writer& end_array() { return close(']'); }

  // A key is a JSON string like any other (analysis keys are move texts).
  Writer& key(std::string_view name) {
    separate();
    string(name);
    out_ += ':';
    need_comma_ = false;
    return *this;
  }

  Writer& value(std::string_view text) {
    separate();
    string(text);
    return done();
  }
  Writer& value(const char* text) { return value(std::string_view(text)); }
  Writer& value(const std::string& text) { return value(std::string_view(text)); }
  Writer& value(std::int64_t number) {
    separate();
    char digits[24];
    const auto end = std::to_chars(digits, digits + sizeof digits, number).ptr;
    out_.append(digits, end);
    return done();
  }
  Writer& value(int number) { return value(static_cast<std::int64_t>(number)); }
  Writer& value(double number) {
    separate();
    out_ += nlohmann::json(number).dump();  // shortest round-trip form; NaN and infinities as null
    return done();
  }
  Writer& value(bool flag) {
    separate();
    out_ += flag ? "true" : "false";
    return done();
  }
  Writer& null() {
    separate();
    out_ += "null";
    return done();
  }
  // A seat, a winner or a side to move: null when absent (negative or empty).
  Writer& value_or_null(int number) { return number < 0 ? null() : value(number); }
  Writer& value_or_null(const std::string& text) { return text.empty() ? null() : value(text); }
  Writer& value(const std::vector<std::string>& texts) {
    begin_array();
    for (const std::string& text : texts) value(text);
    return end_array();
  }
  Writer& value(const std::vector<SeatView>& seats) {
    begin_array();
    for (const SeatView& seat : seats) seat ? value(*seat) : null();
    return end_array();
  }
  // A request's id: already JSON text (parse_request dumped it), echoed as is.
  Writer& id(const RequestId& id) {
    if (id.empty()) return *this;
    key("id");
    separate();
    out_ += id;
    return done();
  }

  std::string take() { return std::move(out_); }

 private:
  static bool plain(std::string_view text) {
    return std::all_of(text.begin(), text.end(), [](char c) {
      const auto byte = static_cast<unsigned char>(c);
      return byte >= 0x20 && byte < 0x80 && c != '"' && c != '\\';
    });
  }
  void string(std::string_view text) {
    if (plain(text)) {
      out_ += '"';
      out_ += text;
      out_ += '"';
      return;
    }
    // replace: a name cut at a length limit may end inside a UTF-8 sequence.
    out_ += nlohmann::json(std::string(text))
                .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  void separate() {
    if (need_comma_) out_ += ',';
  }
  Writer& open(char bracket) {
    separate();
    out_ += bracket;
    need_comma_ = false;
    return *this;
  }
  Writer& close(char bracket) {
    out_ += bracket;
    return done();
  }
  Writer& done() {
    need_comma_ = true;
    return *this;
  }

  std::string out_;
  bool need_comma_ = false;
};

// Starts a message of `type`; the caller adds its fields and calls end_message.
inline Writer message(std::string_view type) {
  Writer out;
  out.begin_object();
  out.key("type").value(type);
  return out;
}

inline std::string end_message(Writer& out, const RequestId& id) {
  out.id(id);
  out.end_object();
  return out.take();
}

}  // namespace tabula::server::protocol
