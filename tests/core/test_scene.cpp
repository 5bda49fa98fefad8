// Scene files checked at the door: ranges, units, unknown keys, overrides, canonical hash.
#include <gtest/gtest.h>

#include "cosim/core/errors.hpp"
#include "cosim/core/scene.hpp"
#include "input_error.hpp"

namespace cosim {
namespace {

const char* text = R"(name = "block"
[time]
dt = 1e-6
steps = 100
scheme = "backward_euler"
[material]
conductivity = 88.0
density = 15250
[[probe]]
name = "A"
position = [1.0e-4, 2.0e-4]
)";

TEST(Scene, ReadsTypedValuesWithRanges) {
  Scene scene = Scene::from_string(text, "block.toml");
  const auto root = scene.root();
  EXPECT_EQ(root.string("name"), "block");
  const auto time = root.section("time");
  EXPECT_DOUBLE_EQ(time.number("dt", "s", Range::positive()), 1e-6);
  EXPECT_EQ(time.integer("steps", 1, 1000000), 100);
  EXPECT_EQ(time.choice("scheme", {"forward_euler", "backward_euler", "crank_nicolson"}),
            "backward_euler");
  const auto material = root.section("material");
  EXPECT_DOUBLE_EQ(material.number("density", "kg/m3", Range::positive()),
                   15250.0);  // int accepted
  EXPECT_DOUBLE_EQ(material.number("conductivity", "W/(m K)", Range::positive()), 88.0);
  EXPECT_DOUBLE_EQ(material.number("specific_heat", "J/(kg K)", Range::positive(), 292.0), 292.0);
  const auto probes = root.sections("probe");
  ASSERT_EQ(probes.size(), 1u);
  EXPECT_EQ(probes[0].string("name"), "A");
  EXPECT_EQ(probes[0].numbers("position", "m", Range::any(), 2), (std::vector<double>{1e-4, 2e-4}));
  EXPECT_NO_THROW(scene.check_all_keys_known());
}

TEST(Scene, OutOfRangeNamesFileLineKeyAndRange) {
  Scene scene = Scene::from_string(text, "block.toml");
  const auto message = testing::input_error_of(
      [&] { scene.root().section("time").number("dt", "s", Range::closed(0, 1e-7)); });
  EXPECT_NE(message.find("block.toml:3"), std::string::npos) << message;
  EXPECT_NE(message.find("time.dt"), std::string::npos) << message;
  EXPECT_NE(message.find("[0, 1e-07]"), std::string::npos) << message;
}

TEST(Scene, UnknownKeysAreRejectedWithTheirLines) {
  Scene scene = Scene::from_string(text, "block.toml");
  const auto root = scene.root();
  root.string("name");
  root.section("time").number("dt", "s", Range::positive());
  const auto message = testing::input_error_of([&] { scene.check_all_keys_known(); });
  EXPECT_NE(message.find("block.toml:4: unknown key 'time.steps'"), std::string::npos) << message;
  EXPECT_NE(message.find("unknown key 'material'"), std::string::npos) << message;
  EXPECT_NE(message.find("unknown key 'probe'"), std::string::npos) << message;
}

TEST(Scene, SkippedSectionsBelongToThePartner) {
  Scene scene = Scene::from_string("[fem]\ndt = 1\n[fem.mesh]\nsize = 2\n[sph]\ndx = 1\ntypo = 3\n",
                                   "pair.toml");
  const auto root = scene.root();
  root.skip("fem");
  root.section("sph").number("dx", "m", Range::positive());
  const auto message = testing::input_error_of([&] { scene.check_all_keys_known(); });
  EXPECT_NE(message.find("pair.toml:7: unknown key 'sph.typo'"), std::string::npos) << message;
  EXPECT_EQ(message.find("fem"), std::string::npos) << message;
}

TEST(Scene, WrongTypesAndBadChoicesAreErrors) {
  Scene scene = Scene::from_string("a = \"x\"\nb = 1.5\nc = \"implicit\"\n", "t.toml");
  const auto root = scene.root();
  EXPECT_NE(testing::input_error_of([&] {
              root.number("a", "m", Range::any());
            }).find("expected a number"),
            std::string::npos);
  EXPECT_NE(testing::input_error_of([&] { root.integer("b", 0, 10); }).find("expected an integer"),
            std::string::npos);
  EXPECT_NE(testing::input_error_of([&] {
              root.choice("c", {"explicit", "backward_euler"});
            }).find("explicit, backward_euler"),
            std::string::npos);
  EXPECT_NE(
      testing::input_error_of([&] { root.number("missing", "m", Range::any()); }).find("missing"),
      std::string::npos);
}

TEST(Scene, SyntaxErrorNamesLineAndColumn) {
  const auto message =
      testing::input_error_of([] { Scene::from_string("a = 1\nb = = 2\n", "bad.toml"); });
  EXPECT_NE(message.find("bad.toml:2:"), std::string::npos) << message;
}

TEST(Scene, MissingFileIsAnInputError) {
  EXPECT_NE(testing::input_error_of([] {
              Scene::from_file("/nonexistent/scene.toml");
            }).find("cannot open"),
            std::string::npos);
}

TEST(Scene, OverridesReplaceAndCreateValues) {
  Scene scene = Scene::from_string(text, "block.toml");
  scene.apply_override("time.dt=2e-6");
  scene.apply_override("time.scheme=crank_nicolson");  // bare word: a string
  scene.apply_override("output.every=5");
  const auto root = scene.root();
  EXPECT_DOUBLE_EQ(root.section("time").number("dt", "s", Range::positive()), 2e-6);
  EXPECT_EQ(root.section("time").string("scheme"), "crank_nicolson");
  EXPECT_EQ(root.section("output").integer("every", 1, 100), 5);
  EXPECT_THROW(scene.apply_override("novalue"), InputError);
  EXPECT_THROW(scene.apply_override("name.sub=1"), InputError);  // name is not a table
}

TEST(Scene, CanonicalHashIgnoresLayoutButNotValues) {
  const auto a = Scene::from_string("x = 1\n[t]\ndt = 1e-6\n", "a");
  const auto b = Scene::from_string("# comment\n[t]\ndt   = 0.000001\n\n[t2]\n", "b");
  const auto c = Scene::from_string("x = 1\n[t]\ndt = 2e-6\n", "c");
  const auto d = Scene::from_string("[t]\ndt = 1e-6\n\nx = 1\n", "d");
  (void)b;
  EXPECT_EQ(a.canonical_hash(),
            Scene::from_string("x=1\n[t]\n  dt = 1.0e-6", "e").canonical_hash());
  EXPECT_NE(a.canonical_hash(), c.canonical_hash());
  EXPECT_NE(a.canonical_text(), d.canonical_text());  // d has x inside [t]
  EXPECT_EQ(fnv1a64(""), 14695981039346656037ull);    // FNV-1a offset basis
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);     // published FNV-1a 64 test vector
}

