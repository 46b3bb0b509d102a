// The robot link's receiver on loopback: the simulator's HDL-32E packets sent at a multiple of
// the sensor's rate (1808 packets/s), received by RobotLink (socket threads → queue → decoder →
// batches). Counters: what was sent, what the link received, what the kernel or the link's
// queue lost. The bar: 10× the sensor's rate (18,080 packets/s) without loss.
//   terrascope_bench_link --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <chrono>
#include <thread>

#include "core/link/robot_link.hpp"
#include "sim/sim_source.hpp"
#include "core/link/udp_socket.hpp"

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
  RobotLinkConfig config;
  config.ports = {.lidar = 21600, .position = 21601, .nav = 21602, .stream = 21603, .command = 21604};
  config.listen_host = "127.0.0.1";
  config.profile = RobotProfile{};
  RobotLink link(config);
  UdpSocket sender;
  const Endpoint to{"127.0.0.1", config.ports.lidar};
  const auto& all = packets();
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(552'960.0 / multiple));
  std::size_t sent = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < all.size(); ++k) {
      while (std::chrono::steady_clock::now() < start + period * static_cast<std::int64_t>(k)) {
      }
      if (sender.send_to(to, all[k].payload)) ++sent;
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
  state.counters["packets_per_s"] = benchmark::Counter(static_cast<double>(sent), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Receive)->Name("link/receive_hdl32e_times")->Arg(10)->Arg(20)->Arg(50)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
