// The statistics of aggregate.csv (include/vibrodem/driver/sweep_aggregate.hpp).
#include "vibrodem/driver/sweep_aggregate.hpp"

#include <cmath>

namespace vibrodem {

SeedAggregate aggregate_seeds(const std::vector<SeedResult>& seeds,
                              const std::vector<std::string>& numbers,
                              const std::vector<std::string>& verdicts) {
  SeedAggregate a;
  a.n = seeds.size();
  for (const SeedResult& s : seeds) a.n_ok += s.ok ? 1 : 0;
  for (const std::string& name : numbers) {
    std::vector<double> v;
    for (const SeedResult& s : seeds)
      if (s.ok)
        if (const auto it = s.numbers.find(name); it != s.numbers.end()) v.push_back(it->second);
    std::optional<double> mean, sem;
    if (!v.empty()) {
      double sum = 0;
      for (double x : v) sum += x;
      mean = sum / static_cast<double>(v.size());
      if (v.size() >= 2) {
        double ss = 0;  // two passes: no cancellation for values far from 0 with a small spread
        for (double x : v) ss += (x - *mean) * (x - *mean);
        const double n = static_cast<double>(v.size());
        sem = std::sqrt(ss / (n - 1.0)) / std::sqrt(n);
      }
    }
    a.mean[name] = mean;
    a.sem[name] = sem;
  }
  for (const std::string& name : verdicts) {
    std::size_t have = 0, yes = 0;
    for (const SeedResult& s : seeds)
      if (s.ok)
        if (const auto it = s.verdicts.find(name); it != s.verdicts.end()) {
          ++have;
          yes += it->second ? 1 : 0;
        }
    a.fraction[name] =
        have > 0 ? std::optional<double>(static_cast<double>(yes) / static_cast<double>(have))
                 : std::nullopt;
  }
  for (const SeedResult& s : seeds) {
    if (!s.ok || !s.slips_total || !s.disk_periods) continue;
    a.slips_total = a.slips_total.value_or(0) + *s.slips_total;
    a.disk_periods = a.disk_periods.value_or(0) + *s.disk_periods;
  }
  if (a.slips_total && a.disk_periods && *a.disk_periods > 0) {
    const double d = static_cast<double>(*a.disk_periods);
    const double p = static_cast<double>(*a.slips_total) / d;
    a.p_pooled = p;
    if (*a.slips_total > 0)
      a.p_pooled_err = std::sqrt(p * (1.0 - p) / d);
    else
      a.p_upper95 = 3.0 / d;
  }
  return a;
}

std::optional<SlipCounts> slip_counts(std::optional<double> slips_total,
                                      std::optional<double> disk_periods, std::optional<double> p_s,
                                      std::optional<double> bulk_disks,
                                      std::optional<double> slip_periods) {
  SlipCounts c;
  if (slips_total && disk_periods) {
    c.slips_total = std::llround(*slips_total);
    c.disk_periods = std::llround(*disk_periods);
    return c;
  }
  if (!bulk_disks || !slip_periods) return std::nullopt;
  const double dp = *bulk_disks * *slip_periods;
  c.disk_periods = std::llround(dp);
  // No p_s with bulk disks counted means no measured period; with none counted, no slips.
  if (p_s)
    c.slips_total = std::llround(*p_s * dp);
  else if (c.disk_periods != 0)
    return std::nullopt;
  c.reconstructed = true;
  return c;
}

}  // namespace vibrodem
