#include "solver/convergence_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ivory {
namespace {

std::vector<ConvergenceRow> SomeRows() {
  std::vector<ConvergenceRow> rows(3);
  for (int i = 0; i < 3; ++i) {
    rows[i].iteration = i;
    rows[i].seconds = 0.1 + i / 3.0;
    rows[i].stage = i / 2;
    rows[i].train_loss = 1.0 / (i + 7);
    rows[i].holdout_loss = i == 1 ? std::numeric_limits<double>::quiet_NaN() : 1e-3 * (i + 1);
    rows[i].physical = {std::exp(i), -1.0 / 3, 1e-300};
  }
  return rows;
}

TEST(ConvergenceLogTest, RoundTripsBitForBitAndDropsRowsFromTheResumedIteration) {
  const std::vector<std::string> names = {"a", "b[0]", "c"};
  const std::string text = FormatConvergenceCsv(names, SomeRows());
  std::vector<ConvergenceRow> rows;
  std::string error;
  ASSERT_TRUE(ParseConvergenceCsv(text, "x.csv", 100, 3, &rows, &error)) << error;
  ASSERT_EQ(rows.size(), 3u);
  const std::vector<ConvergenceRow> expected = SomeRows();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(rows[i].iteration, expected[i].iteration);
    EXPECT_EQ(rows[i].seconds, expected[i].seconds);
    EXPECT_EQ(rows[i].stage, expected[i].stage);
    EXPECT_EQ(rows[i].train_loss, expected[i].train_loss);
    EXPECT_EQ(std::isnan(rows[i].holdout_loss), std::isnan(expected[i].holdout_loss));
    if (!std::isnan(expected[i].holdout_loss)) {
      EXPECT_EQ(rows[i].holdout_loss, expected[i].holdout_loss);
    }
    EXPECT_EQ(rows[i].physical, expected[i].physical);
  }
  ASSERT_TRUE(ParseConvergenceCsv(text, "x.csv", 2, 3, &rows, &error)) << error;
  EXPECT_EQ(rows.size(), 2u);
  // Blank and CRLF lines are tolerated.
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n\n") : std::string(1, c);
  ASSERT_TRUE(ParseConvergenceCsv(crlf, "x.csv", 100, 3, &rows, &error)) << error;
  EXPECT_EQ(rows.size(), 3u);
  ASSERT_TRUE(ParseConvergenceCsv("", "x.csv", 100, 3, &rows, &error)) << error;
  EXPECT_TRUE(rows.empty());
}

TEST(ConvergenceLogTest, MalformedFilesNameTheLineAndTheCell) {
  const std::string header = "iteration,seconds,stage,train_loss,holdout_loss,a\n";
  struct Case {
    std::string text;
    std::string message;
  };
  const Case cases[] = {
      {header + "0,1.5,0,0.1,,2\n1,x,0,0.1,,2\n", "x.csv:3: cell 2 \"x\" is not a number"},
      {header + "0,1.5,0,0.1,,2,\n", "x.csv:2: 7 cells, the header has 6"},
      {header + "0,1.5,0\n", "x.csv:2: 3 cells, the header has 6"},
      {header + "99999999999,1,0,0.1,,2\n", "x.csv:2: cell 1 \"99999999999\" is not a number"},
      {header + "0,1,0,0.1,,1e999\n", "x.csv:2: cell 6 \"1e999\" is not a number"},
      {header + "0,1,0,0.1,,\n", "x.csv:2: cell 6 \"\" is not a number"},
      {header + "1,1,0,0.1,,2\n1,1,0,0.1,,2\n", "x.csv:3: iteration 1 does not follow 1"},
      {"0,1,0,0.1,,2\n", "x.csv:1: not a convergence log"},
      {header, ""},
  };
  for (const Case& c : cases) {
    std::vector<ConvergenceRow> rows;
    std::string error;
    const bool ok = ParseConvergenceCsv(c.text, "x.csv", 100, 1, &rows, &error);
    if (c.message.empty()) {
      EXPECT_TRUE(ok) << error;
      continue;
    }
    EXPECT_FALSE(ok) << c.text;
    EXPECT_EQ(error.rfind(c.message, 0), 0u) << "got: " << error;
    EXPECT_TRUE(rows.empty());
  }
  std::vector<ConvergenceRow> rows;
  std::string error;
  EXPECT_FALSE(ParseConvergenceCsv(header, "x.csv", 100, 2, &rows, &error));
  EXPECT_EQ(error, "x.csv:1: the header names 1 parameters, the scene has 2");
}

}  // namespace
}  // namespace ivory
