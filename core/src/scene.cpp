// Scene files checked at the door: typed, ranged reads with file:line errors, unknown-key
// rejection.
#include "cosim/core/scene.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "cosim/core/errors.hpp"
#include "cosim/core/input_file.hpp"

namespace cosim {

namespace {
const toml::table& as_table(const void* table) { return *static_cast<const toml::table*>(table); }

std::string format_number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
}  // namespace

bool Range::contains(double value) const {
  if (!std::isfinite(value)) return false;
  const bool above = min_inclusive ? value >= min : value > min;
  const bool below = max_inclusive ? value <= max : value < max;
  return above && below;
}

std::string Range::describe() const {
  auto bound = [](double v) {
    return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : format_number(v);
  };
  return std::string(min_inclusive && !std::isinf(min) ? "[" : "(") + bound(min) + ", " +
         bound(max) + (max_inclusive && !std::isinf(max) ? "]" : ")");
}

struct Scene::State {
  std::string source_name;
  toml::table root;
  mutable std::set<std::string> read_keys;         // full dotted paths that the program asked for
  mutable std::set<std::string> skipped_keys;      // subtrees that belong to another program
  mutable std::set<std::string> undeclared_reads;  // keys read by name, not by declaration
  mutable std::set<std::string> declared_reads;    // the paths of the declarations read
  // Where a value that has no line in the file came from: "--set key=value", or what a derived
  // key was derived from; by full dotted path (an array of tables by its own path).
  std::map<std::string, std::string> origins;
  // The origin of `path` or of the nearest table above it that has one; empty if none.
  std::string origin_of(std::string path) const {
    for (;;) {
      if (const auto found = origins.find(path); found != origins.end()) return found->second;
      const auto cut = path.find_last_of(".[");
      if (cut == std::string::npos || cut == 0) return {};
      path.resize(cut);
    }
  }
};

Scene::Scene() : state_(std::make_unique<State>()) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

Scene Scene::from_string(std::string_view text, std::string source_name) {
  Scene scene;
  scene.state_->source_name = source_name;
  try {
    scene.state_->root = toml::parse(text, source_name);
  } catch (const toml::parse_error& error) {
    const auto& begin = error.source().begin;
    throw InputError(source_name + ":" + std::to_string(begin.line) + ":" +
                     std::to_string(begin.column) + ": " + std::string(error.description()));
  }
  return scene;
}

Scene Scene::from_file(const std::string& file) {
  return from_string(read_input_file(file, max_scene_bytes, "scene file"), file);
}

const std::string& Scene::source_name() const noexcept { return state_->source_name; }

SceneSection Scene::root() const { return SceneSection(this, &state_->root, ""); }

void Scene::apply_override(std::string_view assignment) {
  const auto equals = assignment.find('=');
  const std::string origin = "--set " + std::string(assignment);
  if (equals == std::string_view::npos || equals == 0)
    throw InputError(origin + ": expected key=value (for example fem.time.dt=1e-6)");
  const std::string key(assignment.substr(0, equals));
  const std::string value_text(assignment.substr(equals + 1));
  toml::table parsed;
  try {
    parsed = toml::parse("value = " + value_text);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"value", value_text}};  // a bare word: take it as a string
  }
  toml::table* table = &state_->root;
  std::string_view rest = key;
  while (true) {
    const auto dot = rest.find('.');
    const std::string part(rest.substr(0, dot));
    if (part.empty()) throw InputError(origin + ": empty key component");
    if (dot == std::string_view::npos) {
      table->insert_or_assign(part, *parsed.get("value"));
      state_->origins[key] = origin;
      return;
    }
    toml::node* child = table->get(part);
    if (!child) {
      table->insert(part, toml::table{});
      child = table->get(part);
    }
    if (!child->is_table())
      throw InputError(origin + ": '" + part + "' is not a table in the scene");
    table = child->as_table();
    rest = rest.substr(dot + 1);
  }
}

