// foos export AGENT --format onnx|c [--out FILE] [--name PREFIX] [--test-vectors DIR]: an agent's
// deterministic policy for a controller, as an ONNX model or a dependency-free C header
// (rl/agents/export.h, docs/export.md), and test vectors to check a port against foos.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "rl/agents/export.h"
#include "rl/files/file_io.h"

namespace foos::cli {

namespace {

struct ExportArgs {
  std::string agent, format, out, name, vectors_dir;
  ExportVectorsOptions vectors;
  bool json = false;
};

void run_export(const ExportArgs& a) {
  if (a.format != "onnx" && a.format != "c")
    throw std::invalid_argument(fmt::format(
        "{}: {}; pass --format onnx (an ONNX model) or --format c (a C header)", a.agent,
        a.format.empty() ? "no --format given" : "unknown --format '" + a.format + "'"));
  const ExportedPolicy p = load_exported_policy(a.agent);
  const bool c = a.format == "c";
  const std::string out =
      !a.out.empty()
          ? a.out
          : std::filesystem::path(a.agent).replace_extension(c ? ".h" : ".onnx").string();
  if (std::filesystem::exists(out) && std::filesystem::equivalent(out, a.agent))
    throw std::invalid_argument(
        fmt::format("--out {}: that is the checkpoint itself; pass another file", out));
  const std::string prefix = a.name.empty() ? "foos_" + p.role : a.name;
  size_t bytes = 0;
  if (c) {
    const std::string text = c_header_text(p, prefix);
    write_text_atomic(out, text);
    bytes = text.size();
  } else {
    const std::vector<uint8_t> model = onnx_model_bytes(p);
    write_file_atomic(out, model.data(), model.size());
    bytes = model.size();
  }
  std::string arch = std::to_string(p.obs_dim);
  for (const ExportedLayer& l : p.layers) arch += " -> " + std::to_string(l.out);
  nlohmann::json j = {
      {"agent", a.agent}, {"format", a.format},
      {"out", out},       {"bytes", bytes},
      {"role", p.role},   {"obs_dim", p.obs_dim},
      {"layers", arch},   {"action_space", p.multi_discrete ? "multi_discrete" : "continuous"},
      {"fma", p.fma}};
  if (c) j["prefix"] = prefix;
  if (!a.vectors_dir.empty()) {
    const ExportVectors v = make_export_vectors(a.agent, a.vectors);
    write_export_vectors(v, a.vectors_dir);
    j["test_vectors"] = {{"dir", a.vectors_dir}, {"count", v.count}};
  }
  if (a.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("wrote {}: {} of the {} ({}, {}), {} bytes\n", out,
             c ? "a C header (" + prefix + "_act)" : std::string("an ONNX model (opset 13)"),
             p.role, arch, p.multi_discrete ? "multi_discrete" : "continuous", bytes);
  if (!a.vectors_dir.empty())
    fmt::print("wrote {}: {} test vectors (obs.npy, normalized.npy, head.npy, {})\n", a.vectors_dir,
               a.vectors.count, p.multi_discrete ? "bins.npy" : "commands.npy");
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* c = app.add_subcommand(
      "export", "Export an agent's deterministic policy for a controller: ONNX or a C header");
  c->add_option("agent", a->agent, "Agent checkpoint (foos train's agent.ckpt, best.ckpt)")
      ->required();
  c->add_option("--format", a->format, "onnx (an ONNX model) or c (a dependency-free C header)");
  c->add_option("--out", a->out, "File to write; default: the checkpoint's path with .onnx or .h");
  c->add_option("--name", a->name,
                "C header: the prefix of its functions and macros (a C identifier); default "
                "foos_<role>");
  c->add_option("--test-vectors", a->vectors_dir,
                "Also write test vectors into this folder: observations of episodes the agent "
                "plays and the foos policy's outputs on them (NumPy files)");
  c->add_option("--vectors", a->vectors.count, "Test vectors: observations")
      ->check(CLI::Range(1L, 1L << 24))
      ->capture_default_str();
  c->add_option("--opponent", a->vectors.opponent,
                "Test vectors: the other rod (none, idle, random, tracker, a mixture or a "
                "checkpoint)")
      ->capture_default_str();
  c->add_option("--envs", a->vectors.envs, "Test vectors: environments stepped in lockstep")
      ->check(CLI::Range(1, 1 << 16))
      ->capture_default_str();
  c->add_option("--seed", a->vectors.seed, "Test vectors: seed")->capture_default_str();
  c->add_option("--threads", a->vectors.threads, "Test vectors: threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_flag("--json", a->json, "Print one JSON object instead of text");
  c->callback([a] { run_export(*a); });
});

}  // namespace

}  // namespace foos::cli
