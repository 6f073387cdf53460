// Issue 13: limits on derived quantities (include/vibrodem/limits.hpp) and output-path checks
// (include/vibrodem/io/output_path.hpp), each refusal naming file, line, key, value and rule.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <string>
#include <vector>

#include "vibrodem/io/output_path.hpp"
#include "vibrodem/limits.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scene(text, "t.toml", overrides);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

bool starts(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const char* kBase = "[box]\nwidth = 20.0\nheight = 100.0\n";

TEST(Limits, AGoodSceneAndTheExamplePass) {
  EXPECT_EQ(error_of(kBase), "");
  EXPECT_NO_THROW(load_scene(std::string(VIBRODEM_SOURCE_DIR) + "/examples/default.toml"));
}

// Class 5: step counts that overflowed gave a 0-step run marked completed.
TEST(Limits, TotalStepsBlamedOnTheWrittenKeyWithItsLine) {
  std::string e = error_of(std::string(kBase) + "[contact]\nk_n = 1e300\n");
  EXPECT_TRUE(starts(e, "t.toml:5: contact.k_n = 1e+300: the run would be duration / dt")) << e;
  EXPECT_TRUE(has(e, "at most 1e+11")) << e;
  e = error_of(std::string(kBase) + "[time]\nperiods = 1e300\n");
  EXPECT_TRUE(starts(e, "t.toml:5: time.periods = 1e+300: the run would be")) << e;
  e = error_of(std::string(kBase) + "[time]\ndt = 1e-30\n");
  EXPECT_TRUE(starts(e, "t.toml:5: time.dt = 1e-30: the run would be")) << e;
  e = error_of(std::string(kBase) + "[particles]\ndensity = 1e-300\n");
  EXPECT_TRUE(starts(e, "t.toml:5: particles.density = 1e-300: the run would be")) << e;
  // A wall key left out inherits from [contact]: the contact line is blamed.
  e = error_of(std::string(kBase) + "[wall]\nk_n = 1e300\n");
  EXPECT_TRUE(starts(e, "t.toml:5: wall.k_n = 1e+300")) << e;
  e = error_of(kBase, {"time.duration=1e-9"});
  EXPECT_TRUE(starts(e, "--set time.duration=1e-9: the run would be")) << e;
  EXPECT_TRUE(has(e, "a run needs at least one step")) << e;
}

TEST(Limits, ADrivePeriodNeedsTwentySteps) {
  const std::string e = error_of(std::string(kBase) + "[drive]\ngamma = 2\nomega = 1e6\n");
  EXPECT_TRUE(has(e, "drive.omega = 1e+06: a drive period")) << e;
  EXPECT_TRUE(has(e, "at least 20 steps per period")) << e;
  EXPECT_EQ(Limits::kMinStepsPerPeriod, 20);
}

// Class 3: the first sample step overflowed int64 and the loop never ended.
TEST(Limits, FirstSampleStep) {
  const std::string e = error_of(std::string(kBase) + "[measure]\ntracers = true\ntransient_periods = 1e300\n");
  EXPECT_TRUE(starts(e, "t.toml:6: measure.transient_periods = 1e+300: the first sample would come after")) << e;
  EXPECT_EQ(error_of(std::string(kBase) + "[measure]\ntracers = false\ntemperature = false\ntransient_periods = 1e300\n"),
            "");  // nothing samples
}

// Class 3 and 4: giant grids and the lattice capacity overflow.
TEST(Limits, GridsLatticesAndMemory) {
  std::string e = error_of("[box]\nwidth = 1e300\n");
  EXPECT_TRUE(starts(e, "t.toml:2: box.width = 1e+300: the box is 1e+300 disk diameters wide")) << e;
  e = error_of("[box]\nheight = 1e300\n");
  EXPECT_TRUE(starts(e, "t.toml:2: box.height = 1e+300: the box is")) << e;
  e = error_of("[box]\nwidth = 1e7\n");
  EXPECT_TRUE(has(e, "box.width = 1e+07: the neighbour grid would have")) << e;
  e = error_of(std::string(kBase) + "[particles]\ninit = \"random\"\npour_height = 1e300\n");
  EXPECT_TRUE(has(e, "particles.pour_height = 1e+300: the pour region")) << e;
  e = error_of("gravity = 0\n[particles]\ninit = \"random\"\n[time]\nduration = 1\n");
  EXPECT_TRUE(starts(e, "t.toml:1: gravity = 0: particles.init = \"random\" settles the pour under gravity")) << e;
}

TEST(Limits, InitialEnergy) {
  const std::string e = error_of(
      "gravity = 0\n[box]\nwidth = 10\nheight = 10\n[particles]\ninit = \"list\"\n"
      "[[particles.disk]]\nx = 0.0\nz = 0.0\nvx = 1e200\n[time]\nduration = 1\n");
  EXPECT_TRUE(starts(e, "t.toml:7: particles.disk[0] = {vx = 1e+200")) << e;
  EXPECT_TRUE(has(e, "kinetic energy")) << e;
}

// Class 7: dt exactly at the stability limit is not said to exceed it.
TEST(Limits, DtExactlyAtTheStabilityLimit) {
  Scene s = parse_scene(std::string(kBase) + "[contact]\ngamma_n = 2449\n[wall]\ngamma_n = 0\n", "t.toml");
  const double limit = derive(s).dt_limit;
  char dt[64];
  std::snprintf(dt, sizeof dt, "%.17g", limit);
  const std::string e = error_of(std::string(kBase) + "[contact]\ngamma_n = 2449\n[wall]\ngamma_n = 0\n",
                                 {std::string("time.dt=") + dt});
  EXPECT_TRUE(has(e, "is exactly the stability limit")) << e;
  EXPECT_TRUE(has(e, "dt must be below it")) << e;
  EXPECT_FALSE(has(e, "exceeds")) << e;
}

// Class 6: the built-in defaults are examples/default.toml itself. Deleting any one key line
// of it changes nothing, so a truncated or trimmed copy runs the documented physics.
std::string fingerprint(const Scene& s) {
  std::ostringstream o;
  o.precision(17);
  const auto c = [&](const ContactParams& p) {
    o << p.k_n << ' ' << p.k_t << ' ' << p.gamma_n << ' ' << p.gamma_t << ' ' << p.mu << ' ' << p.clamp_normal << ' ';
  };
  o << s.gravity << ' ' << s.box.width << ' ' << s.box.height << ' ' << s.drive.amplitude << ' ' << s.drive.gamma
    << ' ' << s.drive.omega << ' ' << s.drive.phase << ' ' << s.drive.ramp_periods << ' ' << s.drive.move_side_walls
    << ' ';
  c(s.contact);
  c(s.wall);
  const auto& p = s.particles;
  o << p.count << ' ' << p.diameter << ' ' << p.density << ' ' << static_cast<int>(p.init) << ' ' << p.seed << ' '
    << p.pour_height << ' ' << p.settle_speed << ' ' << p.tracers << ' ' << p.jitter << ' ';
  const Derived d = derive(s);
  o << d.duration << ' ' << d.dt << ' ' << s.time.steps_per_contact << ' ' << s.time.dt << ' '
    << static_cast<int>(s.time.integrator) << ' ' << s.neighbor.skin << ' ' << s.neighbor.resort_every << ' '
    << s.output.file << ' ' << s.output.every << ' ' << s.output.frames_per_period << ' ';
  const auto& m = s.measure;
  o << m.tracers << m.temperature << m.slip << m.order << ' ' << m.phases_per_period << ' ' << m.transient_periods
    << ' ' << m.surface_depth << ' ' << m.slip_threshold << ' ' << m.slip_min_neighbors << ' ' << m.neighbor_cutoff
    << ' ' << m.hex_threshold << ' ' << m.square_threshold << ' ' << s.safety.max_overlap << ' '
    << s.safety.max_energy_growth;
  return o.str();
}

TEST(SceneDefaults, AreExamplesDefaultTomlLineByLine) {
  const std::string path = std::string(VIBRODEM_SOURCE_DIR) + "/examples/default.toml";
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::string all;
  for (const std::string& l : lines) all += l + "\n";
  const std::string reference = fingerprint(parse_scene(all, "default.toml"));
  EXPECT_EQ(fingerprint(parse_scene("gravity = 1.0\n", "one.toml")), reference);
  int keys = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.empty() || l[0] == '#' || l[0] == '[' || l.find('=') == std::string::npos) continue;
    std::string without;
    for (std::size_t j = 0; j < lines.size(); ++j)
      if (j != i) without += lines[j] + "\n";
    EXPECT_EQ(fingerprint(parse_scene(without, "trimmed.toml")), reference) << "without line " << i + 1 << ": " << l;
    ++keys;
  }
  EXPECT_GT(keys, 40);
}

