// What two threads get from the two vCPUs of this machine, independent of vibrodem: each
// of T threads runs the same loop on its own cache-resident data. A throughput-bound loop
// (independent multiply-adds and stores) and a latency-bound one (one dependent chain).
// Counter `speedup` = T x (work of one thread) / wall time, relative to one thread's rate
// measured in the same benchmark run: 2 means the two vCPUs do not slow each other; 1
// means they share one core's execution units for this kind of work. The kernel's packed
// phase (gathers, square roots: latency-bound) and its flight phase (streaming loops:
// throughput-bound) sit between the two (docs/performance.md).
#include <benchmark/benchmark.h>

#include <chrono>
#include <thread>
#include <vector>

namespace vibrodem::bench {
namespace {

constexpr int kLen = 2048;  // 16 KB of doubles per thread: L1-resident

double throughput_loop(std::vector<double>& a, int rounds) {
  double* p = a.data();
  for (int r = 0; r < rounds; ++r) {
    for (int i = 0; i < kLen; ++i) p[i] = p[i] * 1.0000001 + 1e-9;
    benchmark::ClobberMemory();
  }
  return p[0];
}

double latency_loop(int rounds) {
  double s = 1.0;
  for (int r = 0; r < rounds * kLen / 8; ++r) s = s * 1.0000001 + 1e-9;
  return s;
}

double run(int threads, bool latency, int rounds) {
  std::vector<std::vector<double>> data(static_cast<std::size_t>(threads),
                                        std::vector<double>(kLen, 1.0));
  std::vector<double> out(static_cast<std::size_t>(threads));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      const auto k = static_cast<std::size_t>(t);
      out[k] = latency ? latency_loop(rounds) : throughput_loop(data[k], rounds);
    });
  for (auto& th : pool) th.join();
  benchmark::DoNotOptimize(out);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_CoreInterference(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const bool latency = state.range(1) != 0;
  const int rounds = 20000;
  double one = 0.0, many = 0.0;
  for (auto _ : state) {
    one += run(1, latency, rounds);
    const double t = run(threads, latency, rounds);
    many += t;
    state.SetIterationTime(t);
  }
  state.counters["speedup"] = one > 0.0 ? threads * one / many : 0.0;
}

}  // namespace

BENCHMARK(BM_CoreInterference)
    ->ArgNames({"threads", "latency"})
    ->ArgsProduct({{2}, {0, 1}})
    ->Iterations(5)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace vibrodem::bench
