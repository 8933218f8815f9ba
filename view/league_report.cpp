#include "view/league_report.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "rl/agents/episode_runner.h"
#include "rl/agents/policy_spec.h"
#include "rl/files/file_io.h"
#include "rl/league/league.h"
#include "view/replay.h"
#include "view/report.h"
#include "view/video.h"

namespace foos {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f)
    throw std::runtime_error(fmt::format("{}: missing; is this a finished league?", p.string()));
  try {
    return json::parse(f);
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not valid JSON: {}", p.string(), e.what()));
  }
}

std::vector<std::vector<double>> matrix_of(const json& j, const char* key) {
  std::vector<std::vector<double>> m;
  for (const auto& row : j.at(key)) {
    m.emplace_back();
    for (const auto& v : row) m.back().push_back(v.is_number() ? v.get<double>() : NAN);
  }
  return m;
}

std::vector<std::string> short_names(const json& names) {
  std::vector<std::string> out;
  for (const auto& n : names) {
    std::string s = n.get<std::string>();
    // iter-K/strikers/striker-I.ckpt -> K:I
    const auto it = s.find("iter-");
    const auto dash = s.rfind('-'), dot = s.rfind(".ckpt");
    if (it == 0 && dash != std::string::npos && dot != std::string::npos)
      s = s.substr(5, s.find('/') - 5) + ":" + s.substr(dash + 1, dot - dash - 1);
    out.push_back(s);
  }
  return out;
}

// Fig. 10: the mean return of every rollout of every agent of a role over all iterations,
// one band across the ensemble.
Band role_band(const fs::path& dir, Role role, int n, int iterations) {
  std::vector<Series> runs;
  for (int i = 0; i < n; ++i) {
    Series s;
    for (int k = 1; k <= iterations; ++k) {
      const fs::path p = dir / fmt::format("iter-{}/progress/{}-{}.csv", k, role_name(role), i);
      for (double v : read_csv(p.string()).values("mean_return")) {
        s.x.push_back(double(s.x.size() + 1));
        s.y.push_back(v);
      }
    }
    runs.push_back(s);
  }
  return bootstrap_band(runs);
}

// One episode on each spawn side of final striker i against final goalkeeper i.
void record_final_matches(const fs::path& dir, const LeagueConfig& cfg,
                          const LeagueReportOptions& opt) {
  const EnvConfig env_cfg = league_env_config(cfg);
  for (int i = 0; i < std::min(opt.gif_matches, cfg.ensemble); ++i) {
    const fs::path replay =
        dir / "replays" / fmt::format("final-striker-{0}-vs-goalkeeper-{0}.foosreplay", i);
    fs::path gif = replay;
    gif.replace_extension(".gif");
    if (fs::exists(gif)) continue;
    fs::create_directories(replay.parent_path());
    const std::string sp = league_agent_path(cfg.iterations, Role::striker, i);
    const std::string gp = league_agent_path(cfg.iterations, Role::goalkeeper, i);
    auto s =
        make_policy(checkpoint_policy_spec((dir / sp).string(), true), Role::striker, env_cfg, 0);
    auto g = make_policy(checkpoint_policy_spec((dir / gp).string(), true), Role::goalkeeper,
                         env_cfg, 0);
    BatchEnv env(env_cfg, 1, cfg.seed, 1);
    RunnerOptions ropt;
    ropt.final_snapshots = true;
    EpisodeRunner runner(
        env, {Match(0, 1).set(Role::striker, s.get()).set(Role::goalkeeper, g.get())}, ropt);
    runner.write_observations();
    ReplayRecorder rec(env, {0}, 2, sp, gp, 0);
    rec.record(env);
    const int max_steps = 2 * (env_cfg.table.max_episode_steps() + 1);
    for (int t = 0; t < max_steps && !rec.done(); ++t) {
      runner.play_step();
      rec.record(env, runner.final_snapshots());
    }
    const Replay r = rec.take();
    save_replay(replay.string(), r);
    VideoOptions v;
    v.out = gif.string();
    v.render.width = opt.gif_width;
    v.render.height = opt.gif_height;
    v.fps = opt.gif_fps;
    v.max_frames = 600;
    render_replay_video(r, v);
  }
}

