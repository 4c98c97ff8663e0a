#pragma once
// Numbers in messages, exactly: a value just outside a range must not print as its limit (1.0000000001
// as "1"), so a message's number reads back as the double it stands for.
#include <cstdio>
#include <cstdlib>
#include <string>

namespace quadtrack {

/// `v` in %g form with `digits` significant digits, or as many more (up to 17) as it takes to read back
/// as `v` exactly: 0.3 stays "0.3", 0.30000000000000004 is shown whole. NaN and infinities as %g writes them.
inline std::string exact_number(double v, int digits = 9) {
  char buf[40];
  for (int p = digits; p < 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// `v` to `digits` significant digits, for a value checked to a tolerance (a limit met to 1e-6 shown to
/// 9 digits is exact enough; 0.16999999999842588 would be noise).
inline std::string rounded_number(double v, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace quadtrack
