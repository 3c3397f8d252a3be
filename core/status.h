#pragma once
// Expected-failure reporting: file missing, bad format, too few inliers. Broken invariants throw instead.
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace twinlabel {

// Success, or a failure with a message a user can act on. [[nodiscard]]: a dropped Status is a compile warning
// (an error under -Werror=unused-result); ignore one only with an explicit (void) and a comment saying why.
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message), true); }
  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const std::string& message() const { return message_; }
  // Prefixes the message with context, e.g. Status::Error("no faces").WithContext("kidney.ply").
  Status WithContext(const std::string& context) const {
    return ok() ? *this : Status::Error(context + ": " + message_);
  }

 private:
  Status(std::string message, bool failed) : message_(std::move(message)), failed_(failed) {}
  std::string message_;
  bool failed_ = false;
};

// A value or the Status explaining why there is none ([[nodiscard]] like Status).
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT
    if (status_.ok()) throw std::logic_error("StatusOr constructed from an ok Status without a value");
  }
  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Status& status() const { return status_; }
  const T& value() const& { Check(); return *value_; }
  T& value() & { Check(); return *value_; }
  T&& value() && { Check(); return std::move(*value_); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  void Check() const {
    if (!value_) throw std::logic_error("StatusOr has no value: " + status_.message());
  }
  std::optional<T> value_;
  Status status_;
};

}  // namespace twinlabel
