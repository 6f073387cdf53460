// Features: the compile-time switches of the passes, and the one dispatch from the run-time choice.
#pragma once

#include "vibrodem/engine/integrator.hpp"

namespace vibrodem {

// What a scene needs of the force passes:
//   kFriction: tangential forces, spin, torque and every spring buffer;
//   kCommit:   the pass writes the springs it advances (with friction only; the probes and
//              the start-up evaluation leave them as they were);
//   kUniform:  every disk has the same size and mass, so the kernels use those numbers
//              instead of reading per-disk and per-pair columns (the same bits).
// measure.wall_forces is not a feature here: it changes only the wall loop, so disk_pass picks
// the recording or the plain loop once per band, outside it (wall_forces<F, kRecord>), and the
// feature sets (and their instantiations) stay as they are.
template <bool kFriction_, bool kCommit_, bool kUniform_>
struct Features {
  static constexpr bool kFriction = kFriction_;
  static constexpr bool kCommit = kFriction_ && kCommit_;
  static constexpr bool kUniform = kUniform_;
};

// The feature sets the dispatch below produces, for the explicit instantiations of the
// passes (src/engine/pair_pass.cpp, disk_pass.cpp, step_region.cpp).
#define VIBRODEM_FEATURE_SETS(X)                                                        \
  X(true, true, true)                                                                   \
  X(true, true, false) X(true, false, true) X(true, false, false) X(false, false, true) \
      X(false, false, false)

enum class Kicks { kForcesOnly, kSemiImplicitEuler, kVelocityVerlet };

// The one run-time -> compile-time dispatch of the engine: every caller of the passes (the
// step region, the start-up and Gear force evaluations, the probes) calls fn with the
// Features and integrator policy of its choice, fn(Features<...>{}, Integrator{}).
template <class Fn>
void with_features(bool friction, bool commit, bool uniform, Kicks kicks, Fn&& fn) {
  const auto integrator = [&](auto features) {
    switch (kicks) {
      case Kicks::kVelocityVerlet:
        return fn(features, VelocityVerlet{});
      case Kicks::kSemiImplicitEuler:
        return fn(features, SemiImplicitEuler{});
      case Kicks::kForcesOnly:
        break;
    }
    return fn(features, ForcesOnly{});
  };
  if (friction && commit && uniform)
    integrator(Features<true, true, true>{});
  else if (friction && commit)
    integrator(Features<true, true, false>{});
  else if (friction && uniform)
    integrator(Features<true, false, true>{});
  else if (friction)
    integrator(Features<true, false, false>{});
  else if (uniform)
    integrator(Features<false, false, true>{});
  else
    integrator(Features<false, false, false>{});
}

}  // namespace vibrodem
