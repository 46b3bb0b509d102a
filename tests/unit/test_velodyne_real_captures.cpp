// The two real MRPT Velodyne captures (../shared/data/velodyne-pcap-mrpt), read through the
// pcap reader and the decoder. Counts come from the capture's SOURCE.md (an independent
// decoder, tcpdump, capinfos) and from a separate Python walk of the same bytes; angles come
// from the HDL-32E and VLP-16 manuals' laser tables.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/sensors/lidar_model.hpp"
#include "core/logs/pcap_reader.hpp"
#include "core/logs/pcap_writer.hpp"
#include "core/sensors/velodyne_decoder.hpp"
#include "core/sensors/velodyne_packet.hpp"
#include "core/logs/velodyne_pcap_source.hpp"
#include "test_data.hpp"

namespace terrascope {
namespace {

struct DecodedCapture {
  std::size_t data_packets = 0;
  std::vector<PositionPacket> positions;
  std::vector<std::int64_t> position_capture_ns;
  std::vector<LidarSweep> sweeps;
  VelodyneDecoderStats stats;
  std::size_t warnings = 0;
  std::set<int> block_degrees;  // whole degrees of every block's azimuth
};

DecodedCapture decode_capture(const std::filesystem::path& file) {
  DecodedCapture out;
  PcapReader reader(file);
  VelodyneDecoder decoder;
  Diagnostics position_diag;
  while (const auto d = reader.next()) {
    if (d->dst_port == velodyne::kDataPort) {
      ++out.data_packets;
      if (const auto p = decode_data_packet(d->payload, position_diag, "data")) {
        for (const auto& b : p->blocks) out.block_degrees.insert(b.azimuth_cdeg / 100);
      }
      for (auto& s : decoder.push(d->payload, d->capture_ns)) out.sweeps.push_back(std::move(s));
    } else if (const auto p = decode_position_packet(d->payload, position_diag, "position")) {
      out.positions.push_back(*p);
      out.position_capture_ns.push_back(d->capture_ns);
    }
  }
  if (auto last = decoder.flush()) out.sweeps.push_back(std::move(*last));
  out.stats = decoder.stats();
  out.warnings = reader.diagnostics().total() + decoder.diagnostics().total() + position_diag.total();
  return out;
}

double elevation_deg(const LidarPoint& p) {
  return std::atan2(static_cast<double>(p.z_m), std::hypot(static_cast<double>(p.x_m), static_cast<double>(p.y_m))) *
         180.0 / std::numbers::pi;
}

// Sorted elevations split wherever consecutive values are more than 0.3° apart: one cluster
// per ring. Returns each cluster's mean.
std::vector<double> elevation_clusters(const std::vector<LidarSweep>& sweeps) {
  std::vector<double> e;
  for (const auto& s : sweeps) {
    for (const auto& p : s.points) e.push_back(elevation_deg(p));
  }
  std::sort(e.begin(), e.end());
  std::vector<double> means;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (n > 0 && e[i] - e[i - 1] > 0.3) {
      means.push_back(sum / static_cast<double>(n));
      sum = 0.0;
      n = 0;
    }
    sum += e[i];
    ++n;
  }
  if (n > 0) means.push_back(sum / static_cast<double>(n));
  return means;
}

void expect_clusters_match(const std::vector<double>& clusters, std::vector<double> table) {
  std::sort(table.begin(), table.end());
  ASSERT_EQ(clusters.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) EXPECT_NEAR(clusters[i], table[i], 0.05) << "ring " << i;
}

void expect_times_strictly_increase(const std::vector<LidarSweep>& sweeps) {
  std::int64_t last = 0;
  std::size_t backwards = 0;
  for (const auto& s : sweeps) {
    for (const auto& f : s.firings) {
      if (f.stamp_ns <= last) ++backwards;
      last = f.stamp_ns;
    }
  }
  EXPECT_EQ(backwards, 0u);
}

std::size_t azimuth_degrees_covered(const LidarSweep& sweep) {
  std::set<int> degrees;
  for (const auto& p : sweep.points) {
    const double az = std::atan2(-static_cast<double>(p.y_m), static_cast<double>(p.x_m)) * 180.0 / std::numbers::pi;
    degrees.insert(static_cast<int>(std::floor(az < 0 ? az + 360 : az)) % 360);
  }
  return degrees.size();
}

TEST(VelodyneRealCaptures, Hdl32eCaptureDecodesCompletely) {
  TERRASCOPE_REQUIRE_VELODYNE_PCAP(dir);
  const DecodedCapture c = decode_capture(dir / "sample_velodyne_hdl32.pcap");
  EXPECT_EQ(c.warnings, 0u);
  EXPECT_EQ(c.data_packets, 500u);
  EXPECT_TRUE(c.positions.empty());
  EXPECT_EQ(c.stats.packets, 500u);
  EXPECT_EQ(c.stats.rejected_packets, 0u);
  EXPECT_EQ(c.stats.lost_packets, 0u);
  EXPECT_EQ(c.stats.laser_firings, 500u * 12 * 32);
  EXPECT_EQ(c.stats.returns, 146'705u);  // SOURCE.md's count of non-zero returns

  // Three azimuth wraps: a partial turn, two full ones, a partial one.
  ASSERT_EQ(c.sweeps.size(), 4u);
  for (const std::size_t i : {1u, 2u}) {
    const LidarSweep& turn = c.sweeps[i];
    // ~200 packets a turn at ~9 Hz: 2401 firings (76,832 firing slots) of which about 75 %
    // return; the Python walk counts 57,734 and 57,882 returns.
    EXPECT_EQ(turn.firings.size(), 2401u);
    EXPECT_EQ(turn.points.size(), i == 1 ? 57'734u : 57'882u);
    const double turn_s = static_cast<double>(turn.firings.back().stamp_ns - turn.stamp_ns) * 1e-9;
    EXPECT_NEAR(turn_s, 2400 * 46.08e-6, 2e-6);  // 110.6 ms: 9.04 Hz
    EXPECT_EQ(azimuth_degrees_covered(turn), 360u);
  }
  // The first firing: stamped 835,374,683 µs past the hour, captured at 02:14:08.284 UTC
  // (1,319,768,048 s) → the same hour, 02:13:55.374683 (the sensor's clock was not synced).
  EXPECT_EQ(c.sweeps[0].stamp_ns, (1'319'767'200LL + 835) * 1'000'000'000 + 374'683'000);
  expect_times_strictly_increase(c.sweeps);
  // 31 rings: laser 11 (−2.67°) returns nothing anywhere in this capture (the Python walk
  // counts 0 returns on channel 11 and 2,694–5,977 on every other channel).
  std::vector<double> rings(hdl32e::kVerticalAnglesDeg.begin(), hdl32e::kVerticalAnglesDeg.end());
  rings.erase(rings.begin() + 11);
  expect_clusters_match(elevation_clusters(c.sweeps), rings);
}

TEST(VelodyneRealCaptures, Vlp16CaptureHas16RingsAndItsGpsFix) {
  TERRASCOPE_REQUIRE_VELODYNE_PCAP(dir);
  const DecodedCapture c = decode_capture(dir / "sample_velodyne_vlp16_gps.pcap");
  EXPECT_EQ(c.warnings, 0u);
  EXPECT_EQ(c.data_packets, 293u);
  ASSERT_EQ(c.positions.size(), 57u);
  EXPECT_EQ(c.stats.lost_packets, 0u);
  EXPECT_EQ(c.stats.returns, 73'486u);  // SOURCE.md
  EXPECT_EQ(c.stats.laser_firings, 293u * 24 * 16);

  // Four wraps; the full turns at 10 Hz are 1811–1812 firing sequences of 55.296 µs.
  ASSERT_EQ(c.sweeps.size(), 5u);
  for (const std::size_t i : {1u, 2u, 3u}) {
    const double turn_s = static_cast<double>(c.sweeps[i].firings.back().stamp_ns - c.sweeps[i].stamp_ns) * 1e-9;
    EXPECT_NEAR(turn_s, 0.100, 0.001) << i;
  }
  // The VLP-16 fires at every degree, but 17 of them (e.g. 67°–72°, 222°–226°) see nothing in
  // range, so coverage is checked on the blocks' azimuths.
  EXPECT_EQ(c.block_degrees.size(), 360u);
  EXPECT_GE(azimuth_degrees_covered(c.sweeps[2]), 330u);
  EXPECT_EQ(c.sweeps[1].points.size(), 18'549u);  // the Python walk's counts
  EXPECT_EQ(c.sweeps[2].points.size(), 18'554u);
  EXPECT_EQ(c.sweeps[3].points.size(), 18'494u);
  expect_times_strictly_increase(c.sweeps);
  expect_clusters_match(elevation_clusters(c.sweeps),
                        std::vector<double>(vlp16::kVerticalAnglesDeg.begin(), vlp16::kVerticalAnglesDeg.end()));

  // $GPRMC,081802.00,A,3649.7478558,N,00224.4542928,W,0.034,...:
  // 36 + 49.7478558 / 60 = 36.829130930° N, 2 + 24.4542928 / 60 = 2.407571547° W.
  const PositionPacket& first = c.positions.front();
  ASSERT_TRUE(first.fix.has_value());
  EXPECT_TRUE(first.fix->valid);
  EXPECT_NEAR(first.fix->lat_deg, 36.829130930, 1e-9);
  EXPECT_NEAR(first.fix->lon_deg, -2.407571547, 1e-9);
  EXPECT_NEAR(first.fix->speed_mps, 0.034 * 1852 / 3600, 1e-9);
  // 2016-01-21 08:18:02 UTC, the second the packet was captured in.
  EXPECT_EQ(first.fix->utc_ns, 1'453'364'282'000'000'000);
  EXPECT_LT(c.position_capture_ns.front() - first.fix->utc_ns, 1'000'000'000);
  for (const auto& p : c.positions) EXPECT_TRUE(p.fix.has_value());
}

TEST(VelodyneRealCaptures, RewrittenCaptureReadsBackIdentically) {
  TERRASCOPE_REQUIRE_VELODYNE_PCAP(dir);
  const auto copy =
      std::filesystem::temp_directory_path() / ("terrascope_vlp16_copy_" + std::to_string(::getpid()) + ".pcap");
  PcapReader original(dir / "sample_velodyne_vlp16_gps.pcap");
  std::vector<std::pair<std::int64_t, std::vector<std::byte>>> datagrams;
  {
    PcapWriter writer(copy);
    while (const auto d = original.next()) {
      writer.write_udp(d->capture_ns, d->src_port, d->dst_port, d->payload);
      datagrams.emplace_back(d->capture_ns, std::vector<std::byte>(d->payload.begin(), d->payload.end()));
    }
    writer.close();
  }
  PcapReader rewritten(copy);
  std::size_t n = 0;
  while (const auto d = rewritten.next()) {
    ASSERT_LT(n, datagrams.size());
    EXPECT_EQ(d->capture_ns, datagrams[n].first);  // both microsecond pcaps
    EXPECT_TRUE(
        std::equal(d->payload.begin(), d->payload.end(), datagrams[n].second.begin(), datagrams[n].second.end()));
    ++n;
  }
  EXPECT_EQ(n, 350u);
  EXPECT_EQ(rewritten.diagnostics().total(), 0u);
  std::filesystem::remove(copy);
}

}  // namespace
}  // namespace terrascope

namespace terrascope {
namespace {

// The HDL-32E capture as a log: one batch per sweep, the sweeps the decoder makes of the whole
// capture (the counts the Python walk gave, above), in order and out of order; no navigation.
TEST(VelodynePcapSource, TheHdl32eCapturePlaysAsItsFourSweepsInAnyOrder) {
  TERRASCOPE_REQUIRE_VELODYNE_PCAP(dir);
  VelodynePcapSource source(dir / "sample_velodyne_hdl32.pcap");
  ASSERT_EQ(source.size(), 4U);
  EXPECT_FALSE(source.has_navigation());
  EXPECT_TRUE(source.rig()->cameras.empty());
  const DecodedCapture c = decode_capture(dir / "sample_velodyne_hdl32.pcap");
  std::size_t returns = 0, packets = 0;
  for (std::size_t i = 0; i < source.size(); ++i) {
    const SensorBatch b = source.read(i);
    EXPECT_EQ(b.index, i);
    EXPECT_EQ(b.stamp_ns, c.sweeps[i].stamp_ns);
    EXPECT_EQ(source.stamp_ns(i), b.stamp_ns);
    ASSERT_EQ(b.lidar.points.size(), c.sweeps[i].points.size()) << i;
    EXPECT_EQ(b.lidar.firings.size(), c.sweeps[i].firings.size());
    EXPECT_TRUE(b.nav.empty());
    returns += b.lidar.points.size();
    packets += b.packets;
    if (i == 1 || i == 2) {
      EXPECT_NEAR(static_cast<double>(b.packets), 200.0, 2.0);  // 2401 firings of 12 a packet: ~200 a turn
    }
  }
  EXPECT_EQ(returns, 146'705U);
  EXPECT_EQ(packets, 500U);  // every data packet of the capture, once
  for (const std::size_t i : {2U, 1U, 3U, 0U, 1U}) {  // scrubbing: jumps back and forth
    const SensorBatch b = source.read(i);
    ASSERT_EQ(b.lidar.points.size(), c.sweeps[i].points.size()) << i;
    EXPECT_EQ(b.lidar.points.back().x_m, c.sweeps[i].points.back().x_m);
    EXPECT_EQ(b.lidar.firings.back().stamp_ns, c.sweeps[i].firings.back().stamp_ns);
  }
  EXPECT_EQ(source.read(1).lidar.points.size(), 57'734U);
  EXPECT_EQ(source.read(2).lidar.points.size(), 57'882U);
}

// The VLP-16 capture's position packets give every sweep the fix of its $GPRMC: position, no
// altitude, and (standing still at 0.034 kn) no course: the heading stays 0.
TEST(VelodynePcapSource, IndexingReportsItsProgressUpToTheWholeFile) {
  TERRASCOPE_REQUIRE_VELODYNE_PCAP(dir);
  std::vector<double> progress;
  PcapSourceOptions options;
  options.on_index_progress = [&](double f) { progress.push_back(f); };
  VelodynePcapSource source(dir / "sample_velodyne_hdl32.pcap", options);
  ASSERT_GE(progress.size(), 8U);  // 500 datagrams, every 64th, then the end
  EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
  EXPECT_GT(progress.front(), 0.0);
  EXPECT_EQ(progress.back(), 1.0);
  // 448 of the 500 datagrams read: the headers are all there is besides the payloads, so the
  // estimate is the true fraction of the file (632,024 bytes, a 24-byte file header).
  EXPECT_NEAR(progress[progress.size() - 2], 448.0 * (1206 + 58) / 632'024.0, 1e-9);
}

TEST(VelodynePcapSource, TheVlp16CapturesFixesBecomeNavigationSamples) {
  TERRASCOPE_REQUIRE_VELODYNE_PCAP(dir);
  VelodynePcapSource source(dir / "sample_velodyne_vlp16_gps.pcap");
  ASSERT_EQ(source.size(), 5U);
  EXPECT_TRUE(source.has_navigation());
  EXPECT_EQ(source.model(), VelodyneModel::kVlp16);
  const SensorBatch b = source.read(2);
  EXPECT_EQ(b.lidar.points.size(), 18'554U);
  ASSERT_FALSE(b.nav.empty());
  for (const NavSample& n : b.nav) {
    EXPECT_NEAR(n.lat_deg, 36.829130930, 1e-9);
    EXPECT_NEAR(n.lon_deg, -2.407571547, 1e-9);
    EXPECT_EQ(n.alt_m, 0.0);
    EXPECT_EQ(n.yaw_rad, 0.0);
  }
  for (std::size_t k = 1; k < b.nav.size(); ++k) EXPECT_GT(b.nav[k].stamp_ns, b.nav[k - 1].stamp_ns);
}

TEST(VelodynePcapSource, AFileThatIsNoCaptureOrHoldsNoSweepIsAClearError) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::filesystem::path text = dir / "terrascope_not_a_capture.pcap";
  { std::ofstream(text) << "not a capture\n"; }
  EXPECT_THROW({ VelodynePcapSource s(text); }, IoError);
  const std::filesystem::path empty = dir / "terrascope_positions_only.pcap";
  {
    PcapWriter writer(empty);
    RmcFix fix;
    fix.utc_ns = 1'453'364'282'000'000'000;
    fix.valid = true;
    fix.lat_deg = 36.8;
    fix.lon_deg = -2.4;
    const auto payload = encode_position_packet(fix, 1'000'000);
    writer.write_udp(fix.utc_ns, velodyne::kPositionPort, velodyne::kPositionPort, payload);
    writer.close();
  }
  try {
    VelodynePcapSource s(empty);
    ADD_FAILURE() << "a capture without data packets was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no Velodyne sweep"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace terrascope
