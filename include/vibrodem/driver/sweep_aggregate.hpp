// The statistics of aggregate.csv (docs/study.md): one physical point's seeds pooled.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vibrodem {

// One seed of a physical point, as results.csv has it.
struct SeedResult {
  bool ok = false;                                     // finished; only ok seeds are pooled
  std::map<std::string, double> numbers;               // numeric observables present (not null)
  std::map<std::string, bool> verdicts;                // boolean observables present (not null)
  std::optional<long long> slips_total, disk_periods;  // slip counts (slip_counts)
};

struct SeedAggregate {
  std::size_t n = 0, n_ok = 0;
  // Per numeric name: the mean over the ok seeds that have it, and the standard error of that
  // mean, s / sqrt(n) with s the sample standard deviation (n - 1 in its denominator); the
  // standard error is empty for fewer than 2 values, the mean for none.
  std::map<std::string, std::optional<double>> mean, sem;
  std::map<std::string, std::optional<double>> fraction;  // per verdict: fraction of ok seeds true
  std::optional<long long> slips_total, disk_periods;     // summed over the ok seeds that have them
  // slips_total / disk_periods; its binomial error sqrt(p (1 - p) / disk_periods) when a slip
  // was seen; when none was, the 95 % upper bound 3 / disk_periods instead (the "rule of three":
  // (1 - p)^D = 0.05 at p ~ 3 / D).
  std::optional<double> p_pooled, p_pooled_err, p_upper95;
};

SeedAggregate aggregate_seeds(const std::vector<SeedResult>& seeds,
                              const std::vector<std::string>& numbers,
                              const std::vector<std::string>& verdicts);

// A run's slip counts: its slips_total and disk_periods observables when the summary has them;
// else (older summaries) reconstructed as round(p_s x bulk_disks x slip_periods) and
// round(bulk_disks x slip_periods), with *reconstructed set; nothing when neither is possible.
struct SlipCounts {
  long long slips_total = 0, disk_periods = 0;
  bool reconstructed = false;
};
std::optional<SlipCounts> slip_counts(std::optional<double> slips_total,
                                      std::optional<double> disk_periods, std::optional<double> p_s,
                                      std::optional<double> bulk_disks,
                                      std::optional<double> slip_periods);

}  // namespace vibrodem
