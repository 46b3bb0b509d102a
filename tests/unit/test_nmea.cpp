// $GPRMC parsing and formatting against hand-worked values.

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "core/base/error.hpp"
#include "core/sensors/nmea.hpp"

namespace terrascope {
namespace {

// The sentence of the VLP-16 capture's position packets (checksum *2E, as sent).
constexpr const char* kVlp16Sentence =
    "$GPRMC,081802.00,A,3649.7478558,N,00224.4542928,W,0.034,212.5,210116,0.0,E,A*2E\r\n";
// 2016-01-21 is day 16,821 of the Unix epoch (2016-01-01 is day 16,801); 08:18:02 is 29,882 s.
constexpr std::int64_t kVlp16FixNs = (16'821LL * 86'400 + 29'882) * 1'000'000'000;

std::string all_messages(const Diagnostics& d) {
  std::string s;
  for (const auto& m : d.messages()) s += m + "\n";
  return s;
}

// A sentence with its checksum appended, for bodies that test fields, not the checksum.
std::string sentence(const std::string& body) {
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X", static_cast<unsigned>(nmea_checksum(body)));
  return "$" + body + tail;
}

TEST(Nmea, ChecksumIsTheXorOfTheBody) {
  EXPECT_EQ(nmea_checksum("GPRMC,081802.00,A,3649.7478558,N,00224.4542928,W,0.034,212.5,210116,0.0,E,A"), 0x2E);
  EXPECT_EQ(nmea_checksum(""), 0);
  EXPECT_EQ(nmea_checksum("AB"), 'A' ^ 'B');  // 0x41 ^ 0x42 = 0x03
}

TEST(Nmea, ParsesTheVlp16CaptureSentence) {
  Diagnostics diag;
  const auto fix = parse_gprmc(kVlp16Sentence, diag, "test");
  ASSERT_TRUE(fix.has_value()) << all_messages(diag);
  EXPECT_EQ(diag.total(), 0u);
  EXPECT_TRUE(fix->valid);
  EXPECT_EQ(fix->utc_ns, kVlp16FixNs);
  // 36° 49.7478558' N = 36 + 49.7478558 / 60 = 36.829130930°.
  EXPECT_NEAR(fix->lat_deg, 36.829130930, 1e-9);
  // 002° 24.4542928' W = −(2 + 24.4542928 / 60) = −2.407571547°.
  EXPECT_NEAR(fix->lon_deg, -2.407571547, 1e-9);
  // 0.034 kn × 1852 m / 3600 s = 0.017491 m/s.
  EXPECT_NEAR(fix->speed_mps, 0.017491111, 1e-9);
  EXPECT_DOUBLE_EQ(fix->course_deg, 212.5);
}

TEST(Nmea, SouthAndEastAreSignedAndFractionalSecondsKept) {
  Diagnostics diag;
  const auto fix = parse_gprmc(sentence("GPRMC,235959.125,A,3351.5000,S,15112.6000,E,10.0,,311299,,"), diag, "t");
  ASSERT_TRUE(fix.has_value()) << all_messages(diag);
  EXPECT_NEAR(fix->lat_deg, -(33 + 51.5 / 60), 1e-12);
  EXPECT_NEAR(fix->lon_deg, 151 + 12.6 / 60, 1e-12);
  EXPECT_NEAR(fix->speed_mps, 10.0 * 1852 / 3600, 1e-12);
  EXPECT_TRUE(std::isnan(fix->course_deg));  // empty field
  // 1999-12-31 is day 10,956; 23:59:59.125 is 86,399.125 s.
  EXPECT_EQ(fix->utc_ns, (10'956LL * 86'400 + 86'399) * 1'000'000'000 + 125'000'000);
}

TEST(Nmea, VoidFixWithoutPositionParsesAsInvalid) {
  Diagnostics diag;
  const auto fix = parse_gprmc(sentence("GPRMC,000001.00,V,,,,,,,010180,,,N"), diag, "t");
  ASSERT_TRUE(fix.has_value()) << all_messages(diag);
  EXPECT_FALSE(fix->valid);
  EXPECT_TRUE(std::isnan(fix->lat_deg));
  EXPECT_TRUE(std::isnan(fix->lon_deg));
  EXPECT_EQ(fix->utc_ns, (3652LL * 86'400 + 1) * 1'000'000'000);  // 1980-01-01 is day 3,652
}

TEST(Nmea, BadChecksumIsACountedWarningNamingBothSums) {
  Diagnostics diag;
  std::string s = kVlp16Sentence;
  s[s.find("*2E") + 2] = 'F';
  EXPECT_FALSE(parse_gprmc(s, diag, "cap.pcap frame 2").has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadChecksum), 1u);
  const std::string msg = all_messages(diag);
  EXPECT_NE(msg.find("cap.pcap frame 2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("*2F does not match the computed *2E"), std::string::npos) << msg;
}

TEST(Nmea, BadSentencesAreRejectedWithTheirReason) {
  const struct {
    std::string text;
    const char* reason;
  } cases[] = {
      {"GPRMC,081802.00,A,3649.7,N,00224.4,W,0.0,0.0,210116,,", "does not start with '$'"},
      {"$GPRMC,081802.00,A,3649.7,N,00224.4,W,0.0,0.0,210116,,", "no '*hh' checksum"},
      {"$GPRMC,081802.00,A*G1", "not two hex digits"},
      {sentence("GPGGA,081802.00,3649.7,N,00224.4,W,1,08,0.9,545.4,M,46.9,M,,"), "'GPGGA' is not a GPRMC"},
      {sentence("GPRMC,081802.00,A,3649.7,N,00224.4,W"), "has 6 fields, RMC has 9 to 13"},
      {sentence("GPRMC,0818.00,A,3649.7,N,00224.4,W,0.0,0.0,210116,,"), "UTC time '0818.00'"},
      {sentence("GPRMC,246000,A,3649.7,N,00224.4,W,0.0,0.0,210116,,"), "UTC time '246000'"},
      {sentence("GPRMC,081802.00,A,3649.7,N,00224.4,W,0.0,0.0,310216,,"), "date '310216'"},
      {sentence("GPRMC,081802.00,X,3649.7,N,00224.4,W,0.0,0.0,210116,,"), "status 'X'"},
      {sentence("GPRMC,081802.00,A,3660.0,N,00224.4,W,0.0,0.0,210116,,"), "latitude '3660.0,N'"},
      {sentence("GPRMC,081802.00,A,9100.0,N,00224.4,W,0.0,0.0,210116,,"), "latitude '9100.0,N'"},
      {sentence("GPRMC,081802.00,A,3649.7,E,00224.4,W,0.0,0.0,210116,,"), "latitude '3649.7,E'"},
      {sentence("GPRMC,081802.00,A,3649.7,N,0224.4,W,0.0,0.0,210116,,"), "longitude '0224.4,W'"},
      {sentence("GPRMC,081802.00,A,,,00224.4,W,0.0,0.0,210116,,"), "status A without a latitude"},
      {sentence("GPRMC,081802.00,A,3649.7,N,00224.4,W,-1.0,0.0,210116,,"), "speed '-1.0'"},
      {sentence("GPRMC,081802.00,A,3649.7,N,00224.4,W,0.0,nan,210116,,"), "course 'nan'"},
      {sentence("GPRMC,081802.00,A,3649.7,N,00224.4,W,0.0,361.0,210116,,"), "course '361.0'"},
  };
  for (const auto& c : cases) {
    Diagnostics diag;
    EXPECT_FALSE(parse_gprmc(c.text, diag, "t").has_value()) << c.text;
    EXPECT_EQ(diag.count(WarningKind::kBadRecord), 1u) << c.text;
    const std::string msg = all_messages(diag);
    EXPECT_NE(msg.find(c.reason), std::string::npos) << c.text << " gave: " << msg;
  }
}

TEST(Nmea, FormatsTheVlp16FixAsTheSensorDid) {
  RmcFix fix;
  fix.utc_ns = kVlp16FixNs;
  fix.valid = true;
  fix.lat_deg = 36.0 + 49.7478558 / 60.0;
  fix.lon_deg = -(2.0 + 24.4542928 / 60.0);
  fix.speed_mps = 0.034 * 1852.0 / 3600.0;
  fix.course_deg = 212.5;
  // The capture's sentence without the magnetic variation, so checksum 0x45 (worked out by XOR).
  EXPECT_EQ(format_gprmc(fix), "$GPRMC,081802.00,A,3649.7478558,N,00224.4542928,W,0.034,212.5,210116,,,A*45\r\n");
}

TEST(Nmea, FormatRoundsMinutesWithoutReaching60AndRoundTrips) {
  RmcFix fix;
  fix.utc_ns = kVlp16FixNs + 990'000'000;
  fix.valid = true;
  fix.lat_deg = -(12.0 + 59.999999999 / 60.0);  // rounds up to 13° 00.0000000'
  fix.lon_deg = 179.5;
  const std::string s = format_gprmc(fix);
  EXPECT_NE(s.find("081802.99,A,1300.0000000,S,17930.0000000,E,,,210116"), std::string::npos) << s;
  Diagnostics diag;
  const auto back = parse_gprmc(s, diag, "t");
  ASSERT_TRUE(back.has_value()) << all_messages(diag);
  EXPECT_EQ(back->utc_ns, fix.utc_ns);
  EXPECT_NEAR(back->lat_deg, -13.0, 1e-9);
  EXPECT_NEAR(back->lon_deg, 179.5, 1e-12);
  EXPECT_TRUE(std::isnan(back->speed_mps));
}

TEST(Nmea, FormatRejectsYearsATwoDigitYearCannotName) {
  RmcFix fix;
  fix.utc_ns = 0;  // 1970
  EXPECT_THROW(format_gprmc(fix), ConfigError);
}

}  // namespace
}  // namespace terrascope
