// Scene key declarations: reading a key through its declaration, and the reference of every
// declared key (--print-keys, docs/scene_keys.md) in markdown or JSON.
#include "cosim/core/scene_keys.hpp"

#include <charconv>
#include <cstdio>
#include <map>

#include "cosim/core/errors.hpp"

namespace cosim::keys {

std::vector<std::string> ChoiceKey::words() const {
  std::vector<std::string> out;
  std::string_view rest = choices;
  for (;;) {
    const auto bar = rest.find('|');
    out.emplace_back(rest.substr(0, bar));
    if (bar == std::string_view::npos) return out;
    rest = rest.substr(bar + 1);
  }
}

namespace {

// The shortest text that reads back as `value` ("0.3", "1e-12", "110000000000").
std::string shortest(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

template <class T>
std::string absent_text(const Default<T>& fallback) {
  switch (fallback.presence) {
    case Presence::required:
      return "required";
    case Presence::required_if:
      return "required if " + std::string(fallback.text);
    case Presence::derived:
      return std::string(fallback.text);
    case Presence::optional:
      return "absent: " + std::string(fallback.text);
    case Presence::constant:
      break;
  }
  return {};
}

KeyInfo common(std::string_view path, const char* kind, std::string_view unit, std::string range,
               std::string_view meaning) {
  KeyInfo out;
  out.path = std::string(path);
  out.kind = kind;
  out.unit = std::string(unit);
  out.range = std::move(range);
  out.meaning = std::string(meaning);
  out.fallback_json = "null";
  return out;
}

std::string word_list(const ChoiceKey& key) {
  std::string out;
  for (const auto& word : key.words()) out += (out.empty() ? "" : ", ") + word;
  return out;
}

}  // namespace

KeyInfo info(const NumberKey& key) {
  KeyInfo out = common(key.path, "number", key.unit, key.range.describe(), key.meaning);
  out.fallback = absent_text(key.fallback);
  if (key.fallback.presence == Presence::constant)
    out.fallback = out.fallback_json = shortest(key.fallback.value);
  return out;
}

KeyInfo info(const IntegerKey& key) {
  KeyInfo out =
      common(key.path, "integer", "",
             "[" + std::to_string(key.min) + ", " + std::to_string(key.max) + "]", key.meaning);
  out.fallback = absent_text(key.fallback);
  if (key.fallback.presence == Presence::constant)
    out.fallback = out.fallback_json = std::to_string(key.fallback.value);
  return out;
}

KeyInfo info(const BooleanKey& key) {
  KeyInfo out = common(key.path, "boolean", "", "true, false", key.meaning);
  out.fallback = absent_text(key.fallback);
  if (key.fallback.presence == Presence::constant)
    out.fallback = out.fallback_json = key.fallback.value ? "true" : "false";
  return out;
}

KeyInfo info(const StringKey& key) {
  KeyInfo out = common(key.path, "string", "", "", key.meaning);
  out.fallback = absent_text(key.fallback);
  if (key.fallback.presence == Presence::constant)
    out.fallback = out.fallback_json = quoted(key.fallback.value);
  return out;
}

KeyInfo info(const ChoiceKey& key) {
  KeyInfo out = common(key.path, "choice", "", word_list(key), key.meaning);
  out.fallback = absent_text(key.fallback);
  if (key.fallback.presence == Presence::constant)
    out.fallback = out.fallback_json = quoted(key.fallback.value);
  return out;
}

KeyInfo info(const NumbersKey& key) {
  const std::string count = key.length ? std::to_string(key.length) + " numbers" : "numbers";
  KeyInfo out = common(key.path, "numbers", key.unit, count + ", each in " + key.range.describe(),
                       key.meaning);
  out.fallback = absent_text(key.fallback);
  return out;
}

KeyInfo info(const TableKey& key) {
  const bool array = key.path.size() > 2 && key.path.substr(key.path.size() - 2) == "[]";
  KeyInfo out = common(key.path, array ? "tables" : "table", "", "", key.meaning);
  out.fallback = absent_text(key.fallback);
  return out;
}

void check_registry(const std::vector<KeyTable>& tables) {
  std::map<std::string, std::string> owner;
  for (const KeyTable& table : tables) {
    for (const KeyInfo& key : table.keys) {
      if (!table.name.empty() && key.path.rfind(table.name + ".", 0) != 0)
        throw InternalError("scene keys: " + key.path + " is listed in [" + table.name + "]");
      const auto [place, fresh] = owner.emplace(key.path, table.name);
      if (!fresh)
        throw InternalError("scene keys: " + key.path + " is declared twice (in [" + place->second +
                            "] and [" + table.name + "])");
    }
  }
}

std::vector<KeyTable> read_by(const std::vector<KeyTable>& tables, std::string_view program) {
  std::vector<KeyTable> out;
  for (const KeyTable& table : tables)
    for (const auto& reader : table.readers)
      if (reader == program) {
        out.push_back(table);
        break;
      }
  return out;
}

namespace {

std::string cell(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& word : words) out += (out.empty() ? "" : ", ") + word;
  return out;
}

std::string relative(const KeyTable& table, const std::string& path) {
  return table.name.empty() ? path : path.substr(table.name.size() + 1);
}

}  // namespace

std::string markdown(const std::vector<KeyTable>& tables) {
  std::string out;
  for (const KeyTable& table : tables) {
    out += table.name.empty() ? "## The top level\n\n" : "## [" + table.name + "]\n\n";
    out += table.meaning + " Read by " + joined(table.readers) + ".\n\n";
    out += "| key | kind | unit | range | default | meaning |\n";
    out += "|---|---|---|---|---|---|\n";
    for (const KeyInfo& key : table.keys)
      out += "| `" + cell(relative(table, key.path)) + "` | " + key.kind + " | " + cell(key.unit) +
             " | " + cell(key.range) + " | " + cell(key.fallback) + " | " + cell(key.meaning) +
             " |\n";
    out += "\n";
  }
  return out;
}

std::string json(const std::vector<KeyTable>& tables) {
  std::string out = "[\n";
  for (std::size_t t = 0; t < tables.size(); ++t) {
    const KeyTable& table = tables[t];
    out += "  {\"table\": " + quoted(table.name) + ", \"readers\": [";
    for (std::size_t r = 0; r < table.readers.size(); ++r)
      out += (r ? ", " : "") + quoted(table.readers[r]);
    out += "], \"keys\": [\n";
    for (std::size_t k = 0; k < table.keys.size(); ++k) {
      const KeyInfo& key = table.keys[k];
      out += "    {\"path\": " + quoted(key.path) + ", \"kind\": " + quoted(key.kind) +
             ", \"unit\": " + quoted(key.unit) + ", \"range\": " + quoted(key.range) +
             ", \"default\": " + key.fallback_json + ", \"default_text\": " + quoted(key.fallback) +
             "}" + (k + 1 < table.keys.size() ? ",\n" : "\n");
    }
    out += std::string("  ]}") + (t + 1 < tables.size() ? ",\n" : "\n");
  }
  return out + "]\n";
}

void print_keys(const std::vector<KeyTable>& tables, std::string_view format) {
  check_registry(tables);
  std::string text;
  if (format == "markdown")
    text = markdown(tables);
  else if (format == "json")
    text = json(tables);
  else
    throw InputError("--print-keys: format '" + std::string(format) +
                     "' is not one of markdown, json");
  std::fwrite(text.data(), 1, text.size(), stdout);
}

namespace {
// A read site that does not match its declaration's presence: a bug, not bad input.
[[noreturn]] void misread(std::string_view path, const char* how) {
  throw InternalError("scene: " + std::string(path) + " " + how);
}
}  // namespace

}  // namespace cosim::keys

