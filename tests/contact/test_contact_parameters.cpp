// The [contact] table of a scene: defaults, units, ranges, and errors that name the key.
#include <gtest/gtest.h>

#include <string>

#include "cosim/contact/contact_parameters.hpp"
#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"

namespace cosim::contact {
namespace {

TEST(ContactParameters, SceneValuesAndDefaults) {
  Scene scene = Scene::from_string(
      "[contact]\npenalty_stiffness = 0.05\nfriction_coefficient = 0.35\nconductance = 1e8\n"
      "thermal_update = \"explicit\"\n",
      "test.toml");
  const ContactParameters p = read_contact_parameters(scene.root().section("contact"), 2e-6, 526);
  scene.check_all_keys_known();
  EXPECT_DOUBLE_EQ(p.penalty_stiffness, 0.05);
  EXPECT_DOUBLE_EQ(p.contact_conductance, 1e8);
  EXPECT_DOUBLE_EQ(p.thermal_contact_distance, 1e-6);  // half the spacing by default
  EXPECT_DOUBLE_EQ(p.contact_length, 2e-6);
  EXPECT_DOUBLE_EQ(p.friction_heat_to_tool, 0.5);
  EXPECT_EQ(p.thermal_update, ThermalUpdate::explicit_rate);
}

TEST(ContactParameters, OutOfRangeValueNamesTheKeyAndLine) {
  Scene scene = Scene::from_string("[contact]\nfriction_heat_to_tool = 1.5\n", "bad.toml");
  try {
    read_contact_parameters(scene.root().section("contact"), 2e-6, 526);
    FAIL() << "no error for beta_fri = 1.5";
  } catch (const InputError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("friction_heat_to_tool"), std::string::npos) << what;
    EXPECT_NE(what.find("bad.toml:2"), std::string::npos) << what;
  }
}

TEST(ContactParameters, ValidateRejectsANonPositiveContactLength) {
  ContactParameters p;
  p.contact_length = 0;
  EXPECT_THROW(validate(p), InputError);
  p.contact_length = 1e-6;
  EXPECT_NO_THROW(validate(p));
  p.penalty_stiffness = 0;
  EXPECT_THROW(validate(p), InputError);
}

}  // namespace
}  // namespace cosim::contact
