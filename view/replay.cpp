#include "view/replay.h"

#include <fmt/core.h>
#include <fmt/format.h>

#include <cstring>
#include <memory>
#include <stdexcept>

#include "rl/files/file_io.h"
#include "schemas/replay_generated.h"

namespace foos {

namespace fb = foos::schema;

EnvConfig Replay::config() const {
  return parse_config(config_json, "replay config");
}

size_t Replay::total_steps() const {
  size_t n = 0;
  for (const auto& t : tracks) n += t.steps.size();
  return n;
}

namespace {

fb::ReplayStep to_fb(const EnvSnapshot& s, bool final) {
  using flatbuffers::span;
  const float cmd[4] = {s.command[0][0], s.command[0][1], s.command[1][0], s.command[1][1]};
  return fb::ReplayStep(s.time, span<const float, 3>(s.ball_pos), span<const float, 3>(s.ball_vel),
                        span<const float, 3>(s.ball_spin), span<const float, 2>(s.rod_lateral),
                        span<const float, 2>(s.rod_lateral_vel), span<const float, 2>(s.rod_angle),
                        span<const float, 2>(s.rod_angular_vel), span<const float, 4>(cmd),
                        s.episode_step, s.episode, s.events, final ? 1 : 0);
}

EnvSnapshot from_fb(const fb::ReplayStep& o) {
  EnvSnapshot s;
  s.time = o.time();
  for (int k = 0; k < 3; ++k) {
    s.ball_pos[k] = o.ball_pos()->Get(k);
    s.ball_vel[k] = o.ball_vel()->Get(k);
    s.ball_spin[k] = o.ball_spin()->Get(k);
  }
  for (int r = 0; r < kNumRoles; ++r) {
    s.rod_lateral[r] = o.rod_lateral()->Get(r);
    s.rod_lateral_vel[r] = o.rod_lateral_vel()->Get(r);
    s.rod_angle[r] = o.rod_angle()->Get(r);
    s.rod_angular_vel[r] = o.rod_angular_vel()->Get(r);
    s.command[r][0] = o.command()->Get(2 * r);
    s.command[r][1] = o.command()->Get(2 * r + 1);
  }
  s.episode_step = o.episode_step();
  s.episode = o.episode();
  s.events = o.events();
  return s;
}

template <class T>
bool bits_equal(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

}  // namespace

std::vector<uint8_t> serialize_replay(const Replay& r) {
  flatbuffers::FlatBufferBuilder b(1024 + r.total_steps() * sizeof(fb::ReplayStep));
  std::vector<flatbuffers::Offset<fb::ReplayTrack>> tracks;
  for (const auto& t : r.tracks) {
    std::vector<fb::ReplayStep> steps;
    steps.reserve(t.steps.size());
    for (size_t k = 0; k < t.steps.size(); ++k)
      steps.push_back(to_fb(t.steps[k], k < t.final.size() && t.final[k]));
    tracks.push_back(fb::CreateReplayTrack(b, t.env, b.CreateVectorOfStructs(steps)));
  }
  auto root = fb::CreateReplay(
      b, static_cast<uint32_t>(fb::ReplayVersion::current), b.CreateString(r.config_json), r.seed,
      r.num_envs, b.CreateString(r.striker_policy), b.CreateString(r.goalkeeper_policy),
      b.CreateVector(tracks), b.CreateString(r.created_by), r.policy_seed);
  fb::FinishReplayBuffer(b, root);
  return {b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize()};
}

Replay parse_replay(const uint8_t* data, size_t size, const std::string& source) {
  if (size < 8 || !flatbuffers::BufferHasIdentifier(data, fb::ReplayIdentifier())) {
    throw ReplayError(fmt::format(
        "{}: not a foos replay (expected FlatBuffers file identifier \"{}\"); record one with "
        "foos play --record FILE",
        source, fb::ReplayIdentifier()));
  }
  flatbuffers::Verifier v(data, size);
  if (!fb::VerifyReplayBuffer(v)) {
    throw ReplayError(fmt::format(
        "{}: damaged or truncated replay ({} bytes failed the FlatBuffers verifier); record it "
        "again",
        source, size));
  }
  const fb::Replay* root = fb::GetReplay(data);
  const uint32_t cur = static_cast<uint32_t>(fb::ReplayVersion::current);
  if (root->version() == 0 || root->version() > cur) {
    throw ReplayError(fmt::format(
        "{}: replay format version {} is not supported (this foos reads versions 1 to {}); "
        "use the foos that wrote it",
        source, root->version(), cur));
  }
  if (!root->config_json() || root->config_json()->size() == 0) {
    throw ReplayError(fmt::format("{}: replay has no config_json (table description)", source));
  }
  Replay r;
  r.config_json = root->config_json()->str();
  r.seed = root->seed();
  r.num_envs = root->num_envs();
  r.policy_seed = root->policy_seed();
  if (root->striker_policy()) r.striker_policy = root->striker_policy()->str();
  if (root->goalkeeper_policy()) r.goalkeeper_policy = root->goalkeeper_policy()->str();
  if (root->created_by()) r.created_by = root->created_by()->str();
  if (root->tracks()) {
    for (const fb::ReplayTrack* t : *root->tracks()) {
      ReplayTrack tr;
      tr.env = t->env();
      if (tr.env < 0 || (r.num_envs > 0 && tr.env >= r.num_envs)) {
        throw ReplayError(fmt::format("{}: track env index {} outside the batch of {} envs", source,
                                      tr.env, r.num_envs));
      }
      if (t->steps()) {
        tr.steps.reserve(t->steps()->size());
        tr.final.reserve(t->steps()->size());
        for (const fb::ReplayStep* s : *t->steps()) {
          tr.steps.push_back(from_fb(*s));
          tr.final.push_back(s->final() ? 1 : 0);
        }
      }
      r.tracks.push_back(std::move(tr));
    }
  }
  // The table description must itself be valid: a replay names its own physics.
  try {
    (void)parse_config(r.config_json, source + " (config_json)");
  } catch (const ConfigError& e) {
    throw ReplayError(fmt::format("{}: its table description is invalid: {}", source, e.what()));
  }
  return r;
}

void save_replay(const std::string& path, const Replay& r) {
  auto buf = serialize_replay(r);
  write_file_atomic(path, buf.data(), buf.size());
}

Replay load_replay(const std::string& path) {
  std::vector<uint8_t> bytes;
  try {
    bytes = read_file_bytes(path);
  } catch (const std::exception& e) {
    throw ReplayError(fmt::format("{} (a replay file was expected here)", e.what()));
  }
  return parse_replay(bytes.data(), bytes.size(), path);
}

ReplayRecorder::ReplayRecorder(const BatchEnv& env, std::vector<int> envs, int episodes_per_env,
                               std::string striker_policy, std::string goalkeeper_policy,
                               uint64_t policy_seed)
    : episodes_per_env_(episodes_per_env) {
  replay_.config_json = config_to_json(env.config());
  replay_.seed = env.seed();
  replay_.num_envs = env.num_envs();
  replay_.policy_seed = policy_seed;
  replay_.striker_policy = std::move(striker_policy);
  replay_.goalkeeper_policy = std::move(goalkeeper_policy);
  replay_.created_by = "foos 0.1.0";
  for (int i : envs) {
    if (i < 0 || i >= env.num_envs()) {
      throw std::invalid_argument(
          fmt::format("replay: environment {} is outside the batch of {}", i, env.num_envs()));
    }
    replay_.tracks.push_back({i, {}, {}});
  }
  finished_.assign(envs.size(), 0);
  stopped_.assign(envs.size(), false);
}

void ReplayRecorder::record(const BatchEnv& env, const EnvSnapshot* final_snapshots) {
  for (size_t t = 0; t < replay_.tracks.size(); ++t) {
    if (stopped_[t]) continue;
    ReplayTrack& tr = replay_.tracks[t];
    const EnvSnapshot s = env.snapshot(tr.env);
    // An episode ended in this step when the episode counter moved on (auto-reset); its
    // terminal state, when the caller collected it, goes in first, marked final.
    if (!tr.steps.empty() && s.episode != tr.steps.back().episode) {
      if (final_snapshots) {
        tr.steps.push_back(final_snapshots[tr.env]);
        tr.final.push_back(1);
      }
      ++finished_[t];
      if (episodes_per_env_ > 0 && finished_[t] >= episodes_per_env_) {
        stopped_[t] = true;
        continue;
      }
    }
    tr.steps.push_back(s);
    tr.final.push_back(0);
  }
}

bool ReplayRecorder::done() const {
  if (episodes_per_env_ <= 0) return false;
  for (bool s : stopped_)
    if (!s) return false;
  return true;
}

std::vector<EnvSnapshot> resimulate_track(const Replay& r, size_t track, int threads) {
  if (track >= r.tracks.size()) {
    throw ReplayError(
        fmt::format("replay has {} tracks, asked for track {}", r.tracks.size(), track));
  }
  const ReplayTrack& t = r.tracks[track];
  BatchEnv env(r.config(), r.num_envs, r.seed, threads);
  env.reset(nullptr, nullptr);
  std::vector<EnvSnapshot> out;
  out.reserve(t.steps.size());
  if (t.steps.empty()) return out;
  out.push_back(env.snapshot(t.env));
  std::vector<EnvSnapshot> finals(size_t(r.num_envs));
  StepOutputs so;
  so.final_snapshots = finals.data();
  for (size_t k = 1; k < t.steps.size(); ++k) {
    if (t.is_final(k)) continue;  // produced by the step of the entry after it
    // The auto-reset clears the commands, so the step that ended an episode is described
    // by its terminal entry (k - 1), not by the reset state it left behind.
    const EnvSnapshot& cmd = t.is_final(k - 1) ? t.steps[k - 1] : t.steps[k];
    for (int role = 0; role < kNumRoles; ++role)
      env.set_commands(Role(role), t.env, 1, cmd.command[role]);
    env.step(so);
    const EnvSnapshot s = env.snapshot(t.env);
    if (s.episode != out.back().episode && t.is_final(k - 1)) out.push_back(finals[size_t(t.env)]);
    out.push_back(s);
  }
  // A track that stops on a terminal entry (recording ended with the episode): that entry
  // is produced by one more step with its own command, and kept as the final snapshot.
  const size_t last = t.steps.size() - 1;
  if (last > 0 && t.is_final(last)) {
    for (int role = 0; role < kNumRoles; ++role)
      env.set_commands(Role(role), t.env, 1, t.steps[last].command[role]);
    env.step(so);
    out.push_back(finals[size_t(t.env)]);
  }
  return out;
}

bool snapshots_bit_equal(const EnvSnapshot& a, const EnvSnapshot& b) {
  return bits_equal(a.time, b.time) && bits_equal(a.ball_pos, b.ball_pos) &&
         bits_equal(a.ball_vel, b.ball_vel) && bits_equal(a.ball_spin, b.ball_spin) &&
         bits_equal(a.rod_lateral, b.rod_lateral) &&
         bits_equal(a.rod_lateral_vel, b.rod_lateral_vel) && bits_equal(a.rod_angle, b.rod_angle) &&
         bits_equal(a.rod_angular_vel, b.rod_angular_vel) && bits_equal(a.command, b.command) &&
         a.events == b.events && a.episode == b.episode && a.episode_step == b.episode_step;
}

RecordedPlay run_recorded_play(const PlayOptions& o, const std::string& path, int record_envs) {
  if (record_envs < 1 || record_envs > o.envs)
    throw std::invalid_argument(
        fmt::format("--record-envs {} must be in 1..--envs ({})", record_envs, o.envs));
  std::vector<int> ids;
  for (int i = 0; i < record_envs; ++i) ids.push_back(i);
  std::unique_ptr<ReplayRecorder> rec;
  RecordedPlay out;
  out.result = run_play(o, [&](const BatchEnv& env, const EnvSnapshot* finals) {
    if (!rec) rec = std::make_unique<ReplayRecorder>(env, ids, 0, o.striker, o.goalkeeper, o.seed);
    rec->record(env, finals);
  });
  out.replay = rec->take();
  save_replay(path, out.replay);
  return out;
}

}  // namespace foos
