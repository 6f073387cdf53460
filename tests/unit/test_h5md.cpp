// H5mdWriter: files read back by tools/h5md_check.py, h5py and h5dump; errors and crash safety.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "vibrodem/io/h5md_writer.hpp"

namespace vibrodem {
namespace {

namespace fs = std::filesystem;

const std::string kSourceDir = VIBRODEM_SOURCE_DIR;

// A fresh directory per test, removed afterwards.
class H5mdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("vibrodem_h5md_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

int exit_status(int rc) { return rc != -1 && WIFEXITED(rc) ? WEXITSTATUS(rc) : -1; }

// Output and exit status of a shell command.
std::pair<std::string, int> run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return {out, -1};
  char buf[4096];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, got);
  return {out, exit_status(::pclose(pipe))};
}

// The interpreter tools/vibrodem_python.sh picks ("" when there is none).
std::string python() {
  static const std::string py = [] {
    auto [out, rc] = run("bash " + quote(kSourceDir + "/tools/vibrodem_python.sh"));
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    return rc == 0 ? out : std::string();
  }();
  return py;
}

#define REQUIRE_PYTHON()                                                                    \
  if (python().empty())                                                                     \
  GTEST_SKIP() << "tools/vibrodem_python.sh found no Python with numpy, scipy, h5py, "      \
                  "matplotlib"

int h5md_check(const std::string& path, int frames, int particles) {
  return exit_status(std::system((quote(python()) + " " +
                                  quote(kSourceDir + "/tools/h5md_check.py") + " " +
                                  quote(path) + " --expect-frames " + std::to_string(frames) +
                                  " --expect-particles " + std::to_string(particles))
                                     .c_str()));
}

// Runs a Python snippet with the file as sys.argv[1]; the snippet exits nonzero on failure.
int py_check(const std::string& path, const std::string& code) {
  return exit_status(std::system(
      (quote(python()) + " -c " + quote("import sys, h5py, numpy as np\n" + code) + " " +
       quote(path))
          .c_str()));
}

Scene small_scene() {
  Scene scene;
  scene.source = "test_h5md.toml";
  scene.text = "[box]\nwidth = 4\nheight = 10\n";
  scene.overrides = {{"drive.gamma", "2.5"}, {"particles.count", "5"}};
  scene.box.width = 4.0;
  scene.box.height = 10.0;
  scene.drive.amplitude = 0.5;
  scene.drive.omega = 2.0;
  scene.particles.count = 5;
  return scene;
}

// Frame f of 5 disks with exactly representable values: x_i = 0.25 i - 1.5 + f, z_i = -1.5 + 0.5 i.
Snapshot frame(int f, std::size_t n = 5) {
  Snapshot s;
  s.step = 100 * f;
  s.time = 0.5 * f;
  s.box_width = 4.0;
  s.z_bottom = -5.0 + 0.125 * f;
  s.z_lid = s.z_bottom + 10.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double di = static_cast<double>(i);
    s.x.push_back(0.25 * di - 1.5 + f);
    s.z.push_back(-1.5 + 0.5 * di);
    s.vx.push_back(0.5 * f);
    s.vz.push_back(-0.25 * di);
    s.omega.push_back(di);
    s.radius.push_back(i == 4 ? 0.75 : 0.5);
    s.mass.push_back(i == 4 ? 2.25 : 1.0);
    s.flags.push_back(i % 2 == 0 ? 1 : 0);
  }
  return s;
}

void write_small_file(const std::string& path, const H5mdOptions& opt = {}) {
  H5mdWriter w(path, small_scene(), 5, opt);
  for (int f = 0; f < 3; ++f) {
    w.write_frame(frame(f));
    w.write_observable("temperature", 100 * f, 0.5 * f, 0.125 * f);
    w.write_observable_vector("tracers/profile", 100 * f, 0.5 * f, {1.0 * f, 2.0, 3.0});
  }
  w.write_observable("energy", 7, 3.5, -2.0);
  w.write_summary_value("s_c", 0.75);
  EXPECT_EQ(w.frames_written(), 3);
  EXPECT_EQ(w.path(), path);
}

