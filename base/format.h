// Numbers as messages and progress lines print them; shared by schema/'s messages and cli/.
#pragma once

#include <cstdint>
#include <string>

namespace cellar {

// 1234567 -> "1,234,567".
inline std::string Thousands(uint64_t n) {
  std::string digits = std::to_string(n), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i && (digits.size() - i) % 3 == 0) out.push_back(',');
    out.push_back(digits[i]);
  }
  return out;
}

}  // namespace cellar
