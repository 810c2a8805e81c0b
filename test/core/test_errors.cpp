#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::core {
namespace {

TEST(Interval, ContainsHonoursOpenAndClosedEndsAndRejectsNaN) {
  const Interval oc = Interval::OpenClosed(0.0, 90.0);
  EXPECT_FALSE(oc.Contains(0.0));
  EXPECT_TRUE(oc.Contains(1e-300));
  EXPECT_TRUE(oc.Contains(90.0));
  EXPECT_FALSE(oc.Contains(90.0000001));
  EXPECT_FALSE(oc.Contains(std::nan("")));
  EXPECT_FALSE(Interval::Any().Contains(std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(Interval::NonNegative().Contains(0.0));
  EXPECT_FALSE(Interval::Positive().Contains(0.0));
}

TEST(Interval, PrintsMathematicalNotation) {
  EXPECT_EQ(Interval::OpenClosed(0.0, 90.0).ToString(), "(0, 90]");
  EXPECT_EQ(Interval::NonNegative().ToString(), "[0, inf)");
}

TEST(FormatNumber, IsShortAndReadsBackExactly) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(1e-5), "1e-05");
  EXPECT_EQ(FormatNumber(std::nan("")), "nan");
  for (double v : {1.0 / 3.0, 2.0e6, -7.25e-13, 1.5707963267948966}) {
    EXPECT_EQ(std::strtod(FormatNumber(v).c_str(), nullptr), v) << FormatNumber(v);
  }
}

TEST(RequireIn, MessageNamesQuantityValueUnitAndRange) {
  try {
    RequireIn("plate mass", -1.0, Interval::Positive(), "kg");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "plate mass = -1 kg is out of range: expected (0, inf) kg");
  }
  EXPECT_NO_THROW(RequireIn("plate mass", 0.5, Interval::Positive(), "kg"));
  EXPECT_THROW(RequireIn("x", std::nan(""), Interval::Any()), InvalidArgument);
}

}  // namespace
}  // namespace granular_hopper::core
