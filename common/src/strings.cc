#include "lift/common/strings.h"

namespace lift {

std::string TrimSpace(const std::string& s) {
  constexpr const char* kSpace = " \t\r\n";
  const size_t begin = s.find_first_not_of(kSpace);
  if (begin == std::string::npos) return "";
  const size_t end = s.find_last_not_of(kSpace);
  return s.substr(begin, end - begin + 1);
}

}  // namespace lift
