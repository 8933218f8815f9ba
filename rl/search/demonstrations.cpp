#include "rl/search/demonstrations.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "rl/agents/episode_runner.h"
#include "schemas/demonstrations_generated.h"

namespace foos {

namespace {
constexpr uint32_t kDemoVersion = 1;
constexpr uint64_t kReplaySeed = 0;  // the planner's batches use their own seed; no draws here
}  // namespace

int64_t Demonstrations::total_steps() const {
  int64_t n = 0;
  for (const DemoEpisode& e : episodes) n += e.steps();
  return n;
}

Demonstrations record_demonstrations(const EnvConfig& cfg, const std::vector<SpawnPlan>& plans,
                                     const OpponentFactory& opponent,
                                     const std::string& opponent_name, int* not_reproduced) {
  Demonstrations d;
  std::vector<Channel> ch = cfg.effective_channels();
  for (Channel c : ch) d.channels.push_back(channel_name(c));
  d.action_space = cfg.action_space;
  d.action_bins = cfg.action_bins;
  d.table_config_json = config_to_json(cfg);
  d.opponent = opponent_name;
  int lost = 0;
  std::vector<float> row;
  for (const SpawnPlan& p : plans) {
    if (!p.solved || p.goals.empty()) continue;
    // the plan's scoring sequences side by side, one environment each
    const int G = int(p.goals.size());
    BatchEnv env(cfg, G, kReplaySeed, 1);
    env.set_ball_start(p.start);
    d.obs_dim = env.obs_dim(Role::striker);
    const int D = d.obs_dim;
    SequencePolicy me(cfg.action_space, cfg.action_bins);
    me.set_sequences(&p.goals);
    std::unique_ptr<Policy> them = opponent ? opponent() : nullptr;
    EpisodeRunner runner = first_episode_runner(env, &me, them.get());
    std::vector<DemoEpisode> eps(static_cast<size_t>(G));
    std::vector<uint8_t> ok(static_cast<size_t>(G), 0);
    int longest = 0;
    for (const ActionSequence& q : p.goals) longest = std::max(longest, q.steps());
    row.resize(size_t(D));
    for (int t = 0; t < longest && !runner.quota_met(); ++t) {
      // a prefix's steps (planner.h) are the policy's own play: they are replayed, not kept
      const bool keep = t >= p.prefix_steps;
      for (int e = 0; e < G && keep; ++e) {
        const ActionSequence& q = p.goals[size_t(e)];
        if (t >= q.steps()) continue;
        DemoEpisode& ep = eps[size_t(e)];
        // the plan's policy reads no observations, so the runner keeps none: write the row
        env.write_observation_row(Role::striker, e, row.data());
        ep.obs.insert(ep.obs.end(), row.begin(), row.end());
        if (cfg.action_space == ActionSpace::multi_discrete)
          ep.bins.insert(ep.bins.end(), &q.bins[size_t(t) * 2], &q.bins[size_t(t) * 2] + 2);
        else
          ep.actions.insert(ep.actions.end(), &q.values[size_t(t) * 2],
                            &q.values[size_t(t) * 2] + 2);
      }
      runner.play_step();
      for (int e = 0; e < G && keep; ++e)
        if (t < p.goals[size_t(e)].steps())
          eps[size_t(e)].rewards.push_back(runner.reward(Role::striker)[e]);
      for (const EndedEpisode& x : runner.ended()) {
        DemoEpisode& ep = eps[size_t(x.env)];
        if (ep.events) continue;  // the first episode only
        ep.events = x.events;
        ok[size_t(x.env)] =
            (x.events & kEventGoal) != 0 && x.steps == p.goals[size_t(x.env)].steps();
      }
    }
    for (int e = 0; e < G; ++e) {
      if (!ok[size_t(e)]) {
        ++lost;
        continue;
      }
      if (eps[size_t(e)].steps() == 0) continue;  // the prefix itself scored
      eps[size_t(e)].start = p.start;
      d.episodes.push_back(std::move(eps[size_t(e)]));
    }
  }
  if (d.obs_dim == 0) {  // no solved plan: the size still describes the file
    BatchEnv env(cfg, 1, kReplaySeed, 1);
    d.obs_dim = env.obs_dim(Role::striker);
  }
  if (not_reproduced) *not_reproduced = lost;
  return d;
}

std::vector<uint8_t> serialize_demonstrations(const Demonstrations& d) {
  flatbuffers::FlatBufferBuilder b(1024 + size_t(d.total_steps()) * size_t(d.obs_dim + 4) * 4);
  std::vector<flatbuffers::Offset<fb::DemoEpisode>> eps;
  eps.reserve(d.episodes.size());
  for (const DemoEpisode& e : d.episodes) {
    std::vector<float> start = {e.start.pos[0], e.start.pos[1], e.start.pos[2],
                                e.start.vel[0], e.start.vel[1], e.start.vel[2]};
    const bool md = d.action_space == ActionSpace::multi_discrete;
    eps.push_back(fb::CreateDemoEpisodeDirect(b, &start, e.steps(), &e.obs, md ? &e.bins : nullptr,
                                              md ? nullptr : &e.actions, &e.rewards, e.events));
  }
  std::vector<flatbuffers::Offset<flatbuffers::String>> ch;
  for (const std::string& c : d.channels) ch.push_back(b.CreateString(c));
  auto root = fb::CreateDemonstrations(b, kDemoVersion, b.CreateString(d.role), b.CreateVector(ch),
                                       d.obs_dim, b.CreateString(action_space_name(d.action_space)),
                                       d.action_bins, b.CreateString(d.table_config_json),
                                       b.CreateString(d.opponent), b.CreateString(d.created_by),
                                       b.CreateVector(eps));
  fb::FinishDemonstrationsBuffer(b, root);
  return {b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize()};
}

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw FileError(fmt::format("{}: {}", source, what));
}

