// Test helper: a Config from TOML scene text, checked like a scene file.
#pragma once

#include <string>

#include "cosim/core/scene.hpp"
#include "cosim/sph/config.hpp"

namespace cosim::sph::testing {

inline Config config_from(const std::string& text) {
  Scene scene = Scene::from_string(text, "test scene");
  Config config = read_config(scene.root());
  scene.check_all_keys_known();
  return config;
}

}  // namespace cosim::sph::testing