// Fig. 10: both roles' bands, with the game boundaries marked.
std::string training_curves(const fs::path& dir, const LeagueConfig& cfg) {
  const int n = cfg.ensemble, N = cfg.iterations;
  ChartSpec c{.title = "Average cumulative reward per rollout (Fig. 10)",
              .x_label = "rollout",
              .y_label = "mean episode return",
              .width = 900,
              .height = 360};
  const Band keepers = role_band(dir, Role::goalkeeper, n, N);
  const Band strikers = role_band(dir, Role::striker, n, N);
  // the paper's colours: strikers blue, goalkeepers red (the palette's first two)
  c.bands = {strikers, keepers};
  c.band_labels = {"strikers", "goalkeepers"};
  double lo = 0, hi = 0;
  for (const Band* b : {&keepers, &strikers})
    for (size_t k = 0; k < b->lo.size(); ++k)
      lo = std::min(lo, b->lo[k]), hi = std::max(hi, b->hi[k]);
  for (int k = 1; k < N; ++k) {
    // the game boundaries: iteration k + 1 starts after k l rollouts
    Series s;
    s.label = fmt::format("game {} starts", k + 1);
    s.x = {double(k * cfg.rollouts_per_iteration) + 0.5,
           double(k * cfg.rollouts_per_iteration) + 0.5};
    s.y = {lo, hi};
    s.color = "#888";
    c.lines.push_back(s);
  }
  return "<p>Mean raw return of the episodes that ended in each rollout, for every agent over "
         "all its games, with the bootstrapped 95% band across the ensemble (strikers blue, "
         "goalkeepers red, as in the paper). The game is zero-sum, but each curve is measured "
         "against that agent's own frozen opponent of the game, so both can rise.</p>" +
         svg_line_chart(c);
}

// Every iteration's sweep (k <= N, with the opponents it chose) and the final one (k = N + 1).
std::string round_robin_sweeps(const fs::path& dir, int N) {
  std::string body;
  for (int k = 1; k <= N + 1; ++k) {
    const fs::path p =
        k <= N ? dir / fmt::format("iter-{}/matrix.json", k) : dir / "final/matrix.json";
    if (!fs::exists(p)) continue;
    const json j = read_json(p);
    const auto sn = short_names(j.at("strikers")), gn = short_names(j.at("goalkeepers"));
    const std::string what = k <= N ? fmt::format("iteration {} opening sweep", k) : "final sweep";
    body += "<div class=\"charts\">" +
            html_matrix(fmt::format("{}: goal rate (rows: strikers, columns: goalkeepers, "
                                    "iteration:index; {} episodes per pair)",
                                    what, j.at("episodes_per_pair").get<int>()),
                        sn, gn, matrix_of(j, "goal_rate"), 0, 1) +
            html_matrix(fmt::format("{}: striker mean return", what), sn, gn,
                        matrix_of(j, "striker_return"), -1, 1) +
            "</div>";
    if (k <= N && fs::exists(dir / fmt::format("iter-{}/opponents.json", k))) {
      const json o = read_json(dir / fmt::format("iter-{}/opponents.json", k));
      // by name: with the opponent pool an index counts the pool's candidates, not the matrix
      // an agent's k strongest opponents (strongest_opponents) as "(a and b)"; older
      // folders name only the one
      auto names = [](const json& a) {
        if (!a.contains("opponents") || a.at("opponents").size() < 2)
          return a.at("opponent").get<std::string>();
        std::string all;
        for (const auto& n : a.at("opponents"))
          all += (all.empty() ? "(" : " and ") + n.get<std::string>();
        return all + ")";
      };
      std::string strikers, keepers;
      for (const auto& a : o.at("strikers")) strikers += (strikers.empty() ? "" : ", ") + names(a);
      for (const auto& a : o.at("goalkeepers")) keepers += (keepers.empty() ? "" : ", ") + names(a);
      body += "<p>Chosen opponents: the strikers in turn train against " + html_escape(strikers) +
              "; the goalkeepers against " + html_escape(keepers) + ".</p>";
    }
  }
  return body;
}

