// The robot link's receiver on loopback: the simulator's HDL-32E packets sent at a multiple of
// the sensor's rate (1808 packets/s), received by RobotLink (socket threads → seal checked →
// queue → decoder → batches), sealed by the robot as it relays them, or unsealed from a bare
// sensor. Counters: what was sent, what the link received, what the kernel or the link's queue
// lost. The bar: 10× the sensor's rate (18,080 packets/s) without loss. And the cost of the
// authentication itself, per datagram: sealing one (the robot) and opening one (the station).
//   terrascope_bench_link --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <chrono>
#include <thread>

#include "core/link/datagram_seal.hpp"
#include "core/link/link_key.hpp"
#include "core/link/robot_link.hpp"
#include "core/link/udp_socket.hpp"
#include "sim/sim_source.hpp"
#include "tests/support/fake_robot.hpp"

namespace {

using namespace terrascope;

const std::vector<sim::SimPacket>& packets() {
  static const std::vector<sim::SimPacket> all = [] {
    sim::SimConfig c;
    c.duration_s = 2.0;
    c.render_cameras = false;
    sim::SimSource s(c);
    std::vector<sim::SimPacket> out;
    for (std::size_t i = 0; i < s.size(); ++i) {
      (void)s.read(i);
      out.insert(out.end(), s.packets().begin(), s.packets().end());
    }
    return out;
  }();
  return all;
}

void BM_Receive(benchmark::State& state) {
  const double multiple = static_cast<double>(state.range(0));  // of the sensor's packet rate
  const bool sealed = state.range(1) != 0;
  const LinkPorts ports{.lidar = 21600, .position = 21601, .nav = 21602, .stream = 21603, .command = 21604};
  const std::vector<std::uint8_t> key = make_link_key();
  test::FakeRobot robot(key, "bench", 1, ports);
  RobotLinkConfig config;
  config.ports = ports;
  config.listen_host = "127.0.0.1";
  RobotProfile profile;
  profile.name = "bench";
  if (sealed) {
    config.link_key = key;
  } else {
    profile.sensor_host = "127.0.0.1";  // a bare sensor
  }
  config.profile = profile;
  RobotLink link(config);
  if (sealed) {  // the handshake names the robot's session
    std::unique_ptr<TcpConnection> c = robot.listener.accept(std::chrono::seconds(5));
    (void)test::accept_operator(*c, robot.keys, robot.epoch);
    while (!link.robot_session()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const Endpoint to{"127.0.0.1", config.ports.lidar};
  const auto& all = packets();
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(552'960.0 / multiple));
  std::size_t sent = 0;
  for (auto _ : state) {
    state.PauseTiming();  // the robot's sealing is not the receiver's cost
    std::vector<std::vector<std::byte>> datagrams;
    for (const auto& p : all) {
      datagrams.push_back(sealed ? robot.sealed(SealedStream::kLidar, p.payload)
                                 : std::vector<std::byte>(p.payload.begin(), p.payload.end()));
    }
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < datagrams.size(); ++k) {
      while (std::chrono::steady_clock::now() < start + period * static_cast<std::int64_t>(k)) {
      }
      if (robot.udp.send_to(to, datagrams[k])) ++sent;
    }
  }
  // Let the link drain what is in flight.
  for (int i = 0; i < 100 && link.health().lidar.received < sent; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const LinkHealth h = link.health();
  state.counters["sent"] = static_cast<double>(sent);
  state.counters["received"] = static_cast<double>(h.lidar.received);
  state.counters["lost"] = static_cast<double>(sent - std::min(sent, h.lidar.received));
  state.counters["queue_dropped"] = static_cast<double>(h.datagrams_dropped);
  state.counters["refused"] = static_cast<double>(h.trust.refused());
  state.counters["packets_per_s"] = benchmark::Counter(static_cast<double>(sent), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Receive)
    ->Name("link/receive_hdl32e_times")
    ->ArgNames({"rate", "sealed"})
    ->Args({10, 1})
    ->Args({20, 1})
    ->Args({50, 1})
    ->Args({10, 0})
    ->Args({50, 0})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Sealing one datagram of `range(0)` bytes (1206: a Velodyne data packet; 112: navigation).
void BM_Seal(benchmark::State& state) {
  const LinkMac mac(make_link_key(), LinkDirection::kRobotToOperator, "rover-7");
  const std::vector<std::byte> message(static_cast<std::size_t>(state.range(0)), std::byte{0x42});
  std::uint64_t counter = 0;
  for (auto _ : state) benchmark::DoNotOptimize(seal_datagram(mac, SealedStream::kLidar, 1, ++counter, message));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_Seal)->Name("link/seal_datagram_bytes")->Arg(1206)->Arg(112);

// Opening one at the station's gate: the tag checked, the session and the counter.
void BM_Open(benchmark::State& state) {
  const LinkMac mac(make_link_key(), LinkDirection::kRobotToOperator, "rover-7");
  const std::vector<std::byte> message(static_cast<std::size_t>(state.range(0)), std::byte{0x42});
  std::vector<std::vector<std::byte>> sealed;
  for (std::uint64_t c = 1; c <= 4096; ++c) sealed.push_back(seal_datagram(mac, SealedStream::kLidar, 1, c, message));
  DatagramGate gate(mac, SealedStream::kLidar);
  gate.set_epoch(1);
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == sealed.size()) {  // each counter once: forget them (another session, then this one again)
      state.PauseTiming();
      gate.set_epoch(2);
      gate.set_epoch(1);
      i = 0;
      state.ResumeTiming();
    }
    DatagramVerdict v{};
    benchmark::DoNotOptimize(gate.open(sealed[i++], v));
    if (v != DatagramVerdict::kAccepted) state.SkipWithError("a genuine datagram was refused");
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_Open)->Name("link/open_datagram_bytes")->Arg(1206)->Arg(112);

}  // namespace

BENCHMARK_MAIN();
