// Text formats: timestamps, OXTS records, KITTI calibration files.

#include <limits>
#include <utility>

#include <gtest/gtest.h>

#include <string>

#include "core/base/error.hpp"
#include "core/logs/kitti_oxts.hpp"
#include "core/base/text_parse.hpp"
#include "core/base/timestamp.hpp"

namespace terrascope {
namespace {

TEST(Timestamp, ParsesKittiLinesToNanosecondsSinceTheEpoch) {
  // 2011-09-26T00:00:00Z is 1316995200 s (date -u -d 2011-09-26 +%s); 13:10:51 adds 47451 s.
  const std::int64_t day = 1'316'995'200LL * 1'000'000'000LL;
  EXPECT_EQ(parse_timestamp_ns("2011-09-26 13:10:51.158069617"), day + 47'451'158'069'617LL);
  EXPECT_EQ(parse_timestamp_ns("2011-09-26 00:00:00"), day);
  EXPECT_EQ(parse_timestamp_ns("2011-09-26 00:00:00.5\r"), day + 500'000'000);
}

TEST(Timestamp, RejectsMalformedLines) {
  for (const char* bad : {"", "2011-09-26", "2011-09-26 13:10", "2011-13-26 13:10:51", "2011-02-30 13:10:51",
                          "2011-09-26 25:10:51", "2011-09-26 13:10:51.", "2011-09-26 13:10:51.12x",
                          "2011-09-26T13:10:51", "2011-09-26 13:10:51.1234567890",
                          "9999-09-26 13:10:51"}) {  // beyond int64 nanoseconds (found by fuzzing)
    EXPECT_FALSE(parse_timestamp_ns(bad)) << bad;
  }
}

TEST(TextParse, ParsesNumbersStrictly) {
  const auto v = parse_doubles(" 1.5e-3 -2 +7\t0 ");
  ASSERT_TRUE(v);
  ASSERT_EQ(v->size(), 4u);
  EXPECT_DOUBLE_EQ((*v)[0], 1.5e-3);
  EXPECT_DOUBLE_EQ((*v)[2], 7.0);
  EXPECT_FALSE(parse_doubles("1.0 abc"));
  EXPECT_FALSE(parse_doubles("1.0,2.0"));
  EXPECT_TRUE(parse_doubles("")->empty());
}

TEST(OxtsRecord, ShortOrMalformedLinesAreParseErrorsNamingTheField) {
  std::string line = "49.0 8.4 114.0";
  for (int i = 3; i < 29; ++i) line += " 0";
  try {
    parse_oxts_line(line, "oxts/data/0000000007.txt:1");
    FAIL() << "a 29-field line must not parse";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("oxts/data/0000000007.txt:1"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("29 fields"), std::string::npos);
  }
  EXPECT_THROW(parse_oxts_line(line + " zero", "f:1"), ParseError);
  EXPECT_THROW(parse_oxts_line(line + " nan", "f:1"), ParseError);
  std::string wild = "149.0 8.4 114.0";  // latitude out of range
  for (int i = 3; i < 30; ++i) wild += " 0";
  EXPECT_THROW(parse_oxts_line(wild, "f:1"), ParseError);
}

// The integer fields (26–30) of an OXTS line are whole numbers an int holds: 1e12 (which a plain
// cast turns into undefined behaviour) and 4.5 are refused naming the field.
TEST(OxtsRecord, AnIntegerFieldOutOfRangeOrFractionalIsAParseErrorNamingIt) {
  auto line_with = [](int field, const std::string& value) {
    std::string line = "49.0 8.4 114.0";
    for (int i = 4; i <= 30; ++i) line += " " + (i == field ? value : std::string("4"));
    return line;
  };
  EXPECT_EQ(parse_oxts_line(line_with(27, "11"), "f:1").numsats, 11);
  for (const auto& [field, value] : {std::pair{26, "1e12"}, std::pair{27, "4.5"}, std::pair{30, "-3e9"}}) {
    try {
      parse_oxts_line(line_with(field, value), "f:1");
      FAIL() << "field " << field << " = " << value << " must not parse";
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find("f:1: OXTS field " + std::to_string(field) + " is not a whole number"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(TextParse, WholeIntTakesOnlyWholeNumbersAnIntHolds) {
  EXPECT_EQ(whole_int(4.0), 4);
  EXPECT_EQ(whole_int(-2147483648.0), std::numeric_limits<int>::min());
  EXPECT_EQ(whole_int(2147483647.0), std::numeric_limits<int>::max());
  for (const double bad : {2147483648.0, -2147483649.0, 0.5, 1e300, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    EXPECT_FALSE(whole_int(bad).has_value()) << bad;
  }
}

}  // namespace
}  // namespace terrascope

namespace terrascope {
namespace {

TEST(Timestamp, FormatIsTheInverseOfParse) {
  const std::int64_t t = (1'316'995'200LL + 47'451LL) * 1'000'000'000LL + 158'069'617LL;
  EXPECT_EQ(format_timestamp(t), "2011-09-26 13:10:51.158069617");
  EXPECT_EQ(format_timestamp(1'767'225'600'000'000'000), "2026-01-01 00:00:00.000000000");
  for (const std::int64_t v : {std::int64_t{0}, std::int64_t{1'234'567'890'123'456'789}}) {
    EXPECT_EQ(parse_timestamp_ns(format_timestamp(v)), v);
  }
}

}  // namespace
}  // namespace terrascope
