// Test helper: a Config from TOML scene text, checked like a scene file.
#pragma once

#include <cstdio>
#include <string>

#include "cosim/core/scene.hpp"
#include "cosim/sph/config.hpp"

namespace cosim::sph::testing {

// A number written exactly for TOML (std::to_string loses small values).
inline std::string number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  std::string text = buffer;
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

inline Config config_from(const std::string& text) {
  Scene scene = Scene::from_string(text, "test scene");
  Config config = read_config(scene.root());
  scene.check_all_keys_known();
  return config;
}

}  // namespace cosim::sph::testing
