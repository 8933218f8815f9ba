// What the ranks of a distributed league exchange (docs/distributed.md), behind one
// interface whose one-process version exchanges nothing: the league's code is the same for
// one process and for K ranks under mpirun. Rank 0 owns the league folder; each rank plays
// its block of the sweep's pairs and trains its block of the learners, blocks cut in
// proportion to the speed every rank reached in the last training phase.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rl/agents/agent.h"
#include "rl/league/tournament.h"

namespace foos {

// One side's ensemble in memory, with the files they came from.
struct Ensemble {
  std::vector<Agent> agents[kNumRoles];
  std::vector<std::string> paths[kNumRoles];  // relative to the league folder
};

// Where a league resumes: iterations done, the sweep of the next one when it was completed
// (its chosen opponents), and whether the final sweep and the cross-iteration tournament
// were written.
struct LeagueState {
  int done = 0;
  std::optional<OpponentChoice> swept;
  bool final_done = false, cross_done = false;
  bool warm_done = false;  // the warm start's report is written (LeagueConfig::warm_start)
};

// An agent as bytes between ranks (its checkpoint file's bytes) and back.
struct AgentCodec {
  std::function<std::vector<uint8_t>(const Agent&, Role)> encode;
  std::function<Agent(const std::vector<uint8_t>&, const std::string& name)> decode;
};

class LeagueExchange {
 public:
  virtual ~LeagueExchange() = default;
  virtual bool distributed() const { return false; }
  virtual int rank() const { return 0; }
  virtual int ranks() const { return 1; }
  bool root() const { return rank() == 0; }
  // What the ranks are doing, for the message of a rank that waits too long.
  virtual void set_phase(const std::string&) {}

  // The blocks of `count` items (learners, sweep pairs) of every rank, and this rank's.
  virtual std::vector<std::pair<int, int>> blocks(int count) const { return {{0, count}}; }
  std::pair<int, int> block(int count) const { return blocks(count)[size_t(rank())]; }
  // One line of the ranks' measured speeds and their blocks of `count` learners, or empty.
  virtual std::string describe_split(int /*count*/) const { return ""; }

  // Rank 0's league config (as JSON text) for every rank.
  virtual std::string share_config(const std::string& text) { return text; }
  // Rank 0's resume state and ensemble for every rank.
  virtual void share_state(LeagueState& /*state*/, Ensemble& /*ensemble*/, int /*n*/,
                           const AgentCodec& /*codec*/) {}
  // Rank 0's choice of opponents for every rank (`entries` per side: n k).
  virtual OpponentChoice share_choice(const OpponentChoice& c, int /*entries*/) { return c; }
  // The tallies of every rank's block of the sweep's pairs, on rank 0 (`r` holds this
  // rank's block; the other ranks keep the result's shape and no pairs).
  virtual void gather_sweep(TournamentResult& /*r*/, const std::vector<std::pair<int, int>>&,
                            const std::string& /*phase*/) {}
  // After a training phase: every rank's trained agents (its block of the 2n learners, in
  // match order) and their progress.csv text go to rank 0, and every agent back to every
  // rank; the speed of each rank (learner samples per second in this phase) sets the next
  // blocks. `agents` and `csv` hold this rank's block on entry and all 2n on return.
  virtual void share_trained(std::vector<Agent>& /*agents*/, std::vector<Role>& /*roles*/,
                             std::vector<std::string>& /*csv*/, double /*samples_per_s*/,
                             int /*learners*/, int /*iteration*/, const AgentCodec&) {}
  // Rank 0's files (their bytes, in order) for every rank; empty with one process, where
  // the caller reads them itself.
  virtual std::vector<std::vector<uint8_t>> share_files(const std::vector<std::string>& /*paths*/) {
    return {};
  }
};

// The exchange of this process: MPI's when started by mpirun as one of several ranks, else
// the one-process version.
std::unique_ptr<LeagueExchange> make_league_exchange();

}  // namespace foos