TEST_F(H5mdTest, FilePassesH5mdCheck) {
  REQUIRE_PYTHON();
  const std::string path = file("small.h5");
  write_small_file(path);
  EXPECT_EQ(h5md_check(path, 3, 5), 0);
  // The checker notices a wrong expectation.
  EXPECT_NE(h5md_check(path, 4, 5), 0);
}

TEST_F(H5mdTest, FileIsReadableByH5dump) {
  if (!fs::exists("/usr/bin/h5dump")) GTEST_SKIP() << "/usr/bin/h5dump not installed";
  const std::string path = file("small.h5");
  write_small_file(path);
  auto [out, rc] = run("/usr/bin/h5dump " + quote(path) + " 2>&1");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\"position\""), std::string::npos);
  EXPECT_NE(out.find("vibrodem"), std::string::npos);
}

TEST_F(H5mdTest, ValuesReadBackExactly) {
  REQUIRE_PYTHON();
  const std::string path = file("small.h5");
  write_small_file(path);
  std::ostringstream expected;
  expected.precision(17);
  const Snapshot s = frame(1);
  expected << "[";
  for (std::size_t i = 0; i < s.size(); ++i) expected << "[" << s.x[i] << "," << s.z[i] << "],";
  expected << "]";
  const std::string code =
      "f = h5py.File(sys.argv[1], 'r')\n"
      "p = f['particles/all/position']\n"
      "assert (p['value'][1] == np.array(" + expected.str() + ")).all(), p['value'][1]\n"
      "assert list(p['step'][:]) == [0, 100, 200] and p['time'][1] == 0.5\n"
      "assert p['value'].shape == (3, 5, 2) and p['value'].maxshape[0] is None\n"
      "assert (f['particles/all/velocity/value'][2, 3] == [1.0, -0.75]).all()\n"
      "assert (f['particles/all/angular_velocity/value'][1] == [0, 1, 2, 3, 4]).all()\n"
      "assert f['particles/all/id/value'].dtype == np.int32\n"
      "assert (f['particles/all/id/value'][2] == np.arange(5)).all()\n"
      "assert (f['particles/all/tracer'][:] == [1, 0, 1, 0, 1]).all()\n"
      "assert f['particles/all/tracer'].dtype == np.uint8\n"
      "assert (f['particles/all/species'][:] == [0, 0, 0, 0, 1]).all()\n"
      "assert (f['particles/all/radius'][:] == [0.5] * 4 + [0.75]).all()\n"
      "assert (f['particles/all/mass'][:] == [1.0] * 4 + [2.25]).all()\n"
      "b = f['particles/all/box']\n"
      "assert b.attrs['dimension'] == 2 and list(b.attrs['boundary']) == ['none', 'none']\n"
      "assert (b['edges/value'][1] == [4.0, 10.0]).all()\n"
      "assert (b['offset/value'][1] == [-2.0, -4.875]).all()\n"
      "assert list(f['h5md'].attrs['version']) == [1, 1]\n"
      "assert f['h5md/author'].attrs['name'] == 'vibrodem user'\n"
      "assert f['h5md/creator'].attrs['name'] == 'vibrodem'\n"
      "o = f['observables']\n"
      "assert list(o['temperature/value'][:]) == [0.0, 0.125, 0.25]\n"
      "assert o['tracers/profile/value'].shape == (3, 3)\n"
      "assert (o['tracers/profile/value'][2] == [2.0, 2.0, 3.0]).all()\n"
      "assert list(o['energy/step'][:]) == [7] and o['energy/time'][0] == 3.5\n"
      "assert o['summary/s_c'].shape == () and o['summary/s_c'][()] == 0.75\n"
      "q = f['parameters']\n"
      "assert q['scene'][()].decode() == '[box]\\nwidth = 4\\nheight = 10\\n'\n"
      "assert q['overrides'][()].decode() == 'drive.gamma=2.5\\nparticles.count=5'\n"
      "assert q['source'][()].decode() == 'test_h5md.toml'\n"
      "v = q['vibrodem'].attrs\n"
      "assert v['box_width'] == 4.0 and v['box_height'] == 10.0 and v['count'] == 5\n"
      "assert v['drive_amplitude'] == 0.5 and v['drive_omega'] == 2.0\n"
      "assert v['k_n'] == 1e6 and v['k_t'] == 1e4 and v['mu'] == 0.6\n"
      "assert v['gamma_n'] == 100 and v['gamma_t'] == 100\n";
  EXPECT_EQ(py_check(path, code), 0);
}

