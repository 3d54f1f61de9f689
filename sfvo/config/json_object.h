#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace sfvo::config {

/// The JSON type of every config file and resolved config: keys keep their declared order, so a
/// written config reads like the documentation.
using Json = nlohmann::ordered_json;

/// Strict reading of one JSON object of a config: each `read` takes a key if present (a missing key
/// leaves the field at its default), checks its type and names "<source>: <path>.<key>" in every
/// error; `finish()` rejects the keys nobody read, listing the allowed ones.
/// Throws InputError for a value of the wrong type or range, and for an unknown key.
class JsonObject {
 public:
  /// `value` must be an object (or null, read as an empty object); `path` is its dotted JSON path
  /// ("" at the root). Throws InputError naming the path otherwise.
  JsonObject(const Json& value, std::string source, std::string path);

  void read(const std::string& key, bool& field);
  void read(const std::string& key, int& field);
  void read(const std::string& key, int64_t& field);
  void read(const std::string& key, double& field);
  void read(const std::string& key, std::string& field);
  void read(const std::string& key, std::vector<std::string>& field);

  /// Reads a string that must be one of `names[i].first` and stores the matching value.
  template <class Enum>
  void read_choice(const std::string& key, Enum& field, const std::vector<std::pair<std::string, Enum>>& names) {
    std::string text;
    for (const auto& [name, value] : names) {
      if (value == field) text = name;
    }
    read(key, text);
    for (const auto& [name, value] : names) {
      if (name == text) {
        field = value;
        return;
      }
    }
    std::string allowed;
    for (const auto& entry : names) allowed += (allowed.empty() ? "" : " | ") + ("\"" + entry.first + "\"");
    fail(key, allowed, "\"" + text + "\"");
  }

  /// The object under `key` (an empty one when the key is missing), for a nested section.
  JsonObject object(const std::string& key);

  /// The objects of the array under `key` (none when the key is missing), each read strictly as
  /// "<path>.<key>[i]". Throws InputError when the value is not an array of objects.
  std::vector<JsonObject> objects(const std::string& key);

  /// Throws InputError for the first key that no `read`/`object` asked for, listing the allowed keys.
  void finish() const;

  /// "<path>.<key>" (or "<key>" at the root).
  std::string path_of(const std::string& key) const;
  const std::string& source() const { return source_; }

  /// Throws InputError("<source>: <path>.<key>: expected <expected>, got <got>").
  [[noreturn]] void fail(const std::string& key, const std::string& expected, const std::string& got) const;

 private:
  const Json* find(const std::string& key);

  Json value_;
  std::string source_;
  std::string path_;
  std::vector<std::string> allowed_;
};

/// Short text of a JSON value for messages: strings quoted, long values cut.
std::string describe(const Json& value);

/// Joins "section.field = value violates rule" problems with "; ".
class Problems {
 public:
  /// Records `text` unless `ok`.
  void check(bool ok, const std::string& text);
  /// Records every "; "-separated problem of a std::invalid_argument thrown by `validate`.
  template <class Validate>
  void collect(Validate&& validate) {
    try {
      validate();
    } catch (const std::invalid_argument& error) {
      add_joined(error.what());
    }
  }
  bool empty() const { return problems_.empty(); }
  const std::vector<std::string>& list() const { return problems_; }
  std::string joined() const;
  /// Throws std::invalid_argument(joined()) when there are problems.
  void throw_if_any() const;

 private:
  void add_joined(const std::string& text);
  std::vector<std::string> problems_;
};

}  // namespace sfvo::config
