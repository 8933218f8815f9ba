// Training config, agent checkpoint conversion, the trainer and `foos train` end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rl/agents/agent_checkpoint.h"
#include "rl/config/league_config.h"
#include "rl/config/train_config.h"
#include "rl/files/checkpoint_io.h"
#include "rl/train/trainer.h"
#include "tests/rl/foos_cli.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

TEST(TrainConfig, PaperPresetIsTable4WithSection44) {
  const TrainConfig c = train_preset("paper");
  EXPECT_EQ(c.learning_rate, 3e-4);
  EXPECT_EQ(c.actor_layers, (std::vector<int>{128, 128}));
  EXPECT_EQ(c.critic_layers, (std::vector<int>{128, 128}));
  EXPECT_EQ(c.action_space, "multi_discrete");
  EXPECT_EQ(c.num_envs, 1);
  EXPECT_EQ(c.rollout_transitions(), 2048);
  EXPECT_EQ(c.minibatch_size, 64);
  EXPECT_EQ(c.n_epochs, 10);
  EXPECT_EQ(c.gamma, 0.99);
  EXPECT_EQ(c.gae_lambda, 0.95);
  EXPECT_EQ(c.clip_range, 0.2);
  EXPECT_EQ(c.clip_range_vf, 0.2);
  EXPECT_EQ(c.ent_coef, 0.01);
  EXPECT_EQ(c.vf_coef, 0.5);
  EXPECT_EQ(c.max_grad_norm, 0.5);
  EXPECT_TRUE(c.obs_norm);
  EXPECT_TRUE(c.normalize_advantage);
  EXPECT_TRUE(c.ortho_init);
}

TEST(TrainConfig, JsonRoundTripsAndRolloutTransitionsIsExplicit) {
  const TrainConfig t = train_preset("throughput");
  const TrainConfig r = parse_train_config(train_config_to_json(t), "roundtrip", TrainConfig{});
  EXPECT_EQ(train_config_to_json(r), train_config_to_json(t));
  const TrainConfig c = parse_train_config(R"({"num_envs": 8, "rollout_transitions": 4096})",
                                           "x.json", train_preset("paper"));
  EXPECT_EQ(c.n_steps_per_env, 512);
  EXPECT_THROW(parse_train_config(R"({"num_envs": 3, "rollout_transitions": 4096})", "x.json", c),
               TrainConfigError);
  EXPECT_THROW(
      parse_train_config(R"({"num_envs": 8, "n_steps_per_env": 100, "rollout_transitions": 4096})",
                         "x.json", c),
      TrainConfigError);
}

// A config file's relative `table` names the table beside the file, from any current
// directory; one that is not there stays relative to the current directory, as before.
TEST(TrainConfig, ARelativeTableIsTheOneBesideTheConfigFile) {
  const fs::path dir = fs::temp_directory_path() / "foos_table_beside";
  fs::remove_all(dir);
  fs::create_directories(dir / "cfg");
  std::ofstream(dir / "cfg" / "rules.json") << R"({"episode": {"possession_limit": 3}})";
  std::ofstream(dir / "cfg" / "train.json") << R"({"table": "rules.json"})";
  std::ofstream(dir / "cfg" / "league.json") << R"({"train": {"table": "rules.json"}})";
  std::ofstream(dir / "cfg" / "old.json") << R"({"table": "elsewhere/rules.json"})";
  const std::string beside = fs::absolute(dir / "cfg" / "rules.json").lexically_normal().string();
  EXPECT_EQ(load_train_config((dir / "cfg" / "train.json").string(), TrainConfig{}).table, beside);
  EXPECT_EQ(load_league_config((dir / "cfg" / "league.json").string(), league_preset("quick"))
                .train.table,
            beside);
  EXPECT_EQ(load_train_config((dir / "cfg" / "old.json").string(), TrainConfig{}).table,
            "elsewhere/rules.json");
  fs::remove_all(dir);
}

