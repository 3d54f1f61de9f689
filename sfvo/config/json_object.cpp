#include "sfvo/config/json_object.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "sfvo/core/error.h"

namespace sfvo::config {

std::string describe(const Json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  if (value.is_object()) return "an object " + text;
  if (value.is_array()) return "an array " + text;
  return text;
}

JsonObject::JsonObject(const Json& value, std::string source, std::string path)
    : value_(value.is_null() ? Json::object() : value), source_(std::move(source)), path_(std::move(path)) {
  if (!value_.is_object()) {
    throw_input_error(source_, (path_.empty() ? std::string("the top level") : path_) +
                                   ": expected an object, got " + describe(value_));
  }
}

std::string JsonObject::path_of(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void JsonObject::fail(const std::string& key, const std::string& expected, const std::string& got) const {
  throw_input_error(source_, path_of(key) + ": expected " + expected + ", got " + got);
}

const Json* JsonObject::find(const std::string& key) {
  allowed_.push_back(key);
  const auto it = value_.find(key);
  return it == value_.end() ? nullptr : &*it;
}

void JsonObject::read(const std::string& key, bool& field) {
  if (const Json* v = find(key)) {
    if (!v->is_boolean()) fail(key, "true or false", describe(*v));
    field = v->get<bool>();
  }
}

void JsonObject::read(const std::string& key, int64_t& field) {
  if (const Json* v = find(key)) {
    // 3.0 is accepted as 3 (JSON writers emit whole floats), 3.5 is not.
    if (v->is_number_float()) {
      const double d = v->get<double>();
      if (d != static_cast<double>(static_cast<int64_t>(d))) fail(key, "an integer", describe(*v));
      field = static_cast<int64_t>(d);
      return;
    }
    if (v->is_number_unsigned() && v->get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      fail(key, "an integer that fits 64 bits", describe(*v));
    }
    if (!v->is_number_integer()) fail(key, "an integer", describe(*v));
    field = v->get<int64_t>();
  }
}

void JsonObject::read(const std::string& key, int& field) {
  int64_t wide = field;
  read(key, wide);
  if (wide < std::numeric_limits<int>::min() || wide > std::numeric_limits<int>::max()) {
    fail(key, "an integer that fits 32 bits", std::to_string(wide));
  }
  field = static_cast<int>(wide);
}

void JsonObject::read(const std::string& key, double& field) {
  if (const Json* v = find(key)) {
    if (!v->is_number()) fail(key, "a number", describe(*v));
    field = v->get<double>();
  }
}

void JsonObject::read(const std::string& key, std::string& field) {
  if (const Json* v = find(key)) {
    if (!v->is_string()) fail(key, "a string", describe(*v));
    field = v->get<std::string>();
  }
}

void JsonObject::read(const std::string& key, std::vector<std::string>& field) {
  if (const Json* v = find(key)) {
    if (!v->is_array()) fail(key, "an array of strings", describe(*v));
    std::vector<std::string> values;
    for (size_t i = 0; i < v->size(); ++i) {
      if (!(*v)[i].is_string()) fail(key + "[" + std::to_string(i) + "]", "a string", describe((*v)[i]));
      values.push_back((*v)[i].get<std::string>());
    }
    field = std::move(values);
  }
}

JsonObject JsonObject::object(const std::string& key) {
  const Json* v = find(key);
  if (v != nullptr && !v->is_object()) fail(key, "an object", describe(*v));
  return JsonObject(v != nullptr ? *v : Json::object(), source_, path_of(key));
}

std::vector<JsonObject> JsonObject::objects(const std::string& key) {
  std::vector<JsonObject> out;
  const Json* v = find(key);
  if (v == nullptr) return out;
  if (!v->is_array()) fail(key, "an array of objects", describe(*v));
  for (size_t i = 0; i < v->size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!(*v)[i].is_object()) fail(item, "an object", describe((*v)[i]));
    out.emplace_back((*v)[i], source_, path_of(item));
  }
  return out;
}

void JsonObject::finish() const {
  for (const auto& item : value_.items()) {
    if (std::find(allowed_.begin(), allowed_.end(), item.key()) != allowed_.end()) continue;
    std::string allowed;
    for (const auto& key : allowed_) allowed += (allowed.empty() ? "" : ", ") + key;
    throw_input_error(source_, path_of(item.key()) + ": unknown key; allowed keys" +
                                   (path_.empty() ? "" : " in " + path_) + ": " + allowed);
  }
}

void Problems::check(bool ok, const std::string& text) {
  if (!ok) problems_.push_back(text);
}

void Problems::add_joined(const std::string& text) {
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = text.find("; ", start);
    const std::string part = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!part.empty()) problems_.push_back(part);
    if (end == std::string::npos) break;
    start = end + 2;
  }
}

std::string Problems::joined() const {
  std::string text;
  for (const auto& p : problems_) text += (text.empty() ? "" : "; ") + p;
  return text;
}

void Problems::throw_if_any() const {
  if (!problems_.empty()) throw std::invalid_argument(joined());
}

}  // namespace sfvo::config
