// Scene files (TOML) checked at the door: every value read with its allowed range and unit, and
// every key that no part of the program asked for rejected as unknown, with file and line.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace cosim {

// An allowed interval for a number; open or closed at each end.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;
  static constexpr Range positive() {
    return {0.0, std::numeric_limits<double>::infinity(), false, true};
  }
  static constexpr Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), true, true};
  }
  static constexpr Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  static constexpr Range open_closed(double lo, double hi) { return {lo, hi, false, true}; }
  static constexpr Range open(double lo, double hi) { return {lo, hi, false, false}; }
  static constexpr Range any() { return {}; }
  bool contains(double value) const;
  std::string describe() const;  // "(0, inf)", "[0, 1]"
};

class Scene;

namespace keys {  // the declarations of scene keys (cosim/core/scene_keys.hpp)
struct NumberKey;
struct IntegerKey;
struct BooleanKey;
struct StringKey;
struct ChoiceKey;
struct NumbersKey;
struct TableKey;
}  // namespace keys

// A value the program derives into a scene from higher-level keys (Scene::derive).
using SceneValue = std::variant<double, std::int64_t, bool, std::string, std::vector<double>>;
// One table of a derived array of tables, flat: a key "region.min" makes a sub-table.
using SceneRecord = std::vector<std::pair<std::string, SceneValue>>;

// One [table] of a scene. Reading a key marks it as known; Scene::check_all_keys_known() then
// reports every key nobody read. Errors are cosim::InputError "file:line: what".
//
// The solvers read every key through its declaration (cosim/core/scene_keys.hpp), which gives
// its unit, range and default; the declaration's path must be this table's (an InternalError
// otherwise). The reads by name below are the scene API's own (its tests); a key read by name is
// noted (Scene::keys_read_without_declaration) so that a test finds a solver doing so.
class SceneSection {
 public:
  bool has(std::string_view key) const;

  // Reads by declaration. A key with a constant default falls back to it; one with a derived
  // default takes the value computed at the read site (`derived`); an optional one is read only
  // where has() says it is there; a required one must be there.
  double number(const keys::NumberKey& key) const;
  double number(const keys::NumberKey& key, double derived) const;
  std::int64_t integer(const keys::IntegerKey& key) const;
  std::int64_t integer(const keys::IntegerKey& key, std::int64_t derived) const;
  bool boolean(const keys::BooleanKey& key) const;
  std::string string(const keys::StringKey& key) const;
  std::string choice(const keys::ChoiceKey& key) const;
  std::string choice(const keys::ChoiceKey& key, std::string_view derived) const;
  std::vector<double> numbers(const keys::NumbersKey& key) const;
  bool has(const keys::NumberKey& key) const;
  bool has(const keys::StringKey& key) const;
  bool has(const keys::NumbersKey& key) const;
  bool has(const keys::IntegerKey& key) const;
  bool has(const keys::TableKey& key) const;
  SceneSection section(const keys::TableKey& key) const;
  std::optional<SceneSection> optional_section(const keys::TableKey& key) const;
  std::vector<SceneSection> sections(const keys::TableKey& key) const;

