// foos export end to end: the C header compiled as C99 (cc) and as C++ (c++) acts as the foos
// policy on 10 000 observations of episodes the agent plays (foos export --test-vectors), the
// errors name the file and the fix, and foos bench export runs and checks its driver's
// actions. The ONNX model is checked in tests/python/test_export.py (onnx.checker and a NumPy
// evaluator of its nodes).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <vector>

#include "engine/env.h"
#include "rl/agents/agent.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/export.h"
#include "rl/agents/policy.h"
#include "rl/files/checkpoint_io.h"
#include "tests/file_text.h"

namespace foos {
namespace {

namespace fs = std::filesystem;
using test::read_file_text;

// A per-process folder (ctest runs the tests in parallel), removed at the end.
struct TmpDir {
  fs::path path;
  explicit TmpDir(const std::string& name)
      : path(fs::temp_directory_path() /
             ("foos_export_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TmpDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

int run(const std::string& cmd, std::string* output, const std::string& log) {
  const int rc = std::system((cmd + " > " + log + " 2>&1").c_str());
  if (output) *output = read_file_text(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

int run_foos(const std::string& args, std::string* output, const TmpDir& dir) {
  return run(std::string(FOOS_BIN) + " " + args, output, dir / "foos.log");
}

struct AgentShape {
  Role role = Role::striker;
  Task task = Task::striker;
  ActionSpace action_space = ActionSpace::multi_discrete;
  std::vector<int> layers = {128, 128};
};

// An agent as training leaves one, without the training: the paper's [128, 128] actor, the
// observation normaliser's statistics from observations of tracker-against-tracker episodes
// (so the normalisation is not the identity), and the head's weights scaled up from SB3's
// 0.01 gain so that its logits have a trained agent's spread (a few units). Saved as an
// ordinary checkpoint with its table config, so foos export and foos play read it.
std::string write_agent(const AgentShape& s, const std::string& path, uint64_t seed) {
  EnvConfig cfg;
  cfg.task = s.task;
  cfg.action_space = s.action_space;
  cfg.goalkeeper_present = true;
  BatchEnv env(cfg, 64, seed, 1);
  AgentSpec spec;
  spec.role = role_name(s.role);
  for (Channel c : cfg.effective_channels()) spec.channels.push_back(channel_name(c));
  spec.net.obs_dim = env.obs_dim(s.role);
  spec.net.head = s.action_space == ActionSpace::multi_discrete ? HeadKind::multi_discrete
                                                                : HeadKind::continuous;
  spec.net.actor_layers = spec.net.critic_layers = s.layers;
  Agent agent(spec, seed);
  ScriptedPolicy striker(ScriptedKind::tracker, seed), keeper(ScriptedKind::tracker, seed + 1);
  EpisodeRunner runner(env,
                       {Match(0, 64).set(Role::striker, &striker).set(Role::goalkeeper, &keeper)});
  // scripted policies read the state, so the runner keeps no observations: write them here
  std::vector<float> obs(size_t(64) * size_t(spec.net.obs_dim));
  for (int step = 0; step < 300; ++step) {
    env.write_observations(s.role, obs.data());
    agent.obs_norm.update(obs.data(), 64);
    runner.play_step();
  }
  const auto& head = agent.net.actor().layers().back();
  for (std::ptrdiff_t i = head.w; i < head.w + std::ptrdiff_t(head.in) * head.out; ++i)
    agent.net.params[size_t(i)] *= 150.0f;
  save_agent_checkpoint(to_checkpoint(agent, "", config_to_json(cfg)), path);
  return path;
}

template <class T>
std::vector<T> read_npy(const std::string& path, int* rows, int* cols) {
  const std::string b = read_file_text(path);
  EXPECT_EQ(b.substr(1, 5), "NUMPY") << path;
  const size_t hlen = uint8_t(b[8]) | size_t(uint8_t(b[9])) << 8;
  const std::string header = b.substr(10, hlen);
  EXPECT_EQ((10 + hlen) % 64, 0u) << header;
  EXPECT_NE(header.find(sizeof(T) == 4 && std::is_integral_v<T> ? "'<i4'" : "'<f4'"),
            std::string::npos)
      << header;
  const size_t open = header.find("'shape': (");
  *rows = std::stoi(header.substr(open + 10));
  *cols = std::stoi(header.substr(header.find(',', open + 10) + 1));
  std::vector<T> v(size_t(*rows) * size_t(*cols));
  EXPECT_EQ(b.size(), 10 + hlen + v.size() * sizeof(T)) << path;
  std::memcpy(v.data(), b.data() + 10 + hlen, std::min(v.size() * sizeof(T), b.size() - 10 - hlen));
  return v;
}

template <class T>
std::vector<T> read_raw(const std::string& path, size_t n) {
  const std::string b = read_file_text(path);
  EXPECT_EQ(b.size(), n * sizeof(T)) << path;
  std::vector<T> v(n);
  std::memcpy(v.data(), b.data(), std::min(b.size(), n * sizeof(T)));
  return v;
}

// A driver valid as C99 and as C++: reads obs.npy, writes the header's normalised
// observations, head outputs and actions as raw little-endian files.
std::string driver_source(const std::string& header, const std::string& P, bool bins) {
  const std::string M = [&] {
    std::string m = P;
    for (char& c : m) c = char(std::toupper(static_cast<unsigned char>(c)));
    return m;
  }();
  std::string s = "#include <stdio.h>\n#include <stdlib.h>\n#include \"" + header + "\"\n";
  s += "#define D " + M + "_OBS_DIM\n#define H " + M + "_HEAD_OUTPUTS\n#define A " + M +
       "_ACTION_DIMS\n";
  s += std::string("typedef ") + (bins ? "int32_t" : "float") + " action_t;\n";
  s += R"(
static long load(const char* path, float** obs) {
  FILE* f = fopen(path, "rb");
  unsigned char pre[10];
  long size, n;
  if (!f || fread(pre, 1, 10, f) != 10) return -1;
  fseek(f, 0, SEEK_END);
  size = ftell(f);
  n = (size - 10 - (pre[8] | pre[9] << 8)) / (long)(sizeof(float) * D);
  fseek(f, 10 + (pre[8] | pre[9] << 8), SEEK_SET);
  *obs = (float*)malloc(sizeof(float) * (size_t)(n * D));
  if (!*obs || fread(*obs, sizeof(float), (size_t)(n * D), f) != (size_t)(n * D)) return -1;
  fclose(f);
  return n;
}
int main(int argc, char** argv) {
  float* obs = 0;
  long i, n;
  FILE *fx, *fh, *fa;
  if (argc != 3) return 2;
  n = load(argv[1], &obs);
  if (n < 1) return 3;
  {
    char name[4096];
    sprintf(name, "%s.normalized", argv[2]);
    fx = fopen(name, "wb");
    sprintf(name, "%s.head", argv[2]);
    fh = fopen(name, "wb");
    sprintf(name, "%s.actions", argv[2]);
    fa = fopen(name, "wb");
  }
  if (!fx || !fh || !fa) return 4;
  for (i = 0; i < n; ++i) {
    float x[D], h[H];
    action_t a[A];
)";
  s += "    " + P + "_normalize(obs + i * D, x);\n";
  s += "    " + P + "_forward(obs + i * D, h);\n";
  s += "    " + P + "_act(obs + i * D, a);\n";
  s += R"(    fwrite(x, sizeof x, 1, fx);
    fwrite(h, sizeof h, 1, fh);
    fwrite(a, sizeof a, 1, fa);
  }
  fclose(fx);
  fclose(fh);
  fclose(fa);
  free(obs);
  printf("%ld\n", n);
  return 0;
}
)";
  return s;
}

// foos export --format c with test vectors, the header compiled by `compiler` into the driver,
// and the driver run on the vectors.
struct CRun {
  int n = 0, obs_dim = 0, heads = 0, axes = 0;
  std::vector<float> obs, want_x, want_head, got_x, got_head, want_commands, got_commands;
  std::vector<int32_t> want_bins, got_bins;
};

CRun export_and_run_c(const std::string& ckpt, const TmpDir& dir, const std::string& compiler,
                      bool bins, long vectors = 10000) {
  CRun r;
  std::string out;
  const std::string vec = dir / "vectors";
  EXPECT_EQ(run_foos("export " + ckpt + " --format c --out " + (dir / "policy.h") +
                         " --name policy --test-vectors " + vec + " --vectors " +
                         std::to_string(vectors) + " --threads 1",
                     &out, dir),
            0)
      << out;
  std::ofstream(dir / "driver.c") << driver_source(dir / "policy.h", "policy", bins);
  const std::string exe = dir / "driver";
  EXPECT_EQ(run(compiler + " -O2 -march=native -ffp-contract=off -Wall -Wextra -pedantic -Werror " +
                    (dir / "driver.c") + " -o " + exe + " -lm",
                &out, dir / "cc.log"),
            0)
      << compiler << ":\n"
      << out;
  EXPECT_EQ(run(exe + " " + vec + "/obs.npy " + (dir / "out"), &out, dir / "driver.log"), 0) << out;
  int rows = 0, cols = 0;
  r.obs = read_npy<float>(vec + "/obs.npy", &r.n, &r.obs_dim);
  r.want_x = read_npy<float>(vec + "/normalized.npy", &rows, &cols);
  r.want_head = read_npy<float>(vec + "/head.npy", &rows, &r.heads);
  if (bins)
    r.want_bins = read_npy<int32_t>(vec + "/bins.npy", &rows, &r.axes);
  else
    r.want_commands = read_npy<float>(vec + "/commands.npy", &rows, &r.axes);
  EXPECT_EQ(r.n, vectors);
  const size_t n = size_t(r.n);
  r.got_x = read_raw<float>(dir / "out.normalized", n * size_t(r.obs_dim));
  r.got_head = read_raw<float>(dir / "out.head", n * size_t(r.heads));
  if (bins)
    r.got_bins = read_raw<int32_t>(dir / "out.actions", n * size_t(r.axes));
  else
    r.got_commands = read_raw<float>(dir / "out.actions", n * size_t(r.axes));
  return r;
}

size_t bit_equal(const std::vector<float>& a, const std::vector<float>& b) {
  size_t same = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    same += std::memcmp(&a[i], &b[i], sizeof(float)) == 0;
  return same;
}

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    m = std::max(m, std::abs(double(a[i]) - double(b[i])));
  return m;
}

double max_abs(const std::vector<float>& a) {
  double m = 0;
  for (float v : a) m = std::max(m, std::abs(double(v)));
  return m;
}

// Rows whose actions equal, row by row.
template <class T>
int equal_rows(const std::vector<T>& a, const std::vector<T>& b, int axes) {
  int same = 0;
  for (size_t i = 0; i + size_t(axes) <= std::min(a.size(), b.size()); i += size_t(axes))
    same += std::equal(a.begin() + std::ptrdiff_t(i), a.begin() + std::ptrdiff_t(i) + axes,
                       b.begin() + std::ptrdiff_t(i),
                       [](T x, T y) { return std::memcmp(&x, &y, sizeof(T)) == 0; });
  return same;
}

// ---- the C header against the foos policy --------------------------------------------------

TEST(CExport, ActsAsThePolicyOn10000ObservationsAsC99) {
  TmpDir dir("c99");
  const std::string ckpt = write_agent({}, dir / "striker.ckpt", 7);
  const CRun r = export_and_run_c(ckpt, dir, "cc -std=c99", true);
  ASSERT_EQ(r.n, 10000);
  // the normaliser's floats are foos's, bit for bit
  EXPECT_EQ(bit_equal(r.got_x, r.want_x), r.want_x.size());
  // the actions: every bin of every observation
  EXPECT_EQ(equal_rows(r.got_bins, r.want_bins, r.axes), r.n);
  // the logits: within the rounding of a different summation order in Eigen's head kernel
  const double diff = max_abs_diff(r.got_head, r.want_head);
  EXPECT_LE(diff, 1e-5 * std::max(1.0, max_abs(r.want_head)));
  std::cout << "C99: actions equal on " << equal_rows(r.got_bins, r.want_bins, r.axes) << " of "
            << r.n << " observations; logits bit-identical " << bit_equal(r.got_head, r.want_head)
            << " of " << r.want_head.size() << ", max |difference| " << diff << " (largest logit "
            << max_abs(r.want_head) << ")\n";

  // foos's own single-observation call (a GEMV in Eigen, another order again): its actions
  Agent agent = from_checkpoint(load_agent_checkpoint(ckpt), ckpt);
  FrozenPolicy one(agent, 0, true);
  std::vector<int32_t> single(r.want_bins.size());
  for (int i = 0; i < r.n; ++i)
    one.act(r.obs.data() + size_t(i) * size_t(r.obs_dim), 1, single.data() + size_t(i) * 2,
            nullptr);
  std::cout << "foos one observation at a time: actions equal to the batch's on "
            << equal_rows(single, r.want_bins, r.axes) << ", to the header's on "
            << equal_rows(single, r.got_bins, r.axes) << " of " << r.n << "\n";
}

TEST(CExport, ActsAsThePolicyAsCxxAndAGoalkeeper) {
  TmpDir dir("cxx");
  AgentShape s;
  s.role = Role::goalkeeper;
  s.task = Task::game;
  const std::string ckpt = write_agent(s, dir / "goalkeeper.ckpt", 11);
  const CRun r = export_and_run_c(ckpt, dir, "c++ -x c++ -std=c++11", true, 4000);
  EXPECT_EQ(bit_equal(r.got_x, r.want_x), r.want_x.size());
  EXPECT_EQ(equal_rows(r.got_bins, r.want_bins, r.axes), r.n);
  EXPECT_LE(max_abs_diff(r.got_head, r.want_head), 1e-5 * std::max(1.0, max_abs(r.want_head)));
}

TEST(CExport, ContinuousCommandsWithinRounding) {
  TmpDir dir("cont");
  AgentShape s;
  s.action_space = ActionSpace::continuous;
  const std::string ckpt = write_agent(s, dir / "striker.ckpt", 5);
  const CRun r = export_and_run_c(ckpt, dir, "cc -std=c99", false);
  ASSERT_EQ(r.n, 10000);
  EXPECT_EQ(bit_equal(r.got_x, r.want_x), r.want_x.size());
  const double diff = max_abs_diff(r.got_commands, r.want_commands);
  EXPECT_LE(diff, 1e-5);
  std::cout << "continuous: commands bit-identical on "
            << equal_rows(r.got_commands, r.want_commands, r.axes) << " of " << r.n
            << " observations, max |difference| " << diff << "\n";
}

TEST(CExport, TwoHeadersInOneTranslationUnit) {
  TmpDir dir("two");
  AgentShape gk;
  gk.role = Role::goalkeeper;
  gk.task = Task::game;
  AgentShape st;
  st.task = Task::game;
  st.layers = {64};
  std::string out;
  ASSERT_EQ(run_foos("export " + write_agent(st, dir / "s.ckpt", 1) + " --format c", &out, dir), 0)
      << out;
  ASSERT_EQ(run_foos("export " + write_agent(gk, dir / "g.ckpt", 2) + " --format c", &out, dir), 0)
      << out;
  // the default names: next to the checkpoint, prefixed by the role
  ASSERT_TRUE(fs::exists(dir / "s.h"));
  std::ofstream(dir / "both.c")
      << "#include \"s.h\"\n#include \"g.h\"\n#include \"s.h\"\n"
         "int main(void) {\n"
         "  float o[FOOS_STRIKER_OBS_DIM] = {0};\n"
         "  float g[FOOS_GOALKEEPER_OBS_DIM] = {0};\n"
         "  int32_t a[2], b[2];\n"
         "  foos_striker_act(o, a);\n"
         "  foos_goalkeeper_act(g, b);\n"
         "  return (a[0] < 0 || b[0] < 0 || foos_striker_command(5) != 0.0f);\n"
         "}\n";
  for (const char* cc : {"cc -std=c99", "c++ -x c++ -std=c++17", "clang -std=c11"}) {
    EXPECT_EQ(
        run(std::string(cc) + " -I " + dir.path.string() + " -O1 -Wall -Wextra -pedantic -Werror " +
                (dir / "both.c") + " -o " + (dir / "both") + " -lm && " + (dir / "both"),
            &out, dir / "cc.log"),
        0)
        << cc << ":\n"
        << out;
  }
}

// ---- errors ---------------------------------------------------------------------------------

TEST(Export, ErrorsNameTheFileAndTheFix) {
  TmpDir dir("errors");
  std::string out;
  const std::string missing = dir / "missing.ckpt";
  EXPECT_EQ(run_foos("export " + missing + " --format c", &out, dir), 2);
  EXPECT_NE(out.find(missing), std::string::npos) << out;
  EXPECT_NE(out.find("check the path"), std::string::npos) << out;

  std::ofstream(dir / "foreign.ckpt") << "this is not a checkpoint, just some text";
  EXPECT_EQ(run_foos("export " + (dir / "foreign.ckpt") + " --format onnx", &out, dir), 2);
  EXPECT_NE(out.find(dir / "foreign.ckpt"), std::string::npos) << out;
  EXPECT_NE(out.find("not a foos checkpoint"), std::string::npos) << out;

  const std::string good = write_agent({}, dir / "good.ckpt", 3);
  std::string bytes = read_file_text(good);
  std::ofstream(dir / "truncated.ckpt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_EQ(run_foos("export " + (dir / "truncated.ckpt") + " --format c", &out, dir), 2);
  EXPECT_NE(out.find(dir / "truncated.ckpt"), std::string::npos) << out;
  EXPECT_NE(out.find("corrupted or truncated"), std::string::npos) << out;

  EXPECT_EQ(run_foos("export " + good + " --format tflite", &out, dir), 2);
  EXPECT_NE(out.find(good), std::string::npos) << out;
  EXPECT_NE(out.find("unknown --format 'tflite'"), std::string::npos) << out;
  EXPECT_NE(out.find("--format onnx"), std::string::npos) << out;
  EXPECT_EQ(run_foos("export " + good, &out, dir), 2);
  EXPECT_NE(out.find("no --format given"), std::string::npos) << out;

  EXPECT_EQ(run_foos("export " + good + " --format c --name 9lives", &out, dir), 2);
  EXPECT_NE(out.find("not a C identifier"), std::string::npos) << out;
  EXPECT_EQ(run_foos("export " + good + " --format c --out " + good, &out, dir), 2);
  EXPECT_NE(out.find("the checkpoint itself"), std::string::npos) << out;
  // nothing was written by the failures, and no temporary file is left
  for (const auto& e : fs::directory_iterator(dir.path))
    EXPECT_TRUE(e.path().extension() == ".ckpt" || e.path().extension() == ".log") << e.path();
}

TEST(Export, OnnxFileIsAModelProto) {
  TmpDir dir("onnx");
  const std::string good = write_agent({}, dir / "good.ckpt", 3);
  std::string out;
  ASSERT_EQ(run_foos("export " + good + " --format onnx --json", &out, dir), 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["out"], dir / "good.onnx");
  const std::string b = read_file_text(dir / "good.onnx");
  EXPECT_EQ(b.size(), j["bytes"].get<size_t>());
  // field 1 (ir_version) = 7, then field 2 (producer_name), as onnx.proto numbers them
  ASSERT_GT(b.size(), 4u);
  EXPECT_EQ(uint8_t(b[0]), 0x08);
  EXPECT_EQ(uint8_t(b[1]), 7);
  EXPECT_EQ(uint8_t(b[2]), 0x12);
  // every weight is in it as raw little-endian floats (about 4 bytes per parameter)
  EXPECT_GT(b.size(), size_t(4 * (128 * 128 + 128 * 22)));
}

// ---- foos bench export ----------------------------------------------------------------------

TEST(Export, BenchCompilesTheHeaderAndChecksItsActions) {
  TmpDir dir("bench");
  std::string out;
  ASSERT_EQ(run_foos("bench export --calls 2000 --observations 200 --json", &out, dir), 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out.substr(out.find('{')));
  EXPECT_EQ(j["observations"], 200);
  EXPECT_EQ(j["agree"], 200);
  EXPECT_EQ(j["calls"], 2000);
  EXPECT_GT(j["median_us"].get<double>(), 0);
}

}  // namespace
}  // namespace foos