TEST(TrainConfig, BadKeysAndValuesNameTheFileAndTheKey) {
  auto message = [](const std::string& text) {
    try {
      parse_train_config(text, "my.json", TrainConfig{});
    } catch (const TrainConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"learning_rat": 0.1})").find("my.json: unknown key 'learning_rat'"),
            std::string::npos);
  EXPECT_NE(message(R"({"n_steps": 64})").find("n_steps_per_env"), std::string::npos);
  EXPECT_NE(message(R"({"gamma": "high"})").find("'gamma' must be a number"), std::string::npos);
  EXPECT_NE(message(R"({"minibatch_size": 0})").find("'minibatch_size'"), std::string::npos);
  EXPECT_NE(message(R"({"role": "midfield"})").find("'role'"), std::string::npos);
  // the old name of role is still read (with a notice on stderr), and so is its error
  EXPECT_EQ(parse_train_config(R"({"task": "goalkeeper", "opponent": "tracker"})", "old.json",
                               TrainConfig{})
                .role,
            "goalkeeper");
  EXPECT_NE(message(R"({"task": "midfield"})").find("key 'task' must be one of striker"),
            std::string::npos);
  EXPECT_NE(message(R"({"preset": "fast"})").find("unknown training preset 'fast'"),
            std::string::npos);
  EXPECT_NE(message("[1, 2]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(message(R"({"minibatch_size": 4096})").find("exceeds the rollout's 2048"),
            std::string::npos);
}

TEST(TrainConfig, EveryKeyIsDocumentedInTrainingMd) {
  // docs/training.md holds the schema's reference verbatim, and the schema covers every key
  // a run's config.json holds
  const std::string doc = test::read_file_text(std::string(FOOS_SOURCE_DIR) + "/docs/training.md");
  const std::string ref = train_config_reference_markdown();
  ASSERT_FALSE(doc.empty());
  EXPECT_NE(doc.find(ref), std::string::npos)
      << "docs/training.md lacks foos config --reference train:\n"
      << ref;
  const auto j = nlohmann::json::parse(train_config_to_json(TrainConfig{}));
  for (auto it = j.begin(); it != j.end(); ++it)
    EXPECT_NE(ref.find("| `" + it.key() + "` |"), std::string::npos) << it.key();
}

