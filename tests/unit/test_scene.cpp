// Scene parsing, overrides, validation messages and derived quantities (include/vibrodem/scene.hpp).
#include "vibrodem/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

namespace vibrodem {
namespace {

constexpr double kPi = 3.14159265358979323846;

const std::string kScenes = std::string(VIBRODEM_TEST_DATA) + "/scenes/";

// The SceneError message of parsing `text` as "scene.toml", or "" when it parses.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scene(text, "scene.toml", overrides);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

std::string load_error_of(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    load_scene(path, overrides);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

std::string validate_error_of(const Scene& scene) {
  try {
    validate_scene(scene);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

// Every part must occur in the message.
::testing::AssertionResult contains(const std::string& message, std::initializer_list<std::string> parts) {
  if (message.empty()) return ::testing::AssertionFailure() << "no error was raised";
  for (const std::string& part : parts)
    if (message.find(part) == std::string::npos)
      return ::testing::AssertionFailure() << "message \"" << message << "\" lacks \"" << part << "\"";
  return ::testing::AssertionSuccess();
}

// ---------------------------------------------------------------------------

TEST(SceneDefaults, ArePaperValues) {
  const Scene s = parse_scene("", "empty.toml");
  EXPECT_EQ(s.source, "empty.toml");
  EXPECT_DOUBLE_EQ(s.gravity, 1.0);
  EXPECT_DOUBLE_EQ(s.box.width, 20.0);
  EXPECT_DOUBLE_EQ(s.box.height, 100.0);
  EXPECT_DOUBLE_EQ(s.drive.omega, 1.0);
  EXPECT_DOUBLE_EQ(s.drive.amplitude, 2.0);  // Gamma = 2: examples/default.toml (issue 13)
  EXPECT_TRUE(s.drive.move_side_walls);
  for (const ContactParams* c : {&s.contact, &s.wall}) {
    EXPECT_DOUBLE_EQ(c->k_n, 1e6);
    EXPECT_DOUBLE_EQ(c->k_t, 1e4);
    EXPECT_DOUBLE_EQ(c->gamma_n, 100);
    EXPECT_DOUBLE_EQ(c->gamma_t, 100);
    EXPECT_DOUBLE_EQ(c->mu, 0.6);
    EXPECT_FALSE(c->clamp_normal);
  }
  EXPECT_EQ(s.particles.count, 400);
  EXPECT_DOUBLE_EQ(s.particles.diameter, 1.0);
  EXPECT_EQ(s.particles.init, InitKind::kCrystalA);
  EXPECT_EQ(s.time.steps_per_contact, 50);
  EXPECT_EQ(s.time.integrator, IntegratorKind::kVelocityVerlet);
  EXPECT_DOUBLE_EQ(s.measure.surface_depth, 10.0);
  EXPECT_DOUBLE_EQ(s.measure.slip_threshold, 0.2);
  EXPECT_EQ(s.measure.slip_min_neighbors, 2);
  EXPECT_NO_THROW(validate_scene(Scene{}));
}

TEST(SceneDerive, PaperContactTimeAndStepsPerPeriod) {
  const Derived d = derive(Scene{});
  EXPECT_NEAR(d.particle_mass, 1.0, 1e-15);
  EXPECT_NEAR(d.m_eff, 0.5, 1e-15);
  const double t_c = kPi / std::sqrt(2e6 - 2500);
  EXPECT_NEAR(d.t_c / t_c, 1.0, 1e-6);
  EXPECT_NEAR(d.t_c, 2.22e-3, 0.01e-3);
  EXPECT_NEAR(d.t_c_wall, kPi / std::sqrt(1e6 - 2500), 1e-12);
  EXPECT_NEAR(d.e_n, std::exp(-100 * t_c / 2), 1e-12);
  EXPECT_NEAR(d.dt, t_c / 50, 1e-15);
  EXPECT_NEAR(d.dt_limit, 2 / std::sqrt(2e6), 1e-15);
  const double steps = 2 * kPi / (t_c / 50);  // = 100 sqrt(2e6 - 2500) = 141,332.2...
  EXPECT_NEAR(d.steps_per_period, steps, 1e-6 * steps);
  EXPECT_NEAR(d.steps_per_period, 141'000, 1'000);
  EXPECT_NEAR(d.period, 2 * kPi, 1e-12);
  EXPECT_NEAR(d.duration, 2 * kPi, 1e-12);  // periods = 1
  EXPECT_EQ(d.total_steps, std::llround(steps));
  EXPECT_DOUBLE_EQ(d.n_layers, 10.0);
}

TEST(SceneDerive, GammaAndAmplitude) {
  const Scene a = parse_scene("[drive]\ngamma = 2\nomega = 2\n", "a.toml");
  EXPECT_DOUBLE_EQ(a.drive.amplitude, 0.5);
  const Derived da = derive(a);
  EXPECT_DOUBLE_EQ(da.amplitude, 0.5);
  EXPECT_DOUBLE_EQ(da.gamma, 2.0);
  EXPECT_DOUBLE_EQ(da.k_m, 0.25 * 4);
  EXPECT_DOUBLE_EQ(da.period, kPi);

  const Scene b = parse_scene("[drive]\namplitude = 3\n", "b.toml");
  EXPECT_DOUBLE_EQ(b.drive.gamma, 3.0);
  EXPECT_DOUBLE_EQ(derive(b).k_m, 9.0);

  const Scene c = parse_scene("gravity = 0\n[drive]\namplitude = 3\n[time]\nduration = 1\n", "c.toml");
  EXPECT_DOUBLE_EQ(derive(c).gamma, 0.0);  // Gamma has no meaning without gravity
}

TEST(SceneDerive, DurationAndExplicitDt) {
  const Scene s = parse_scene("[time]\nduration = 1\ndt = 1e-5\n", "t.toml");
  const Derived d = derive(s);
  EXPECT_DOUBLE_EQ(d.dt, 1e-5);
  EXPECT_DOUBLE_EQ(d.duration, 1.0);
  EXPECT_EQ(d.total_steps, 100'000);
  const Derived p = derive(parse_scene("[time]\nperiods = 3\nsteps_per_contact = 20\n", "p.toml"));
  EXPECT_NEAR(p.duration, 6 * kPi, 1e-12);
  EXPECT_NEAR(p.dt, kPi / std::sqrt(2e6 - 2500) / 20, 1e-15);
}

TEST(SceneParse, IntegersForDoublesAndEnums) {
  const Scene s = parse_scene(
      "[contact]\nk_n = 2000000\nclamp_normal = true\n[particles]\ninit = \"random\"\ncount = 50\nseed = 42\n"
      "[time]\nintegrator = \"gear4\"\n",
      "s.toml");
  EXPECT_DOUBLE_EQ(s.contact.k_n, 2e6);
  EXPECT_DOUBLE_EQ(s.wall.k_n, 2e6);  // [wall] inherits from [contact]
  EXPECT_TRUE(s.wall.clamp_normal);
  EXPECT_EQ(s.particles.init, InitKind::kRandom);
  EXPECT_EQ(s.particles.seed, 42u);
  EXPECT_EQ(s.time.integrator, IntegratorKind::kGear4);
}

// contact.onset: "touch" by default, "step" (the classic start) on request; [wall] inherits it
// and may set its own; any other value is refused with the allowed ones.
TEST(SceneParse, ContactOnset) {
  const Scene d = parse_scene("", "d.toml");
  EXPECT_EQ(d.contact.onset, ContactOnset::kTouch);
  EXPECT_EQ(d.wall.onset, ContactOnset::kTouch);
  const Scene s = parse_scene("[contact]\nonset = \"step\"\n", "s.toml");
  EXPECT_EQ(s.contact.onset, ContactOnset::kStep);
  EXPECT_EQ(s.wall.onset, ContactOnset::kStep);
  const Scene w = parse_scene("[wall]\nonset = \"step\"\n", "w.toml", {"contact.onset=touch"});
  EXPECT_EQ(w.contact.onset, ContactOnset::kTouch);
  EXPECT_EQ(w.wall.onset, ContactOnset::kStep);
  try {
    parse_scene("[contact]\nonset = \"first\"\n", "b.toml");
    FAIL() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown value"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"touch\", \"step\""), std::string::npos) << e.what();
  }
}

TEST(SceneParse, WallOverridesContact) {
  const Scene s = parse_scene("[contact]\nmu = 0.4\n[wall]\nmu = 0.9\n", "w.toml");
  EXPECT_DOUBLE_EQ(s.contact.mu, 0.4);
  EXPECT_DOUBLE_EQ(s.wall.mu, 0.9);
  EXPECT_DOUBLE_EQ(s.wall.k_n, 1e6);
}

// ---------------------------------------------------------------------------

TEST(SceneOverrides, AreAppliedAndStored) {
  const Scene s = parse_scene("[contact]\nmu = 0.4\n", "o.toml",
                              {"drive.gamma=3", "particles.init=random", "contact.mu = 0.5",
                               "output.file=run.h5", "measure.slip=true", "particles.count=100"});
  EXPECT_DOUBLE_EQ(s.drive.gamma, 3.0);
  EXPECT_DOUBLE_EQ(s.drive.amplitude, 3.0);
  EXPECT_EQ(s.particles.init, InitKind::kRandom);
  EXPECT_DOUBLE_EQ(s.contact.mu, 0.5);
  EXPECT_DOUBLE_EQ(s.wall.mu, 0.5);  // wall defaults follow the overridden contact
  EXPECT_EQ(s.output.file, "run.h5");
  EXPECT_TRUE(s.measure.slip);
  EXPECT_EQ(s.particles.count, 100);
  ASSERT_EQ(s.overrides.size(), 6u);
  EXPECT_EQ(s.overrides[2].first, "contact.mu");
  EXPECT_EQ(s.overrides[2].second, "0.5");
  EXPECT_NO_THROW(validate_scene(s));
}

TEST(SceneOverrides, QuotedStringsAndLastWins) {
  const Scene s = parse_scene("", "o.toml", {"output.file='a b.h5'", "drive.omega=2", "drive.omega=3"});
  EXPECT_EQ(s.output.file, "a b.h5");
  EXPECT_DOUBLE_EQ(s.drive.omega, 3.0);
}

TEST(SceneOverrides, CanGiveAWholeDiskList) {
  const Scene s = parse_scene("", "o.toml", {"particles.init=list", "particles.disk=[{x = 0, z = 0, vz = -1}]"});
  ASSERT_EQ(s.particles.disks.size(), 1u);
  EXPECT_EQ(s.particles.count, 1);
  EXPECT_DOUBLE_EQ(s.particles.disks[0].vz, -1.0);
  EXPECT_TRUE(contains(error_of("", {"particles.init=list", "particles.disk=[{x = 0}]"}),
                       {"--set particles.disk=[{x = 0}]", "particles.disk[0]", "missing required key z"}));
}

TEST(SceneOverrides, AreValidated) {
  EXPECT_TRUE(contains(error_of("", {"contact.k_n=-1"}), {"--set contact.k_n=-1", "must be > 0"}));
  EXPECT_TRUE(contains(error_of("", {"particles.count=2.5"}), {"--set particles.count=2.5", "expected an integer"}));
  EXPECT_TRUE(contains(error_of("", {"particles.init=randm"}),
                       {"--set particles.init=randm", "unknown value", "\"random\"", "did you mean random"}));
  EXPECT_TRUE(contains(error_of("[contact]\ngamma_n = 100\n", {"contact.gamma_n=3000"}),
                       {"--set contact.gamma_n=3000", "overdamped", "at most 2828.43"}));
  EXPECT_TRUE(contains(error_of("", {"box={widht=3}"}), {"--set box={widht=3}", "box.widht", "unknown key",
                                                         "did you mean box.width"}));
}

TEST(SceneOverrides, UnknownKeyNamesItAndFromSet) {
  EXPECT_TRUE(contains(error_of("", {"contact.gama_n=3"}),
                       {"contact.gama_n", "unknown key", "(from --set)", "did you mean contact.gamma_n"}));
  EXPECT_TRUE(contains(error_of("", {"nonsense=1"}), {"nonsense", "(from --set)"}));
  EXPECT_TRUE(contains(error_of("", {"drive.gamma"}), {"--set drive.gamma", "expected KEY=VALUE"}));
  EXPECT_TRUE(contains(error_of("", {"particles.disk.x=1"}), {"--set particles.disk.x=1", "set the whole list"}));
}

// ---------------------------------------------------------------------------

TEST(SceneErrors, SyntaxNamesFileLineColumn) {
  EXPECT_TRUE(contains(error_of("[box]\nwidth = = 3\n"), {"scene.toml:2:", "TOML syntax error"}));
  EXPECT_TRUE(contains(load_error_of(kScenes + "bad_syntax.toml"), {"bad_syntax.toml:4:", "TOML syntax error"}));
}

TEST(SceneErrors, MissingFileIsNamed) {
  EXPECT_TRUE(contains(load_error_of(kScenes + "no_such_scene.toml"),
                       {"no_such_scene.toml", "cannot open scene file"}));
}

TEST(SceneErrors, UnknownKeysSuggestTheClosest) {
  EXPECT_TRUE(contains(load_error_of(kScenes + "bad_unknown_key.toml"),
                       {"bad_unknown_key.toml:4: contact.gama_n = 100", "unknown key",
                        "did you mean contact.gamma_n?"}));
  EXPECT_TRUE(contains(error_of("gravity = 1\n[contct]\nk_n = 1\n"),
                       {"scene.toml:2: contct", "unknown key", "did you mean contact?"}));
  EXPECT_TRUE(contains(error_of("[contact]\nwidth = 3\n"),
                       {"scene.toml:2: contact.width = 3", "unknown key", "did you mean box.width?"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\n[[particles.disk]]\nx = 0\nz = 0\nvy = 1\n"),
                       {"scene.toml:6: particles.disk[0].vy = 1", "unknown key", "particles.disk.vx"}));
  const std::string far = error_of("zzzzzzzzzz = 1\n");
  EXPECT_TRUE(contains(far, {"scene.toml:1: zzzzzzzzzz = 1: unknown key"}));
  EXPECT_EQ(far.find("did you mean"), std::string::npos);
}

TEST(SceneErrors, WrongTypes) {
  EXPECT_TRUE(contains(error_of("[box]\nwidth = \"wide\"\n"),
                       {"scene.toml:2: box.width = \"wide\"", "expected a number"}));
  EXPECT_TRUE(contains(error_of("[particles]\ncount = 200.0\n"),
                       {"scene.toml:2: particles.count = 200", "expected an integer"}));
  EXPECT_TRUE(contains(error_of("[drive]\nmove_side_walls = 1\n"),
                       {"scene.toml:2: drive.move_side_walls = 1", "expected a boolean"}));
  EXPECT_TRUE(contains(error_of("[output]\nfile = 3\n"), {"scene.toml:2: output.file = 3", "expected a string"}));
  EXPECT_TRUE(contains(error_of("\nbox = 3\n"), {"scene.toml:2: box = 3", "expected a table"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\ndisk = 3\n"),
                       {"scene.toml:3: particles.disk = 3", "expected an array of tables"}));
}

struct RangeCase {
  std::string text;    // the scene; the bad key is on line 2
  std::string prefix;  // "scene.toml:2: KEY = VALUE"
  std::string rule;
};

TEST(SceneErrors, OutOfRangeValues) {
  const std::vector<RangeCase> cases = {
      {"[contact]\nk_n = 0\n", "contact.k_n = 0", "must be > 0"},
      {"[contact]\nk_t = -1\n", "contact.k_t = -1", "must be >= 0"},
      {"[contact]\ngamma_n = -5\n", "contact.gamma_n = -5", "must be >= 0"},
      {"[contact]\ngamma_t = -5\n", "contact.gamma_t = -5", "must be >= 0"},
      {"[contact]\nmu = -0.1\n", "contact.mu = -0.1", "must be >= 0"},
      {"[wall]\nk_n = -1e6\n", "wall.k_n = -1e+06", "must be > 0"},
      {"[particles]\ncount = 0\n", "particles.count = 0", "must be between 1 and 10000000"},
      {"[particles]\ncount = 20000000\n", "particles.count = 20000000", "must be between 1 and 10000000"},
      {"[particles]\ndiameter = 0\n", "particles.diameter = 0", "must be > 0"},
      {"[particles]\ndensity = -1\n", "particles.density = -1", "must be > 0"},
      {"[particles]\nseed = -1\n", "particles.seed = -1", "must be >= 0"},
      {"[particles]\ntracers = -2\n", "particles.tracers = -2", "must be >= 0"},
      {"[particles]\njitter = -1e-3\n", "particles.jitter = -0.001", "must be >= 0"},
      {"[particles]\njitter = nan\n", "particles.jitter = nan", "must be finite"},
      {"[particles]\njitter = 2\n", "particles.jitter = 2", "must be <= 1 [sqrt(g sigma)]"},
      {"[box]\nwidth = -20\n", "box.width = -20", "must be > 0"},
      {"[box]\nheight = 0\n", "box.height = 0", "must be > 0"},
      {"[drive]\ngamma = -1\n", "drive.gamma = -1", "must be >= 0"},
      {"[drive]\namplitude = -1\n", "drive.amplitude = -1", "must be >= 0"},
      {"[drive]\nomega = -1\n", "drive.omega = -1", "must be >= 0"},
      {"[drive]\nramp_periods = -1\n", "drive.ramp_periods = -1", "must be >= 0"},
      {"[drive]\nphase = nan\n", "drive.phase = nan", "must be finite"},
      {"[time]\nsteps_per_contact = 1\n", "time.steps_per_contact = 1", "must be between 2 and"},
      {"[time]\ndt = -1e-5\n", "time.dt = -1e-05", "must be >= 0"},
      {"[time]\nduration = 0\n", "time.duration = 0", "must be > 0"},
      {"[time]\nperiods = 0\n", "time.periods = 0", "must be > 0"},
      {"[neighbor]\nskin = 0\n", "neighbor.skin = 0", "must be > 0"},
      {"[neighbor]\nresort_every = -1\n", "neighbor.resort_every = -1", "must be >= 0"},
      {"[output]\nevery = -1\n", "output.every = -1", "must be >= 0"},
      {"[output]\nframes_per_period = 0\n", "output.frames_per_period = 0", "must be between 1 and"},
      {"[measure]\nphases_per_period = 0\n", "measure.phases_per_period = 0", "must be between 1 and"},
      {"[measure]\nhex_threshold = 1.5\n", "measure.hex_threshold = 1.5", "must be in (0, 1]"},
      {"[measure]\nsquare_threshold = 0\n", "measure.square_threshold = 0", "must be in (0, 1]"},
      {"[measure]\nslip_threshold = 0\n", "measure.slip_threshold = 0", "must be > 0"},
      {"[measure]\nslip_min_neighbors = 0\n", "measure.slip_min_neighbors = 0", "must be between 1 and"},
      {"[measure]\nsurface_depth = -1\n", "measure.surface_depth = -1", "must be >= 0"},
      {"[measure]\ntransient_periods = -1\n", "measure.transient_periods = -1", "must be >= 0"},
      {"[safety]\nmax_overlap = 2\n", "safety.max_overlap = 2", "must be in (0, 1]"},
      {"gravity = 0\ngravity = -1\n", "", "TOML syntax error"},  // duplicate keys are TOML errors
      {"\ngravity = -1\n", "gravity = -1", "must be >= 0"},
  };
  for (const RangeCase& c : cases) {
    const std::string prefix = c.prefix.empty() ? "scene.toml:2" : "scene.toml:2: " + c.prefix;
    EXPECT_TRUE(contains(error_of(c.text), {prefix, c.rule})) << c.text;
  }
}

TEST(SceneErrors, UnknownEnumListsTheAllowed) {
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"crystal\"\n"),
                       {"scene.toml:2: particles.init = \"crystal\"", "unknown value",
                        "allowed: \"crystal-a\", \"crystal-b\", \"random\", \"list\""}));
  EXPECT_TRUE(contains(error_of("[time]\nintegrator = \"verlet\"\n"),
                       {"scene.toml:2: time.integrator = \"verlet\"", "\"velocity-verlet\"",
                        "\"semi-implicit-euler\"", "\"gear4\""}));
}

TEST(SceneErrors, GammaAndAmplitudeBoth) {
  EXPECT_TRUE(contains(error_of("[drive]\ngamma = 2\namplitude = 2\n"),
                       {"scene.toml:3: drive.amplitude = 2", "not both", "scene.toml:2"}));
  EXPECT_TRUE(contains(error_of("[drive]\ngamma = 2\nomega = 0\n"), {"scene.toml:2: drive.gamma = 2", "omega > 0"}));
  EXPECT_TRUE(contains(error_of("gravity = 0\n[drive]\ngamma = 2\n"),
                       {"scene.toml:3: drive.gamma = 2", "gravity > 0"}));
}

TEST(SceneErrors, DurationAndPeriodsBoth) {
  EXPECT_TRUE(contains(error_of("[time]\nduration = 5\nperiods = 2\n"),
                       {"scene.toml:3: time.periods = 2", "not both", "scene.toml:2"}));
}

// Issue 15: a --set of one key of an either/or pair replaces the file's other key, in both
// directions; both keys given by --set are refused, naming both.
TEST(SceneOverrides, GammaOrAmplitudeFromTheCommandLineWins) {
  Scene s = parse_scene("[drive]\ngamma = 2\n", "scene.toml", {"drive.amplitude=0.5"});
  EXPECT_DOUBLE_EQ(s.drive.amplitude, 0.5);
  EXPECT_DOUBLE_EQ(s.drive.gamma, 0.5);  // omega = g = 1
  s = parse_scene("[drive]\namplitude = 0.5\n", "scene.toml", {"drive.gamma=3"});
  EXPECT_DOUBLE_EQ(s.drive.gamma, 3.0);
  EXPECT_DOUBLE_EQ(s.drive.amplitude, 3.0);
  EXPECT_TRUE(contains(error_of("[drive]\ngamma = 2\n", {"drive.gamma=3", "drive.amplitude=1"}),
                       {"--set drive.gamma=3 and --set drive.amplitude=1", "not both"}));
}

TEST(SceneOverrides, DurationOrPeriodsFromTheCommandLineWins) {
  Scene s = parse_scene("[time]\nperiods = 3\n", "scene.toml", {"time.duration=5"});
  EXPECT_DOUBLE_EQ(s.time.duration, 5.0);
  EXPECT_DOUBLE_EQ(derive(s).duration, 5.0);
  s = parse_scene("[time]\nduration = 5\n", "scene.toml", {"time.periods=2"});
  EXPECT_EQ(s.time.duration, 0.0);
  EXPECT_DOUBLE_EQ(s.time.periods, 2.0);
  EXPECT_DOUBLE_EQ(derive(s).duration, 4 * kPi);
  EXPECT_TRUE(contains(error_of("[time]\nperiods = 3\n", {"time.duration=5", "time.periods=2"}),
                       {"--set time.duration=5 and --set time.periods=2", "not both"}));
}

TEST(SceneOverrides, DtOrStepsPerContactFromTheCommandLineWins) {
  Scene s = parse_scene("[time]\ndt = 1e-5\n", "scene.toml", {"time.steps_per_contact=20"});
  EXPECT_EQ(s.time.dt, 0.0);
  EXPECT_EQ(s.time.steps_per_contact, 20);
  EXPECT_DOUBLE_EQ(derive(s).dt, derive(s).t_c / 20);
  s = parse_scene("[time]\nsteps_per_contact = 20\n", "scene.toml", {"time.dt=1e-5"});
  EXPECT_DOUBLE_EQ(derive(s).dt, 1e-5);
  // dt = 0 is no choice ("derive it"): it combines with steps_per_contact.
  s = parse_scene("[time]\ndt = 1e-5\n", "scene.toml", {"time.dt=0", "time.steps_per_contact=30"});
  EXPECT_EQ(s.time.steps_per_contact, 30);
  EXPECT_DOUBLE_EQ(derive(s).dt, derive(s).t_c / 30);
  EXPECT_TRUE(contains(error_of("", {"time.dt=1e-5", "time.steps_per_contact=20"}),
                       {"--set time.dt=1e-5 and --set time.steps_per_contact=20", "not both"}));
}

TEST(SceneOverrides, FrameSpacingFromTheCommandLineWins) {
  Scene s = parse_scene("[output]\nevery = 100\n", "scene.toml", {"output.every_periods=2"});
  EXPECT_EQ(s.output.every, 0);
  EXPECT_DOUBLE_EQ(s.output.every_periods, 2.0);
  s = parse_scene("[output]\nevery_periods = 2\n", "scene.toml", {"output.every=100"});
  EXPECT_EQ(s.output.every, 100);
  EXPECT_EQ(s.output.every_periods, 0.0);
  s = parse_scene("[output]\nevery = 100\n", "scene.toml", {"output.frames_per_period=20"});
  EXPECT_EQ(s.output.every, 0);
  EXPECT_EQ(s.output.frames_per_period, 20);
  s = parse_scene("[output]\nframes_per_period = 20\n", "scene.toml", {"output.every=100"});
  EXPECT_EQ(s.output.every, 100);
  s = parse_scene("[output]\nevery = 100\n", "scene.toml", {"output.phases=[0, 4]"});
  EXPECT_EQ(s.output.every, 0);
  EXPECT_EQ(s.output.phases, (std::vector<int>{0, 4}));
  s = parse_scene("[output]\nphases = [0, 4]\nevery_periods = 1\n", "scene.toml", {"output.every=100"});
  EXPECT_TRUE(s.output.phases.empty());
  EXPECT_EQ(s.output.every_periods, 0.0);
  s = parse_scene("[output]\nevery_periods = 2\n", "scene.toml", {"output.frames_per_period=20"});
  EXPECT_EQ(s.output.every_periods, 0.0);
  EXPECT_EQ(s.output.frames_per_period, 20);
  s = parse_scene("[output]\nframes_per_period = 20\n", "scene.toml", {"output.every_periods=2"});
  EXPECT_DOUBLE_EQ(s.output.every_periods, 2.0);
  EXPECT_TRUE(contains(error_of("", {"output.every=100", "output.every_periods=2"}),
                       {"--set output.every=100 and --set output.every_periods=2", "not both"}));
  EXPECT_TRUE(contains(error_of("", {"output.every=100", "output.frames_per_period=20"}),
                       {"--set output.every=100 and --set output.frames_per_period=20", "not both"}));
  EXPECT_TRUE(contains(error_of("", {"output.phases=[1]", "output.every=100"}),
                       {"--set output.every=100 and --set output.phases=[1]", "not both"}));
  EXPECT_TRUE(contains(error_of("", {"output.every_periods=1", "output.frames_per_period=20"}),
                       {"--set output.every_periods=1 and --set output.frames_per_period=20", "not both"}));
  // Both in the file are still refused by the reader or the validation.
  EXPECT_TRUE(contains(error_of("[output]\nevery = 100\nevery_periods = 2\n"), {"not both"}));
}

// Issue 15: particles.size_distribution and particles.polydispersity.
TEST(SceneParse, SizeDistribution) {
  Scene s = parse_scene("[particles]\ninit = \"random\"\nsize_distribution = \"uniform\"\npolydispersity = 0.2\n",
                        "scene.toml");
  EXPECT_EQ(s.particles.size_distribution, SizeDistribution::kUniform);
  EXPECT_DOUBLE_EQ(s.particles.polydispersity, 0.2);
  EXPECT_DOUBLE_EQ(diameter_bounds(s).first, 0.8);
  EXPECT_DOUBLE_EQ(diameter_bounds(s).second, 1.2);
  // dt is made for the lightest disk the distribution can give.
  const Scene mono = parse_scene("[particles]\ninit = \"random\"\n", "scene.toml");
  EXPECT_LT(derive(s).dt, derive(mono).dt);
  s = parse_scene("[particles]\ninit = \"random\"\nsize_distribution = \"normal\"\npolydispersity = 0.1\n",
                  "scene.toml");
  EXPECT_DOUBLE_EQ(diameter_bounds(s).first, 0.7);
  EXPECT_DOUBLE_EQ(diameter_bounds(s).second, 1.3);
}

TEST(SceneErrors, SizeDistribution) {
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"random\"\nsize_distribution = \"gauss\"\n"),
                       {"scene.toml:3: particles.size_distribution = \"gauss\"", "unknown value",
                        "allowed: \"mono\", \"uniform\", \"normal\""}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"crystal-a\"\nsize_distribution = \"uniform\"\npolydispersity = 0.1\n"),
                       {"scene.toml:3: particles.size_distribution = \"uniform\"", "only for a random pour",
                        "a lattice needs one size"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"crystal-b\"\npolydispersity = 0.1\n"),
                       {"scene.toml:3: particles.polydispersity = 0.1", "a lattice needs one size"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"random\"\npolydispersity = 0.1\n"),
                       {"particles.polydispersity = 0.1", "needs particles.size_distribution"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"random\"\nsize_distribution = \"uniform\"\npolydispersity = 1\n"),
                       {"particles.polydispersity = 1", "must be < 1"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"random\"\nsize_distribution = \"normal\"\npolydispersity = 0.34\n"),
                       {"particles.polydispersity = 0.34", "must be < 1/3"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"random\"\nsize_distribution = \"uniform\"\npolydispersity = -0.1\n"),
                       {"particles.polydispersity = -0.1", ">= 0"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\nsize_distribution = \"normal\"\n"
                                "[[particles.disk]]\nx = 0\nz = 0\n"),
                       {"particles.size_distribution = \"normal\"", "a list gives each disk its diameter"}));
}