namespace {

// Inserts (or replaces) `key` = `value` in `table`.
void put(toml::table& table, const std::string& key, const SceneValue& value) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::vector<double>>) {
          toml::array array;
          for (double x : v) array.push_back(x);
          table.insert_or_assign(key, std::move(array));
        } else {
          table.insert_or_assign(key, v);
        }
      },
      value);
}

std::string describe_node(const toml::node& node) {
  std::ostringstream out;
  if (const auto* n = node.as_floating_point())
    out << format_number(n->get());
  else if (const auto* i = node.as_integer())
    out << i->get();
  else if (const auto* b = node.as_boolean())
    out << (b->get() ? "true" : "false");
  else if (const auto* t = node.as_string())
    out << '"' << t->get() << '"';
  else if (const auto* a = node.as_array()) {
    out << '[';
    for (std::size_t k = 0; k < a->size(); ++k) out << (k ? ", " : "") << describe_node(*a->get(k));
    out << ']';
  } else if (const auto* table = node.as_table()) {
    out << '{';
    bool first = true;
    for (const auto& [key, value] : *table) {
      out << (first ? "" : ", ") << key.str() << " = " << describe_node(value);
      first = false;
    }
    out << '}';
  }
  return out.str();
}

std::optional<double> number_of(const toml::node& node) {
  if (const auto* n = node.as_floating_point()) return n->get();
  if (const auto* i = node.as_integer()) return double(i->get());
  return std::nullopt;
}

// The same value, numbers to 1e-12 relative (a scene written out and read back), integers and
// floats alike.
bool same_value(const toml::node& a, const toml::node& b) {
  const auto x = number_of(a), y = number_of(b);
  if (x || y) return x && y && std::abs(*x - *y) <= 1e-12 * std::max(std::abs(*x), std::abs(*y));
  if (a.type() != b.type()) return false;
  if (const auto* s = a.as_string()) return s->get() == b.as_string()->get();
  if (const auto* f = a.as_boolean()) return f->get() == b.as_boolean()->get();
  if (const auto* array = a.as_array()) {
    const auto& other = *b.as_array();
    if (array->size() != other.size()) return false;
    for (std::size_t k = 0; k < array->size(); ++k)
      if (!same_value(*array->get(k), *other.get(k))) return false;
    return true;
  }
  if (const auto* table = a.as_table()) {
    const auto& other = *b.as_table();
    if (table->size() != other.size()) return false;
    for (const auto& [key, value] : *table) {
      const toml::node* match = other.get(key.str());
      if (!match || !same_value(value, *match)) return false;
    }
    return true;
  }
  return false;
}

// The table at the dotted path `key` less its last part, made where missing; the last part.
std::pair<toml::table*, std::string> parent_of(toml::table& root, std::string_view key,
                                               const std::string& origin) {
  toml::table* table = &root;
  std::string_view rest = key;
  for (;;) {
    const auto dot = rest.find('.');
    const std::string part(rest.substr(0, dot));
    if (part.empty())
      throw InternalError("scene: empty part in the derived key " + std::string(key));
    if (dot == std::string_view::npos) return {table, part};
    toml::node* child = table->get(part);
    if (!child) {
      table->insert(part, toml::table{});
      child = table->get(part);
    }
    if (!child->is_table())
      throw InputError(origin + ": '" + part + "' of " + std::string(key) +
                       " is not a table in the scene");
    table = child->as_table();
    rest = rest.substr(dot + 1);
  }
}

std::string line_of(const toml::node& node, const std::string& file) {
  const auto line = node.source().begin.line;
  return file + ":" + (line ? std::to_string(line) : std::string("?"));
}

}  // namespace

