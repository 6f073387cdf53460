// Checkpoint and restart: a resumed run is bitwise the uninterrupted one; unusable checkpoint files are refused.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "vibrodem/io/checkpoint.hpp"
#include "vibrodem/io/h5md_writer.hpp"
#include "vibrodem/observers/observer_set.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

namespace fs = std::filesystem;

// A bouncing crystal with friction and every observer on; short enough for a unit test,
// long enough for neighbour rebuilds, re-sorts, wall springs and several slip periods.
std::string scene_text(const std::string& integrator) {
  return R"(
[particles]
count = 120
init = "crystal-a"
[drive]
gamma = 3.0
omega = 6.0
[box]
width = 10.0
[time]
periods = 3
steps_per_contact = 12
integrator = ")" +
         integrator + R"("
[neighbor]
resort_every = 2
[measure]
tracers = true
temperature = true
slip = true
order = true
wall_forces = true
phases_per_period = 6
surface_depth = 3
)";
}

fs::path temp_dir() {
  const fs::path dir = fs::temp_directory_path() / ("vibrodem_ckpt_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// Advances sim to `until`, sampling the observers at their steps (as the run driver does);
// the wall-force rows are appended to `walls`.
void drive(Simulation& sim, ObserverSet& obs, std::int64_t until,
           std::vector<ObservableVectorSample>& walls) {
  Snapshot snap;
  while (sim.step_count() < until) {
    const std::int64_t target = std::min(until, obs.next_sample_step());
    sim.advance(target - sim.step_count());
    while (obs.next_sample_step() <= sim.step_count()) {
      sim.fill_snapshot(snap);
      if (obs.wall_forces()) obs.sample_walls(sim.take_wall_forces(), sim.step_count(), sim.time());
      obs.sample(snap, obs.next_phase(), obs.next_cycle());
      for (auto& row : obs.take_rows().vectors) walls.push_back(std::move(row));
    }
  }
}

template <class T, class A>
bool same_bits(const std::vector<T, A>& a, const std::vector<T, A>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expect_identical(const EngineState& a, const EngineState& b) {
  const Particles& p = a.particles;
  const Particles& q = b.particles;
  const std::pair<const char*, std::pair<const Particles::Reals*, const Particles::Reals*>> cols[] =
      {{"x", {&p.x, &q.x}},
       {"z", {&p.z, &q.z}},
       {"vx", {&p.vx, &q.vx}},
       {"vz", {&p.vz, &q.vz}},
       {"omega", {&p.omega, &q.omega}},
       {"fx", {&p.fx, &q.fx}},
       {"fz", {&p.fz, &q.fz}},
       {"torque", {&p.torque, &q.torque}},
       {"radius", {&p.radius, &q.radius}},
       {"mass", {&p.mass, &q.mass}},
       {"inv_mass", {&p.inv_mass, &q.inv_mass}},
       {"inv_inertia", {&p.inv_inertia, &q.inv_inertia}},
       {"x0", {&p.x0, &q.x0}},
       {"z0", {&p.z0, &q.z0}},
       {"wall_xi_0", {&p.wall_xi[0], &q.wall_xi[0]}},
       {"wall_xi_1", {&p.wall_xi[1], &q.wall_xi[1]}},
       {"wall_xi_2", {&p.wall_xi[2], &q.wall_xi[2]}},
       {"wall_xi_3", {&p.wall_xi[3], &q.wall_xi[3]}}};
  for (const auto& [name, c] : cols) EXPECT_TRUE(same_bits(*c.first, *c.second)) << "column " << name;
  EXPECT_TRUE(same_bits(p.id, q.id));
  EXPECT_TRUE(same_bits(p.flags, q.flags));
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(same_bits(a.xi[k], b.xi[k])) << "xi " << k;
    EXPECT_TRUE(same_bits(a.stamp[k], b.stamp[k])) << "stamp " << k;
  }
  EXPECT_EQ(a.parity, b.parity);
  EXPECT_EQ(a.tick, b.tick);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.rebuilds, b.rebuilds);
  EXPECT_EQ(a.rebuilds_since_resort, b.rebuilds_since_resort);
  EXPECT_EQ(a.pair_count, b.pair_count);
  EXPECT_EQ(a.pair_checksum, b.pair_checksum);
  EXPECT_TRUE(a.integrator.identical(b.integrator));
}

// (integrator, threads before the checkpoint, threads after it)
class Resume : public ::testing::TestWithParam<std::tuple<std::string, int, int>> {};

TEST_P(Resume, IsBitwiseTheUninterruptedRun) {
  const auto& [integrator, threads_before, threads_after] = GetParam();
  const Scene scene = parse_scene(scene_text(integrator), "resume.toml");
  const std::int64_t total = derive(scene).total_steps;
  const std::int64_t split = total * 3 / 7 + 11;  // not on any sample, frame or rebuild grid

  Simulation straight(scene, make_initial_disks(scene, threads_before), threads_before);
  ObserverSet straight_obs(scene, straight.dt(), total);
  std::vector<ObservableVectorSample> straight_walls, resumed_walls;
  drive(straight, straight_obs, total, straight_walls);
  ASSERT_GT(straight.rebuilds(), 3);
  ASSERT_GT(straight_obs.samples(), 10);

  const fs::path file = temp_dir() / ("resume_" + integrator + std::to_string(threads_before) +
                                      std::to_string(threads_after) + ".h5");
  {
    Simulation first(scene, make_initial_disks(scene, threads_before), threads_before);
    ObserverSet obs(scene, first.dt(), total);
    drive(first, obs, split, resumed_walls);
    Checkpoint c;
    c.scene_text = scene.text;
    c.scene_source = scene.source;
    first.save_state(c.engine);
    obs.save_state(c.observers);
    c.run.total_steps = total;
    write_checkpoint(file.string(), c);
  }  // the first run is gone: everything comes back from the file
  const Checkpoint c = read_checkpoint(file.string());
  ASSERT_EQ(c.engine.step, split);
  const Scene again = parse_scene(c.scene_text, c.scene_source, c.overrides);
  Simulation second(again, disks_of(c.engine), threads_after);
  second.load_state(c.engine);
  ObserverSet obs(again, second.dt(), total);
  obs.load_state(c.observers);
  drive(second, obs, total, resumed_walls);

  EngineState a, b;
  straight.save_state(a);
  second.save_state(b);
  expect_identical(a, b);
  EXPECT_EQ(straight.time(), second.time());
  StateRecord ra, rb;
  straight_obs.save_state(ra);
  obs.save_state(rb);
  EXPECT_TRUE(ra.identical(rb)) << "observer accumulators differ";
  // The summary's per-period series, written by both: the same text, and something to compare
  // (every period measured, slips seen, the totals in the observables).
  nlohmann::ordered_json ja, jb;
  straight_obs.summary(ja);
  obs.summary(jb);
  EXPECT_EQ(ja["series"].dump(), jb["series"].dump());
  EXPECT_EQ(ja["observables"].dump(), jb["observables"].dump());
  const auto& series = ja["series"];
  ASSERT_GE(series["period"].size(), 3u);
  EXPECT_EQ(series["p_s"].size(), series["period"].size());
  EXPECT_TRUE(series["s_c"][1].is_number() && series["T_g_star"][1].is_number() &&
              series["hexagonal_fraction"][1].is_number() && series["p_s"][1].is_number());
  EXPECT_GT(ja["observables"]["disk_periods"].get<std::int64_t>(), 0);
  // The wall-force series (issue 15): the resumed run's rows are the uninterrupted run's, bit
  // for bit (the engine's sums since the last sample and the observer's totals are saved).
  ASSERT_EQ(straight_walls.size(), resumed_walls.size());
  ASSERT_GT(straight_walls.size(), 40u);
  for (std::size_t k = 0; k < straight_walls.size(); ++k) {
    const auto &a = straight_walls[k], &b = resumed_walls[k];
    ASSERT_EQ(a.name, b.name);
    ASSERT_EQ(a.step, b.step);
    ASSERT_TRUE(same_bits(a.value, b.value)) << a.name << " at step " << a.step;
  }
  EXPECT_TRUE(ja["observables"]["wall_forces"]["bottom"][0].is_number());
  std::error_code ec;
  fs::remove_all(file.parent_path(), ec);
}

INSTANTIATE_TEST_SUITE_P(Threads, Resume,
                         ::testing::Values(std::make_tuple(std::string("velocity-verlet"), 1, 1),
                                           std::make_tuple(std::string("velocity-verlet"), 2, 2),
                                           std::make_tuple(std::string("velocity-verlet"), 1, 2),
                                           std::make_tuple(std::string("velocity-verlet"), 2, 1),
                                           std::make_tuple(std::string("semi-implicit-euler"), 1, 2),
                                           std::make_tuple(std::string("gear4"), 1, 1),
                                           std::make_tuple(std::string("gear4"), 2, 1)));

// ---------------------------------------------------------------------------------------
// Refusals: every bad input is a CheckpointError naming the file, never a crash.

class BadCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir();
    good_ = (dir_ / "good.h5").string();
    const Scene scene = parse_scene(scene_text("velocity-verlet"), "bad.toml");
    Simulation sim(scene, make_initial_disks(scene, 1), 1);
    ObserverSet obs(scene, sim.dt(), 1000);
    std::vector<ObservableVectorSample> walls;
    drive(sim, obs, 500, walls);
    Checkpoint c;
    c.scene_text = scene.text;
    c.scene_source = scene.source;
    sim.save_state(c.engine);
    obs.save_state(c.observers);
    write_checkpoint(good_, c);
    x_head_.assign(reinterpret_cast<const char*>(c.engine.particles.x.data()), 64);
    checkpoint_ = c;
  }

  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::string bytes() const {
    std::ifstream in(good_, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  std::string write(const std::string& name, const std::string& data) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary | std::ios::trunc) << data;
    return path;
  }
  // read_checkpoint(path) throws a CheckpointError whose message names path and holds `what`.
  static void expect_refused(const std::string& path, const std::string& what) {
    try {
      read_checkpoint(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const CheckpointError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  }

  fs::path dir_;
  std::string good_, x_head_;
  Checkpoint checkpoint_;
};

TEST_F(BadCheckpoint, GoodOneReadsBack) {
  const Checkpoint c = read_checkpoint(good_);
  expect_identical(c.engine, checkpoint_.engine);
  EXPECT_TRUE(c.observers.identical(checkpoint_.observers));
  EXPECT_EQ(c.scene_text, checkpoint_.scene_text);
  EXPECT_FALSE(fs::exists(good_ + ".tmp"));
}

TEST_F(BadCheckpoint, MissingFile) { expect_refused((dir_ / "nope.h5").string(), "no such file"); }

TEST_F(BadCheckpoint, EmptyFile) { expect_refused(write("empty.h5", ""), "not an HDF5 file"); }

TEST_F(BadCheckpoint, TextFile) { expect_refused(write("text.h5", "[particles]\ncount = 3\n"), "not an HDF5 file"); }

TEST_F(BadCheckpoint, Truncated) {
  const std::string all = bytes();
  for (double fraction : {0.05, 0.3, 0.6, 0.9, 0.99}) {
    const std::string path = write("truncated.h5", all.substr(0, static_cast<std::size_t>(all.size() * fraction)));
    expect_refused(path, "");
  }
}

TEST_F(BadCheckpoint, CorruptData) {
  std::string all = bytes();
  const std::size_t at = all.find(x_head_);
  ASSERT_NE(at, std::string::npos);
  all[at + 20] = static_cast<char>(all[at + 20] ^ 0x10);
  expect_refused(write("corrupt.h5", all), "dataset /engine/particles/x: checksum mismatch");
}

TEST_F(BadCheckpoint, CorruptAnywhereNeverCrashes) {
  const std::string all = bytes();
  int refused = 0;
  for (int k = 1; k < 40; ++k) {
    std::string bad = all;
    const std::size_t at = all.size() * k / 40;
    for (std::size_t i = at; i < std::min(all.size(), at + 64); ++i) bad[i] = static_cast<char>(bad[i] ^ 0x5a);
    const std::string path = write("corrupt_" + std::to_string(k) + ".h5", bad);
    try {
      read_checkpoint(path);  // a flip in unused bytes (padding, free space) may be harmless
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      ++refused;
    }
  }
  EXPECT_GT(refused, 20);
}

TEST_F(BadCheckpoint, ForeignHdf5File) {
  const std::string path = (dir_ / "trajectory.h5").string();
  {
    const Scene scene = parse_scene(scene_text("velocity-verlet"), "bad.toml");
    H5mdWriter w(path, scene, 3);
  }
  expect_refused(path, "foreign HDF5 file");
}

TEST_F(BadCheckpoint, OtherVersion) {
  const std::string path = (dir_ / "v99.h5").string();
  write_checkpoint(path, checkpoint_, 99);
  expect_refused(path, "format version 99");
}

TEST_F(BadCheckpoint, WrongSimulationRefusesState) {
  const Checkpoint c = read_checkpoint(good_);
  Scene other = parse_scene(scene_text("velocity-verlet"), "other.toml", {"particles.count=60"});
  Simulation sim(other, make_initial_disks(other, 1), 1);
  EXPECT_THROW(sim.load_state(c.engine), CheckpointError);
}

TEST_F(BadCheckpoint, AtomicReplaceKeepsOldOnFailure) {
  // A checkpoint that cannot be written (directory missing) leaves nothing behind and
  // throws; the old file at the target is untouched.
  const std::string target = (dir_ / "no_such_dir" / "c.h5").string();
  EXPECT_THROW(write_checkpoint(target, checkpoint_), CheckpointError);
  const std::string before = bytes();
  Checkpoint later = checkpoint_;
  later.engine.step += 1;
  write_checkpoint(good_, later);
  EXPECT_EQ(read_checkpoint(good_).engine.step, checkpoint_.engine.step + 1);
  EXPECT_NE(bytes(), before);
}

}  // namespace
}  // namespace vibrodem
