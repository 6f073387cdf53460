// ThreadChoice: chunks on one thread or the team, probes of the other count, the switch.
#include "vibrodem/engine/thread_choice.hpp"

#include <algorithm>
#include <cmath>

namespace vibrodem {

std::int64_t ThreadChoice::chunk_steps_for(std::size_t disks, double steps_per_period) noexcept {
  std::int64_t steps =
      kChunkParticleSteps / static_cast<std::int64_t>(std::max<std::size_t>(disks, 1));
  // Within 1/64 period the cost of a step changes little, so a probe's neighbours are fair.
  if (steps_per_period > 0.0 && std::isfinite(steps_per_period))
    steps = std::min(steps, static_cast<std::int64_t>(steps_per_period / 64.0));
  return std::max<std::int64_t>(256, steps);
}

void ThreadChoice::configure(int team, std::int64_t chunk_steps, bool adaptive,
                             int first) noexcept {
  *this = ThreadChoice{};
  team_ = std::max(1, team);
  adaptive_ = adaptive && team_ > 1;
  chosen_ = first == 1 ? 1 : team_;
  set_chunk_steps(chunk_steps);
}

void ThreadChoice::set_chunk_steps(std::int64_t steps) noexcept {
  chunk_steps_ = std::max<std::int64_t>(1, steps);
  chunk_done_ = std::min(chunk_done_, chunk_steps_ - 1);
}

void ThreadChoice::record(std::int64_t steps, double seconds) noexcept {
  if (steps <= 0) return;
  (next() == 1 ? steps_on_one_ : steps_on_team_) += steps;
  if (!adaptive_) return;
  chunk_done_ += steps;
  chunk_seconds_ += seconds;
  if (chunk_done_ >= length()) end_chunk();
}

void ThreadChoice::end_chunk() noexcept {
  const double rate = chunk_seconds_ / static_cast<double>(chunk_done_);
  chunk_done_ = 0;
  chunk_seconds_ = 0.0;
  if (alternate_) {
    probing_ = !probing_;
    return;
  }
  if (probing_) {
    ++probes_;
    probe_ = rate;
    probing_ = false;
    return;
  }
  if (probe_ >= 0.0 && before_ >= 0.0) judge(probe_ / (0.5 * (before_ + rate)));
  probe_ = -1.0;
  if (switched_now_) {
    switched_now_ = false;
    before_ = -1.0;  // this chunk ran the old count: no reference for the new one yet
    return;
  }
  before_ = rate;
  if (++since_probe_ >= interval_) {
    since_probe_ = 0;
    probing_ = true;
  }
}

// ratio: the probe's time per step over the chosen count's around it.
void ThreadChoice::judge(double ratio) noexcept {
  votes_[static_cast<std::size_t>(vote_count_ % kVotes)] = ratio;
  ++vote_count_;
  const auto vote = [&](int back) {
    return votes_[static_cast<std::size_t>((vote_count_ - back) % kVotes)];
  };
  bool move = false;
  if (vote_count_ >= kVotes) {
    std::array<double, kVotes> last = votes_;
    std::nth_element(last.begin(), last.begin() + kVotes / 2, last.end());
    move = last[kVotes / 2] < 1.0 - kMargin;
  }
  // Two probes in a row that won clearly need no third.
  if (vote_count_ >= 2 && vote(1) * kClearLoss < 1.0 && vote(2) * kClearLoss < 1.0) move = true;
  if (move) {
    chosen_ = other(chosen_);
    ++switches_;
    vote_count_ = 0;
    interval_ = 1;
    since_probe_ = 0;
    probe_shift_ = 0;
    switched_now_ = true;
    return;
  }
  // A probe that confirms the choice spaces the next one out (four times as far, and the
  // next probe half as long, down to an eighth of a chunk, when the other count lost
  // clearly: on a machine whose cores are all busy a team can take several times as long);
  // one that does not calls for more soon.
  const bool clear_loss = ratio >= kClearLoss;
  probe_shift_ = clear_loss ? std::min(probe_shift_ + 1, kMaxProbeShift) : 0;
  interval_ = ratio >= 1.0 - kMargin ? std::min((clear_loss ? 4 : 2) * interval_, kMaxInterval) : 1;
}

}  // namespace vibrodem