void Scene::derive(std::string_view key, const SceneValue& value, const std::string& origin) {
  auto [table, last] = parent_of(state_->root, key, origin);
  toml::table wrapper;
  put(wrapper, "value", value);
  const toml::node& derived = *wrapper.get("value");
  if (const toml::node* present = table->get(last)) {
    const std::string set_by = state_->origin_of(std::string(key));
    if (!same_value(*present, derived))
      throw InputError((present->source().begin.line || set_by.empty()
                            ? line_of(*present, state_->source_name)
                            : set_by) +
                       ": " + std::string(key) + " = " + describe_node(*present) +
                       " differs from " + describe_node(derived) + ", the value " + origin +
                       ": leave the key out (it is derived) or change what it is derived from");
    return;
  }
  put(*table, last, value);
  state_->origins[std::string(key)] = origin;
}

void Scene::derive_default(std::string_view key, const SceneValue& value,
                           const std::string& origin) {
  auto [table, last] = parent_of(state_->root, key, origin);
  if (table->get(last)) return;
  put(*table, last, value);
  state_->origins[std::string(key)] = origin;
}

void Scene::derive_records(std::string_view key, const std::vector<SceneRecord>& records,
                           const std::string& origin) {
  toml::array array;
  for (const SceneRecord& record : records) {
    toml::table table;
    for (const auto& [name, value] : record) {
      auto [parent, last] = parent_of(table, name, origin);
      put(*parent, last, value);
    }
    array.push_back(std::move(table));
  }
  auto [table, last] = parent_of(state_->root, key, origin);
  if (const toml::node* present = table->get(last)) {
    if (!same_value(*present, array))
      throw InputError(line_of(*present, state_->source_name) + ": [[" + std::string(key) +
                       "]] differs from the tables " + origin + " (" + describe_node(array) +
                       "): leave them out (they are derived) or change what they are derived "
                       "from");
    return;
  }
  table->insert(last, std::move(array));
  state_->origins[std::string(key)] = origin;
}

std::string Scene::toml_text() const {
  std::ostringstream out;
  out << toml::toml_formatter(state_->root, toml::format_flags::none);
  return out.str();
}

namespace {
void collect_unread(const toml::table& table, const std::string& prefix, const Scene::State& state,
                    std::vector<std::string>& problems) {
  for (const auto& [key, node] : table) {
    const std::string full =
        prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (!state.read_keys.count(full)) {
      const auto line = node.source().begin.line;
      const std::string origin = line ? std::string() : state.origin_of(full);
      problems.push_back((origin.empty() ? line_of(node, state.source_name) : origin) +
                         ": unknown key '" + full + "'");
      continue;
    }
    if (state.skipped_keys.count(full)) continue;
    if (const auto* sub = node.as_table()) collect_unread(*sub, full, state, problems);
    if (const auto* array = node.as_array()) {
      for (std::size_t i = 0; i < array->size(); ++i)
        if (const auto* element = array->get(i)->as_table())
          collect_unread(*element, full + "[" + std::to_string(i) + "]", state, problems);
    }
  }
}
}  // namespace

void Scene::check_all_keys_known() const {
  std::vector<std::string> problems;
  collect_unread(state_->root, "", *state_, problems);
  if (problems.empty()) return;
  std::string message;
  for (const auto& problem : problems) message += (message.empty() ? "" : "\n") + problem;
  throw InputError(message +
                   "\n(every key, its unit, range and default: docs/scene_keys.md, or the solver's "
                   "--print-keys; misspelt keys are errors)");
}

std::vector<std::string> Scene::keys_read_without_declaration() const {
  return {state_->undeclared_reads.begin(), state_->undeclared_reads.end()};
}

std::vector<std::string> Scene::declarations_read() const {
  return {state_->declared_reads.begin(), state_->declared_reads.end()};
}