// The canonical form written out by hand from its definition in docs/protocol.md ("The scene
// hash"), which partners in other languages implement.
TEST(Scene, CanonicalTextFollowsTheDocumentedForm) {
  const auto scene = Scene::from_string(
      "name = \"a \\\"q\\\"\"\n"
      "b = true\nn = 10\nx = 5e-7\nv = [1.5, 2, []]\n"
      "[[body]]\nshape = \"r\"\n[[body]]\nt = 1000.0\n[empty]\n[z.y]\nk = -0.1\n",
      "doc");
  EXPECT_EQ(scene.canonical_text(),
            "b=true\n"
            "body[0].shape=\"r\"\n"
            "body[1].t=1000\n"
            "empty={}\n"
            "n=10\n"
            "name=\"a \\\"q\\\"\"\n"
            "v=[1.5,2,[]]\n"
            "x=4.9999999999999998e-07\n"
            "z.y.k=-0.10000000000000001\n");
  EXPECT_THROW(Scene::from_string("d = 1979-05-27\n", "date").canonical_text(), InputError);
  EXPECT_THROW(Scene::from_string("m = [{a = 1}, 2]\n", "mixed").canonical_text(), InputError);
}

TEST(Scene, DerivedKeysAreInsertedOrMustAgree) {
  Scene scene = Scene::from_string("[sph]\ndx = 2e-6\n[tool]\nrake = 0.0\n", "cut.toml");
  const std::string origin = "derived from [cutting] at cut.toml:1";
  scene.derive("sph.dx", 2e-6 * (1 + 1e-14), origin);  // the file's value agrees: it stays
  scene.derive("sph.time.end", 1e-4, origin);          // absent: inserted, tables made
  scene.derive("tool.velocity", std::vector<double>{4.0, 0.0}, origin);
  scene.derive("tool.kind", std::string("rigid"), origin);
  const auto root = scene.root();
  EXPECT_DOUBLE_EQ(root.section("sph").number("dx", "m", Range::positive()), 2e-6);
  EXPECT_DOUBLE_EQ(root.section("sph").section("time").number("end", "s", Range::positive()), 1e-4);
  EXPECT_EQ(root.section("tool").numbers("velocity", "m/s", Range::any(), 2),
            (std::vector<double>{4.0, 0.0}));
  // A value the scene sets otherwise: refused, naming the line, both values and the origin.
  const auto message = testing::input_error_of([&] { scene.derive("sph.dx", 3e-6, origin); });
  EXPECT_NE(message.find("cut.toml:2: sph.dx = 2e-06 differs from 3e-06"), std::string::npos)
      << message;
  EXPECT_NE(message.find(origin), std::string::npos) << message;
  // A derived value out of its reader's range is reported where it came from.
  const auto range = testing::input_error_of(
      [&] { root.section("sph").section("time").number("end", "s", Range::closed(0, 1e-5)); });
  EXPECT_NE(range.find(origin + ": sph.time.end"), std::string::npos) << range;
}