// A config built in code (or changed by a flag) is checked against the same ranges as a
// file: validate names the key, its range and the value.
TEST(TrainConfig, ValidateChecksTheSchemasRangesOfAConfigBuiltInCode) {
  auto message = [](TrainConfig c) {
    try {
      validate(c, "--flags");
    } catch (const TrainConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TrainConfig c;
  EXPECT_EQ(message(c), "no error");
  c.gamma = 1.5;
  EXPECT_EQ(message(c), "--flags: key 'gamma' must be in (0, 1], got 1.5");
  c = TrainConfig{};
  c.role = "midfield";
  EXPECT_EQ(message(c), "--flags: key 'role' must be one of striker, goalkeeper, got \"midfield\"");
  c = TrainConfig{};
  c.critic_layers = {128, 0};
  EXPECT_EQ(message(c), "--flags: key 'critic_layers[1]' must be in [1, 65536], got 0");
  c = TrainConfig{};
  c.action_bins = 12;
  EXPECT_NE(message(c).find("key 'action_bins': must be odd"), std::string::npos);
  // a file says the same for the same value
  EXPECT_THROW(
      {
        try {
          parse_train_config(R"({"gamma": 1.5})", "my.json", TrainConfig{});
        } catch (const TrainConfigError& e) {
          EXPECT_STREQ(e.what(), "my.json: key 'gamma' must be in (0, 1], got 1.5");
          throw;
        }
      },
      TrainConfigError);
}

// A mixture of scripted opponents: environment i (numbered from the batch's first_env)
// plays the (i mod k)-th kind, with exactly the commands that kind gives it on its own, so
// the mixture does not depend on how the environments are grouped into slices or batches.
TEST(MixedScriptedPolicy, EachEnvironmentPlaysItsKindsCommands) {
  EnvConfig cfg;
  cfg.task = Task::game;
  for (int first_env : {0, 3}) {
    BatchEnv env(cfg, 7, 11, 1, first_env);
    for (int k = 0; k < 5; ++k) env.step(StepOutputs{});  // move the balls off their spawns
    const std::vector<ScriptedKind> kinds = {ScriptedKind::tracker, ScriptedKind::random};
    MixedScriptedPolicy mix(kinds, 5);
    EXPECT_EQ(mix.name(), "tracker+random");
    const std::vector<EnvSlice> slices = {{0, 2}, {2, 5}};
    ActRequest req{env, Role::goalkeeper, slices, 7};
    std::vector<float> got(14);
    mix.act(req, nullptr, got.data());
    for (int i = 0; i < 7; ++i) {
      float want[2];
      scripted_commands(kinds[size_t((first_env + i) % 2)], Role::goalkeeper, env, i, 1, 5, want);
      EXPECT_EQ(got[2 * i], want[0]) << "env " << i << ", first_env " << first_env;
      EXPECT_EQ(got[2 * i + 1], want[1]) << "env " << i << ", first_env " << first_env;
    }
  }
}

TEST(TrainConfig, AnOpponentMixtureIsParsedAndABadPartIsNamed) {
  TrainConfig c;
  c.opponent = "tracker+random";
  const PolicySpec s = resolve_setup(c).opponent;
  EXPECT_EQ(s.kind, PolicySpec::Kind::mixture);
  ASSERT_EQ(s.scripted.size(), 2u);
  EXPECT_EQ(s.scripted[0], ScriptedKind::tracker);
  EXPECT_EQ(s.scripted[1], ScriptedKind::random);
  EXPECT_EQ(s.name(), "tracker+random");
  EXPECT_TRUE(make_env_config(c).goalkeeper_present);
  c.opponent = "tracker+foo.ckpt";
  try {
    resolve_setup(c);
    ADD_FAILURE() << "a mixture with a part that is no file was accepted";
  } catch (const TrainConfigError& e) {
    EXPECT_NE(
        std::string(e.what()).find("'foo.ckpt' is neither a scripted policy nor a checkpoint file"),
        std::string::npos)
        << e.what();
  }
}

TEST(TrainConfig, EnvConfigUsesThePpoGammaForShaping) {
  TrainConfig c;
  c.gamma = 0.97;
  const EnvConfig e = make_env_config(c);
  EXPECT_FLOAT_EQ(e.reward.shaping_gamma, 0.97f);
  EXPECT_EQ(e.task, Task::striker);
  EXPECT_FALSE(e.goalkeeper_present);  // striker default opponent: none (empty goal)
  c.opponent = "tracker";
  EXPECT_TRUE(make_env_config(c).goalkeeper_present);
  c.role = "goalkeeper";
  c.opponent = "default";
  EXPECT_EQ(make_env_config(c).task, Task::game);
  EXPECT_EQ(resolve_setup(c).opponent.kind, PolicySpec::Kind::scripted);
  EXPECT_EQ(resolve_setup(c).opponent.scripted, std::vector<ScriptedKind>{ScriptedKind::tracker});
  c.opponent = "none";
  EXPECT_THROW(validate(c, "cli"), TrainConfigError);
}

TrainConfig tiny_config(uint64_t seed) {
  TrainConfig c = train_preset("paper");
  c.num_envs = 4;
  c.n_steps_per_env = 128;
  c.minibatch_size = 128;
  c.n_epochs = 2;
  c.actor_layers = {16, 16};
  c.critic_layers = {16, 16};
  c.seed = seed;
  c.threads = 2;
  return c;
}

TEST(AgentCheckpoint, EveryFieldRoundTripsThroughTheFile) {
  TrainConfig c = tiny_config(5);
  c.reward_norm = true;
  Trainer tr(c, std::nullopt);
  tr.train_rollout();
  tr.train_rollout();
  const AgentCheckpoint k = tr.checkpoint();
  EXPECT_EQ(k.role, "striker");
  EXPECT_EQ(k.channels, (std::vector<std::string>{"own_rod", "player_positions", "ball"}));
  EXPECT_EQ(k.obs_dim, tr.env().obs_dim(Role::striker));
  EXPECT_EQ(k.action_space, "multi_discrete");
  EXPECT_EQ(k.action_nvec, (std::vector<int32_t>{11, 11}));
  EXPECT_EQ(k.params.size(), 12u);  // 3 layers x (weight, bias) x (actor, critic)
  EXPECT_EQ(k.params[0].name, "actor.0.weight");
  EXPECT_EQ(k.params[0].shape, (std::vector<int32_t>{16, k.obs_dim}));
  EXPECT_EQ(k.adam_m.size(), k.params.size());
  EXPECT_EQ(k.adam_step, 2 * 2 * (4 * 128 / 128));
  EXPECT_TRUE(k.obs_norm.enabled);
  EXPECT_EQ(int(k.obs_norm.mean.size()), k.obs_dim);
  EXPECT_NEAR(k.obs_norm.count, 1e-4 + 4 + 2 * 4 * 128, 1e-6);
  EXPECT_TRUE(k.ret_norm.enabled);
  EXPECT_EQ(k.ret_running.size(), 4u);
  EXPECT_EQ(k.rng_state.size(), 4u);
  EXPECT_EQ(k.samples, 2 * 4 * 128);
  EXPECT_EQ(k.rollouts, 2);
  EXPECT_EQ(k.updates, 4);
  EXPECT_GT(k.wall_s, 0);
  EXPECT_NE(k.train_config_json.find("\"n_steps_per_env\": 128"), std::string::npos);
  EXPECT_NE(k.table_config_json.find("shaping_gamma"), std::string::npos);
  EXPECT_NE(k.trainer_state_json.find("foos-trainer-state-1"), std::string::npos);

  const std::string path = (fs::temp_directory_path() / "foos_rl_ckpt_test.ckpt").string();
  save_agent_checkpoint(k, path);
  const Agent a = from_checkpoint(load_agent_checkpoint(path), path);
  fs::remove(path);
  const Agent& b = tr.agent();
  EXPECT_EQ(a.net.params, b.net.params);
  EXPECT_EQ(a.adam.m(), b.adam.m());
  EXPECT_EQ(a.adam.v(), b.adam.v());
  EXPECT_EQ(a.adam.steps(), b.adam.steps());
  EXPECT_EQ(a.obs_norm.stats().mean(), b.obs_norm.stats().mean());
  EXPECT_EQ(a.obs_norm.stats().var(), b.obs_norm.stats().var());
  EXPECT_EQ(a.ret_norm.stats().var(), b.ret_norm.stats().var());
  EXPECT_EQ(a.ret_norm.running(), b.ret_norm.running());
  EXPECT_EQ(a.rng.state(), b.rng.state());
  EXPECT_EQ(a.spec().net.actor_layers, b.spec().net.actor_layers);
  AgentCheckpoint bad = k;
  bad.params[1].shape = {3};
  EXPECT_THROW(from_checkpoint(bad, "bad.ckpt"), std::invalid_argument);
}

TEST(Trainer, SameSeedIsBitIdenticalAndResumeContinuesExactly) {
  const TrainConfig c = tiny_config(11);
  Trainer a(c, std::nullopt), b(c, std::nullopt);
  for (int i = 0; i < 2; ++i) {
    a.train_rollout();
    b.train_rollout();
  }
  EXPECT_EQ(a.agent().net.params, b.agent().net.params);
  // the saved state holds the real environments only (padding lanes depend on the CPU's
  // chunk width and never influence a real lane)
  const auto state = nlohmann::json::parse(a.checkpoint().trainer_state_json);
  EXPECT_EQ(state.at("env").at("px").size(), size_t(c.num_envs));
  // resume a third trainer from a's checkpoint and state, then continue both
  Trainer r(c, std::nullopt, a.checkpoint());
  for (int i = 0; i < 2; ++i) {
    const RolloutReport x = a.train_rollout(), y = r.train_rollout();
    EXPECT_EQ(x.episodes.return_sum[int(Role::striker)], y.episodes.return_sum[int(Role::striker)]);
    EXPECT_EQ(x.ppo.loss, y.ppo.loss);
  }
  EXPECT_EQ(a.agent().net.params, r.agent().net.params);
  EXPECT_EQ(a.buffer().obs, r.buffer().obs);
  // one thread (serial actor and critic) gives the same numbers as two
  TrainConfig c1 = c;
  c1.threads = 1;
  Trainer one(c1, std::nullopt);
  for (int i = 0; i < 4; ++i) one.train_rollout();
  EXPECT_EQ(one.agent().net.params, a.agent().net.params);
}

// --init: a run starts from the given agent's networks and normalisers, its counts at 0.
TEST(Trainer, AnInitAgentIsWhereTheRunStarts) {
  const TrainConfig c = tiny_config(11);
  Trainer a(c, std::nullopt);
  a.train_rollout();
  const Agent trained = a.agent();
  TrainConfig other = tiny_config(12);  // another seed: a fresh agent would differ
  Trainer b(other, std::nullopt, nullptr, trained);
  EXPECT_EQ(b.agent().net.params, trained.net.params);
  // the observation statistics go on from the agent's, with the run's first observations
  EXPECT_EQ(b.agent().obs_norm.stats().count(),
            trained.obs_norm.stats().count() + other.num_envs);
  Trainer fresh_stats(other, std::nullopt);
  EXPECT_EQ(fresh_stats.agent().obs_norm.stats().count(), 1e-4 + other.num_envs);
  // the run's own: counts, optimiser and random stream
  EXPECT_GT(trained.adam.steps(), 0);
  EXPECT_EQ(b.agent().adam.steps(), 0);
  EXPECT_EQ(b.agent().samples, 0);
  EXPECT_EQ(b.agent().rollouts, 0);
  EXPECT_EQ(b.agent().updates, 0);
  EXPECT_EQ(b.agent().rng.state(), Agent(trained.spec(), other.seed).rng.state());
  Trainer fresh(other, std::nullopt);
  EXPECT_NE(fresh.agent().net.params, trained.net.params);
  // networks of another size are refused
  TrainConfig wide = other;
  wide.actor_layers = {32, 32};
  try {
    Trainer(wide, std::nullopt, nullptr, trained, "--init a.ckpt");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--init a.ckpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("actor_layers"), std::string::npos) << e.what();
  }
}

// Self-imitation (sil_updates > 0) keeps its store in the trainer state: a resumed run goes on
// bit-identically, and the store changes what the agent learns.
TEST(Trainer, SelfImitationResumesExactlyAndChangesTheUpdate) {
  TrainConfig c = tiny_config(12);
  c.sil_updates = 3;
  c.sil_min_return = -1e9;  // every terminated episode (a tiny run scores rarely)
  Trainer a(c, std::nullopt);
  for (int i = 0; i < 3; ++i) a.train_rollout();
  ASSERT_GT(a.learner().self_imitation().size(), 0);
  const auto state = nlohmann::json::parse(a.checkpoint().trainer_state_json);
  ASSERT_TRUE(state.contains("self_imitation"));
  Trainer r(c, std::nullopt, a.checkpoint());
  EXPECT_EQ(r.learner().self_imitation().state(), a.learner().self_imitation().state());
  for (int i = 0; i < 2; ++i) {
    const RolloutReport x = a.train_rollout(), y = r.train_rollout();
    EXPECT_EQ(x.ppo.loss, y.ppo.loss);
  }
  EXPECT_EQ(a.agent().net.params, r.agent().net.params);
  // the same run without self-imitation learns other weights
  TrainConfig off = c;
  off.sil_updates = 0;
  Trainer o(off, std::nullopt);
  for (int i = 0; i < 5; ++i) o.train_rollout();
  EXPECT_NE(o.agent().net.params, a.agent().net.params);
  // a state without the store cannot resume a self-imitating run
  Trainer plain(off, std::nullopt);
  plain.train_rollout();
  try {
    Trainer bad(c, std::nullopt, plain.checkpoint());
    FAIL() << "resumed without the self-imitation store";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no self_imitation store"), std::string::npos) << e.what();
  }
}

TEST(Trainer, GoalkeeperAgainstAFrozenStrikerCheckpoint) {
  TrainConfig g = tiny_config(2);
  g.role = "goalkeeper";
  g.opponent = "striker_under_test.ckpt";
  // a striker agent for the game task's striker observations
  EnvConfig e = make_env_config(g);
  ASSERT_EQ(e.task, Task::game);
  BatchEnv env(e, 1, 0, 1);
  AgentSpec spec;
  spec.role = "striker";
  for (Channel c : e.effective_channels()) spec.channels.push_back(channel_name(c));
  spec.net.obs_dim = env.obs_dim(Role::striker);
  spec.net.actor_layers = spec.net.critic_layers = {8};
  const AgentCheckpoint striker = to_checkpoint(Agent(spec, 3), "", "");
  Trainer t(g, striker);
  const RolloutReport r = t.train_rollout();
  EXPECT_EQ(r.samples, 4 * 128);
  EXPECT_GT(r.episodes.episodes, 0);
  // the same agent labelled goalkeeper cannot play the striker rod
  AgentCheckpoint wrong = striker;
  wrong.role = "goalkeeper";
  EXPECT_THROW(Trainer(g, wrong), CheckpointError);
  // nor can a striker trained with other channels, or with other action bins
  AgentCheckpoint other_channels = striker;
  other_channels.channels.pop_back();
  EXPECT_THROW(Trainer(g, other_channels), CheckpointError);
  AgentCheckpoint other_bins = striker;
  other_bins.action_nvec = {21, 21};
  EXPECT_THROW(Trainer(g, other_bins), CheckpointError);
}

// ---- foos train, end to end --------------------------------------------------------------

int run(const std::string& args, std::string* output = nullptr) {
  return test::run_foos(args, output, "foos_rl_cli");
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST(FoosTrain, ShortStrikerRunWritesProgressAndACheckpoint) {
  const fs::path dir = fs::temp_directory_path() / "foos_rl_train_e2e";
  fs::remove_all(dir);
  std::string out;
  ASSERT_EQ(run("train --role striker --preset paper --samples 6144 --seed 1 --checkpoint-every 2 "
                "--out " +
                    dir.string(),
                &out),
            0)
      << out;
  EXPECT_NE(out.find("samples 6144/6144"), std::string::npos) << out;
  const auto rows = read_csv((dir / "progress.csv").string());
  ASSERT_EQ(rows.size(), 4u);  // header + 3 rollouts of 2048
  const auto& h = rows[0];
  auto col = [&](const std::string& name) {
    auto it = std::find(h.begin(), h.end(), name);
    EXPECT_NE(it, h.end()) << name;
    return size_t(it - h.begin());
  };
  for (const char* name :
       {"samples", "wall_s", "mean_return", "goal_rate", "behind_striker_rate",
        "mean_episode_steps", "train/policy_gradient_loss", "train/value_loss",
        "train/entropy_loss", "train/approx_kl", "train/clip_fraction", "train/explained_variance",
        "train/learning_rate", "train/loss", "train/n_updates"})
    col(name);
  for (int r = 1; r <= 3; ++r) {
    EXPECT_EQ(std::stoll(rows[r][col("samples")]), 2048LL * r);
    EXPECT_EQ(std::stoll(rows[r][col("train/n_updates")]), 10LL * r);
    const double g = std::stod(rows[r][col("goal_rate")]),
                 b = std::stod(rows[r][col("behind_striker_rate")]);
    EXPECT_GE(g, 0.0);
    EXPECT_LE(g + b, 1.0);
    EXPECT_GT(std::stod(rows[r][col("mean_episode_steps")]), 1.0);
    EXPECT_TRUE(std::isfinite(std::stod(rows[r][col("train/value_loss")])));
    EXPECT_NEAR(std::stod(rows[r][col("train/learning_rate")]), 3e-4, 1e-12);
    // entropy of two 11-way categoricals: at most 2 ln 11
    EXPECT_GT(-std::stod(rows[r][col("train/entropy_loss")]), 0.0);
    EXPECT_LE(-std::stod(rows[r][col("train/entropy_loss")]), 2 * std::log(11.0) + 1e-6);
  }
  const AgentCheckpoint k = load_agent_checkpoint((dir / "agent.ckpt").string());
  EXPECT_EQ(k.samples, 6144);
  EXPECT_EQ(k.rollouts, 3);
  EXPECT_TRUE(fs::exists(dir / "checkpoints" / "ckpt-000000002.ckpt"));
  EXPECT_TRUE(fs::exists(dir / "config.json"));
  // --resume continues bit-identically: same rows as one uninterrupted run (this one given
  // --role under its old name --task, which is read the same way after a notice)
  const fs::path one = fs::temp_directory_path() / "foos_rl_train_one";
  fs::remove_all(one);
  ASSERT_EQ(
      run("train --task striker --samples 10240 --seed 1 --checkpoint-every 2 --quiet --out " +
              one.string(),
          &out),
      0)
      << out;
  EXPECT_NE(out.find("--task is now called --role"), std::string::npos) << out;
  std::ifstream config(one / "config.json");
  EXPECT_EQ(nlohmann::json::parse(config)["role"], "striker");
  ASSERT_EQ(run("train --resume " + dir.string() + " --samples 10240 --quiet", &out), 0) << out;
  const auto a = read_csv((one / "progress.csv").string()),
             b = read_csv((dir / "progress.csv").string());
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(b.size(), 6u);
  for (size_t r = 1; r < a.size(); ++r)
    for (size_t c = 0; c <= col("train/n_updates"); ++c)
      if (c != col("wall_s")) EXPECT_EQ(a[r][c], b[r][c]) << "row " << r << " column " << h[c];
  fs::remove_all(dir);
  fs::remove_all(one);
}

TEST(FoosTrain, BadConfigKeyFailsWithItsName) {
  const fs::path cfg = fs::temp_directory_path() / "foos_rl_bad.json";
  std::ofstream(cfg) << R"({"learning_rate": 1e-3, "n_epoch": 4})";
  std::string out;
  EXPECT_EQ(run("train --samples 100 --out /tmp/foos_rl_never --config " + cfg.string(), &out), 2);
  EXPECT_NE(out.find("unknown key 'n_epoch'"), std::string::npos) << out;
  EXPECT_NE(run("train --samples 100 --out /tmp/foos_rl_never --opponent no_such.ckpt", &out), 0);
  EXPECT_NE(out.find("no_such.ckpt"), std::string::npos) << out;
  fs::remove(cfg);
}

}  // namespace
}  // namespace foos
