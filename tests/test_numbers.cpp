// The shared number parser (lab/numbers.hpp) that labctl, labd and labctl hw
// use: issue 17 #6 — decimal only, the full double range with subnormals,
// "out of range" for overflow, the value echoed as typed, no wrapping of
// integers.
#include "robustlab/lab/numbers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

namespace np = rl::lab::numparse;
using np::Error;

TEST(Numbers, DecimalForms) {
  EXPECT_EQ(np::parseDouble("3").value, 3.0);
  EXPECT_EQ(np::parseDouble("-0.5").value, -0.5);
  EXPECT_EQ(np::parseDouble("+2").value, 2.0);
  EXPECT_EQ(np::parseDouble(".5").value, 0.5);
  EXPECT_EQ(np::parseDouble("2.").value, 2.0);
  EXPECT_EQ(np::parseDouble("1E+4").value, 1e4);
  EXPECT_EQ(np::parseDouble("100000.0001").value, 100000.0001);
}

TEST(Numbers, HexInfNanAndGarbageAreNotNumbers) {
  for (const char* s : {"0x10", "0X1p3", "inf", "-inf", "nan", "1e", "e5", "1,5", " 1", "1 ", "--1", "+-1", "1.2.3", "abc", "."})
    EXPECT_EQ(np::parseDouble(s).error, Error::not_a_number) << s;
  EXPECT_EQ(np::parseDouble("").error, Error::empty);
}

TEST(Numbers, FullRangeWithSubnormalsAndOverflowIsOutOfRange) {
  const auto sub = np::parseDouble("1e-320");
  ASSERT_TRUE(sub);
  EXPECT_GT(sub.value, 0.0);
  EXPECT_LT(sub.value, std::numeric_limits<double>::min());
  EXPECT_TRUE(np::parseDouble("4.9e-324"));
  EXPECT_EQ(np::parseDouble("1.7976931348623157e308").value, std::numeric_limits<double>::max());
  EXPECT_EQ(np::parseDouble("1e400").error, Error::out_of_range);
  EXPECT_EQ(np::parseDouble("-1e999").error, Error::out_of_range);
  EXPECT_EQ(np::parseDouble("1e-400").error, Error::out_of_range);  // nonzero, below the smallest subnormal
  EXPECT_TRUE(np::parseDouble("0e-400"));                            // zero is zero
}

TEST(Numbers, MessagesEchoTheTextAndNameTheRange) {
  try {
    np::toDouble("1e400", "--set k =");
    FAIL();
  } catch (const np::NumberError& e) {
    EXPECT_EQ(e.kind(), Error::out_of_range);
    EXPECT_NE(std::string(e.what()).find("'1e400' is out of range"), std::string::npos) << e.what();
  }
  try {
    np::toDouble("0x10", "--duration");
    FAIL();
  } catch (const np::NumberError& e) {
    EXPECT_NE(std::string(e.what()).find("--duration '0x10' is not a number"), std::string::npos) << e.what();
  }
  try {
    np::toDouble("100000.0001", "k", 0, 1e5);
    FAIL();
  } catch (const np::NumberError& e) {
    EXPECT_NE(std::string(e.what()).find("'100000.0001' is out of range; allowed: [0, 100000]"), std::string::npos)
        << e.what();
  }
}

TEST(Numbers, IntegersDoNotWrap) {
  EXPECT_EQ(np::parseUint("0").value, 0u);
  EXPECT_EQ(np::parseUint("18446744073709551615").value, UINT64_MAX);
  EXPECT_EQ(np::parseUint("-1").error, Error::out_of_range);
  EXPECT_EQ(np::parseUint("99999999999999999999999").error, Error::out_of_range);
  EXPECT_EQ(np::parseUint("1.5").error, Error::not_an_integer);
  EXPECT_EQ(np::parseUint("1e3").error, Error::not_an_integer);
  EXPECT_EQ(np::parseUint("0x10").error, Error::not_a_number);
  EXPECT_EQ(np::parseInt("-3", -5, 5).value, -3);
  EXPECT_EQ(np::parseInt("6", -5, 5).error, Error::out_of_range);
  EXPECT_EQ(np::parseInt("99999999999999999999", 0, 10).error, Error::out_of_range);
  try {
    np::toUint("-1", "--seed");
    FAIL();
  } catch (const np::NumberError& e) {
    EXPECT_NE(std::string(e.what()).find("--seed '-1' is out of range; allowed: whole numbers in [0, 18446744073709551615]"),
              std::string::npos)
        << e.what();
  }
}

TEST(Numbers, Lists) {
  EXPECT_EQ(np::toList("3", "v"), (std::vector<double>{3}));
  EXPECT_EQ(np::toList("1,2.5", "v"), (std::vector<double>{1, 2.5}));
  EXPECT_EQ(np::toList("1e-320,1", "v").size(), 2u);
  for (const char* bad : {"1,,2", "abc", "1,", "", "0x10,1"}) EXPECT_THROW(np::toList(bad, "v"), np::NumberError) << bad;
}

TEST(Numbers, FormatRoundTrips) {
  EXPECT_EQ(np::format(0.1), "0.1");
  EXPECT_EQ(np::format(100000.0001), "100000.0001");
  EXPECT_EQ(np::parseDouble(np::format(1e-320)).value, 1e-320);
}

}  // namespace
