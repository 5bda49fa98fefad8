// Numbers with their units for messages and logs, in engineering notation: "879.3 ps",
// "1.250 mm", "182.7e3 particles", never "0.000000 s".
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace cosim {

// `value` in `unit` with `digits` significant digits: an SI prefix for the base units s, m, Pa,
// W, J, N, B and Hz ("3.500 um", "12.6 kJ"), else a power of ten that is a multiple of three
// ("100.0e6 W/(m2 K)", "300.0 K"). Non-finite values print as "nan" / "inf" with the unit.
std::string with_unit(double value, std::string_view unit, int digits = 4);

// A count: a whole number below 1e9 with its thousands grouped (182700 -> "182,700"), else in
// engineering notation (2.4e9 -> "2.400e9").
std::string count_text(double count, int digits = 4);

// The whole number `ratio` is (a count of steps or windows that must fit exactly): its rounded
// value when that is at least 1 and within 1e-9 of ratio relatively, else 0 (also for a ratio
// that is not finite). The one rule of every "a whole number of steps / windows" check.
std::int64_t whole_count(double ratio);

}  // namespace cosim