namespace cosim {

using keys::Presence;

double SceneSection::number(const keys::NumberKey& key) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence == Presence::derived)
    keys::misread(key.path, "has a derived default: read it with the value");
  if (key.fallback.presence == Presence::optional && !has(name))
    keys::misread(key.path, "is optional: read it where has() finds it");
  return number_at(name, key.unit, key.range,
                   key.fallback.presence == Presence::constant ? std::optional(key.fallback.value)
                                                               : std::nullopt);
}

double SceneSection::number(const keys::NumberKey& key, double derived) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence != Presence::derived) keys::misread(key.path, "has no derived default");
  return number_at(name, key.unit, key.range, derived);
}

std::int64_t SceneSection::integer(const keys::IntegerKey& key) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence == Presence::derived)
    keys::misread(key.path, "has a derived default: read it with the value");
  if (key.fallback.presence == Presence::optional && !has(name))
    keys::misread(key.path, "is optional: read it where has() finds it");
  return integer_at(name, key.min, key.max,
                    key.fallback.presence == Presence::constant ? std::optional(key.fallback.value)
                                                                : std::nullopt);
}

std::int64_t SceneSection::integer(const keys::IntegerKey& key, std::int64_t derived) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence != Presence::derived) keys::misread(key.path, "has no derived default");
  return integer_at(name, key.min, key.max, derived);
}

