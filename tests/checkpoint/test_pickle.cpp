#include <catch2/catch.hpp>

#include <cstring>

#include "sfvo/checkpoint/pickle.h"
#include "sfvo/checkpoint/tensor_records.h"
#include "sfvo/core/error.h"
#include "tests/checkpoint/pickle_builder.h"

namespace {

using sfvo::checkpoint::PickleValue;
using sfvo::test::PickleBuilder;

sfvo::checkpoint::PickleDocument parse(const std::string& bytes) {
  return sfvo::checkpoint::parse_pickle(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "test.pkl");
}

// A record of `floats` float32 values 0, 1, 2, ...
sfvo::checkpoint::Record float_record(int floats) {
  auto data = std::shared_ptr<float>(new float[static_cast<size_t>(floats)], std::default_delete<float[]>());
  for (int i = 0; i < floats; ++i) data.get()[i] = static_cast<float>(i);
  return {std::shared_ptr<const void>(data, data.get()), static_cast<size_t>(floats) * sizeof(float)};
}

}  // namespace

TEST_CASE("the pickle reader parses the dict, tensor and int of a torch.save state dict", "[checkpoint][pickle]") {
  const auto doc = parse(sfvo::test::tiny_checkpoint_pickle());
  const auto& root = doc.at(doc.root);
  REQUIRE(root.kind == PickleValue::Kind::kDict);
  const auto* step = doc.find(root, "step");
  REQUIRE(step != nullptr);
  CHECK(step->integer == 7);
  const auto* model = doc.find(root, "model");
  REQUIRE(model != nullptr);
  const auto* w = doc.find(*model, "w");
  REQUIRE(w != nullptr);
  REQUIRE(w->kind == PickleValue::Kind::kTensor);
  CHECK(w->sizes == std::vector<int64_t>{2, 2});

  sfvo::checkpoint::TensorMaterializer materializer([](const std::string& key) { return float_record(4); }, "test.pth");
  const auto tensor = materializer.tensor(doc, *w, "w");
  CHECK(tensor.sizes() == torch::IntArrayRef({2, 2}));
  CHECK(tensor[1][0].item<float>() == 2.0f);
}

TEST_CASE("the pickle reader names a global that is not whitelisted", "[checkpoint][pickle]") {
  PickleBuilder p;
  p.global("os", "system").text("echo pwned").op('\x85').op('R');
  try {
    parse(p.done());
    FAIL("os.system was accepted");
  } catch (const sfvo::InputError& error) {
    CHECK_THAT(error.what(), Catch::Contains("test.pkl") && Catch::Contains("'os.system'"));
  }
}

TEST_CASE("the pickle reader rejects a storage class used as a callable", "[checkpoint][pickle]") {
  PickleBuilder p;
  p.global("torch", "FloatStorage").op(')').op('R');
  CHECK_THROWS_AS(parse(p.done()), sfvo::InputError);
}

TEST_CASE("the pickle reader rejects every truncation of a valid pickle", "[checkpoint][pickle]") {
  const auto bytes = sfvo::test::tiny_checkpoint_pickle();
  for (size_t n = 0; n < bytes.size(); ++n) {
    CAPTURE(n);
    CHECK_THROWS_AS(parse(bytes.substr(0, n)), sfvo::InputError);
  }
}

TEST_CASE("the pickle reader rejects a tensor view that reaches past its storage", "[checkpoint][pickle]") {
  PickleBuilder p;
  p.op('}').op('(').text("w").float_tensor("0", 4, 1, {2, 2}, {2, 1}).op('u');  // offset 1: last element 4
  CHECK_THROWS_WITH(parse(p.done()), Catch::Contains("inside its storage of 4 elements"));
  PickleBuilder q;
  q.op('}').op('(').text("w").float_tensor("0", 4, 0, {2, 2}, {3, 1}).op('u');  // stride 3: last element 4
  CHECK_THROWS_AS(parse(q.done()), sfvo::InputError);
  PickleBuilder r;
  r.op('}').op('(').text("w").float_tensor("0", 4, 0, {2, 2}, {2}).op('u');  // fewer strides than sizes
  CHECK_THROWS_WITH(parse(r.done()), Catch::Contains("as many strides as sizes"));
}

TEST_CASE("a storage record shorter than the pickle declares is an error, not an over-read", "[checkpoint][pickle]") {
  const auto doc = parse(sfvo::test::tiny_checkpoint_pickle());
  const auto* w = doc.find(*doc.find(doc.at(doc.root), "model"), "w");
  sfvo::checkpoint::TensorMaterializer materializer([](const std::string&) { return float_record(3); }, "short.pth");
  CHECK_THROWS_WITH(materializer.tensor(doc, *w, "w"), Catch::Contains("short.pth") && Catch::Contains("'w'") &&
                                                            Catch::Contains("got 12 bytes"));
}

TEST_CASE("self-referencing memo entries neither crash nor recurse", "[checkpoint][pickle]") {
  // l = []; l.append(l) : EMPTY_LIST BINPUT 0 BINGET 0 APPEND
  PickleBuilder p;
  p.op(']').op('q').op('\0').op('h').op('\0').op('a');
  const auto doc = parse(p.done());
  CHECK(doc.at(doc.root).items.size() == 1);
  CHECK(doc.at(doc.root).items[0] == doc.root);
}

TEST_CASE("the pickle reader rejects unknown opcodes, bad memo keys and stack underflow", "[checkpoint][pickle]") {
  CHECK_THROWS_WITH(parse(std::string("\x80\x02i__main__\nX\n.", 15)), Catch::Contains("opcode"));
  CHECK_THROWS_WITH(parse(std::string("\x80\x02h\x05.", 5)), Catch::Contains("memo key 5"));
  CHECK_THROWS_WITH(parse(std::string("\x80\x02\x30.", 4)), Catch::Contains("empty stack"));
  CHECK_THROWS_WITH(parse(std::string("\x80\x02N(N\x30\x30.", 8)), Catch::Contains("empty stack"));  // POP below MARK
  CHECK_THROWS_WITH(parse(std::string("\x80\x09N.", 4)), Catch::Contains("protocol"));
}
