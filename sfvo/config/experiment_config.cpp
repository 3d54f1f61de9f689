#include "sfvo/config/experiment_config.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sfvo/config/sections.h"
#include "sfvo/core/atomic_file.h"
#include "sfvo/core/error.h"

namespace sfvo::config {
namespace {

template <class Options>
ConfigSection make_section(const std::string& name, Options ExperimentConfig::*member) {
  return ConfigSection{
      name,
      [member](JsonObject& in, ExperimentConfig& config) { read_section(in, config.*member); },
      [member](const ExperimentConfig& config) { return write_section(config.*member); },
      [member](const ExperimentConfig& config) { (config.*member).validate(); },
  };
}

long line_of_offset(const std::string& text, size_t offset) {
  long line = 1;
  for (size_t i = 0; i < text.size() && i < offset; ++i) line += text[i] == '\n';
  return line;
}

}  // namespace

const std::vector<ConfigSection>& config_sections() {
  static const std::vector<ConfigSection> sections = {
      make_section("training", &ExperimentConfig::training),
      make_section("model", &ExperimentConfig::model),
      make_section("solver", &ExperimentConfig::solver),
      make_section("loss", &ExperimentConfig::loss),
      make_section("data", &ExperimentConfig::data),
  };
  return sections;
}

ExperimentConfig parse_experiment_config(const Json& document, const std::string& source) {
  ExperimentConfig config;
  JsonObject root(document, source, "");
  for (const auto& section : config_sections()) {
    JsonObject in = root.object(section.name);
    section.read(in, config);
    in.finish();
  }
  root.finish();
  return config;
}

Json to_json(const ExperimentConfig& config) {
  Json document = Json::object();
  for (const auto& section : config_sections()) document[section.name] = section.write(config);
  return document;
}

void validate(const ExperimentConfig& config, const std::string& source) {
  Problems problems;
  for (const auto& section : config_sections()) problems.collect([&] { section.validate(config); });
  if (!problems.empty()) throw_input_error(source, problems.joined());
}

void apply_override(Json& resolved, const std::string& assignment) {
  const std::string where = "--set " + assignment;
  const size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw_input_error(where, "expected key=value with a dotted key (training.lr=3e-4), got no '='");
  }
  const std::string key = assignment.substr(0, equals);
  const std::string text = assignment.substr(equals + 1);
  Json* node = &resolved;
  std::string walked;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object() || !node->contains(part)) {
      std::string allowed;
      if (node->is_object()) {
        for (const auto& item : node->items()) allowed += (allowed.empty() ? "" : ", ") + item.key();
      }
      const std::string full = walked.empty() ? part : walked + "." + part;
      throw_input_error(where, full + ": unknown key" +
                                   (allowed.empty() ? std::string(" (") + walked + " is not an object)"
                                                    : "; allowed keys" + (walked.empty() ? "" : " in " + walked) +
                                                          ": " + allowed));
    }
    walked = walked.empty() ? part : walked + "." + part;
    node = &(*node)[part];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  Json value;
  if (node->is_string()) {
    value = text;
  } else {
    try {
      value = Json::parse(text);
    } catch (const Json::exception&) {  // parse_error, or out_of_range for a number beyond double
      throw_input_error(where, key + ": expected " + std::string(node->type_name()) + ", got \"" + text + "\"");
    }
    const bool same = (node->is_number_integer() && value.is_number_integer()) ||
                      (node->is_number_float() && value.is_number()) ||
                      (node->is_boolean() && value.is_boolean()) || (node->is_object() && value.is_object()) ||
                      (node->is_array() && value.is_array());
    if (!same) {
      const std::string expected = node->is_number_integer() ? "an integer"
                                   : node->is_number_float() ? "a number"
                                   : node->is_boolean()      ? "true or false"
                                                             : std::string(node->type_name());
      throw_input_error(where, key + ": expected " + expected + ", got " + describe(value));
    }
    if (node->is_number_float()) value = value.get<double>();
  }
  *node = value;
}

ExperimentConfig load_experiment_config(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path, "cannot open the config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  Json document;
  try {
    document = Json::parse(text);
  } catch (const Json::parse_error& error) {
    std::string what = error.what();
    const size_t colon = what.rfind(": ");
    throw InputError(located(path, line_of_offset(text, error.byte), "invalid JSON: " +
                                                                         (colon == std::string::npos ? what : what.substr(colon + 2))));
  } catch (const Json::exception& error) {
    // nlohmann reports a number beyond double's range (1e999) as out_of_range, without a position.
    throw InputError(located(path, 0, std::string("invalid JSON: ") + error.what()));
  }
  ExperimentConfig config = parse_experiment_config(document, path);
  if (!overrides.empty()) {
    Json resolved = to_json(config);
    for (const auto& assignment : overrides) apply_override(resolved, assignment);
    config = parse_experiment_config(resolved, path + " (with --set)");
  }
  validate(config, path);
  return config;
}

void write_resolved_config(const std::string& path, const ExperimentConfig& config) {
  const std::string text = to_json(config).dump(2) + "\n";
  write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace sfvo::config
