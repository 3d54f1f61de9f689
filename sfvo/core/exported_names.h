#pragma once

#include <string>

namespace sfvo {

/// The attribute name under which an exported model (sfvo_export) keeps a network parameter or
/// buffer: TorchScript attribute names cannot hold ".", so "stereo.backbone.conv1.weight" becomes
/// "stereo__backbone__conv1__weight". No parameter name of the network contains "__".
inline std::string exported_attribute_name(const std::string& parameter_name) {
  std::string out;
  out.reserve(parameter_name.size() + 8);
  for (char c : parameter_name) {
    if (c == '.') {
      out += "__";
    } else {
      out += c;
    }
  }
  return out;
}

/// The inverse of exported_attribute_name: the network's own name of an exported attribute.
inline std::string parameter_name_of_exported(const std::string& attribute_name) {
  std::string out;
  out.reserve(attribute_name.size());
  for (size_t i = 0; i < attribute_name.size(); ++i) {
    if (attribute_name.compare(i, 2, "__") == 0) {
      out += '.';
      ++i;
    } else {
      out += attribute_name[i];
    }
  }
  return out;
}

}  // namespace sfvo