namespace {
// The language-neutral canonical form of docs/protocol.md ("The scene hash"): one line
// `path=value` per leaf, sorted by path; floats as %.17g so any language's printf agrees.
std::string canonical_value(const toml::node& node, const std::string& path) {
  if (const auto* text = node.as_string()) {
    std::string out = "\"";
    for (const char c : text->get()) {
      if (c == '\\' || c == '"') out += '\\';
      if (c == '\n') {
        out += "\\n";
        continue;
      }
      out += c;
    }
    return out + "\"";
  }
  if (const auto* flag = node.as_boolean()) return flag->get() ? "true" : "false";
  if (const auto* integer = node.as_integer()) return std::to_string(integer->get());
  if (const auto* number = node.as_floating_point()) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.17g", number->get());
    return buffer;
  }
  if (const auto* array = node.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < array->size(); ++i) {
      if (array->get(i)->is_table())
        throw InputError(path +
                         ": an array that mixes tables and values is not allowed in a scene");
      out += (i ? "," : "") + canonical_value(*array->get(i), path + "[" + std::to_string(i) + "]");
    }
    return out + "]";
  }
  throw InputError(path + ": dates and times are not allowed in a scene");
}

bool is_array_of_tables(const toml::node& node) {
  const auto* array = node.as_array();
  if (!array || array->empty()) return false;
  for (const auto& element : *array)
    if (!element.is_table()) return false;
  return true;
}

void flatten(const toml::table& table, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& lines) {
  if (table.empty() && !prefix.empty()) lines.emplace_back(prefix, "{}");
  for (const auto& [key, node] : table) {
    const std::string path =
        prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, path, lines);
    } else if (is_array_of_tables(node)) {
      const auto& array = *node.as_array();
      for (std::size_t i = 0; i < array.size(); ++i)
        flatten(*array.get(i)->as_table(), path + "[" + std::to_string(i) + "]", lines);
    } else {
      lines.emplace_back(path, canonical_value(node, path));
    }
  }
}
}  // namespace

std::string Scene::canonical_text() const {
  std::vector<std::pair<std::string, std::string>> lines;
  flatten(state_->root, "", lines);
  std::sort(lines.begin(), lines.end());  // by path, in byte order (paths are unique)
  std::string out;
  for (const auto& [path, value] : lines) out += path + "=" + value + "\n";
  return out;
}

std::uint64_t Scene::canonical_hash() const { return fnv1a64(canonical_text()); }

std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t hash = 14695981039346656037ull;
  for (const unsigned char byte : bytes) {
    hash ^= byte;
    hash *= 1099511628211ull;
  }
  return hash;
}

// --- SceneSection ---------------------------------------------------------------------------

