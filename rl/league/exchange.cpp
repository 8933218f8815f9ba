#include "rl/league/exchange.h"

#include <fmt/format.h>

#include "rl/distributed/mpi_world.h"
#include "rl/files/file_io.h"

namespace foos {

namespace {

// The fields of a tally in a message.
void put(ByteWriter& w, const EpisodeTally& t) {
  for (int64_t v : {t.episodes, t.goals, t.behind_striker, t.stopped, t.timeouts, t.steps_sum,
                    t.fouls[0], t.fouls[1]})
    w.u64(uint64_t(v));
  for (double v : t.return_sum) w.f64(v);
}
EpisodeTally get_tally(ByteReader& r) {
  EpisodeTally t;
  for (int64_t* v : {&t.episodes, &t.goals, &t.behind_striker, &t.stopped, &t.timeouts,
                     &t.steps_sum, &t.fouls[0], &t.fouls[1]})
    *v = int64_t(r.u64());
  for (double& v : t.return_sum) v = r.f64();
  return t;
}

void put(ByteWriter& w, const OpponentChoice& c, int entries) {
  for (int i = 0; i < entries; ++i)
    w.u64(uint64_t(c.striker_opponents[size_t(i)])),
        w.u64(uint64_t(c.goalkeeper_opponents[size_t(i)]));
}
OpponentChoice get_choice(ByteReader& in, int entries) {
  OpponentChoice c;
  for (int i = 0; i < entries; ++i)
    c.striker_opponents.push_back(int(in.u64())), c.goalkeeper_opponents.push_back(int(in.u64()));
  return c;
}

// The ranks of an MPI world (rl/distributed/mpi_world.h).
class RanksExchange : public LeagueExchange {
 public:
  explicit RanksExchange(MpiWorld& world) : world_(world), speeds_(size_t(world.size()), 1.0) {}
  bool distributed() const override { return true; }
  int rank() const override { return world_.rank(); }
  int ranks() const override { return world_.size(); }
  void set_phase(const std::string& p) override { world_.set_phase(p); }

  // In proportion to the learner samples per second each rank reached in the last training
  // phase (equal before the first); rank 0 measures and broadcasts, so every rank cuts the
  // same blocks.
  std::vector<std::pair<int, int>> blocks(int count) const override {
    return speed_blocks(
        count, world_.split_by_speed() ? speeds_ : std::vector<double>(speeds_.size(), 1.0));
  }

  std::string describe_split(int count) const override {
    if (!world_.split_by_speed()) return "";
    const auto split = blocks(count);
    std::string s;
    for (size_t q = 0; q < split.size(); ++q)
      s += fmt::format("{}rank {}: {} ({})", q ? ", " : "", q, split[q].second - split[q].first,
                       !measured_ ? std::string("not measured yet")
                                  : fmt::format("{:.0f} samples/s", speeds_[q]));
    return s;
  }

  std::string share_config(const std::string& text) override {
    set_phase("start (the config from rank 0)");
    std::vector<uint8_t> b(text.begin(), text.end());
    world_.broadcast(b);
    return std::string(b.begin(), b.end());
  }

  void share_state(LeagueState& s, Ensemble& ens, int n, const AgentCodec& codec) override {
    ByteWriter w;
    if (root()) {
      w.u64(uint64_t(s.done));
      w.u64(s.swept ? 1 : 0);
      if (s.swept) put(w, *s.swept, n);
      w.u64(s.final_done), w.u64(s.cross_done), w.u64(s.warm_done);
      for (Role role : {Role::striker, Role::goalkeeper})
        for (int i = 0; i < n; ++i) {
          w.str(ens.paths[int(role)][size_t(i)]);
          w.bytes(codec.encode(ens.agents[int(role)][size_t(i)], role));
        }
    }
    world_.broadcast(w.out());
    if (root()) return;
    ByteReader in(w.out(), "the league state from rank 0");
    s.done = int(in.u64());
    s.swept.reset();
    if (in.u64()) s.swept = get_choice(in, n);
    s.final_done = in.u64() != 0;
    s.cross_done = in.u64() != 0;
    s.warm_done = in.u64() != 0;
    for (Role role : {Role::striker, Role::goalkeeper}) {
      ens.agents[int(role)].clear();
      ens.paths[int(role)].clear();
      for (int i = 0; i < n; ++i) {
        ens.paths[int(role)].push_back(in.str());
        ens.agents[int(role)].push_back(codec.decode(in.bytes(), ens.paths[int(role)].back()));
      }
    }
  }

