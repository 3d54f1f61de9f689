#include <catch2/catch.hpp>

#include <cstdlib>
#include <string>
#include <utility>

#include "sfvo/core/environment.h"

namespace {

// Sets `name` for the scope's lifetime and unsets it after, also when a check throws.
class ScopedVariable {
 public:
  ScopedVariable(const char* name, const char* value) : name_(name) { setenv(name, value, 1); }
  ~ScopedVariable() { unsetenv(name_); }
  ScopedVariable(const ScopedVariable&) = delete;
  ScopedVariable& operator=(const ScopedVariable&) = delete;

 private:
  const char* name_;
};

constexpr const char* kName = "SFVO_TEST_ENVIRONMENT_SWITCH";

}  // namespace

TEST_CASE("an environment flag is on for any value but empty and 0", "[core][environment]") {
  unsetenv(kName);
  CHECK_FALSE(sfvo::environment_flag(kName));
  for (const char* off : {"", "0"}) {
    const ScopedVariable set(kName, off);
    CHECK_FALSE(sfvo::environment_flag(kName));
  }
  for (const char* on : {"1", "yes", "00", "true"}) {
    const ScopedVariable set(kName, on);
    CHECK(sfvo::environment_flag(kName));
  }
}

TEST_CASE("an environment integer is unset, in range, or an error that names it", "[core][environment]") {
  unsetenv(kName);
  CHECK_FALSE(sfvo::environment_integer(kName, 1, 32).has_value());
  {
    const ScopedVariable set(kName, "");
    CHECK_FALSE(sfvo::environment_integer(kName, 1, 32).has_value());
  }
  for (const char* bad : {"0", "-3", "33", "4x", "x4", "2.5", "99999999999999999999"}) {
    const ScopedVariable set(kName, bad);
    INFO("value '" << bad << "'");
    CHECK_THROWS_WITH(sfvo::environment_integer(kName, 1, 32),
                      Catch::Contains(kName) && Catch::Contains("an integer in [1, 32]") &&
                          Catch::Contains(std::string("\"") + bad + "\""));
  }
  for (const auto& [text, value] : {std::pair<const char*, long>{"1", 1}, {"19", 19}, {"32", 32}, {"+7", 7}}) {
    const ScopedVariable set(kName, text);
    CHECK(sfvo::environment_integer(kName, 1, 32) == value);
  }
}
