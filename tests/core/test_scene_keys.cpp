// Scene keys read through their declarations: the declared default, range and unit apply; a
// declaration of another table, or a read that does not match its presence, is a bug; reads by
// name are noted; the registry refuses a path twice; the unknown-key error names the reference.
#include <gtest/gtest.h>

#include <algorithm>

#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "cosim/core/scene_keys.hpp"
#include "input_error.hpp"

namespace cosim {
namespace {

using testing::input_error_of;

constexpr keys::TableKey time_table{"time", keys::required, "time stepping"};
constexpr keys::NumberKey dt{"time.dt", "s", Range::positive(), keys::required, "the step"};
constexpr keys::NumberKey safety{"time.safety", "1", Range::open_closed(0, 1), 0.5, "a factor"};
constexpr keys::NumberKey gap{"time.gap", "m", Range::non_negative(), keys::Derived{"2 dt"},
                              "a derived one"};
constexpr keys::NumberKey limit{"time.limit", "s", Range::positive(), keys::Optional{"no limit"},
                                "an optional one"};
constexpr keys::IntegerKey steps{"time.steps", 1, 100, 10, "steps"};
constexpr keys::ChoiceKey scheme{"time.scheme", "explicit|implicit", "explicit", "the scheme"};
constexpr keys::TableKey probes{"probe[]", keys::Optional{"none"}, "probes"};
constexpr keys::NumbersKey position{"probe[].position", "m",    Range::any(), 2,
                                    keys::required,     "where"};

TEST(SceneKeys, ReadsWithTheDeclaredDefaultRangeAndUnit) {
  Scene scene = Scene::from_string(
      "[time]\ndt = 1e-3\nsteps = 7\n[[probe]]\nposition = [1, 2]\n"
      "[[probe]]\nposition = [3, 4]\n",
      "s.toml");
  const auto time = scene.root().section(time_table);
  EXPECT_DOUBLE_EQ(time.number(dt), 1e-3);
  EXPECT_DOUBLE_EQ(time.number(safety), 0.5);
  EXPECT_DOUBLE_EQ(time.number(gap, 2e-3), 2e-3);
  EXPECT_EQ(time.integer(steps), 7);
  EXPECT_EQ(time.choice(scheme), "explicit");
  EXPECT_FALSE(time.has(limit));
  const auto tables = scene.root().sections(probes);
  ASSERT_EQ(tables.size(), 2u);
  EXPECT_DOUBLE_EQ(tables[0].numbers(position)[1], 2.0);
  EXPECT_DOUBLE_EQ(tables[1].numbers(position)[0], 3.0);
  EXPECT_NO_THROW(scene.check_all_keys_known());
  EXPECT_TRUE(scene.keys_read_without_declaration().empty());
  const auto read = scene.declarations_read();
  EXPECT_NE(std::find(read.begin(), read.end(), "probe[].position"), read.end());
  EXPECT_NE(std::find(read.begin(), read.end(), "time.safety"), read.end());
}

TEST(SceneKeys, OutOfRangeNamesFileLineKeyAndUnit) {
  Scene scene = Scene::from_string("[time]\ndt = 1e-3\nsafety = 2\n", "s.toml");
  const auto time = scene.root().section(time_table);
  const std::string message = input_error_of([&] { time.number(safety); });
  EXPECT_NE(message.find("s.toml:3: time.safety: value 2 1 is outside the allowed range (0, 1]"),
            std::string::npos)
      << message;
  EXPECT_NE(input_error_of([&] {
              scene.root().section(probes).numbers(position);
            }).find("required table [probe]"),
            std::string::npos);
}

TEST(SceneKeys, ADeclarationOfAnotherTableIsABug) {
  Scene scene = Scene::from_string("[time]\ndt = 1e-3\n[other]\ndt = 1\n", "s.toml");
  const auto other = scene.root().section("other");
  EXPECT_THROW(other.number(dt), InternalError);
  // A derived default read without its value, an optional key read where absent.
  const auto time = scene.root().section(time_table);
  EXPECT_THROW(time.number(gap), InternalError);
  EXPECT_THROW(time.number(limit), InternalError);
  EXPECT_THROW(time.number(safety, 0.7), InternalError);
}

TEST(SceneKeys, ReadsByNameAreNoted) {
  Scene scene = Scene::from_string("[time]\ndt = 1e-3\n", "s.toml");
  scene.root().section(time_table).number("dt", "s", Range::positive());
  EXPECT_EQ(scene.keys_read_without_declaration(), std::vector<std::string>{"time.dt"});
}

TEST(SceneKeys, TheRegistryRefusesAPathTwiceOrOutsideItsTable) {
  keys::KeyTable time{"time", "t", {"test"}, {keys::info(dt), keys::info(safety)}};
  EXPECT_NO_THROW(keys::check_registry({time}));
  keys::KeyTable twice = time;
  twice.keys.push_back(keys::info(dt));
  EXPECT_THROW(keys::check_registry({twice}), InternalError);
  keys::KeyTable misplaced{"probe[]", "p", {"test"}, {keys::info(dt)}};
  EXPECT_THROW(keys::check_registry({misplaced}), InternalError);
  EXPECT_THROW(keys::check_registry({time, keys::KeyTable{"", "", {}, {keys::info(safety)}}}),
               InternalError);
}

TEST(SceneKeys, TheReferenceGivesUnitRangeDefaultAndMeaning) {
  const std::string text = keys::markdown(
      {{"time",
        "Time.",
        {"test"},
        {keys::info(safety), keys::info(gap), keys::info(limit), keys::info(scheme)}}});
  EXPECT_NE(text.find("## [time]"), std::string::npos);
  EXPECT_NE(text.find("| `safety` | number | 1 | (0, 1] | 0.5 | a factor |"), std::string::npos)
      << text;
  EXPECT_NE(text.find("| `gap` | number | m | [0, inf) | 2 dt |"), std::string::npos) << text;
  EXPECT_NE(text.find("absent: no limit"), std::string::npos);
  EXPECT_NE(text.find("explicit, implicit"), std::string::npos);
  const std::string json = keys::json({{"time", "Time.", {"test"}, {keys::info(safety)}}});
  EXPECT_NE(json.find("\"path\": \"time.safety\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"default\": 0.5"), std::string::npos) << json;
}

TEST(SceneKeys, TheUnknownKeyErrorNamesTheReference) {
  Scene scene = Scene::from_string("[time]\ndt = 1e-3\ndtt = 2\n", "s.toml");
  scene.root().section(time_table).number(dt);
  const std::string message = input_error_of([&] { scene.check_all_keys_known(); });
  EXPECT_NE(message.find("s.toml:3: unknown key 'time.dtt'"), std::string::npos) << message;
  EXPECT_NE(message.find("docs/scene_keys.md"), std::string::npos) << message;
}

}  // namespace
}  // namespace cosim
