// Engineering notation for messages (core/include/cosim/core/units.hpp).
#include "cosim/core/units.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

namespace cosim {

namespace {

bool takes_prefix(std::string_view unit) {
  for (std::string_view base : {"s", "m", "Pa", "W", "J", "N", "B", "Hz"})
    if (unit == base) return true;
  return false;
}

// `value` rounded to `digits` significant digits, as the mantissa's text in [1, 1000) and the
// exponent (a multiple of 3): 999.96 at 4 digits is "1.000" and 3, not "1000.0" and 0.
std::string split(double value, int digits, int& exponent) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*e", digits - 1, std::abs(value));  // d.ddde+XX
  const std::string scientific = text;
  const auto e = scientific.find('e');
  const int decimal_exponent = std::stoi(scientific.substr(e + 1));
  exponent = decimal_exponent >= 0 ? decimal_exponent / 3 * 3 : -((-decimal_exponent + 2) / 3) * 3;
  const int shift = decimal_exponent - exponent;  // 0, 1 or 2 digits before the point move up
  std::string significant;                        // the digits of the mantissa, without its point
  for (char c : scientific.substr(0, e))
    if (c != '.') significant += c;
  significant.resize(std::size_t(std::max(digits, shift + 1)), '0');
  std::string out = significant.substr(0, std::size_t(shift + 1));
  if (std::size_t(shift + 1) < significant.size())
    out += "." + significant.substr(std::size_t(shift + 1));
  return value < 0 ? std::string("-").append(out) : out;
}

}  // namespace

std::string with_unit(double value, std::string_view unit, int digits) {
  const std::string suffix = unit.empty() ? std::string() : std::string(" ").append(unit);
  if (std::isnan(value)) return std::string("nan").append(suffix);
  if (std::isinf(value)) return std::string(value < 0 ? "-inf" : "inf").append(suffix);
  int exponent = 0;
  const std::string number = split(value, digits, exponent);
  if (exponent == 0) return number + suffix;
  if (takes_prefix(unit) && exponent >= -15 && exponent <= 12) {
    static const std::array<const char*, 10> prefixes = {"f", "p", "n", "u", "m",
                                                         "",  "k", "M", "G", "T"};
    return number + " " + prefixes[std::size_t(exponent / 3 + 5)] + std::string(unit);
  }
  return number + "e" + std::to_string(exponent) + suffix;
}

std::string count_text(double count, int digits) {
  if (std::abs(count) < 1e9 && count == std::round(count)) {  // 182,700
    char text[32];
    std::snprintf(text, sizeof text, "%.0f", std::abs(count));
    std::string grouped;
    const std::string plain = text;
    for (std::size_t i = 0; i < plain.size(); ++i) {
      if (i > 0 && (plain.size() - i) % 3 == 0) grouped += ',';
      grouped += plain[i];
    }
    return count < 0 ? std::string("-").append(grouped) : grouped;
  }
  return with_unit(count, "", digits);
}

std::int64_t whole_count(double ratio) {
  if (!std::isfinite(ratio) || ratio < 0.5 || ratio > 9e15) return 0;
  const double whole = std::round(ratio);
  return std::abs(ratio - whole) <= 1e-9 * whole ? std::int64_t(whole) : 0;
}

}  // namespace cosim