// The cross-iteration table (cross/matrix.json) and its ratings (cross/ratings.json).
std::string across_iterations(const fs::path& dir) {
  const json m = read_json(dir / "cross/matrix.json");
  const json r = read_json(dir / "cross/ratings.json");
  std::string body = html_matrix(
      fmt::format("goal rate of every iteration's strikers (rows) against every iteration's "
                  "goalkeepers and the scripted baselines ({} episodes per pair; iteration 0: "
                  "the untrained agents)",
                  m.at("episodes_per_pair").get<int>()),
      short_names(m.at("strikers")), short_names(m.at("goalkeepers")), matrix_of(m, "goal_rate"), 0,
      1);
  body += "<p>" + html_escape(r.at("rating_scale").get<std::string>()) +
          "</p><table><tr><th>iteration</th><th>mean striker rating</th><th>mean goalkeeper "
          "rating</th></tr>";
  for (const auto& it : r.at("iteration_mean_rating"))
    body += fmt::format("<tr><td>{}</td><td>{:.0f}</td><td>{:.0f}</td></tr>",
                        it.at("iteration").get<int>(), it.at("striker_rating").get<double>(),
                        it.at("goalkeeper_rating").get<double>());
  body += "</table><table><tr><th>agent</th><th>rating</th></tr>";
  for (const char* side : {"strikers", "goalkeepers"})
    for (const auto& a : r.at(side))
      body +=
          fmt::format("<tr><td>{} {}</td><td>{:.0f}</td></tr>", side,
                      html_escape(a.at("name").get<std::string>()), a.at("rating").get<double>());
  body += "</table>";
  return body;
}

// final/play_style.json: the numbers behind the paper's section 6.2, per spawn class, for
// the final agents against each other and against the trackers.
std::string agents_play(const fs::path& dir) {
  const json j = read_json(dir / "final/play_style.json");
  const char* pools[] = {"final_strikers_vs_final_goalkeepers", "final_strikers_vs_tracker",
                         "tracker_vs_final_goalkeepers", "tracker_vs_tracker"};
  const char* heads[] = {"final strikers vs final goalkeepers", "final strikers vs tracker",
                         "tracker vs final goalkeepers", "tracker vs tracker"};
  struct Row {
    const char* key;
    const char* what;
    bool percent;
  };
  const Row rows[] = {
      {"episodes_with_striker_shot", "episodes in which the striker shoots", true},
      {"first_shot_s", "time to the striker's first shot (s, mean)", false},
      {"striker_shots_per_episode", "striker shots per episode", false},
      {"striker_shots_blocked", "striker shots blocked by the keeper's figure", true},
      {"striker_shots_scored", "striker shots that score", true},
      {"keeper_on_line", "keeper on the line between ball and goal (share of steps)", true},
      {"keeper_shots_per_episode", "keeper shots per episode", false},
      {"keeper_shots_past_striker", "keeper shots between the striker's figures", true},
  };
  auto cell = [](const json& v, bool percent) {
    if (v.is_null()) return std::string("&ndash;");
    return percent ? fmt::format("{:.1f}%", 100 * v.get<double>())
                   : fmt::format("{:.2f}", v.get<double>());
  };
  std::string body = fmt::format(
      "<p>What the paper's section 6.2 describes in words, counted over {} episodes per pair "
      "(every final striker and the tracker against every final goalkeeper and the tracker). "
      "A shot is a figure's touch after which the ball leaves that rod faster than {:.1f} m/s; "
      "the definitions are in docs/league.md, \"The agents' play\".</p>",
      j.at("episodes_per_pair").get<int>(), j.at("shot_speed").get<double>());
  for (const char* cls : {"striker_spawns", "goalkeeper_spawns"}) {
    body += fmt::format("<table><tr><th>{}</th>", cls == std::string("striker_spawns")
                                                      ? "ball in front of the striker"
                                                      : "ball in front of the goalkeeper");
    for (const char* h : heads) body += fmt::format("<th>{}</th>", h);
    body += "</tr>";
    for (const Row& r : rows) {
      body += fmt::format("<tr><td>{}</td>", r.what);
      for (const char* p : pools)
        body += "<td>" + cell(j.at(p).at(cls).at(r.key), r.percent) + "</td>";
      body += "</tr>";
    }
    // the striker's spawns per figure (folders older than the breakdown have none)
    const json& first = j.at(pools[0]);
    if (cls == std::string("striker_spawns") && first.contains("striker_spawns_by_figure"))
      for (size_t f = 0; f < first.at("striker_spawns_by_figure").size(); ++f) {
        body += fmt::format(
            "<tr><td>goals, ball in front of striker figure {} (z = {:+.3f} m)</td>", f + 1,
            first.at("striker_spawns_by_figure").at(f).at("figure_z").get<double>());
        for (const char* p : pools)
          body += "<td>" +
                  cell(j.at(p).at("striker_spawns_by_figure").at(f).at("goal_rate"), true) +
                  "</td>";
        body += "</tr>";
      }
    body += "</table>";
  }
  return body;
}

