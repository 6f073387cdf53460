// Polydisperse random pours (issue 15): the diameters follow particles.size_distribution, are
// fixed by particles.seed, and the grid keys of a sweep reach them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "vibrodem/driver/sweep.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem {
namespace {

Scene pour_scene(const std::string& distribution, double w, std::uint64_t seed, int count = 2000) {
  return parse_scene(
      "[box]\nwidth = 40.0\nheight = 300.0\n[particles]\ninit = \"random\"\ncount = " +
          std::to_string(count) + "\nsize_distribution = \"" + distribution +
          "\"\npolydispersity = " + std::to_string(w) + "\nseed = " + std::to_string(seed) + "\n",
      "pour.toml");
}

std::vector<double> diameters(const Scene& s) {
  double height = 0.0;
  std::vector<double> out;
  for (const DiskSpec& d : random_pour(s, height)) out.push_back(d.diameter);
  return out;
}

struct Moments {
  double mean = 0.0, sd = 0.0, lo = 0.0, hi = 0.0;
};

Moments moments(const std::vector<double>& v) {
  Moments m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  for (double x : v) m.sd += (x - m.mean) * (x - m.mean);
  m.sd = std::sqrt(m.sd / static_cast<double>(v.size() - 1));
  m.lo = *std::min_element(v.begin(), v.end());
  m.hi = *std::max_element(v.begin(), v.end());
  return m;
}

// Kolmogorov-Smirnov distance between the sample and the distribution function cdf.
template <class Cdf>
double ks_distance(std::vector<double> v, Cdf cdf) {
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double f = cdf(v[i]);
    worst = std::max({worst, (static_cast<double>(i) + 1) / n - f, f - static_cast<double>(i) / n});
  }
  return worst;
}

double phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// N = 2000, w = 0.2: the mean within 4 standard errors of 1, the sd within 6 % of w/sqrt(3)
// (its standard error is 1 % here), every diameter in [0.8, 1.2), and the KS distance below
// the 1 % critical value 1.63/sqrt(N) = 0.036.
TEST(SizeDistribution, UniformPourMatchesTheDistribution) {
  const double w = 0.2;
  const std::vector<double> d = diameters(pour_scene("uniform", w, 7));
  ASSERT_EQ(d.size(), 2000u);
  const Moments m = moments(d);
  const double sd = w / std::sqrt(3.0), n = static_cast<double>(d.size());
  const double ks =
      ks_distance(d, [&](double x) { return std::clamp((x - (1 - w)) / (2 * w), 0.0, 1.0); });
  std::printf(
      "  uniform w = %.2f: mean %.5f (expected 1, sigma_mean %.5f), sd %.5f (expected %.5f), "
      "range [%.4f, %.4f], KS %.4f\n",
      w, m.mean, sd / std::sqrt(n), m.sd, sd, m.lo, m.hi, ks);
  EXPECT_NEAR(m.mean, 1.0, 4 * sd / std::sqrt(n));
  EXPECT_NEAR(m.sd / sd, 1.0, 0.06);
  EXPECT_GE(m.lo, 1 - w);
  EXPECT_LT(m.hi, 1 + w);
  EXPECT_LT(ks, 1.63 / std::sqrt(n));
}

// Gaussian with sd w = 0.1 truncated at +-3 sd: the truncated sd is 0.98659 w; the same
// tolerances, against the truncated normal's distribution function.
TEST(SizeDistribution, NormalPourMatchesTheTruncatedDistribution) {
  const double w = 0.1;
  const std::vector<double> d = diameters(pour_scene("normal", w, 7));
  const Moments m = moments(d);
  const double sd = w * std::sqrt(1 - 6 * std::exp(-4.5) / std::sqrt(2 * M_PI) / (2 * phi(3) - 1));
  const double n = static_cast<double>(d.size());
  const double ks = ks_distance(d, [&](double x) {
    return std::clamp((phi((x - 1) / w) - phi(-3)) / (phi(3) - phi(-3)), 0.0, 1.0);
  });
  std::printf(
      "  normal w = %.2f: mean %.5f (sigma_mean %.5f), sd %.5f (expected %.5f), "
      "range [%.4f, %.4f], KS %.4f\n",
      w, m.mean, sd / std::sqrt(n), m.sd, sd, m.lo, m.hi, ks);
  EXPECT_NEAR(m.mean, 1.0, 4 * sd / std::sqrt(n));
  EXPECT_NEAR(m.sd / sd, 1.0, 0.06);
  EXPECT_GE(m.lo, 1 - 3 * w);
  EXPECT_LE(m.hi, 1 + 3 * w);
  EXPECT_LT(ks, 1.63 / std::sqrt(n));
}

TEST(SizeDistribution, SeededAndMonoUnchanged) {
  for (const char* dist : {"uniform", "normal"}) {
    const auto a = diameters(pour_scene(dist, 0.15, 3, 300));
    EXPECT_EQ(a, diameters(pour_scene(dist, 0.15, 3, 300))) << dist << ": same seed, same sizes";
    EXPECT_NE(a, diameters(pour_scene(dist, 0.15, 4, 300)))
        << dist << ": another seed, other sizes";
  }
  // "mono" draws no size: every disk particles.diameter.
  for (double d : diameters(pour_scene("mono", 0.0, 3, 300))) EXPECT_EQ(d, 1.0);
  // A polydisperse pour places its disks without overlap.
  double height = 0.0;
  const auto disks = random_pour(pour_scene("uniform", 0.3, 5, 600), height);
  for (std::size_t i = 0; i < disks.size(); ++i)
    for (std::size_t j = i + 1; j < disks.size(); ++j)
      ASSERT_GE(std::hypot(disks[i].x - disks[j].x, disks[i].z - disks[j].z),
                0.5 * (disks[i].diameter + disks[j].diameter))
          << i << " and " << j;
}

// box.width and particles.polydispersity as grid keys of a sweep: every point's scene gets them.
TEST(SizeDistribution, SweepGridKeys) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("vibrodem_poly_sweep_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "base.toml")
      << "[particles]\ninit = \"random\"\ncount = 100\nsize_distribution = "
         "\"uniform\"\n[time]\nperiods = 1\n";
  std::ofstream(dir / "sweep.toml")
      << "base = \"base.toml\"\noutput = \"out\"\n[grid]\n\"box.width\" = [16.0, 24.0]\n"
         "\"particles.polydispersity\" = [0.1, 0.25]\n";
  const Sweep sweep = load_sweep((dir / "sweep.toml").string());
  ASSERT_EQ(sweep.points.size(), 4u);
  std::vector<std::pair<double, double>> seen;
  for (const SweepPoint& p : sweep.points) {
    const Scene s = load_scene(sweep.base, p.overrides);
    seen.emplace_back(s.box.width, s.particles.polydispersity);
    EXPECT_EQ(s.particles.size_distribution, SizeDistribution::kUniform);
  }
  const std::vector<std::pair<double, double>> expected = {
      {16, 0.1}, {16, 0.25}, {24, 0.1}, {24, 0.25}};
  EXPECT_EQ(seen, expected);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace vibrodem
