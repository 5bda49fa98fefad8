// Scene keys declared once: each key's dotted path, unit, range, default and one line of meaning,
// read through SceneSection and printed (--print-keys) into docs/scene_keys.md.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "cosim/core/scene.hpp"

namespace cosim::keys {

// Whether a key must be given (always, or where another key says so), falls back to a constant,
// to a value computed from other keys (the text says how), or means something by its absence
// (the text says what).
enum class Presence { required, required_if, constant, derived, optional };

struct Required {};
inline constexpr Required required{};
// Required where another key says so: `text` says where ("shape = ring").
struct RequiredIf {
  std::string_view text;
};
// A default computed at the read site from other keys: `text` says how ("0.5 sph.dx").
struct Derived {
  std::string_view text;
};
// A key whose absence means something: `text` says what ("no initial velocity").
struct Optional {
  std::string_view text;
};

template <class T>
struct Default {
  Presence presence = Presence::required;
  T value{};
  std::string_view text;
  constexpr Default(Required) {}
  constexpr Default(RequiredIf r) : presence(Presence::required_if), text(r.text) {}
  constexpr Default(Derived d) : presence(Presence::derived), text(d.text) {}
  constexpr Default(Optional o) : presence(Presence::optional), text(o.text) {}
  template <class U>
  requires std::is_convertible_v<U, T>
  constexpr Default(U v) : presence(Presence::constant), value(T(v)) {}
  // The constant default (only where presence is constant; a compile-time error in a constant
  // expression otherwise).
  constexpr T operator*() const { return presence == Presence::constant ? value : throw 0; }
};

// A number (int or float in the file) in `unit` (SI; "1" for a dimensionless one) within range.
struct NumberKey {
  std::string_view path;  // "sph.time.cfl"; an array of tables as "sph.body[].temperature"
  std::string_view unit;
  Range range;
  Default<double> fallback;
  std::string_view meaning;
};
struct IntegerKey {
  std::string_view path;
  std::int64_t min, max;
  Default<std::int64_t> fallback;
  std::string_view meaning;
};
struct BooleanKey {
  std::string_view path;
  Default<bool> fallback;
  std::string_view meaning;
};
struct StringKey {
  std::string_view path;
  Default<std::string_view> fallback;
  std::string_view meaning;
};
// One of a few words, given as "a|b|c".
struct ChoiceKey {
  std::string_view path;
  std::string_view choices;
  Default<std::string_view> fallback;
  std::string_view meaning;
  std::vector<std::string> words() const;
};
// An array of numbers, each within range; `length` 0: any length.
struct NumbersKey {
  std::string_view path;
  std::string_view unit;
  Range range;
  std::size_t length;
  Default<std::string_view> fallback;  // never a constant: required, derived or optional
  std::string_view meaning;
};
// A table, or an array of tables when the path ends in "[]": its presence and meaning.
struct TableKey {
  std::string_view path;
  Default<std::string_view> fallback;  // required, or optional with what absence means
  std::string_view meaning;
};

// One key as the reference prints it.
struct KeyInfo {
  std::string path, kind, unit, range, fallback, meaning;
  std::string fallback_json;  // the constant default as JSON ("0.3", "\"lumped\""); else null
};
KeyInfo info(const NumberKey& key);
KeyInfo info(const IntegerKey& key);
KeyInfo info(const BooleanKey& key);
KeyInfo info(const StringKey& key);
KeyInfo info(const ChoiceKey& key);
KeyInfo info(const NumbersKey& key);
KeyInfo info(const TableKey& key);

// The keys of one [table] of a scene (its array-of-tables and sub-table keys included where
// they belong to it), with the programs that read it.
struct KeyTable {
  std::string name;  // "sph.time", "" for the scene's top level
  std::string meaning;
  std::vector<std::string> readers;  // "sph_solver", "fem_solver", "fenicsx"
  std::vector<KeyInfo> keys;
};

// Throws InternalError when two keys of `tables` share a path or a key lies outside its table.
void check_registry(const std::vector<KeyTable>& tables);
// A markdown section per table: "## [name]", its meaning, readers, and a table of key | kind |
// unit | range | default | meaning.
std::string markdown(const std::vector<KeyTable>& tables);
// The same as JSON: [{"table": ..., "keys": [{"path": ..., "default": ...}, ...]}, ...].
std::string json(const std::vector<KeyTable>& tables);
// The tables of `tables` that `program` reads.
std::vector<KeyTable> read_by(const std::vector<KeyTable>& tables, std::string_view program);
// --print-keys FORMAT: writes markdown or json of `tables` to stdout; InputError for another.
void print_keys(const std::vector<KeyTable>& tables, std::string_view format);

}  // namespace cosim::keys
