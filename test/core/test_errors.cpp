#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include <unistd.h>

#include <filesystem>

#include "granular_hopper/core/errors.h"
#include "granular_hopper/core/process.h"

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

namespace granular_hopper::core {
namespace {

// Programs run from argument vectors: a word with shell syntax in it is one argument, never a command.
TEST(Process, RunsArgumentVectorsWithoutAShell) {
  EXPECT_EQ(SplitWords("  srun -n\t{ranks}  "), (std::vector<std::string>{"srun", "-n", "{ranks}"}));
  EXPECT_FALSE(FindProgram("sh").empty());
  EXPECT_EQ(FindProgram("no-such-program-granular-hopper"), "");
  const std::string dir = ::testing::TempDir() + "gh_process_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string marker = dir + "/injected";
  // As a path a user might pass: were it given to sh, it would create the marker.
  const std::string hostile = "x'; touch " + marker + "; echo '";
  EXPECT_EQ(RunProgram({"true", hostile}), 0);
  EXPECT_FALSE(std::filesystem::exists(marker));
  EXPECT_EQ(RunProgram({"false"}), 1);
  EXPECT_EQ(RunProgram({"no-such-program-granular-hopper"}), 127);
  // The directory it runs in, and its output captured.
  const Child c = StartProgram({"pwd"}, dir, /*capture=*/true);
  std::string out;
  char buf[256];
  for (ssize_t n; (n = ::read(c.output_fd, buf, sizeof(buf))) > 0;) out.append(buf, static_cast<std::size_t>(n));
  ::close(c.output_fd);
  EXPECT_EQ(WaitProgram(c.pid), 0);
  EXPECT_EQ(out, std::filesystem::canonical(dir).string() + "\n");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace granular_hopper::core
