// Invariant checks. A failed LIFT_CHECK is a bug: it logs critical with the
// condition, file and line, then aborts. Never use it for input validation.
#pragma once

#include <sstream>
#include <string>

namespace lift::internal {
[[noreturn]] void CheckFailed(const char* condition, const char* file, int line, const std::string& message);
}  // namespace lift::internal

#define LIFT_CHECK(cond)                                                       \
  do {                                                                         \
    if (!(cond)) ::lift::internal::CheckFailed(#cond, __FILE__, __LINE__, ""); \
  } while (0)

// LIFT_CHECK_MSG(n > 0, "n=" << n)
#define LIFT_CHECK_MSG(cond, stream_expr)                                             \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::ostringstream lift_check_os_;                                              \
      lift_check_os_ << stream_expr;                                                  \
      ::lift::internal::CheckFailed(#cond, __FILE__, __LINE__, lift_check_os_.str()); \
    }                                                                                 \
  } while (0)

#ifdef NDEBUG
#define LIFT_DCHECK(cond) \
  do {                    \
  } while (0)
#else
#define LIFT_DCHECK(cond) LIFT_CHECK(cond)
#endif