// warm-start/report.json (rl/league/warm_start.cpp): what iteration 0 was trained from and
// what it cost. Older folders lack the newer fields; those rows are left out.
std::string warm_start(const fs::path& dir) {
  const json j = read_json(dir / "warm-start/report.json");
  std::string body = "<table>";
  auto row = [&](const std::string& what, const std::string& value) {
    body += fmt::format("<tr><td>{}</td><td>{}</td></tr>", what, html_escape(value));
  };
  // "idle+tracker": spawn by spawn against each (LeagueConfig::warm_start_demos_opponent)
  std::string against = j.value("demonstrations_opponent", std::string("tracker"));
  const bool both = against.find('+') != std::string::npos;
  if (both) against.replace(against.find('+'), 1, " and ");
  against += both ? " goalkeepers (spawn by spawn)" : " goalkeeper";
  row("demonstrations",
      fmt::format("{} episodes, {} steps, from {} striker spawns against the {}",
                  j.at("demonstration_episodes").get<int64_t>(),
                  j.at("demonstration_steps").get<int64_t>(), j.at("spawns").get<int>(), against));
  for (const auto& c : j.at("clones"))
    row(fmt::format("striker {} cloned ({} epoch{})", c.at("striker").get<int>(),
                    j.at("cloning_epochs").get<int>(), j.at("cloning_epochs") == 1 ? "" : "s"),
        fmt::format("negative log-likelihood {:.3f} -> {:.3f}; {:.1f}% of the demonstrated "
                    "actions reproduced",
                    c.at("first_nll").get<double>(), c.at("final_nll").get<double>(),
                    100 * c.at("accuracy").get<double>()));
  row("training",
      fmt::format("{} rollouts per agent: the strikers against {}, the goalkeepers "
                  "against {}",
                  j.at("rollouts").get<int>(), j.at("striker_opponent").get<std::string>(),
                  j.at("goalkeeper_opponent").get<std::string>()));
  if (const int extra = j.value("striker_extra_rollouts", 0); extra > 0)
    row("the strikers' extra training",
        fmt::format("{} more rollouts per striker against {} (warm_start_striker_extra_rollouts)",
                    extra, j.at("striker_opponent").get<std::string>()));
  if (j.contains("train") && !j["train"].empty())
    row("the warm start's own settings (warm_start_train)", j["train"].dump());
  row("seconds", fmt::format("{:.0f} in all: search {:.0f}, cloning {:.0f}, training the rest",
                             j.at("total_s").get<double>(), j.at("search_s").get<double>(),
                             j.at("cloning_s").get<double>()));
  return body + "</table>";
}

// The GIFs in DIR/replays (recorded by record_final_matches), in directory order.
std::string final_agents(const fs::path& dir) {
  std::string body;
  for (const auto& e : fs::directory_iterator(dir / "replays"))
    if (e.path().extension() == ".gif")
      body += fmt::format(
          "<figure><img class=\"replay\" src=\"data:image/gif;base64,{1}\"><figcaption>{0}"
          "</figcaption></figure>",
          html_escape(e.path().stem().string()), base64_encode(read_file_bytes(e.path().string())));
  return body;
}

}  // namespace

std::string write_league_report(const std::string& dir_s, const LeagueReportOptions& opt) {
  const fs::path dir(dir_s);
  const LeagueConfig cfg =
      load_league_config((dir / "config.json").string(), league_preset("quick"));
  const int n = cfg.ensemble, N = cfg.iterations;
  Report report(fmt::format("foos league: {} strikers and {} goalkeepers, {} iterations", n, n, N));
  if (fs::exists(dir / "warm-start/report.json"))
    report.add_section("Warm start (iteration 0)", warm_start(dir));
  report.add_section("Training curves", training_curves(dir, cfg));
  report.add_section("Round-robin sweeps", round_robin_sweeps(dir, N));
  if (fs::exists(dir / "final/play_style.json"))
    report.add_section("The agents' play (paper 6.2)", agents_play(dir));
  if (fs::exists(dir / "cross/ratings.json"))
    report.add_section("Across iterations", across_iterations(dir));
  if (opt.gif_matches > 0) {  // GIFs of the final agents
    record_final_matches(dir, cfg, opt);
    report.add_section("Final agents", final_agents(dir));
  }
  const std::string out = (dir / "report.html").string();
  write_text_atomic(out, report.html());
  return out;
}

}  // namespace foos