TEST(SceneParse, WallForcesKey) {
  EXPECT_FALSE(parse_scene("", "scene.toml").measure.wall_forces);
  EXPECT_TRUE(parse_scene("[measure]\nwall_forces = true\n", "scene.toml").measure.wall_forces);
  EXPECT_TRUE(contains(error_of("[measure]\nwall_forces = 1\n"),
                       {"scene.toml:2: measure.wall_forces = 1", "expected a boolean"}));
}

TEST(SceneErrors, ListStructure) {
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\n"),
                       {"scene.toml:2: particles.init = \"list\"", "[[particles.disk]]"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\ncount = 3\n[[particles.disk]]\nx = 0\nz = 0\n"),
                       {"scene.toml:3: particles.count = 3", "does not match the 1"}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\n[[particles.disk]]\nx = 0\n"),
                       {"scene.toml:3: particles.disk[0]", "missing required key z"}));
  EXPECT_TRUE(contains(error_of("[particles]\ncount = 1\n[[particles.disk]]\nx = 0\nz = 0\n"),
                       {"scene.toml:3: particles.disk", "particles.init = \"crystal-a\""}));
  EXPECT_TRUE(contains(error_of("[particles]\ninit = \"list\"\n[[particles.disk]]\nx = 0\nz = 0\ndiameter = -1\n"),
                       {"scene.toml:6: particles.disk[0].diameter = -1", "must be > 0"}));
}

