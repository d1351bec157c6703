// Result<T>: a value or an error message, for operations on untrusted input
// (a FEN typed by a user, a frame from the network, a database file). C++20 has
// no std::expected; this is the small subset Tabula needs. Invariant violations
// are asserts, not Results.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace tabula {

struct Error {
  std::string message;  // names the input and what is wrong with it
  // What kind of failure, for callers that act on it (the store's Fault,
  // store/backend.h: busy, disk full, connection lost...); 0 when it does not matter.
  int code = 0;
};

struct Unit {};  // the value of a Result that has nothing to return

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : data_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : data_(std::move(error)) {}  // NOLINT

  bool ok() const { return data_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(data_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(data_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(data_));
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const std::string& error() const {
    assert(!ok());
    return std::get<1>(data_).message;
  }
  // The whole error, code included, to pass on unchanged.
  const Error& failure() const {
    assert(!ok());
    return std::get<1>(data_);
  }
  int code() const { return ok() ? 0 : std::get<1>(data_).code; }

 private:
  std::variant<T, Error> data_;
};

inline Error make_error(std::string message, int code = 0) {
  return Error{std::move(message), code};
}

}  // namespace tabula