  // A required number (int or float in the file) in `unit` (SI) within `range`.
  double number(std::string_view key, std::string_view unit, Range range) const;
  // An optional number with a default used when the key is absent.
  double number(std::string_view key, std::string_view unit, Range range, double fallback) const;
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max) const;
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max,
                       std::int64_t fallback) const;
  bool boolean(std::string_view key) const;
  bool boolean(std::string_view key, bool fallback) const;
  std::string string(std::string_view key) const;
  std::string string(std::string_view key, std::string_view fallback) const;
  // A string that must be one of `choices`.
  std::string choice(std::string_view key, const std::vector<std::string>& choices) const;
  std::string choice(std::string_view key, const std::vector<std::string>& choices,
                     std::string_view fallback) const;
  // An array of numbers, each within range; `length` 0 means any length.
  std::vector<double> numbers(std::string_view key, std::string_view unit, Range range,
                              std::size_t length = 0) const;
  // A sub-table; required unless optional_section is used.
  SceneSection section(std::string_view key) const;
  std::optional<SceneSection> optional_section(std::string_view key) const;
  // An array of tables ([[probe]] ...).
  std::vector<SceneSection> sections(std::string_view key) const;
  // Marks `key` and everything under it as known without reading it: for a section that belongs
  // to the partner process (the FEM solver skips [sph], and the other way round).
  void skip(std::string_view key) const;
  // The names of the keys of this table (for tables keyed by user-given names).
  std::vector<std::string> keys() const;

  // "fem.time" for messages; "" at the root.
  const std::string& path() const noexcept { return path_; }
  // "file:line" of this table (or of one of its keys), for messages.
  std::string where(std::string_view key = {}) const;
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;

 private:
  friend class Scene;
  SceneSection(const Scene* scene, const void* table, std::string path)
      : scene_(scene), table_(table), path_(std::move(path)) {}
  std::string full_key(std::string_view key) const;
  void mark(std::string_view key) const;
  // Checks that `path` is the declaration of a key of this table, notes it as read by
  // declaration and returns the key's name within the table.
  std::string_view declared(std::string_view path) const;
  void note_undeclared(std::string_view key) const;
  double number_at(std::string_view key, std::string_view unit, Range range,
                   std::optional<double> fallback) const;
  std::int64_t integer_at(std::string_view key, std::int64_t min, std::int64_t max,
                          std::optional<std::int64_t> fallback) const;
  bool boolean_at(std::string_view key, std::optional<bool> fallback) const;
  std::string string_at(std::string_view key, std::optional<std::string_view> fallback) const;
  std::string choice_at(std::string_view key, const std::vector<std::string>& choices,
                        std::optional<std::string_view> fallback) const;
  std::vector<double> numbers_at(std::string_view key, std::string_view unit, Range range,
                                 std::size_t length) const;
  std::optional<SceneSection> optional_section_at(std::string_view key) const;
  std::vector<SceneSection> sections_at(std::string_view key) const;
  const Scene* scene_;
  const void* table_;  // a toml::table, kept opaque so toml++ stays out of this header
  std::string path_;
};

class Scene {
 public:
  // Parses a scene file; a syntax error is an InputError with the file, line and column.
  static Scene from_file(const std::string& file);
  // The largest scene file read [bytes] (a scene is a page of keys; more is not a scene).
  static constexpr std::size_t max_scene_bytes = std::size_t(16) << 20;
  static Scene from_string(std::string_view text, std::string source_name);
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  // Applies "dotted.key=value" (value in TOML syntax; bare words are taken as strings), before
  // any key is read. Throws InputError naming the override.
  void apply_override(std::string_view assignment);

  // Sets the dotted `key` to a value derived from other keys (a [cutting] table, say), before
  // any key is read. `origin` names what it came from ("derived from [cutting] at cut.toml:12"),
  // for the messages about that key. A key the scene already holds must hold the same value
  // (numbers to 1e-12 relative), so a scene written out with its derived keys reads back the
  // same; otherwise InputError naming the key, both values and the origin.
  void derive(std::string_view key, const SceneValue& value, const std::string& origin);
  // A derived default: set only when the scene does not hold the key (a value the scene may give
  // otherwise, such as a deadline).
  void derive_default(std::string_view key, const SceneValue& value, const std::string& origin);
  // The same for a whole array of tables ([[sph.body]]): absent from the scene, or equal.
  void derive_records(std::string_view key, const std::vector<SceneRecord>& records,
                      const std::string& origin);
  // The scene as TOML text (after overrides and derived keys), for the record of a run.
  std::string toml_text() const;

  SceneSection root() const;
  // Throws InputError listing every key present in the file that no part of the program read.
  void check_all_keys_known() const;
  // The keys (full paths) read by name rather than by declaration, and the declarations read
  // (their paths, "sph.body[].min"), for the tests that hold the solvers to their registries.
  std::vector<std::string> keys_read_without_declaration() const;
  std::vector<std::string> declarations_read() const;
  // The scene in canonical form (keys sorted, one format) and its FNV-1a 64-bit hash, so two
  // processes can check they run the same scene.
  std::string canonical_text() const;
  std::uint64_t canonical_hash() const;
  const std::string& source_name() const noexcept;

  struct State;  // (public only so that the implementation's helpers can name it)

 private:
  friend class SceneSection;
  Scene();
  std::unique_ptr<State> state_;
};

// FNV-1a 64-bit hash of bytes (stable across machines and builds).
std::uint64_t fnv1a64(std::string_view bytes) noexcept;

}  // namespace cosim
