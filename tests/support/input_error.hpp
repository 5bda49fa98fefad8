// Test helper: the message of the InputError an action throws, or "(no error)" when it throws
// none (so that a find() on the message fails the test).
#pragma once

#include <functional>
#include <string>

#include "cosim/core/errors.hpp"

namespace cosim::testing {

inline std::string input_error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

}  // namespace cosim::testing
