#include <catch2/catch.hpp>

#include "sfvo/core/exported_names.h"

TEST_CASE("an exported attribute name holds no dot and maps back to the parameter name", "[core][export]") {
  for (const std::string name : {"stereo.backbone.conv1.weight", "head.decoder.layers.2.norm1.bias",
                                 "flow.transformer.layers.0.self_attn.q_proj.weight", "scale", ""}) {
    const auto attribute = sfvo::exported_attribute_name(name);
    CHECK(attribute.find('.') == std::string::npos);
    CHECK(sfvo::parameter_name_of_exported(attribute) == name);
  }
  CHECK(sfvo::exported_attribute_name("a.b_c.d") == "a__b_c__d");
  CHECK(sfvo::parameter_name_of_exported("a__b_c__d") == "a.b_c.d");
}
