// Status and Result<T>: the error strategy for hot paths.
//
// Setup errors (bad config, entity creation, missing files) throw; expected
// steady-state failures (timeout, malformed or stale sample, overload, peer
// absent) return a Status; broken invariants use LIFT_CHECK (check.h).
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace lift {

class [[nodiscard]] Status {
 public:
  enum class Code {
    kOk = 0,
    kTimeout,          // a deadline passed
    kInvalidArgument,  // malformed input (e.g. inconsistent sample sizes)
    kNotFound,         // a named thing does not exist (yet)
    kUnavailable,      // peer or service unreachable / overloaded
    kClosed,           // queue or entity shut down
    kStale,            // data too old to use (policy lag, old version)
    kInternal,         // unexpected library failure (DDS rc, I/O)
  };

  Status() = default;
  static Status Ok() { return Status(); }
  static Status Timeout(std::string m) { return Status(Code::kTimeout, std::move(m)); }
  static Status InvalidArgument(std::string m) { return Status(Code::kInvalidArgument, std::move(m)); }
  static Status NotFound(std::string m) { return Status(Code::kNotFound, std::move(m)); }
  static Status Unavailable(std::string m) { return Status(Code::kUnavailable, std::move(m)); }
  static Status Closed(std::string m) { return Status(Code::kClosed, std::move(m)); }
  static Status Stale(std::string m) { return Status(Code::kStale, std::move(m)); }
  static Status Internal(std::string m) { return Status(Code::kInternal, std::move(m)); }

  bool ok() const { return code_ == Code::kOk; }
  bool IsTimeout() const { return code_ == Code::kTimeout; }
  bool IsInvalidArgument() const { return code_ == Code::kInvalidArgument; }
  bool IsNotFound() const { return code_ == Code::kNotFound; }
  bool IsUnavailable() const { return code_ == Code::kUnavailable; }
  bool IsClosed() const { return code_ == Code::kClosed; }
  bool IsStale() const { return code_ == Code::kStale; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "Timeout: no Weights within 30 s"
  std::string ToString() const;
  static const char* CodeName(Code code);

 private:
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

// A value or the Status that explains why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}          // NOLINT: implicit on purpose
  Result(Status status) : status_(std::move(status)) {}  // NOLINT
  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }

 private:
  std::optional<T> value_;
  Status status_ = Status::Internal("empty Result");
};

}  // namespace lift
