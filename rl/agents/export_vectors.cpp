// foos export --test-vectors DIR: observations of episodes the agent plays, with what the foos
// policy makes of them, as NumPy files a port of the exported policy is checked against.
#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/export.h"
#include "rl/agents/play.h"
#include "rl/agents/policy_spec.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/file_io.h"

namespace foos {

namespace {

// A .npy file (NumPy format 1.0): magic, version, the header's length (uint16 LE), a Python
// dict literal padded with spaces to a multiple of 64 bytes with its newline, then the data
// in C order. descr: '<f4' or '<i4'.
std::vector<uint8_t> npy_bytes(const char* descr, int rows, int cols, const void* data) {
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}, {}), }}",
                                   descr, rows, cols);
  const size_t pre = 10;  // magic (6), version (2), header length (2)
  header.append((64 - (pre + header.size() + 1) % 64) % 64, ' ');
  header.push_back('\n');
  std::vector<uint8_t> out = {0x93,
                              'N',
                              'U',
                              'M',
                              'P',
                              'Y',
                              1,
                              0,
                              uint8_t(header.size() & 0xff),
                              uint8_t(header.size() >> 8)};
  out.insert(out.end(), header.begin(), header.end());
  const auto* p = static_cast<const uint8_t*>(data);
  out.insert(out.end(), p, p + size_t(rows) * size_t(cols) * 4);
  return out;
}

void write_npy(const std::filesystem::path& file, const char* descr, int rows, int cols,
               const void* data) {
  const std::vector<uint8_t> b = npy_bytes(descr, rows, cols, data);
  write_file_atomic(file.string(), b.data(), b.size());
}

}  // namespace

ExportVectors make_export_vectors(const std::string& path, const ExportVectorsOptions& opt) {
  if (opt.count < 1 || opt.count > (1L << 24))
    throw std::invalid_argument(
        fmt::format("--vectors {}: pass between 1 and 16777216 observations", opt.count));
  const AgentCheckpoint ck = load_agent_checkpoint(path);
  const Role role = role_from_name(ck.role);
  PlayOptions po;
  (role == Role::striker ? po.striker : po.goalkeeper) = path;
  (role == Role::striker ? po.goalkeeper : po.striker) = opt.opponent;
  po.envs = opt.envs;
  po.seed = opt.seed;
  po.threads = opt.threads;
  const EnvConfig cfg = play_env_config(po);
  const PolicySpec opponent = parse_policy_spec(opt.opponent);
  if (opponent.kind == PolicySpec::Kind::none &&
      (role == Role::goalkeeper || cfg.task == Task::game))
    throw std::invalid_argument(fmt::format(
        "--opponent none: {} plays the {} in the game task, which needs a {} (idle, random, "
        "tracker or a checkpoint)",
        path, ck.role, role == Role::striker ? "goalkeeper" : "striker"));
  std::unique_ptr<Policy> striker =
      make_policy(parse_policy_spec(po.striker), Role::striker, cfg, po.seed);
  std::unique_ptr<Policy> keeper =
      make_policy(parse_policy_spec(po.goalkeeper), Role::goalkeeper, cfg, po.seed);

  BatchEnv env(cfg, po.envs, po.seed, po.threads);
  EpisodeRunner runner(
      env,
      {Match(0, po.envs).set(Role::striker, striker.get()).set(Role::goalkeeper, keeper.get())});
  runner.write_observations();
  ExportVectors v;
  v.count = int(opt.count);
  v.obs_dim = ck.obs_dim;
  v.obs.resize(size_t(v.count) * size_t(v.obs_dim));
  for (size_t have = 0; have < v.obs.size();) {
    const size_t n = std::min(v.obs.size() - have, size_t(po.envs) * size_t(v.obs_dim));
    std::copy(runner.obs(role), runner.obs(role) + n, v.obs.begin() + std::ptrdiff_t(have));
    have += n;
    if (have < v.obs.size()) runner.play_step();
  }

  // The policy's outputs, all observations as one batch: the actions through FrozenPolicy, and
  // the normaliser's and the actor's outputs on the way (the same code FrozenPolicy runs).
  Agent agent = from_checkpoint(ck, path);
  v.multi_discrete = agent.spec().net.head == HeadKind::multi_discrete;
  v.action_dims = agent.spec().net.action_components();
  v.head_outputs = agent.spec().net.head_outputs();
  FrozenPolicy frozen(agent, opt.seed, true);
  if (v.multi_discrete) {
    v.bins.resize(size_t(v.count) * size_t(v.action_dims));
    frozen.act(v.obs.data(), v.count, v.bins.data(), nullptr);
  } else {
    v.commands.resize(size_t(v.count) * size_t(v.action_dims));
    frozen.act(v.obs.data(), v.count, nullptr, v.commands.data());
  }
  v.normalized = v.obs;
  agent.obs_norm.normalize(v.normalized.data(), v.count);
  agent.net.reserve(v.count);
  using CMap = Eigen::Map<const Eigen::MatrixXf>;
  const CMap z = agent.net.actor().forward(agent.net.params.data(),
                                           CMap(v.normalized.data(), v.obs_dim, v.count));
  v.head.assign(z.data(), z.data() + size_t(v.count) * size_t(v.head_outputs));
  return v;
}

void write_export_vectors(const ExportVectors& v, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw FileError(
        fmt::format("{}: cannot create the folder: {}; pass a writable --test-vectors "
                    "folder",
                    dir, ec.message()));
  const std::filesystem::path d(dir);
  write_npy(d / "obs.npy", "<f4", v.count, v.obs_dim, v.obs.data());
  write_npy(d / "normalized.npy", "<f4", v.count, v.obs_dim, v.normalized.data());
  write_npy(d / "head.npy", "<f4", v.count, v.head_outputs, v.head.data());
  if (v.multi_discrete)
    write_npy(d / "bins.npy", "<i4", v.count, v.action_dims, v.bins.data());
  else
    write_npy(d / "commands.npy", "<f4", v.count, v.action_dims, v.commands.data());
}

}  // namespace foos
