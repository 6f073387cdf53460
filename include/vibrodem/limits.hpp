// Limits on quantities derived from a scene (steps, cells, memory, energies): range and overflow
// checks run before anything is built, each refusal naming file, line, key, value and rule.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "vibrodem/scene.hpp"

namespace vibrodem {

// The limits (docs/long_runs.md "Limits" says why each exists).
struct Limits {
  static constexpr double kMinStepsPerPeriod = 20;        // a drive period resolved by >= 20 steps
  static constexpr std::int64_t kMaxTotalSteps = 100'000'000'000;  // 1e11 steps (days at 400 disks)
  static constexpr std::int64_t kMaxCells = std::int64_t{1} << 26;   // cell grid (and pour grid) cells
  static constexpr double kMaxMemoryBytes = 16.0 * (1ull << 30);     // estimated engine memory, 16 GiB
  static constexpr std::int64_t kMaxSettleSteps = 1'000'000'000;     // random pour: settling steps
  static constexpr double kMaxLatticeSide = 1e8;                     // disks along one side of the box
  static constexpr double kMaxEnergy = 1e150;                        // |initial energy| [m g sigma]
};

// How a key is named in messages; supplied by the scene checks (check_scene, src/scene/scene_validation.cpp).
struct KeyWhere {
  // "FILE:LINE: KEY = VALUE" (or "--set KEY=VALUE") for `key` holding `value`.
  std::function<std::string(const std::string& key, const std::string& value)> at;
  // Whether the file or a --set wrote `key`.
  std::function<bool(const std::string& key)> written;
};

// Geometry limits that must hold before any lattice, grid or mass is computed: disks per
// side, cells of the engine's grid and of the pour grid, memory. Throws SceneError.
void check_geometry_limits(const Scene& scene, const KeyWhere& where);

// Time limits on the derived quantities: dt, steps per period, total steps (>= 1, bounded),
// first sample step, frame/checkpoint intervals, settling, initial energy. Throws SceneError.
void check_derived_limits(const Scene& scene, const KeyWhere& where);

}  // namespace vibrodem