  OpponentChoice share_choice(const OpponentChoice& c, int entries) override {
    ByteWriter w;
    if (root()) put(w, c, entries);
    world_.broadcast(w.out());
    ByteReader in(w.out(), "the chosen opponents from rank 0");
    return get_choice(in, entries);
  }

  void gather_sweep(TournamentResult& r, const std::vector<std::pair<int, int>>& split,
                    const std::string& phase) override {
    ByteWriter w;
    w.u64(uint64_t(r.env_steps));
    for (const EpisodeTally& t : r.pairs) put(w, t);
    const auto all = world_.gather(w.out());
    r.pairs.clear();
    r.env_steps = 0;
    for (size_t k = 0; k < all.size(); ++k) {  // rank 0 only
      ByteReader in(all[k], fmt::format("{} tallies from rank {}", phase, k));
      r.env_steps += int64_t(in.u64());
      const auto [kb, ke] = split[k];
      for (int p = kb; p < ke; ++p) r.pairs.push_back(get_tally(in));
    }
  }

  void share_trained(std::vector<Agent>& agents, std::vector<Role>& roles,
                     std::vector<std::string>& csv, double samples_per_s, int learners,
                     int iteration, const AgentCodec& codec) override {
    const auto split = blocks(learners);
    ByteWriter w;
    w.f64(samples_per_s);
    for (size_t j = 0; j < agents.size(); ++j) {
      w.bytes(codec.encode(agents[j], roles[j]));
      w.str(csv[j]);
    }
    const auto all = world_.gather(w.out());
    std::vector<std::string> csv_all(static_cast<size_t>(learners));
    ByteWriter out;
    std::vector<double> speeds = speeds_;
    for (size_t q = 0; q < all.size(); ++q) {  // rank 0 only
      ByteReader in(all[q], fmt::format("the agents trained by rank {}", q));
      if (const double v = in.f64(); v > 0) speeds[q] = v;  // a rank without learners keeps its
      const auto [qb, qe] = split[q];
      for (int k = qb; k < qe; ++k) {
        out.bytes(in.bytes());
        csv_all[size_t(k)] = in.str();
      }
    }
    for (double v : speeds) out.f64(v);
    world_.broadcast(out.out());
    ByteReader in(out.out(), "the trained agents from rank 0");
    agents.clear();
    for (int k = 0; k < learners; ++k)
      agents.push_back(
          codec.decode(in.bytes(), fmt::format("trained agent {} of iteration {}", k, iteration)));
    for (double& v : speeds_) v = in.f64();
    measured_ = true;
    csv = std::move(csv_all);
  }

  std::vector<std::vector<uint8_t>> share_files(const std::vector<std::string>& paths) override {
    ByteWriter files;
    if (root())
      for (const std::string& p : paths) files.bytes(read_file_bytes(p));
    world_.broadcast(files.out());
    ByteReader in(files.out(), "the agents of every iteration from rank 0");
    std::vector<std::vector<uint8_t>> out;
    for (size_t i = 0; i < paths.size(); ++i) out.push_back(in.bytes());
    return out;
  }

 private:
  MpiWorld& world_;
  std::vector<double> speeds_;  // per rank, learner samples per second (all 1: not measured)
  bool measured_ = false;
};

}  // namespace

std::unique_ptr<LeagueExchange> make_league_exchange() {
  MpiWorld& world = MpiWorld::world();
  if (!world.distributed()) return std::make_unique<LeagueExchange>();
  return std::make_unique<RanksExchange>(world);
}

}  // namespace foos
