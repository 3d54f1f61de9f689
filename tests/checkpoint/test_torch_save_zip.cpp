// torch.save-layout zip archives assembled in the test (LibTorch's own zip writer, hand-made
// pickles), for the cases the official fixture does not cover.
#include <catch2/catch.hpp>

#include <caffe2/serialize/inline_container.h>

#include "sfvo/checkpoint/state_dict.h"
#include "sfvo/core/error.h"
#include "tests/checkpoint/pickle_builder.h"
#include "tests/support.h"

namespace {

using sfvo::test::PickleBuilder;

// Writes <dir>/<name>.pth with data.pkl = `pickle` and record data/0 of `floats` floats 0, 1, ...
std::string write_archive(const std::string& name, const std::string& pickle, int floats) {
  const auto path = sfvo::test::make_temp_dir("sfvo_zip") + "/" + name + ".pth";
  caffe2::serialize::PyTorchStreamWriter writer(path);
  writer.writeRecord("data.pkl", pickle.data(), pickle.size());
  std::vector<float> values(static_cast<size_t>(floats));
  for (int i = 0; i < floats; ++i) values[static_cast<size_t>(i)] = static_cast<float>(i);
  writer.writeRecord("data/0", values.data(), values.size() * sizeof(float));
  const std::string version = "3\n";
  writer.writeRecord("version", version.data(), version.size());
  writer.writeEndOfFile();
  return path;
}

}  // namespace

TEST_CASE("a checkpoint with the state dict under 'model' loads it and its scalars", "[checkpoint][zip]") {
  const auto state = sfvo::checkpoint::load_state_dict(write_archive("tiny", sfvo::test::tiny_checkpoint_pickle(), 4));
  REQUIRE(state.entries.size() == 1);
  CHECK(state.entries[0].first == "w");
  CHECK(torch::equal(state.entries[0].second, torch::arange(4, torch::kFloat32).view({2, 2})));
  CHECK(state.metadata.at("step") == "7");
}

TEST_CASE("a bare state dict (torch.save(model.state_dict())) loads as the state dict", "[checkpoint][zip]") {
  PickleBuilder p;
  p.global("collections", "OrderedDict").op(')').op('R').op('(');
  p.text("a").float_tensor("0", 4, 1, {3}, {1}).text("b").float_tensor("0", 4, 0, {2}, {2});
  p.op('u');
  const auto state = sfvo::checkpoint::load_state_dict(write_archive("bare", p.done(), 4));
  REQUIRE(state.entries.size() == 2);
  CHECK(torch::equal(state.entries[0].second, torch::tensor({1.0f, 2.0f, 3.0f})));  // offset 1
  CHECK(torch::equal(state.entries[1].second, torch::tensor({0.0f, 2.0f})));        // stride 2
}

TEST_CASE("a storage record shorter than its pickle declares is refused by name", "[checkpoint][zip]") {
  const auto path = write_archive("short", sfvo::test::tiny_checkpoint_pickle(), 3);
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(path),
                    Catch::Contains(path) && Catch::Contains("'w'") && Catch::Contains("12 bytes"));
}

TEST_CASE("a tensor whose storage record is absent is refused", "[checkpoint][zip]") {
  PickleBuilder p;
  p.op('}').op('(').text("w").float_tensor("7", 4, 0, {4}, {1}).op('u');
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(write_archive("absent", p.done(), 4)), Catch::Contains("data/7"));
}

TEST_CASE("a hostile global inside a real archive is named with the file", "[checkpoint][zip]") {
  PickleBuilder p;
  p.global("builtins", "eval").text("print(1)").op('\x85').op('R');
  const auto path = write_archive("hostile", p.done(), 4);
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(path),
                    Catch::Contains("hostile.pth:data.pkl") && Catch::Contains("'builtins.eval'"));
}

TEST_CASE("state-dict entries that are not tensors are refused by key", "[checkpoint][zip]") {
  PickleBuilder p;
  p.op('}').op('(').text("model").op('}').op('(').text("w").small_int(3).op('u').op('u');
  CHECK_THROWS_WITH(sfvo::checkpoint::load_state_dict(write_archive("notensor", p.done(), 4)),
                    Catch::Contains("'w' to be a tensor, got a int"));
}