TEST(Scene, DerivedDefaultsGiveWayToTheScenesValue) {
  Scene scene = Scene::from_string("[channel]\ndeadline = 7.5\n", "cut.toml");
  scene.derive_default("channel.deadline", 30.0, "derived");
  scene.derive_default("channel.other", 2.0, "derived");
  const auto channel = scene.root().section("channel");
  EXPECT_DOUBLE_EQ(channel.number("deadline", "s", Range::positive()), 7.5);
  EXPECT_DOUBLE_EQ(channel.number("other", "s", Range::positive()), 2.0);
}

TEST(Scene, DerivedArraysOfTablesAndTheRoundTrip) {
  Scene scene = Scene::from_string("name = \"cut\"\n", "cut.toml");
  const std::vector<SceneRecord> bodies = {{{"shape", std::string("rectangle")},
                                            {"min", std::vector<double>{0.0, 0.0}},
                                            {"region.max", std::vector<double>{1e-3, 3e-4}},
                                            {"rows", std::int64_t(30)}}};
  scene.derive_records("sph.body", bodies, "derived");
  const auto body = scene.root().section("sph").sections("body");
  ASSERT_EQ(body.size(), 1u);
  EXPECT_EQ(body[0].string("shape"), "rectangle");
  EXPECT_EQ(body[0].section("region").numbers("max", "m", Range::any(), 2),
            (std::vector<double>{1e-3, 3e-4}));
  // Written out and read back, the scene derives to the same (idempotent) with the same hash.
  Scene back = Scene::from_string(scene.toml_text(), "back.toml");
  EXPECT_NO_THROW(back.derive_records("sph.body", bodies, "derived"));
  EXPECT_EQ(back.canonical_hash(), scene.canonical_hash());
  const std::vector<SceneRecord> other = {{{"shape", std::string("ring")}}};
  EXPECT_NE(testing::input_error_of([&] {
              back.derive_records("sph.body", other, "derived");
            }).find("[[sph.body]] differs"),
            std::string::npos);
}

TEST(Scene, OverriddenValuesAreNamedByTheirSetInMessages) {
  Scene scene = Scene::from_string(text, "block.toml");
  scene.apply_override("time.dt=-1");
  scene.apply_override("time.typo=3");
  const auto message = testing::input_error_of(
      [&] { scene.root().section("time").number("dt", "s", Range::positive()); });
  EXPECT_NE(message.find("--set time.dt=-1: time.dt"), std::string::npos) << message;
  const auto unknown = testing::input_error_of([&] { scene.check_all_keys_known(); });
  EXPECT_NE(unknown.find("--set time.typo=3: unknown key 'time.typo'"), std::string::npos)
      << unknown;
}

}  // namespace
}  // namespace cosim
