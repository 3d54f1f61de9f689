#include <catch2/catch.hpp>

#include <cstdlib>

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

TEST_CASE("an environment count takes positive integers only, else the fallback", "[core][environment]") {
  unsetenv(kName);
  CHECK(sfvo::environment_positive_int(kName, 7) == 7);
  for (const char* bad : {"", "0", "-3", "4x", "x4", "2.5", "99999999999"}) {
    const ScopedVariable set(kName, bad);
    INFO("value '" << bad << "'");
    CHECK(sfvo::environment_positive_int(kName, 7) == 7);
  }
  const ScopedVariable set(kName, "19");
  CHECK(sfvo::environment_positive_int(kName, 7) == 19);
}