// ---------------------------------------------------------------------------

TEST(ScenePhysics, OverdampedContact) {
  EXPECT_TRUE(contains(load_error_of(kScenes + "bad_overdamped.toml"),
                       {"bad_overdamped.toml:14: contact.gamma_n = 3000",
                        "overdamped (gamma_n^2/4 >= k_n/m_eff = 2e+06); at most 2828.43"}));
  // 2500 is fine between disks (m_eff = 1/2) but overdamped against a wall (m_eff = 1).
  EXPECT_TRUE(contains(error_of("[contact]\ngamma_n = 2500\n"),
                       {"scene.toml:2: contact.gamma_n = 2500", "wall contacts overdamped", "at most 2000"}));
  EXPECT_TRUE(contains(error_of("[contact]\ngamma_n = 2500\n[wall]\ngamma_n = 2500\n"),
                       {"scene.toml:4: wall.gamma_n = 2500", "wall contacts overdamped"}));
  EXPECT_EQ(error_of("[contact]\ngamma_n = 2500\n[wall]\ngamma_n = 100\n"), "");
}

TEST(ScenePhysics, OverdampedUsesSmallestListDisk) {
  // A disk of diameter 0.5 has m = 1/4: k_n/m_eff = 8e6 between two of them, 4e6 at a wall.
  const std::string list =
      "gravity = 0\n[time]\nduration = 1\n[particles]\ninit = \"list\"\n"
      "[[particles.disk]]\nx = 0\nz = 0\ndiameter = 0.5\n[contact]\ngamma_n = 3000\n";
  EXPECT_EQ(error_of(list), "");
  EXPECT_TRUE(contains(error_of(list + "[wall]\ngamma_n = 4100\n"), {"wall.gamma_n = 4100", "at most 4000"}));
}