TEST_F(H5mdTest, CompressedFileIsChunkedAndDeflated) {
  REQUIRE_PYTHON();
  const std::string path = file("deflate.h5");
  H5mdOptions opt;
  opt.compression_level = 6;
  opt.author = "Ada";
  write_small_file(path, opt);
  EXPECT_EQ(h5md_check(path, 3, 5), 0);
  EXPECT_EQ(py_check(path,
                     "f = h5py.File(sys.argv[1], 'r')\n"
                     "v = f['particles/all/position/value']\n"
                     "assert v.compression == 'gzip' and v.compression_opts == 6, v.compression\n"
                     "assert v.chunks[1:] == (5, 2) and v.chunks[0] >= 1\n"
                     "assert f['h5md/author'].attrs['name'] == 'Ada'\n"),
            0);
}

TEST_F(H5mdTest, UnwritablePathThrowsNamingThePath) {
  const std::string path = "/nonexistent/dir/x.h5";
  try {
    H5mdWriter w(path, small_scene(), 5);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST_F(H5mdTest, BadInputThrows) {
  const std::string path = file("bad.h5");
  H5mdWriter w(path, small_scene(), 5);
  EXPECT_THROW(w.write_frame(frame(0, 4)), std::runtime_error);
  EXPECT_EQ(w.frames_written(), 0);
  w.write_observable_vector("profile", 0, 0.0, {1.0, 2.0});
  EXPECT_THROW(w.write_observable_vector("profile", 1, 0.1, {1.0}), std::runtime_error);
  EXPECT_THROW(w.write_observable("profile", 1, 0.1, 1.0), std::runtime_error);
  EXPECT_THROW(w.write_observable("summary", 1, 0.1, 1.0), std::runtime_error);
  EXPECT_THROW(w.write_observable("", 1, 0.1, 1.0), std::runtime_error);
  EXPECT_THROW(w.write_summary_value("a/b", 1.0), std::runtime_error);
  EXPECT_THROW(H5mdWriter(file("zero.h5"), small_scene(), 0), std::runtime_error);
  H5mdOptions opt;
  opt.compression_level = 12;
  EXPECT_THROW(H5mdWriter(file("level.h5"), small_scene(), 5, opt), std::runtime_error);
}

TEST_F(H5mdTest, NotH5mdFilesAreRejectedByTheChecker) {
  REQUIRE_PYTHON();
  const std::string text = file("plain.h5");
  std::ofstream(text) << "not hdf5\n";
  EXPECT_NE(h5md_check(text, 0, 0), 0);
  const std::string bare = file("bare.h5");
  EXPECT_EQ(py_check(bare, "h5py.File(sys.argv[1], 'w').create_group('particles')\n"), 0);
  EXPECT_NE(h5md_check(bare, 0, 0), 0);
}

TEST_F(H5mdTest, CrashedRunLeavesReadableFile) {
  REQUIRE_PYTHON();
  const std::string path = file("crash.h5");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Write two frames, then die without closing the file or running destructors.
    try {
      auto* w = new H5mdWriter(path, small_scene(), 5);
      w->write_frame(frame(0));
      w->write_frame(frame(1));
      w->write_observable("temperature", 100, 0.5, 1.0);  // buffered: lost with the crash
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 1) << "the child failed before its simulated crash";
  EXPECT_EQ(h5md_check(path, 2, 5), 0);
}

}  // namespace
}  // namespace vibrodem