// The identifier, the FlatBuffers verifier and the schema version; the root after them.
const fb::Demonstrations* checked_root(const uint8_t* data, size_t size,
                                       const std::string& source) {
  if (size < 8 || !flatbuffers::BufferHasIdentifier(data, fb::DemonstrationsIdentifier()))
    fail(source, fmt::format("not a foos demonstrations file (expected FlatBuffers file identifier "
                             "\"{}\"); write one with foos plan --demos FILE",
                             fb::DemonstrationsIdentifier()));
  flatbuffers::Verifier v(data, size);
  if (!fb::VerifyDemonstrationsBuffer(v))
    fail(source,
         fmt::format("damaged or truncated demonstrations file ({} bytes failed the FlatBuffers "
                     "verifier); write it again with foos plan --demos",
                     size));
  const fb::Demonstrations* r = fb::GetDemonstrations(data);
  if (r->schema_version() == 0 || r->schema_version() > kDemoVersion)
    fail(source,
         fmt::format("schema_version {} is not supported (this foos reads 1 to {}); use the foos "
                     "that wrote it",
                     r->schema_version(), kDemoVersion));
  return r;
}

// Everything but the episodes: the role, the observation and action spaces, provenance.
Demonstrations read_header(const fb::Demonstrations* r, const std::string& source) {
  Demonstrations d;
  d.role = r->role()->str();
  if (d.role != "striker")
    fail(source, fmt::format("role \"{}\": only striker demonstrations exist (foos plan)", d.role));
  for (const auto* c : *r->channels()) d.channels.push_back(c->str());
  d.obs_dim = r->obs_dim();
  if (d.obs_dim < 1) fail(source, fmt::format("obs_dim {} must be at least 1", d.obs_dim));
  try {
    d.action_space = action_space_from_name(r->action_space()->str());
  } catch (const ConfigError&) {
    fail(source, fmt::format("action_space \"{}\" is neither multi_discrete nor continuous",
                             r->action_space()->str()));
  }
  d.action_bins = r->action_bins();
  if (d.action_space == ActionSpace::multi_discrete && d.action_bins < 3)
    fail(source, fmt::format("action_bins {} must be at least 3", d.action_bins));
  if (r->table_config_json()) d.table_config_json = r->table_config_json()->str();
  if (r->opponent()) d.opponent = r->opponent()->str();
  if (r->created_by()) d.created_by = r->created_by()->str();
  return d;
}

