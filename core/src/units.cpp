// Engineering notation for messages (core/include/cosim/core/units.hpp).
#include "cosim/core/units.hpp"

#include <array>
#include <cmath>
#include <cstdio>

namespace cosim {

namespace {

bool takes_prefix(std::string_view unit) {
  for (std::string_view base : {"s", "m", "Pa", "W", "J", "N", "B", "Hz"})
    if (unit == base) return true;
  return false;
}

// The mantissa in [1, 1000) and the exponent (a multiple of 3) of `value`, rounded to `digits`
// significant digits first so that 999.96 becomes 1.000e3, not 1000.0.
void split(double value, int digits, double& mantissa, int& exponent) {
  const double magnitude = std::abs(value);
  exponent = magnitude > 0 ? int(std::floor(std::log10(magnitude))) : 0;
  const double scale = std::pow(10.0, digits - 1 - exponent);
  const double rounded = std::round(magnitude * scale) / scale;
  exponent = rounded > 0 ? int(std::floor(std::log10(rounded) + 1e-12)) : 0;
  exponent = exponent >= 0 ? exponent / 3 * 3 : -((-exponent + 2) / 3) * 3;
  mantissa = std::copysign(rounded / std::pow(10.0, exponent), value);
}

std::string mantissa_text(double mantissa, int digits) {
  const double magnitude = std::abs(mantissa);
  const int before = magnitude >= 100 ? 3 : magnitude >= 10 ? 2 : 1;
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", std::max(0, digits - before), mantissa);
  return text;
}

}  // namespace

std::string with_unit(double value, std::string_view unit, int digits) {
  const std::string suffix = unit.empty() ? "" : " " + std::string(unit);
  if (std::isnan(value)) return "nan" + suffix;
  if (std::isinf(value)) return (value < 0 ? "-inf" : "inf") + suffix;
  double mantissa = 0;
  int exponent = 0;
  split(value, digits, mantissa, exponent);
  const std::string number = mantissa_text(mantissa, digits);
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
    return (count < 0 ? "-" : "") + grouped;
  }
  return with_unit(count, "", digits);
}

}  // namespace cosim