TEST(ScenePhysics, ExplicitDtBeyondStability) {
  EXPECT_TRUE(contains(error_of("[time]\ndt = 2e-3\n"),
                       {"scene.toml:2: time.dt = 0.002",
                        "dt = 0.002 exceeds the stability limit 2/sqrt(k_n/m_eff) = 0.00141421 of the normal spring"}));
  // Below the stability limit but above t_c / 2 = 1.11e-3.
  EXPECT_TRUE(contains(error_of("[time]\ndt = 1.2e-3\n"),
                       {"scene.toml:2: time.dt = 0.0012", "fewer than 2 steps per contact"}));
  EXPECT_EQ(error_of("[time]\ndt = 1e-4\n"), "");
}

TEST(ScenePhysics, ListDisksOverlapOrLeaveTheBox) {
  EXPECT_TRUE(contains(load_error_of(kScenes + "bad_overlap.toml"),
                       {"bad_overlap.toml:11: particles.disk[1]", "overlaps particles.disk[0] by 0.5"}));
  const std::string head = "gravity = 0\n[box]\nwidth = 4\nheight = 4\n[particles]\ninit = \"list\"\n";
  EXPECT_TRUE(contains(error_of(head + "[[particles.disk]]\nx = 1.6\nz = 0\n"),
                       {"scene.toml:7: particles.disk[0]", "outside the box", "x + r = 2.1 > width/2 = 2"}));
  EXPECT_TRUE(contains(error_of(head + "[[particles.disk]]\nx = 0\nz = -1.9\n"),
                       {"scene.toml:7: particles.disk[0]", "outside the box", "z - r"}));
  // The box at t = 0 sits at A sin(phase): lifted by 1 here, so z = -1.9 is outside and z = 2.9 inside.
  const std::string lifted =
      head + "[drive]\namplitude = 1\nphase = 1.5707963267948966\nramp_periods = 0\n[time]\nduration = 1\n";
  EXPECT_TRUE(contains(error_of(lifted + "[[particles.disk]]\nx = 0\nz = -0.9\n"), {"outside the box"}));
  EXPECT_EQ(error_of(lifted + "[[particles.disk]]\nx = 0\nz = 2.4\n"), "");
  // Touching disks are fine.
  EXPECT_EQ(error_of(head + "[[particles.disk]]\nx = -0.5\nz = 0\n[[particles.disk]]\nx = 0.5\nz = 0\n"), "");
}

