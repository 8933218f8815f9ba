// Every seed the learning side derives from a run's seed, in one list (as kernels/rng.h lists
// the engine's streams). Each use keeps the derivation it was given when it was introduced,
// so that every earlier run reproduces bit for bit; a new use should take the SplitMix form
// (SeedUse::league_*), which spreads any index over the whole 64 bits.
#pragma once

#include <cstdint>

namespace foos {

enum class SeedUse {
  trainer_opponent,      // foos train's opponent rod: seed ^ "opponent"
  frozen_goalkeeper,     // a frozen agent on the goalkeeper rod: seed ^ "goalkeep"
  frozen_striker,        // ... on the striker rod: seed ^ "striker!"
  evaluation_player,     // evaluate(): the evaluated rod, seed ^ 0x1234
  evaluation_opponent,   // evaluate(): the other rod, seed ^ 0x5678
  evaluation_batch,      // eval.json's batches: seed + 1000 (not the training's)
  importance_batch,      // an experiment's permutation test: seed + 2000 (nor eval.json's)
  importance_channel,    // the test's draws for channel `index`: splitmix(seed 1000 + index + 1)
  importance_dimension,  // ... for dimension `index`: splitmix(seed 1000 + 500 + index + 1)
  recording,             // foos train --record-every: seed ^ "record"
  league_agent,          // a league agent's initialisation, index role 1000 + i
  league_sweep,          // the sweep that opens iteration `index`
  league_train,          // the training batch of iteration `index`
  league_cross,          // the cross-iteration tournament
  league_frozen,         // the frozen opponent of match `index` (iteration 1000 + match)
  league_plan,           // the warm start's spawns and search
  league_clone,          // the warm start's cloning of striker `index`
  league_extra_train,    // the batch of the strikers' extra rollouts of iteration `index`
                         // (0: the warm start's)
  league_extra_frozen,   // their frozen opponent of match `index` (as league_frozen)
  league_history,        // the history opponents drawn for learner `index` (iteration 1000 + k)
  league_dagger,         // the warm start's closed-loop round `index`: its search (index)
                         // and its cloning of striker i (1000 * index + i)
};

// SplitMix64's finaliser (Steele, Lea, Flood 2014).
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

inline uint64_t derive_seed(uint64_t seed, SeedUse use, uint64_t index = 0) {
  // the league's uses: independent seeds for (use, index) by SplitMix
  auto league = [&](uint64_t a) {
    uint64_t z = seed + 0x9e3779b97f4a7c15ull * (1 + a) + 0xbf58476d1ce4e5b9ull * (1 + index);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  switch (use) {
    case SeedUse::trainer_opponent:
      return seed ^ 0x6f70706f6e656e74ull;  // "opponent"
    case SeedUse::frozen_goalkeeper:
      return seed ^ 0x676f616c6b656570ull;  // "goalkeep"
    case SeedUse::frozen_striker:
      return seed ^ 0x737472696b657221ull;  // "striker!"
    case SeedUse::evaluation_player:
      return seed ^ 0x1234;
    case SeedUse::evaluation_opponent:
      return seed ^ 0x5678;
    case SeedUse::evaluation_batch:
      return seed + 1000;
    case SeedUse::importance_batch:
      return seed + 2000;
    case SeedUse::importance_channel:
      return splitmix64(seed * 1000 + index + 1);
    case SeedUse::importance_dimension:
      return splitmix64(seed * 1000 + 500 + index + 1);
    case SeedUse::recording:
      return seed ^ 0x7265636f7264ull;  // "record"
    case SeedUse::league_agent:
      return league(1);
    case SeedUse::league_sweep:
      return league(2);
    case SeedUse::league_train:
      return league(3);
    case SeedUse::league_cross:
      return league(4);
    case SeedUse::league_frozen:
      return league(5);
    case SeedUse::league_plan:
      return league(6);
    case SeedUse::league_clone:
      return league(7);
    case SeedUse::league_extra_train:
      return league(8);
    case SeedUse::league_extra_frozen:
      return league(9);
    case SeedUse::league_history:
      return league(10);
    case SeedUse::league_dagger:
      return league(11);
  }
  return seed;
}

// Streams of the learner's Philox generator (rl/nets/rng.h) that are not a run's main one.
enum RngStreamId : uint64_t {
  kRngStreamPretrain = 0x70726574,  // "pret": behaviour cloning's minibatch order
  kRngStreamPlan = 0x706c616e,      // "plan" + spawn: the open-loop search of one spawn
};

}  // namespace foos
