// The names of the scene's choices: initial states and integrators, as a scene file spells
// them and (initial states) as an H5MD file records them in /parameters/vibrodem +init.
#pragma once

#include "vibrodem/scene.hpp"

namespace vibrodem {

struct InitName {
  InitKind kind;
  const char* scene;  // particles.init in a scene file, sweep tables and messages
  const char* file;   // attribute /parameters/vibrodem/init of the H5MD trajectory
};

inline constexpr InitName kInitNames[] = {
    {InitKind::kCrystalA, "crystal-a", "crystal_a"},
    {InitKind::kCrystalB, "crystal-b", "crystal_b"},
    {InitKind::kRandom, "random", "random"},
    {InitKind::kList, "list", "list"},
};

struct SizeDistributionName {
  SizeDistribution kind;
  const char* scene;  // particles.size_distribution in a scene file
};

inline constexpr SizeDistributionName kSizeDistributionNames[] = {
    {SizeDistribution::kMono, "mono"},
    {SizeDistribution::kUniform, "uniform"},
    {SizeDistribution::kNormal, "normal"},
};

constexpr const char* size_distribution_name(SizeDistribution kind) {
  for (const SizeDistributionName& n : kSizeDistributionNames)
    if (n.kind == kind) return n.scene;
  return "?";
}

struct IntegratorName {
  IntegratorKind kind;
  const char* scene;  // time.integrator in a scene file
};

inline constexpr IntegratorName kIntegratorNames[] = {
    {IntegratorKind::kVelocityVerlet, "velocity-verlet"},
    {IntegratorKind::kSemiImplicitEuler, "semi-implicit-euler"},
    {IntegratorKind::kGear4, "gear4"},
};

// The row of kInitNames for `kind`.
constexpr const InitName& init_name(InitKind kind) {
  for (const InitName& n : kInitNames)
    if (n.kind == kind) return n;
  return kInitNames[0];
}

constexpr const char* integrator_name(IntegratorKind kind) {
  for (const IntegratorName& n : kIntegratorNames)
    if (n.kind == kind) return n.scene;
  return "?";
}

}  // namespace vibrodem