TEST(ScenePhysics, TooManyDisksForTheBox) {
  // Gamma = 2 at omega = 1: A = 2, room 96 -> 110 rows of 20/19 = 2145 disks.
  EXPECT_EQ(error_of("[drive]\ngamma = 2\n[particles]\ncount = 2145\n"), "");
  EXPECT_TRUE(contains(error_of("[drive]\ngamma = 2\n[particles]\ncount = 2146\n"),
                       {"scene.toml:4: particles.count = 2146", "more disks than fit", "crystal-a",
                        "at most 2145"}));
  // Orientation B in a static 20 x 100 box: 22 columns of 100/99 = 2189.
  const std::string still = "[drive]\namplitude = 0\n";
  EXPECT_TRUE(contains(error_of(still + "[particles]\ninit = \"crystal-b\"\ncount = 2190\n"),
                       {"scene.toml:5: particles.count = 2190", "crystal-b", "at most 2189"}));
  EXPECT_EQ(error_of(still + "[particles]\ninit = \"crystal-b\"\ncount = 2189\n"), "");
  // Random: area fraction 0.8 of 20 x 100 is 2037.18 disks.
  EXPECT_EQ(error_of(still + "[particles]\ninit = \"random\"\ncount = 2037\n"), "");
  EXPECT_TRUE(contains(error_of(still + "[particles]\ninit = \"random\"\ncount = 2038\n"),
                       {"scene.toml:5: particles.count = 2038", "area fraction", "exceeds 0.8"}));
}

TEST(ScenePhysics, GeometryAndMeasureConsistency) {
  EXPECT_TRUE(contains(error_of("[box]\nwidth = 0.5\n"),
                       {"scene.toml:2: box.width = 0.5", "narrower than one disk diameter"}));
  EXPECT_TRUE(contains(error_of("[box]\nheight = 3\n[drive]\namplitude = 1.5\n"),
                       {"scene.toml:2: box.height = 3", "no room for a disk"}));
  EXPECT_TRUE(contains(error_of("[measure]\nneighbor_cutoff = 0.9\n"),
                       {"scene.toml:2: measure.neighbor_cutoff = 0.9", "smaller than the disk diameter"}));
  EXPECT_TRUE(contains(error_of("[particles]\ntracers = 401\n"),
                       {"scene.toml:2: particles.tracers = 401", "more tracers than disks"}));
  EXPECT_TRUE(contains(error_of("[drive]\nomega = 0\n"), {"scene.toml:2: drive.omega = 0", "drive.omega > 0"}));
  EXPECT_TRUE(contains(error_of("[drive]\nomega = 0\n[time]\nperiods = 2\n"),
                       {"scene.toml:4: time.periods = 2", "drive.omega > 0", "time.duration"}));
  EXPECT_EQ(error_of("[drive]\nomega = 0\n[time]\nduration = 3\n"), "");
}

