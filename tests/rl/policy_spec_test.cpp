// The one policy spec: what each name parses to, and the one factory's checks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/policy_spec.h"
#include "rl/files/checkpoint_io.h"
#include "tests/rl/small_agents.h"

namespace foos {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(PolicySpec, EveryNameParsesToItsKindAndBack) {
  EXPECT_EQ(parse_policy_spec("none").kind, PolicySpec::Kind::none);
  const PolicySpec t = parse_policy_spec("tracker");
  EXPECT_EQ(t.kind, PolicySpec::Kind::scripted);
  EXPECT_EQ(t.scripted, std::vector<ScriptedKind>{ScriptedKind::tracker});
  const PolicySpec m = parse_policy_spec("idle+random+tracker");
  EXPECT_EQ(m.kind, PolicySpec::Kind::mixture);
  EXPECT_EQ(m.scripted.size(), 3u);
  const PolicySpec c = parse_policy_spec("some/agent.ckpt");
  EXPECT_EQ(c.kind, PolicySpec::Kind::checkpoint);
  EXPECT_TRUE(c.deterministic);
  for (const char* name : {"none", "random", "idle+random+tracker", "some/agent.ckpt"})
    EXPECT_EQ(parse_policy_spec(name).name(), name);
  try {
    parse_policy_spec("tracker+champion");
    ADD_FAILURE() << "a mixture with a part that is not scripted was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("'champion' is neither a scripted policy nor a checkpoint file"));
  }
}

TEST(PolicySpec, AFileWithAPlusInItsNameIsACheckpoint) {
  const fs::path dir = fs::temp_directory_path() / "foos-policy-spec+test";
  fs::create_directories(dir);
  const std::string file = (dir / "striker+1.ckpt").string();
  save_agent_checkpoint(to_checkpoint(small_agent(Role::striker, 1), "", ""), file);
  const PolicySpec s = parse_policy_spec(file);
  EXPECT_EQ(s.kind, PolicySpec::Kind::checkpoint);
  const std::unique_ptr<Policy> p = make_policy(s, Role::striker, game(), 1);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->name(), file);
  fs::remove_all(dir);
}

TEST(PolicySpec, MakePolicyChecksTheRodAndNamesTheSource) {
  EXPECT_EQ(make_policy(parse_policy_spec("none"), Role::goalkeeper, game(), 1), nullptr);
  EXPECT_EQ(make_policy(parse_policy_spec("tracker+random"), Role::goalkeeper, game(), 1)->name(),
            "tracker+random");
  const Agent striker = small_agent(Role::striker, 2);
  EXPECT_NE(make_policy(agent_policy_spec(striker, "s", true), Role::striker, game(), 1), nullptr);
  // a striker on the goalkeeper's rod
  try {
    make_policy(agent_policy_spec(striker, "my striker", true), Role::goalkeeper, game(), 1);
    ADD_FAILURE() << "a striker was accepted on the goalkeeper's rod";
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr("my striker: role mismatch"));
  }
  // other action bins than the table's
  EnvConfig bins = game();
  bins.action_bins = 21;
  EXPECT_THROW(make_policy(agent_policy_spec(striker, "s", true), Role::striker, bins, 1),
               CheckpointError);
  // a checkpoint that is not there is named with the choices
  PolicySpec missing = parse_policy_spec("no/such.ckpt");
  try {
    missing.load_checkpoint("--opponent");
    ADD_FAILURE() << "a missing checkpoint was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("--opponent no/such.ckpt: not a policy"));
    EXPECT_THAT(e.what(), HasSubstr("no such checkpoint file"));
  }
}

// A mixture with an agent among its parts: each environment's rod gets the command its part
// alone gives it (an agent's bins mapped as the batch maps them), part i % k, counted from
// the batch's first environment.
TEST(PolicySpec, AMixtureWithAnAgentMovesEachRodAsItsPartAlone) {
  const fs::path dir = fs::temp_directory_path() / "foos-policy-spec-mixture";
  fs::create_directories(dir);
  const std::string file = (dir / "keeper.ckpt").string();
  save_agent_checkpoint(to_checkpoint(small_agent(Role::goalkeeper, 5), "", ""), file);
  const PolicySpec spec = parse_policy_spec(file + "+idle+tracker");
  EXPECT_EQ(spec.kind, PolicySpec::Kind::mixture);
  ASSERT_EQ(spec.parts.size(), 3u);
  EXPECT_TRUE(spec.has_agent());
  EXPECT_EQ(spec.name(), file + "+idle+tracker");
  PolicySpec sampled = spec;  // foos train's opponent_deterministic false reaches every part
  sampled.set_deterministic(false);
  EXPECT_FALSE(sampled.parts[0].deterministic);
  const EnvConfig cfg = game();
  const int E = 10, first = 7;  // the batch numbered from 7: environment 0 plays part 7 % 3
  BatchEnv env(cfg, E, 3, 1, first);
  std::vector<float> obs(size_t(E) * size_t(env.obs_dim(Role::goalkeeper)));
  std::vector<float> striker_obs(size_t(E) * size_t(env.obs_dim(Role::striker)));
  env.reset(obs.data(), striker_obs.data());
  const std::vector<EnvSlice> all = {{0, E}};
  const ActRequest req{env, Role::goalkeeper, all, E, obs.data()};
  std::vector<float> mixed(size_t(E) * 2), alone(size_t(E) * 2);
  std::vector<int32_t> bins(size_t(E) * 2);
  const auto mixture = make_policy(spec, Role::goalkeeper, cfg, 1);
  EXPECT_EQ(mixture->action_kind(), ActionKind::commands);
  mixture->act(req, bins.data(), mixed.data());
  const int c = (cfg.action_bins - 1) / 2;
  for (int part = 0; part < 3; ++part) {
    const auto p = make_policy(spec.parts[size_t(part)], Role::goalkeeper, cfg, 1);
    p->act(req, bins.data(), alone.data());
    for (int e = 0; e < E; ++e) {
      if ((first + e) % 3 != part) continue;
      for (int a = 0; a < 2; ++a) {
        const size_t i = size_t(e) * 2 + size_t(a);
        const float want =
            p->action_kind() == ActionKind::bins ? float(bins[i] - c) / float(c) : alone[i];
        EXPECT_EQ(mixed[i], want) << "environment " << e << ", part " << part;
      }
    }
  }
  // a part that is neither scripted nor a file is named
  try {
    parse_policy_spec(file + "+champion");
    ADD_FAILURE() << "a mixture with a part that is no file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("'champion' is neither a scripted policy nor a checkpoint"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos
