#include <catch2/catch.hpp>

#include "sfvo/config/json_object.h"
#include "sfvo/core/error.h"

using sfvo::InputError;
using sfvo::config::Json;
using sfvo::config::JsonObject;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;

TEST_CASE("a missing key keeps the field's default and a present one replaces it", "[config]") {
  JsonObject in(Json::parse(R"({"a": 3, "c": true})"), "x.json", "sec");
  int a = 1, b = 2;
  bool c = false;
  in.read("a", a);
  in.read("b", b);
  in.read("c", c);
  in.finish();
  CHECK(a == 3);
  CHECK(b == 2);
  CHECK(c);
}

TEST_CASE("a value of the wrong type names the file and the JSON path", "[config]") {
  JsonObject in(Json::parse(R"({"iterations": "x"})"), "configs/kitti.json", "solver");
  int iterations = 20;
  CHECK_THROWS_WITH(in.read("iterations", iterations),
                    Equals("configs/kitti.json: solver.iterations: expected an integer, got \"x\""));
}

TEST_CASE("a fractional number is not an integer but a whole float is", "[config]") {
  JsonObject in(Json::parse(R"({"a": 3.0, "b": 3.5})"), "f.json", "");
  int a = 0, b = 0;
  in.read("a", a);
  CHECK(a == 3);
  CHECK_THROWS_WITH(in.read("b", b), Equals("f.json: b: expected an integer, got 3.5"));
}

TEST_CASE("an integer too large for its field is rejected", "[config]") {
  JsonObject in(Json::parse(R"({"a": 4294967296})"), "f.json", "s");
  int a = 0;
  CHECK_THROWS_WITH(in.read("a", a), Contains("s.a: expected an integer that fits 32 bits"));
}

TEST_CASE("an unknown key is named with the keys that are allowed", "[config]") {
  JsonObject in(Json::parse(R"({"lr": 1e-4, "lrr": 2})"), "configs/x.json", "training");
  double lr = 0;
  int epochs = 0;
  in.read("lr", lr);
  in.read("epochs", epochs);
  CHECK_THROWS_WITH(in.finish(), Equals("configs/x.json: training.lrr: unknown key; allowed keys in training: lr, epochs"));
}

TEST_CASE("a choice outside its names lists the allowed names", "[config]") {
  enum class Mode { kA, kB };
  JsonObject in(Json::parse(R"({"mode": "c"})"), "m.json", "s");
  Mode mode = Mode::kA;
  CHECK_THROWS_WITH(in.read_choice("mode", mode, {{"a", Mode::kA}, {"b", Mode::kB}}),
                    Equals("m.json: s.mode: expected \"a\" | \"b\", got \"c\""));
}

TEST_CASE("a nested section that is not an object is named by its path", "[config]") {
  JsonObject in(Json::parse(R"({"init": 3})"), "n.json", "training");
  CHECK_THROWS_WITH(in.object("init"), Equals("n.json: training.init: expected an object, got 3"));
}

TEST_CASE("string arrays name the element of the wrong type", "[config]") {
  JsonObject in(Json::parse(R"({"names": ["a", 2]})"), "a.json", "");
  std::vector<std::string> names;
  CHECK_THROWS_WITH(in.read("names", names), Equals("a.json: names[1]: expected a string, got 2"));
}