TEST(ScenePhysics, ValidateSceneBuiltInCode) {
  Scene s;
  s.contact.gamma_n = 3000;
  EXPECT_TRUE(contains(validate_error_of(s), {"<defaults>: contact.gamma_n = 3000", "overdamped"}));
  s = Scene{};
  s.source = "";
  s.particles.count = 0;
  EXPECT_TRUE(contains(validate_error_of(s), {"<scene>: particles.count = 0", "must be between"}));
  // A parsed scene edited afterwards still names the line of the key.
  Scene parsed = parse_scene("\n[time]\ndt = 1e-5\n", "edited.toml");
  parsed.time.dt = 1.0;
  EXPECT_TRUE(contains(validate_error_of(parsed), {"edited.toml:3: time.dt = 1", "stability limit"}));
}

// ---------------------------------------------------------------------------

TEST(SceneFiles, ExamplesAndGoodScenesLoad) {
  const Scene def = load_scene(std::string(VIBRODEM_SOURCE_DIR) + "/examples/default.toml");
  EXPECT_DOUBLE_EQ(def.drive.gamma, 2.0);
  EXPECT_DOUBLE_EQ(def.drive.amplitude, 2.0);
  EXPECT_EQ(def.particles.count, 400);
  EXPECT_EQ(def.output.file, "");
  EXPECT_EQ(def.output.frames_per_period, 10);
  EXPECT_NEAR(def.particles.density, Scene{}.particles.density, 1e-15);
  EXPECT_FALSE(def.text.empty());
  const Derived d = derive(def);
  EXPECT_DOUBLE_EQ(d.n_layers, 20.0);
  EXPECT_NEAR(d.duration, 6 * kPi, 1e-12);  // periods = 3

  const Scene list = load_scene(kScenes + "good_list.toml");
  ASSERT_EQ(list.particles.disks.size(), 2u);
  EXPECT_EQ(list.particles.count, 2);
  EXPECT_DOUBLE_EQ(list.particles.disks[0].vx, 1.0);
  EXPECT_DOUBLE_EQ(list.particles.disks[0].diameter, 1.0);
  EXPECT_DOUBLE_EQ(list.particles.disks[1].diameter, 1.5);
  EXPECT_TRUE(list.particles.disks[1].tracer);
  EXPECT_DOUBLE_EQ(derive(list).duration, 2.0);

  const Scene random = load_scene(kScenes + "good_random.toml", {"particles.seed=9"});
  EXPECT_EQ(random.particles.init, InitKind::kRandom);
  EXPECT_EQ(random.particles.seed, 9u);
  EXPECT_DOUBLE_EQ(random.wall.mu, 0.3);
  EXPECT_DOUBLE_EQ(random.contact.mu, 0.6);
  EXPECT_DOUBLE_EQ(random.drive.gamma, 2.0);
  EXPECT_EQ(random.time.integrator, IntegratorKind::kSemiImplicitEuler);
}

}  // namespace
}  // namespace vibrodem