std::string SceneSection::full_key(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void SceneSection::mark(std::string_view key) const {
  scene_->state_->read_keys.insert(full_key(key));
}

bool SceneSection::has(std::string_view key) const {
  mark(key);
  return as_table(table_).contains(key);
}

std::string SceneSection::where(std::string_view key) const {
  const auto& table = as_table(table_);
  toml::source_position position = table.source().begin;
  if (!key.empty())
    if (const toml::node* node = table.get(key)) position = node->source().begin;
  if (!position.line) {
    const std::string origin = scene_->state_->origin_of(full_key(key));
    if (!origin.empty()) return origin;
  }
  return scene_->source_name() + ":" +
         (position.line ? std::to_string(position.line) : std::string("?"));
}

void SceneSection::fail(std::string_view key, const std::string& message) const {
  throw InputError(where(key) + ": " + full_key(key) + ": " + message);
}

namespace {
const toml::node* find(const void* table, std::string_view key) { return as_table(table).get(key); }
}  // namespace

void SceneSection::note_undeclared(std::string_view key) const {
  scene_->state_->undeclared_reads.insert(full_key(key));
}

std::string_view SceneSection::declared(std::string_view path) const {
  // An array of tables is declared as "sph.body[]".
  const bool array = path.size() > 2 && path.substr(path.size() - 2) == "[]";
  const std::string_view bare = array ? path.substr(0, path.size() - 2) : path;
  const auto dot = bare.find_last_of('.');
  const std::string_view key = dot == std::string_view::npos ? bare : bare.substr(dot + 1);
  // This table's path with its array indices as [] ("sph.body[2]" -> "sph.body[]").
  std::string generic;
  for (std::size_t i = 0; i < path_.size(); ++i) {
    generic += path_[i];
    if (path_[i] == '[') {
      while (i + 1 < path_.size() && path_[i + 1] != ']') ++i;
    }
  }
  const std::string expected =
      (generic.empty() ? std::string(key) : generic + "." + std::string(key)) + (array ? "[]" : "");
  if (expected != path)
    throw InternalError("scene: the key " + full_key(key) + " read with the declaration of " +
                        std::string(path));
  scene_->state_->declared_reads.insert(std::string(path));
  return key;
}

double SceneSection::number(std::string_view key, std::string_view unit, Range range) const {
  note_undeclared(key);
  return number_at(key, unit, range, std::nullopt);
}

double SceneSection::number(std::string_view key, std::string_view unit, Range range,
                            double fallback) const {
  note_undeclared(key);
  return number_at(key, unit, range, fallback);
}

double SceneSection::number_at(std::string_view key, std::string_view unit, Range range,
                               std::optional<double> fallback) const {
  mark(key);
  const toml::node* node = find(table_, key);
  if (!node && fallback) return *fallback;
  if (!node)
    fail(key, "required number [" + std::string(unit) + "] is missing, allowed range " +
                  range.describe());
  double value;
  if (auto as_float = node->value_exact<double>())
    value = *as_float;
  else if (auto as_integer = node->value_exact<std::int64_t>())
    value = double(*as_integer);
  else
    fail(key, "expected a number [" + std::string(unit) + "]");
  if (!range.contains(value))
    fail(key, "value " + format_number(value) + " " + std::string(unit) +
                  " is outside the allowed range " + range.describe() + " " + std::string(unit));
  return value;
}

std::int64_t SceneSection::integer(std::string_view key, std::int64_t min, std::int64_t max) const {
  note_undeclared(key);
  return integer_at(key, min, max, std::nullopt);
}

std::int64_t SceneSection::integer(std::string_view key, std::int64_t min, std::int64_t max,
                                   std::int64_t fallback) const {
  note_undeclared(key);
  return integer_at(key, min, max, fallback);
}

std::int64_t SceneSection::integer_at(std::string_view key, std::int64_t min, std::int64_t max,
                                      std::optional<std::int64_t> fallback) const {
  mark(key);
  const toml::node* node = find(table_, key);
  if (!node && fallback) return *fallback;
  if (!node)
    fail(key, "required integer is missing, allowed range [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
  auto value = node->value_exact<std::int64_t>();
  if (!value) fail(key, "expected an integer");
  if (*value < min || *value > max)
    fail(key, "value " + std::to_string(*value) + " is outside the allowed range [" +
                  std::to_string(min) + ", " + std::to_string(max) + "]");
  return *value;
}

bool SceneSection::boolean(std::string_view key) const {
  note_undeclared(key);
  return boolean_at(key, std::nullopt);
}

bool SceneSection::boolean(std::string_view key, bool fallback) const {
  note_undeclared(key);
  return boolean_at(key, fallback);
}

bool SceneSection::boolean_at(std::string_view key, std::optional<bool> fallback) const {
  mark(key);
  const toml::node* node = find(table_, key);
  if (!node && fallback) return *fallback;
  if (!node) fail(key, "required boolean (true/false) is missing");
  auto value = node->value_exact<bool>();
  if (!value) fail(key, "expected true or false");
  return *value;
}

std::string SceneSection::string(std::string_view key) const {
  note_undeclared(key);
  return string_at(key, std::nullopt);
}

std::string SceneSection::string(std::string_view key, std::string_view fallback) const {
  note_undeclared(key);
  return string_at(key, fallback);
}

std::string SceneSection::string_at(std::string_view key,
                                    std::optional<std::string_view> fallback) const {
  mark(key);
  const toml::node* node = find(table_, key);
  if (!node && fallback) return std::string(*fallback);
  if (!node) fail(key, "required string is missing");
  auto value = node->value_exact<std::string>();
  if (!value) fail(key, "expected a string");
  return *value;
}

namespace {
std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& word : words) out += (out.empty() ? "" : ", ") + word;
  return out;
}
}  // namespace

