// The start-up trap (docs/lammps.md): a crystal touching both static, frictional side walls of
// a driven box is refused unless asked for; particles.wall_gap leaves a stated gap.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "vibrodem/initial_state.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem {
namespace {

// The shaken bed of the LAMMPS comparison: 400 disks, Gamma = 2, only the plate moves.
const std::string kTrap =
    "[drive]\ngamma = 2.0\nmove_side_walls = false\n[particles]\ncount = 400\n";

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_scene(text, "scene.toml", overrides);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(LockedCrystal, IsRefusedWithTheWayOut) {
  const std::string e = error_of(kTrap);
  for (const char* part : {"particles.init = \"crystal-a\": the crystal touches both side walls",
                           "drive.move_side_walls = false", "wall.mu = 0.6", "particles.wall_gap",
                           "particles.allow_locked_crystal = true"})
    EXPECT_NE(e.find(part), std::string::npos) << part << " not in: " << e;
}

TEST(LockedCrystal, IsAcceptedWhenAskedForOrHarmless) {
  EXPECT_EQ(error_of(kTrap, {"particles.allow_locked_crystal=true"}), "");
  EXPECT_EQ(error_of(kTrap, {"particles.wall_gap=0.05"}), "");
  EXPECT_EQ(error_of(kTrap, {"drive.move_side_walls=true"}), "");  // the walls move with the bed
  EXPECT_EQ(error_of(kTrap, {"wall.mu=0"}), "");                   // nothing holds it
  EXPECT_EQ(error_of(kTrap, {"drive.gamma=0"}), "");               // nothing pushes it
  EXPECT_EQ(error_of(kTrap, {"particles.init=random", "particles.count=100"}), "");
  // Crystal B in a box 20 wide leaves 0.41 d at each wall by itself.
  EXPECT_EQ(error_of(kTrap, {"particles.init='crystal-b'"}), "");
  // Fewer disks than one row: the partial row is centred, off both walls.
  EXPECT_EQ(error_of(kTrap, {"particles.count=15"}), "");
}

TEST(LockedCrystal, WallGapIsLeftAtBothWalls) {
  Scene s = parse_scene(kTrap, "scene.toml", {"particles.wall_gap=0.05"});
  const auto [left, right] = crystal_side_gaps(s);
  // Rows of floor(19.9) = 19 and floor(19.4) = 19 disks (shifted by a radius), 19.5 d in
  // all, centred: 0.25 d at each wall.
  EXPECT_NEAR(left, 0.25, 1e-12);
  EXPECT_NEAR(right, 0.25, 1e-12);
  const auto disks = crystal_a(s);
  ASSERT_EQ(disks.size(), 400u);
  for (const auto& d : disks) {
    EXPECT_GE(d.x - 0.5 * d.diameter, -10.0 + 0.05);
    EXPECT_LE(d.x + 0.5 * d.diameter, 10.0 - 0.05);
  }
  // A box 20.1 wide: rows of 20 disks with 0.05 d at each wall.
  s = parse_scene(kTrap, "scene.toml", {"box.width=20.1", "particles.wall_gap=0.05"});
  const auto gaps = crystal_side_gaps(s);
  EXPECT_NEAR(gaps.first, 0.05, 1e-9);
  EXPECT_NEAR(gaps.second, 0.05, 1e-9);
  EXPECT_EQ(error_of(kTrap, {"box.width=20.1", "particles.wall_gap=0.05"}), "");
  // Without the gap it touches: 0 at both walls.
  const auto zero =
      crystal_side_gaps(parse_scene(kTrap, "scene.toml", {"particles.allow_locked_crystal=true"}));
  EXPECT_EQ(zero.first, 0.0);
  EXPECT_EQ(zero.second, 0.0);
  // Crystal B: as many columns as fit in width - 2 wall_gap.
  s = parse_scene(kTrap, "scene.toml", {"particles.init='crystal-b'", "particles.wall_gap=0.5"});
  const auto b = crystal_side_gaps(s);
  EXPECT_GE(b.first, 0.5);
  EXPECT_NEAR(b.first, b.second, 1e-9);
}

TEST(LockedCrystal, BadGapIsRefused) {
  EXPECT_NE(
      error_of(kTrap, {"particles.wall_gap=-1"}).find("--set particles.wall_gap=-1: must be >= 0"),
      std::string::npos);
  EXPECT_NE(error_of(kTrap, {"particles.wall_gap=9.6"}).find("leaves no room for a disk"),
            std::string::npos);
  // The gap costs room: 110 rows of 20/19 hold 2145 disks, of 19/19 only 2090.
  EXPECT_EQ(error_of(kTrap, {"particles.allow_locked_crystal=true", "particles.count=2100"}), "");
  EXPECT_NE(error_of(kTrap, {"particles.wall_gap=0.05", "particles.count=2100"})
                .find("more disks than fit"),
            std::string::npos);
}

}  // namespace
}  // namespace vibrodem
