// ThreadChoice, the automatic thread count, on made-up step times: it finds the faster count,
// stays there, pays little for its probes, follows a change of regime, and is not fooled by
// a cost that drifts over the drive cycle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "vibrodem/engine/thread_choice.hpp"

namespace vibrodem {
namespace {

// Seconds per step of a count at chunk c; noise is a fixed pseudo-random factor in
// [1 - noise, 1 + noise].
using CostOf = std::function<double(int threads, int chunk)>;

struct Outcome {
  std::int64_t on_one = 0, on_team = 0, switches = 0;  // totals of the choice so far
  int first_switch = -1;  // chunk of the first switch in this call
  double seconds = 0.0;   // time of this call's chunks
};

// Runs chunks first .. last - 1 (cost(threads, k) per step).
Outcome drive(ThreadChoice& c, int first, int last, const CostOf& cost, double noise) {
  Outcome o;
  std::uint32_t state = 12345u + static_cast<std::uint32_t>(first);
  const std::int64_t switches_before = c.switches();
  for (int k = first; k < last; ++k) {
    const std::int64_t steps = c.chunk_left();  // a probe may be shorter than a chunk
    state = state * 1664525u + 1013904223u;
    const double u = static_cast<double>(state >> 8) / static_cast<double>(1u << 24);
    const double factor = 1.0 + noise * (2.0 * u - 1.0);
    const double seconds = cost(c.next(), k) * factor * static_cast<double>(steps);
    o.seconds += seconds;
    // In two calls, as a run's step loop may cut a chunk.
    const std::int64_t part = steps / 3;
    c.record(part, seconds * static_cast<double>(part) / static_cast<double>(steps));
    c.record(steps - part,
             seconds * static_cast<double>(steps - part) / static_cast<double>(steps));
    if (o.first_switch < 0 && c.switches() > switches_before) o.first_switch = k;
  }
  o.on_one = c.steps_on_one();
  o.on_team = c.steps_on_team();
  o.switches = c.switches();
  return o;
}

Outcome drive(ThreadChoice& c, int chunks, const CostOf& cost, double noise) {
  return drive(c, 0, chunks, cost, noise);
}

constexpr std::size_t kDisks = 1600;

ThreadChoice starting_on(int first) {
  ThreadChoice c;
  c.configure(2, ThreadChoice::chunk_steps_for(kDisks, 0.0), true, first);
  return c;
}

TEST(ThreadChoice, ChunksOfAbout2To21ParticleStepsAndAtMostAPeriodOver64) {
  EXPECT_EQ(ThreadChoice::chunk_steps_for(1600, 0.0), (std::int64_t{1} << 21) / 1600);
  EXPECT_EQ(ThreadChoice::chunk_steps_for(1600, 141333.0), 1310);
  EXPECT_EQ(ThreadChoice::chunk_steps_for(400, 141333.0), 141333 / 64);
  EXPECT_EQ(ThreadChoice::chunk_steps_for(100000, 0.0), 256);  // at least 256 steps
  ThreadChoice c;
  c.configure(2, 1000, true, 1);
  EXPECT_EQ(c.chunk_left(), 1000);
  EXPECT_EQ(c.next(), 1);
}

TEST(ThreadChoice, OneThreadTeamDoesNotMeasure) {
  ThreadChoice c;
  c.configure(1, 1000, true, 1);
  EXPECT_FALSE(c.adaptive());
  const Outcome o = drive(
      c, 50, [](int t, int) { return t == 1 ? 2e-6 : 1e-6; }, 0.0);
  EXPECT_EQ(o.on_one, 50 * c.chunk_left());
  EXPECT_EQ(o.on_team, 0);
  EXPECT_EQ(o.switches, 0);
}

// The team 1.5x faster, 20 % noise on every chunk, starting on one thread: it switches
// within 12 chunks and stays; later probes of one thread cost few steps.
TEST(ThreadChoice, FindsTheFasterTeamAndStays) {
  ThreadChoice c = starting_on(1);
  const Outcome o = drive(
      c, 2000, [](int t, int) { return t == 1 ? 1.5e-6 : 1.0e-6; }, 0.2);
  ASSERT_GE(o.first_switch, 0);
  EXPECT_LE(o.first_switch, 12);
  EXPECT_EQ(o.switches, 1);
  EXPECT_EQ(c.chosen(), 2);
  const double share_one =
      static_cast<double>(o.on_one) / static_cast<double>(o.on_one + o.on_team);
  EXPECT_LT(share_one, 0.05) << "probes of the slower count took too many steps";
}

// The team 1.5x slower (a small bed): it never leaves one thread, and the probes of the
// team cost under 2 % of the run's time.
TEST(ThreadChoice, KeepsOneThreadWhenTheTeamIsSlower) {
  ThreadChoice c = starting_on(1);
  const Outcome o = drive(
      c, 2000, [](int t, int) { return t == 1 ? 1.0e-6 : 1.5e-6; }, 0.2);
  EXPECT_EQ(o.switches, 0);
  EXPECT_EQ(c.chosen(), 1);
  const double ideal = 1.0e-6 * static_cast<double>(o.on_one + o.on_team);
  EXPECT_LT(o.seconds / ideal, 1.02);
}

// The same started on the team (the guess for 1600 disks was wrong here): it moves to one
// thread within 12 chunks.
TEST(ThreadChoice, LeavesAWrongFirstGuess) {
  ThreadChoice c = starting_on(2);
  const Outcome o = drive(
      c, 500, [](int t, int) { return t == 1 ? 1.0e-6 : 1.5e-6; }, 0.2);
  ASSERT_GE(o.first_switch, 0);
  EXPECT_LE(o.first_switch, 12);
  EXPECT_EQ(c.chosen(), 1);
}

// The team faster for 500 chunks, then slower (a bed coming to rest or taking off): the
// choice follows within 80 chunks of the change (the probes are then at most 64 chunks
// apart; after one that disagrees they come at every other chunk, and three vote).
TEST(ThreadChoice, FollowsAChangeOfRegime) {
  ThreadChoice c = starting_on(1);
  const CostOf cost = [](int t, int k) {
    const bool early = k < 500;
    return (t == 1) == early ? 1.4e-6 : 1.0e-6;
  };
  drive(c, 0, 500, cost, 0.1);
  EXPECT_EQ(c.chosen(), 2);
  const int back = drive(c, 500, 1000, cost, 0.1).first_switch;
  ASSERT_GE(back, 0) << "never went back to one thread";
  EXPECT_LE(back - 500, 80);
  EXPECT_EQ(c.chosen(), 1);
}

// Both counts equally fast while the cost of a step swings by 3.5x over a cycle of 64
// chunks (free flight against the packed phase; a chunk is at most 1/64 period):
// comparing each probe with the chunks on either side keeps the choice where it is (with
// the chunk before alone it would switch on the falling side).
TEST(ThreadChoice, NotFooledByTheCycle) {
  ThreadChoice c = starting_on(1);
  const Outcome o = drive(
      c, 2000,
      [](int, int k) {
        const double phase = 2.0 * M_PI * static_cast<double>(k) / 64.0;
        return 1e-6 * (2.25 + 1.25 * std::sin(phase));
      },
      0.0);
  EXPECT_EQ(o.switches, 0);
}

// The team 2x faster: two clear wins in a row are enough, so the first guess (one thread)
// is left after two probes, within 5 chunks.
TEST(ThreadChoice, TwoClearWinsSwitchAtOnce) {
  ThreadChoice c = starting_on(1);
  const Outcome o = drive(
      c, 200, [](int t, int) { return t == 1 ? 2.0e-6 : 1.0e-6; }, 0.1);
  ASSERT_GE(o.first_switch, 0);
  EXPECT_LE(o.first_switch, 5);
  EXPECT_EQ(o.switches, 1);
}

// Two runs side by side on a two-core machine: the team's probes take 3.3x as long as one
// thread (measured: 40 us against 12 us per step at N = 800). The probes grow far apart and
// short, so keeping one thread costs under 1 % over 2000 chunks, and it never switches.
TEST(ThreadChoice, BusyMachineProbesCostLittle) {
  ThreadChoice c = starting_on(1);
  const Outcome o = drive(
      c, 2000, [](int t, int) { return t == 1 ? 1.0e-6 : 3.3e-6; }, 0.2);
  EXPECT_EQ(o.switches, 0);
  const double steps = static_cast<double>(o.on_one + o.on_team);
  EXPECT_LT(o.seconds / (1.0e-6 * steps), 1.01);
  EXPECT_LT(static_cast<double>(o.on_team), 0.01 * steps);
  EXPECT_GE(c.probes(), 20) << "it should keep checking";
}

// Tests' mode: the counts alternate at every chunk.
TEST(ThreadChoice, AlternatesWhenAsked) {
  ThreadChoice c = starting_on(1);
  c.alternate(true);
  c.set_chunk_steps(10);
  std::vector<int> seen;
  for (int k = 0; k < 6; ++k) {
    seen.push_back(c.next());
    c.record(10, 1.0);
  }
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 1, 2, 1, 2}));
  EXPECT_EQ(c.steps_on_one(), 30);
  EXPECT_EQ(c.steps_on_team(), 30);
}

}  // namespace
}  // namespace vibrodem