// Episode k, every size checked against its steps, obs_dim and the action space, and every
// value finite (and in range for the actions).
DemoEpisode read_episode(const fb::DemoEpisode* e, int k, const Demonstrations& d,
                         const std::string& source) {
  const int n = e->steps();
  auto where = [&](const char* field) { return fmt::format("episode {} field {}", k, field); };
  if (n < 1) fail(source, fmt::format("{}: steps {} must be at least 1", where("steps"), n));
  if (e->ball_start()->size() != 6)
    fail(source, fmt::format("{}: {} values where 6 are expected", where("ball_start"),
                             e->ball_start()->size()));
  if (e->obs()->size() != size_t(n) * size_t(d.obs_dim))
    fail(source, fmt::format("{}: {} values where steps x obs_dim = {} are expected", where("obs"),
                             e->obs()->size(), size_t(n) * size_t(d.obs_dim)));
  if (e->rewards()->size() != size_t(n))
    fail(source, fmt::format("{}: {} values where {} are expected", where("rewards"),
                             e->rewards()->size(), n));
  DemoEpisode ep;
  for (int a = 0; a < 3; ++a)
    ep.start.pos[a] = e->ball_start()->Get(a), ep.start.vel[a] = e->ball_start()->Get(3 + a);
  ep.obs.assign(e->obs()->begin(), e->obs()->end());
  ep.rewards.assign(e->rewards()->begin(), e->rewards()->end());
  ep.events = e->events();
  if (d.action_space == ActionSpace::multi_discrete) {
    if (!e->bins() || e->bins()->size() != size_t(n) * 2)
      fail(source, fmt::format("{}: {} values where steps x 2 = {} are expected", where("bins"),
                               e->bins() ? e->bins()->size() : 0, n * 2));
    ep.bins.assign(e->bins()->begin(), e->bins()->end());
    for (int32_t b : ep.bins)
      if (b < 0 || b >= d.action_bins)
        fail(source, fmt::format("{}: bin {} outside [0, {})", where("bins"), b, d.action_bins));
  } else {
    if (!e->actions() || e->actions()->size() != size_t(n) * 2)
      fail(source, fmt::format("{}: {} values where steps x 2 = {} are expected", where("actions"),
                               e->actions() ? e->actions()->size() : 0, n * 2));
    ep.actions.assign(e->actions()->begin(), e->actions()->end());
    for (float a : ep.actions)
      if (!(std::abs(a) <= 1.0f))
        fail(source, fmt::format("{}: {} outside [-1, 1]", where("actions"), a));
  }
  for (float x : ep.obs)
    if (!std::isfinite(x)) fail(source, fmt::format("{}: a non-finite value", where("obs")));
  for (float x : ep.rewards)
    if (!std::isfinite(x)) fail(source, fmt::format("{}: a non-finite value", where("rewards")));
  return ep;
}

}  // namespace

Demonstrations parse_demonstrations(const uint8_t* data, size_t size, const std::string& source) {
  const fb::Demonstrations* r = checked_root(data, size, source);
  Demonstrations d = read_header(r, source);
  int k = 0;
  for (const fb::DemoEpisode* e : *r->episodes())
    d.episodes.push_back(read_episode(e, k++, d, source));
  return d;
}

void save_demonstrations(const std::string& path, const Demonstrations& d) {
  const std::vector<uint8_t> bytes = serialize_demonstrations(d);
  write_file_atomic(path, bytes.data(), bytes.size());
}

Demonstrations load_demonstrations(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  return parse_demonstrations(bytes.data(), bytes.size(), path);
}

}  // namespace foos