std::string SceneSection::choice(std::string_view key,
                                 const std::vector<std::string>& choices) const {
  note_undeclared(key);
  return choice_at(key, choices, std::nullopt);
}

std::string SceneSection::choice(std::string_view key, const std::vector<std::string>& choices,
                                 std::string_view fallback) const {
  note_undeclared(key);
  return choice_at(key, choices, fallback);
}

std::string SceneSection::choice_at(std::string_view key, const std::vector<std::string>& choices,
                                    std::optional<std::string_view> fallback) const {
  if (!find(table_, key) && fallback) {
    mark(key);
    return std::string(*fallback);
  }
  const std::string value = string_at(key, std::nullopt);
  if (std::find(choices.begin(), choices.end(), value) == choices.end())
    fail(key, "'" + value + "' is not allowed; allowed values: " + join(choices));
  return value;
}

std::vector<double> SceneSection::numbers(std::string_view key, std::string_view unit, Range range,
                                          std::size_t length) const {
  note_undeclared(key);
  return numbers_at(key, unit, range, length);
}

std::vector<double> SceneSection::numbers_at(std::string_view key, std::string_view unit,
                                             Range range, std::size_t length) const {
  mark(key);
  const toml::node* node = find(table_, key);
  if (!node) fail(key, "required array of numbers [" + std::string(unit) + "] is missing");
  const toml::array* array = node->as_array();
  if (!array) fail(key, "expected an array of numbers [" + std::string(unit) + "]");
  if (length && array->size() != length)
    fail(key,
         "expected " + std::to_string(length) + " numbers, found " + std::to_string(array->size()));
  std::vector<double> values;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    double value;
    if (auto f = element.value_exact<double>())
      value = *f;
    else if (auto n = element.value_exact<std::int64_t>())
      value = double(*n);
    else
      fail(key, "element " + std::to_string(i) + " is not a number");
    if (!range.contains(value))
      fail(key, "element " + std::to_string(i) + " = " + format_number(value) + " " +
                    std::string(unit) + " is outside the allowed range " + range.describe());
    values.push_back(value);
  }
  return values;
}

SceneSection SceneSection::section(std::string_view key) const {
  auto found = optional_section(key);
  if (!found) fail(key, "required table [" + full_key(key) + "] is missing");
  return *found;
}

std::optional<SceneSection> SceneSection::optional_section(std::string_view key) const {
  note_undeclared(key);
  return optional_section_at(key);
}

std::optional<SceneSection> SceneSection::optional_section_at(std::string_view key) const {
  mark(key);
  const toml::node* node = find(table_, key);
  if (!node) return std::nullopt;
  const toml::table* table = node->as_table();
  if (!table) fail(key, "expected a table");
  return SceneSection(scene_, table, full_key(key));
}

std::vector<SceneSection> SceneSection::sections(std::string_view key) const {
  note_undeclared(key);
  return sections_at(key);
}

std::vector<SceneSection> SceneSection::sections_at(std::string_view key) const {
  mark(key);
  std::vector<SceneSection> result;
  const toml::node* node = find(table_, key);
  if (!node) return result;
  const toml::array* array = node->as_array();
  if (!array) fail(key, "expected an array of tables ([[" + full_key(key) + "]])");
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::table* table = array->get(i)->as_table();
    if (!table) fail(key, "element " + std::to_string(i) + " is not a table");
    result.push_back(SceneSection(scene_, table, full_key(key) + "[" + std::to_string(i) + "]"));
  }
  return result;
}

void SceneSection::skip(std::string_view key) const {
  mark(key);
  scene_->state_->skipped_keys.insert(full_key(key));
}

std::vector<std::string> SceneSection::keys() const {
  std::vector<std::string> names;
  for (const auto& [key, node] : as_table(table_)) names.emplace_back(key.str());
  return names;
}

}  // namespace cosim
