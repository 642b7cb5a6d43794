// Errors as values across module boundaries (after Draco's Status/StatusOr).
// Messages about the user's input name the file, mesh, primitive and, where it
// helps, the first bad element.
#pragma once
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace lumitex {

class Status {
public:
  Status() = default;
  static Status error(std::string message) { Status s; s.message_ = std::move(message); s.failed_ = true; return s; }
  bool ok() const { return !failed_; }
  const std::string& message() const { return message_; }

private:
  bool failed_ = false;
  std::string message_;
};

template <class T>
class StatusOr {
public:
  StatusOr(T value) : value_(std::move(value)) {}
  StatusOr(Status status) : status_(std::move(status)) {}
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T&& take() { return std::move(*value_); }

private:
  Status status_;
  std::optional<T> value_;
};

#define LUMITEX_RETURN_IF_ERROR(expr)          \
  do {                                          \
    ::lumitex::Status _st = (expr);             \
    if (!_st.ok()) return _st;                  \
  } while (0)

}  // namespace lumitex