bool SceneSection::boolean(const keys::BooleanKey& key) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence == Presence::derived || key.fallback.presence == Presence::optional)
    keys::misread(key.path, "must be required or have a constant default");
  return boolean_at(name, key.fallback.presence == Presence::constant
                              ? std::optional(key.fallback.value)
                              : std::nullopt);
}

std::string SceneSection::string(const keys::StringKey& key) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence == Presence::derived) keys::misread(key.path, "has a derived default");
  if (key.fallback.presence == Presence::optional && !has(name))
    keys::misread(key.path, "is optional: read it where has() finds it");
  return string_at(name, key.fallback.presence == Presence::constant
                             ? std::optional(key.fallback.value)
                             : std::nullopt);
}

std::string SceneSection::choice(const keys::ChoiceKey& key) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence == Presence::derived || key.fallback.presence == Presence::optional)
    keys::misread(key.path, "has no constant default: read it with the value");
  return choice_at(name, key.words(),
                   key.fallback.presence == Presence::constant ? std::optional(key.fallback.value)
                                                               : std::nullopt);
}

std::string SceneSection::choice(const keys::ChoiceKey& key, std::string_view derived) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence != Presence::derived) keys::misread(key.path, "has no derived default");
  return choice_at(name, key.words(), derived);
}

std::vector<double> SceneSection::numbers(const keys::NumbersKey& key) const {
  const std::string_view name = declared(key.path);
  if (key.fallback.presence != Presence::required &&
      key.fallback.presence != Presence::required_if && !has(name))
    keys::misread(key.path, "is not required: read it where has() finds it");
  return numbers_at(name, key.unit, key.range, key.length);
}

bool SceneSection::has(const keys::NumberKey& key) const { return has(declared(key.path)); }
bool SceneSection::has(const keys::StringKey& key) const { return has(declared(key.path)); }
bool SceneSection::has(const keys::NumbersKey& key) const { return has(declared(key.path)); }
bool SceneSection::has(const keys::IntegerKey& key) const { return has(declared(key.path)); }
bool SceneSection::has(const keys::TableKey& key) const {
  const std::string_view name = declared(key.path);
  return has(name);
}

SceneSection SceneSection::section(const keys::TableKey& key) const {
  const std::string_view name = declared(key.path);
  auto found = optional_section_at(name);
  if (!found) fail(name, "required table [" + full_key(name) + "] is missing");
  return *found;
}

std::optional<SceneSection> SceneSection::optional_section(const keys::TableKey& key) const {
  return optional_section_at(declared(key.path));
}

std::vector<SceneSection> SceneSection::sections(const keys::TableKey& key) const {
  return sections_at(declared(key.path));
}

}  // namespace cosim
