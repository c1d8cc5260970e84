#pragma once
// Result<T>: a value or an Error, like std::expected (which clang 14's libstdc++ support
// lacks, and the fuzzers are built with clang 14). Holds its value inline: no allocation.

#include <cstdlib>
#include <optional>
#include <type_traits>
#include <utility>
#include <variant>

#include "touchline/hal/error.hpp"

namespace touchline::hal {

namespace detail {
// Reached only by a programming error: taking the value of a failed result, or the
// error of a good one. Prints the error and aborts.
[[noreturn]] void bad_result_access(const Error* error);
}  // namespace detail

template <class T>
class [[nodiscard]] Result {
  static_assert(!std::is_same_v<std::remove_cv_t<T>, Error>, "Result<Error> makes no sense");

 public:
  Result(T value) : storage_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : storage_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool ok() const { return storage_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    if (!ok()) detail::bad_result_access(std::get_if<1>(&storage_));
    return *std::get_if<0>(&storage_);
  }
  const T& value() const& {
    if (!ok()) detail::bad_result_access(std::get_if<1>(&storage_));
    return *std::get_if<0>(&storage_);
  }
  T&& value() && { return std::move(value()); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }

  const Error& error() const {
    if (ok()) detail::bad_result_access(nullptr);
    return *std::get_if<1>(&storage_);
  }

  T value_or(T fallback) const { return ok() ? *std::get_if<0>(&storage_) : std::move(fallback); }

 private:
  std::variant<T, Error> storage_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return !error_.has_value(); }
  explicit operator bool() const { return ok(); }
  void value() const {
    if (!ok()) detail::bad_result_access(&*error_);
  }
  const Error& error() const {
    if (ok()) detail::bad_result_access(nullptr);
    return *error_;
  }

 private:
  std::optional<Error> error_;
};

// The success value of Result<void>, for symmetry: `return hal::ok();`.
inline Result<void> ok() { return {}; }

}  // namespace touchline::hal
