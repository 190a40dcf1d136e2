// The grades of failure and their exit codes: a broken invariant names its
// file, line and condition and maps to 3; bad input and insufficient data to 2.
#include "fpr/common/error.h"

#include <gtest/gtest.h>

#include "fpr/common/config.h"

namespace fpr {
namespace {

TEST(Error, AnInvariantNamesItsPlaceAndCondition) {
  const int views = 2;
  try {
    FPR_INVARIANT(views >= 3, "views: " + std::to_string(views));
    FAIL() << "no throw";
  } catch (const InvariantError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("error_test.cc:"), std::string::npos) << what;
    EXPECT_NE(what.find("'views >= 3'"), std::string::npos) << what;
    EXPECT_NE(what.find("views: 2"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(FPR_INVARIANT(views == 2, "unused"));
}

TEST(Error, ExitCodesByGrade) {
  EXPECT_EQ(ExitCodeOf(InvariantError("x")), kExitBug);
  EXPECT_EQ(ExitCodeOf(InsufficientData("x")), kExitBadInput);
  EXPECT_EQ(ExitCodeOf(ConfigError("x")), kExitBadInput);
  EXPECT_EQ(ExitCodeOf(std::invalid_argument("x")), kExitBadInput);
}

}  // namespace
}  // namespace fpr