TEST(SceneDefaults, ExclusiveChoicesAndMessages) {
  // Giving the alternative of a default replaces it, with no "not both" error.
  EXPECT_DOUBLE_EQ(parse_scene("[drive]\namplitude = 0.5\n", "t.toml").drive.amplitude, 0.5);
  EXPECT_DOUBLE_EQ(parse_scene("[time]\nduration = 2\n", "t.toml").time.duration, 2.0);
  EXPECT_DOUBLE_EQ(derive(parse_scene("gravity = 0\n", "t.toml")).amplitude, 0.0);  // no Gamma without g
  EXPECT_DOUBLE_EQ(parse_scene("[wall]\n", "t.toml", {"contact.mu=0.3"}).wall.mu, 0.3);  // inherits [contact]
  // A default blamed in a message is named by its line in examples/default.toml.
  const std::string e = error_of("[particles]\ncount = 3000\n");
  EXPECT_TRUE(has(e, "t.toml:2: particles.count = 3000: more disks than fit")) << e;
}

class LimitsFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vibrodem_limits_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string at(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// Classes 6 and 7: an empty scene file is refused; unreadable, missing and looping files are named as such.
TEST_F(LimitsFolder, SceneFilesThatCannotBeRead) {
  std::ofstream(at("empty.toml")).flush();
  std::ofstream(at("comments.toml")) << "# nothing here\n\n";
  fs::create_symlink("b.toml", at("a.toml"));
  fs::create_symlink("a.toml", at("b.toml"));
  const auto error = [](const std::string& path) {
    try {
      load_scene(path);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_TRUE(has(error(at("empty.toml")), "the scene file sets no key")) << error(at("empty.toml"));
  EXPECT_TRUE(has(error(at("comments.toml")), "the scene file sets no key"));
  EXPECT_TRUE(has(error(at("a.toml")), "symlink loop")) << error(at("a.toml"));
  EXPECT_TRUE(has(error(at("missing.toml")), "no such file")) << error(at("missing.toml"));
  EXPECT_TRUE(has(error(dir_.string()), "not a regular file (a folder)")) << error(dir_.string());
  EXPECT_EQ(io::input_problem(at("a.toml")).rfind("symlink loop", 0), 0u);
}

// Class 1: nothing at an output path that is not a regular file is ever replaced.
TEST_F(LimitsFolder, OutputPaths) {
  EXPECT_NO_THROW(io::check_output_path(at("new.h5"), "checkpoint.file"));
  EXPECT_THROW(io::check_output_path("/dev/null", "checkpoint.file"), io::OutputPathError);
  EXPECT_THROW(io::replace_target("/dev/null"), io::OutputPathError);
  ASSERT_EQ(mkfifo(at("fifo").c_str(), 0644), 0);
  EXPECT_THROW(io::check_output_path(at("fifo"), "--output"), io::OutputPathError);
  EXPECT_THROW(io::write_text_atomically(at("fifo"), "x"), io::OutputPathError);
  EXPECT_THROW(io::check_output_path(dir_.string(), "--summary"), io::OutputPathError);
  EXPECT_THROW(io::check_output_path(at("missing/x.h5"), "--summary"), io::OutputPathError);
  try {
    io::check_output_path("/dev/null", "checkpoint.file");
  } catch (const io::OutputPathError& e) {
    EXPECT_EQ(std::string(e.what()),
              "checkpoint.file /dev/null is a character device, not a regular file; refusing to replace it");
  }
  // A symlink is written through; the link stays a link.
  std::ofstream(at("target.json")) << "old\n";
  fs::create_symlink("target.json", at("link.json"));
  io::write_text_atomically(at("link.json"), "new\n");
  EXPECT_TRUE(fs::is_symlink(at("link.json")));
  std::ifstream in(at("target.json"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "new");
  EXPECT_FALSE(fs::exists(at("target.json.tmp")));
  EXPECT_EQ(io::cause_of_hdf5_error("file write failed: errno = 28, error message = 'x'"), "No space left on device");
  EXPECT_EQ(io::cause_of_hdf5_error("no errno here"), "");
}

}  // namespace
}  // namespace vibrodem
