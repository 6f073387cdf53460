// ThreadChoice: the automatic thread count, chosen from the run's own measured step times.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

namespace vibrodem {

// When no thread count is asked for, a run steps in chunks of about 2^21 particle-steps (and
// at most 1/64 of a drive period), each on one thread or on the whole team. Mostly it runs the
// count it has chosen; now and then one chunk runs the other count (a probe), and the probe's
// time per step is compared with the mean of the chosen chunks just before and just after it,
// so that the slow drift of the cost over the drive cycle cancels. The choice moves to the
// other count when the median of the last three probes says it is faster by more than
// kMargin, or when the last two both took less than 1/kClearLoss of the time. Each probe that
// confirms the choice doubles the chunks until the next one, up to kMaxInterval; one that
// lost clearly (took kClearLoss times as long or more) quadruples them and halves the next
// probe's length, down to an eighth of a chunk, so that a team on a machine whose cores are
// busy with other work (several times slower then) costs little to keep checking. Which
// thread count steps a chunk never changes a bit of the results.
class ThreadChoice {
 public:
  static constexpr std::int64_t kChunkParticleSteps = std::int64_t{1} << 21;
  static constexpr double kMargin = 0.05;
  static constexpr double kClearLoss = 1.25;
  static constexpr int kMaxInterval = 64;
  static constexpr int kVotes = 3;
  static constexpr int kMaxProbeShift = 3;

  // The chunk for a bed of this many disks: 2^21 particle-steps, at most 1/64 of a drive
  // period (steps_per_period <= 0: no drive), at least 256 steps.
  static std::int64_t chunk_steps_for(std::size_t disks, double steps_per_period) noexcept;
  // team: the threads the engine was built for; adaptive: measure and choose (else every
  // chunk runs `first`); first: the count of the first chunks (1 or team).
  void configure(int team, std::int64_t chunk_steps, bool adaptive, int first) noexcept;
  bool adaptive() const noexcept { return adaptive_; }
  int team() const noexcept { return team_; }
  // The thread count of the current chunk, and the steps left in it.
  int next() const noexcept { return probing_ ? other(chosen_) : chosen_; }
  std::int64_t chunk_left() const noexcept { return length() - chunk_done_; }
  // Steps run on next() threads and the seconds they took (the step loop only).
  void record(std::int64_t steps, double seconds) noexcept;

  int chosen() const noexcept { return chosen_; }
  std::int64_t steps_on_one() const noexcept { return steps_on_one_; }
  std::int64_t steps_on_team() const noexcept { return steps_on_team_; }
  std::int64_t switches() const noexcept { return switches_; }
  std::int64_t probes() const noexcept { return probes_; }

  // Tests: alternate the count at every chunk whatever the times; chunks of `steps`.
  void alternate(bool on) noexcept { alternate_ = on; }
  void set_chunk_steps(std::int64_t steps) noexcept;

 private:
  int other(int threads) const noexcept { return threads == 1 ? team_ : 1; }
  // Steps of the current chunk: a probe may be shorter (probe_shift_).
  std::int64_t length() const noexcept {
    return probing_ ? std::max<std::int64_t>(1, chunk_steps_ >> probe_shift_) : chunk_steps_;
  }
  void end_chunk() noexcept;
  void judge(double ratio) noexcept;

  int team_ = 1;
  bool adaptive_ = false;
  bool alternate_ = false;
  int chosen_ = 1;
  bool probing_ = false;
  bool switched_now_ = false;  // the chosen count changed at the end of this chunk
  std::int64_t chunk_steps_ = 1;
  std::int64_t chunk_done_ = 0;
  double chunk_seconds_ = 0.0;
  // Seconds per step of the last chosen chunk (< 0: none since the last switch) and of the
  // probe waiting for the chosen chunk after it (< 0: none).
  double before_ = -1.0, probe_ = -1.0;
  int interval_ = 1;  // chosen chunks between two probes
  int probe_shift_ = 0;  // a probe runs chunk_steps_ >> probe_shift_ steps
  int since_probe_ = 0;
  std::array<double, kVotes> votes_{};  // the last probes' ratios (probe / chosen)
  int vote_count_ = 0;
  std::int64_t steps_on_one_ = 0, steps_on_team_ = 0, switches_ = 0, probes_ = 0;
};

}  // namespace vibrodem
