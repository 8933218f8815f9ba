// foos export --format c: the policy as one dependency-free C99 / C++ header.
//
// The header computes what FrozenPolicy::act computes, operation for operation where foos's
// order is a plain one: the normaliser ((o - shift) * scale, then the clamp), the bias add,
// Eigen's rational tanh (generic_fast_tanh_float, MathFunctionsImpl.h, with its FMA or plain
// polynomial and clamp), the first-of-equals argmax, the continuous head's + 0 and clamp. Each
// matrix-vector product sums its terms in index order, fused (fmaf) when the exporting build's
// Eigen fuses: that is the order in which Eigen's GEMM micro-kernel accumulates each output
// row of its 3- and 2-packet kernels, so the hidden layers of the paper's nets equal foos's
// batched forward bit for bit; the head's few rows go through Eigen's 1-packet and remainder
// kernels, which pair even and odd terms or sum SIMD partial sums, so logits may differ in the
// last bits (docs/export.md, "What is bit-identical").
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <stdexcept>
#include <string>

#include "rl/agents/export.h"

namespace foos {

namespace {

std::string upper(std::string s) {
  for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// A float literal that reads back as exactly `v`: 9 significant digits round-trip every
// float, and C and C++ compilers round decimal literals correctly.
std::string float_literal(float v) {
  return fmt::format("{:.8e}f", v);
}

void put_array(std::string& out, const std::string& name, const std::vector<float>& v,
               const std::string& size_expr) {
  out += fmt::format("static const float {}[{}] = {{\n", name, size_expr);
  for (size_t i = 0; i < v.size(); ++i) {
    out += (i % 6 == 0) ? "    " : " ";
    out += float_literal(v[i]);
    if (i + 1 < v.size()) out += ",";
    if (i % 6 == 5 || i + 1 == v.size()) out += "\n";
  }
  out += "};\n";
}

}  // namespace

std::string c_header_text(const ExportedPolicy& p, const std::string& prefix) {
  if (!is_c_identifier(prefix))
    throw std::invalid_argument(fmt::format(
        "--name {}: not a C identifier; use letters, digits and _ (not first a digit)", prefix));
  if (p.layers.empty()) throw std::invalid_argument(p.source + ": the agent has no actor layers");
  const std::string P = prefix, M = upper(prefix);
  const int L = int(p.layers.size());
  const int A = p.action_dims;
  std::string o;
  o.reserve(size_t(p.max_width()) * size_t(p.max_width()) * 20 * size_t(L) + 16384);

  // ---- what it is and how to use it
  std::string arch = std::to_string(p.obs_dim);
  for (const ExportedLayer& l : p.layers) arch += " -> " + std::to_string(l.out);
  std::string channels;
  for (const std::string& c : p.channels) channels += (channels.empty() ? "" : ", ") + c;
  o += fmt::format("/* The deterministic policy of the {} agent\n", p.role);
  o += fmt::format(" *   {}\n", p.source);
  o += fmt::format(" *   (SHA-256 {})\n", p.source_sha256);
  o += " * exported by `foos export --format c` (docs/export.md). Dependency-free C99 and C++.\n";
  o += " *\n";
  o += fmt::format(" * Observation: {} floats, the channels [{}]\n", p.obs_dim, channels);
  o += " * as the simulator writes them, raw (the normaliser is applied here).\n";
  o += " * Network: " + arch + (L > 1 ? " (tanh hidden)" : "") + ".\n";
  if (p.multi_discrete) {
    o += fmt::format(
        " * Action: {} bins per axis (lateral, angular); {}_act writes the argmax bin of each\n"
        " * axis and {}_command(bin) is its velocity command in [-1, 1], (bin - c) / c with\n"
        " * c = (bins - 1) / 2, to be scaled by the axis's speed limit of the table.\n",
        p.nvec.empty() ? 0 : p.nvec[0], P, P);
  } else {
    o += fmt::format(
        " * Action: {} commands in [-1, 1] (lateral, angular), the Gaussian's mean clipped;\n"
        " * each is a velocity command to be scaled by the axis's speed limit of the table.\n",
        A);
  }
  o += " *\n";
  o += fmt::format(" *     float obs[{}_OBS_DIM];\n", M);
  if (p.multi_discrete)
    o += fmt::format(" *     int32_t bins[{}_ACTION_DIMS];\n *     {}_act(obs, bins);\n", M, P);
  else
    o += fmt::format(" *     float command[{}_ACTION_DIMS];\n *     {}_act(obs, command);\n", M, P);
  o += " *\n";
  o += " * Numbers as foos's: do not compile with -ffast-math (nor -Ofast), and pass\n";
  o += " * -ffp-contract=off to GCC in its GNU modes (its default there fuses a * b + c). Link\n";
  o += " * with -lm where fmaf is not an instruction. The stack holds 2 x MAX_WIDTH floats. */\n";
  o += fmt::format("#ifndef {}_H\n#define {}_H\n\n", M, M);
  o += "#include <math.h>\n#include <stdint.h>\n\n";
  o += fmt::format("#define {}_OBS_DIM {}\n", M, p.obs_dim);
  o += fmt::format("#define {}_HEAD_OUTPUTS {}\n", M, p.head_outputs());
  o += fmt::format("#define {}_ACTION_DIMS {}\n", M, A);
  if (p.multi_discrete) o += fmt::format("#define {}_BINS {}\n", M, p.nvec.empty() ? 0 : p.nvec[0]);
  o += fmt::format("#define {}_MAX_WIDTH {}\n", M, p.max_width());
  o += fmt::format(
      "/* 1: multiply-adds fused (fmaf), as the foos build that exported this header computes\n"
      " * them (Eigen with FMA); 0: a multiply and an add, as a foos build without FMA. */\n"
      "#ifndef {}_FMA\n#define {}_FMA {}\n#endif\n\n",
      M, M, p.fma ? 1 : 0);

  // ---- the weights
  if (p.obs_norm) {
    o += "/* x = clamp((obs - shift) * scale, -clip, clip), the frozen observation normaliser */\n";
    put_array(o, P + "_obs_shift", p.obs_shift, M + "_OBS_DIM");
    put_array(o, P + "_obs_scale", p.obs_scale, M + "_OBS_DIM");
    o += fmt::format("#define {}_OBS_CLIP ({})\n\n", M, float_literal(p.obs_clip));
  } else {
    o += "/* the agent was trained without observation normalisation: x = obs */\n\n";
  }
  for (int l = 0; l < L; ++l) {
    const ExportedLayer& e = p.layers[size_t(l)];
    o += fmt::format("/* actor.{}: {} x {}{} */\n", l, e.out, e.in,
                     l + 1 < L ? ", tanh" : ", the head");
    put_array(o, fmt::format("{}_actor_{}_weight", P, l), e.weight,
              fmt::format("{} * {}", e.out, e.in));
    put_array(o, fmt::format("{}_actor_{}_bias", P, l), e.bias, std::to_string(e.out));
    o += "\n";
  }

  // ---- the arithmetic
  o += fmt::format(
      "static inline float {0}_madd(float a, float b, float c) {{\n"
      "#if {1}_FMA\n"
      "  return fmaf(a, b, c);\n"
      "#else\n"
      "  const float ab = a * b;\n"
      "  return ab + c;\n"
      "#endif\n"
      "}}\n\n",
      P, M);
  o += fmt::format(
      "/* tanh as foos's Eigen evaluates it (generic_fast_tanh_float): a 13/6-degree rational\n"
      " * function on the input clamped to +/-c, and x itself below 0.0004. */\n"
      "static inline float {0}_tanh(float v) {{\n"
      "#if {1}_FMA\n"
      "  const float c = 7.99881172180175781f;\n"
      "#else\n"
      "  const float c = 7.90531110763549805f;\n"
      "#endif\n"
      "  float x = v > c ? c : v;\n"
      "  x = x < -c ? -c : x;\n"
      "  if (fabsf(v) < 0.0004f) return x;\n"
      "  {{\n"
      "    const float x2 = x * x;\n"
      "    float p = {0}_madd(x2, -2.76076847742355e-16f, 2.00018790482477e-13f);\n"
      "    float q;\n"
      "    p = {0}_madd(x2, p, -8.60467152213735e-11f);\n"
      "    p = {0}_madd(x2, p, 5.12229709037114e-08f);\n"
      "    p = {0}_madd(x2, p, 1.48572235717979e-05f);\n"
      "    p = {0}_madd(x2, p, 6.37261928875436e-04f);\n"
      "    p = {0}_madd(x2, p, 4.89352455891786e-03f);\n"
      "    p = x * p;\n"
      "    q = {0}_madd(x2, 1.19825839466702e-06f, 1.18534705686654e-04f);\n"
      "    q = {0}_madd(x2, q, 2.26843463243900e-03f);\n"
      "    q = {0}_madd(x2, q, 4.89352518554385e-03f);\n"
      "    return p / q;\n"
      "  }}\n"
      "}}\n\n",
      P, M);
  o += fmt::format(
      "/* y = W x + b ([out][in] row-major W), each sum in index order; tanh when hidden.\n"
      " * Four rows at a time: four independent chains of multiply-adds, the same sums. */\n"
      "static inline void {0}_layer(const float* w, const float* b, int in, int out,\n"
      "                              const float* x, float* y, int hidden) {{\n"
      "  int i = 0, k;\n"
      "  for (; i + 4 <= out; i += 4) {{\n"
      "    const float *w0 = w + (long)i * in, *w1 = w0 + in, *w2 = w1 + in, *w3 = w2 + in;\n"
      "    float a0 = 0.0f, a1 = 0.0f, a2 = 0.0f, a3 = 0.0f;\n"
      "    for (k = 0; k < in; ++k) {{\n"
      "      a0 = {0}_madd(w0[k], x[k], a0);\n"
      "      a1 = {0}_madd(w1[k], x[k], a1);\n"
      "      a2 = {0}_madd(w2[k], x[k], a2);\n"
      "      a3 = {0}_madd(w3[k], x[k], a3);\n"
      "    }}\n"
      "    a0 = a0 + b[i];\n"
      "    a1 = a1 + b[i + 1];\n"
      "    a2 = a2 + b[i + 2];\n"
      "    a3 = a3 + b[i + 3];\n"
      "    y[i] = hidden ? {0}_tanh(a0) : a0;\n"
      "    y[i + 1] = hidden ? {0}_tanh(a1) : a1;\n"
      "    y[i + 2] = hidden ? {0}_tanh(a2) : a2;\n"
      "    y[i + 3] = hidden ? {0}_tanh(a3) : a3;\n"
      "  }}\n"
      "  for (; i < out; ++i) {{\n"
      "    const float* wi = w + (long)i * in;\n"
      "    float acc = 0.0f;\n"
      "    for (k = 0; k < in; ++k) acc = {0}_madd(wi[k], x[k], acc);\n"
      "    acc = acc + b[i];\n"
      "    y[i] = hidden ? {0}_tanh(acc) : acc;\n"
      "  }}\n"
      "}}\n\n",
      P);
  o += fmt::format(
      "/* The normalised observation x[{1}_OBS_DIM] of a raw one. */\n"
      "static inline void {0}_normalize(const float* obs, float* x) {{\n"
      "  int d;\n",
      P, M);
  if (p.obs_norm)
    o += fmt::format(
        "  for (d = 0; d < {1}_OBS_DIM; ++d) {{\n"
        "    const float v = (obs[d] - {0}_obs_shift[d]) * {0}_obs_scale[d];\n"
        "    x[d] = v < -{1}_OBS_CLIP ? -{1}_OBS_CLIP : ({1}_OBS_CLIP < v ? {1}_OBS_CLIP : v);\n"
        "  }}\n",
        P, M);
  else
    o += fmt::format("  for (d = 0; d < {}_OBS_DIM; ++d) x[d] = obs[d];\n", M);
  o += "}\n\n";
  o += fmt::format(
      "/* The head's outputs ({2}) for a raw observation. */\n"
      "static inline void {0}_forward(const float* obs, float* head) {{\n"
      "  float a[{1}_MAX_WIDTH], b[{1}_MAX_WIDTH];\n"
      "  {0}_normalize(obs, a);\n",
      P, M, p.multi_discrete ? "logits, axis after axis" : "the Gaussian's means");
  for (int l = 0; l < L; ++l) {
    const ExportedLayer& e = p.layers[size_t(l)];
    const char* in = l % 2 == 0 ? "a" : "b";
    const std::string out = l + 1 == L ? "head" : (l % 2 == 0 ? "b" : "a");
    o += fmt::format(
        "  {0}_layer({0}_actor_{1}_weight, {0}_actor_{1}_bias, {2}, {3}, {4}, {5}, {6});\n", P, l,
        e.in, e.out, in, out, l + 1 < L ? 1 : 0);
  }
  o += "}\n\n";
  if (p.multi_discrete) {
    o += fmt::format(
        "/* The action for a raw observation: per axis the first bin of the largest logit. */\n"
        "static inline void {0}_act(const float* obs, int32_t* bins) {{\n"
        "  float z[{1}_HEAD_OUTPUTS];\n"
        "  int d, i, first = 0;\n"
        "  static const int nvec[{1}_ACTION_DIMS] = {{",
        P, M);
    for (size_t d = 0; d < p.nvec.size(); ++d) o += (d ? ", " : "") + std::to_string(p.nvec[d]);
    o += fmt::format(
        "}};\n"
        "  {0}_forward(obs, z);\n"
        "  for (d = 0; d < {1}_ACTION_DIMS; ++d) {{\n"
        "    int best = 0;\n"
        "    for (i = 1; i < nvec[d]; ++i)\n"
        "      if (z[first + i] > z[first + best]) best = i;\n"
        "    bins[d] = best;\n"
        "    first += nvec[d];\n"
        "  }}\n"
        "}}\n\n"
        "/* Bin -> velocity command in [-1, 1], as the simulator converts it. */\n"
        "static inline float {0}_command(int32_t bin) {{\n"
        "  const int32_t c = ({1}_BINS - 1) / 2;\n"
        "  return (float)(bin - c) / (float)c;\n"
        "}}\n\n",
        P, M);
  } else {
    o += fmt::format(
        "/* The action for a raw observation: the Gaussian's mean (+ 0, as foos adds the\n"
        " * deterministic noise), clipped to [-1, 1]. */\n"
        "static inline void {0}_act(const float* obs, float* command) {{\n"
        "  float z[{1}_HEAD_OUTPUTS];\n"
        "  int d;\n"
        "  {0}_forward(obs, z);\n"
        "  for (d = 0; d < {1}_ACTION_DIMS; ++d) {{\n"
        "    const float m = z[d] + 0.0f;\n"
        "    command[d] = m < -1.0f ? -1.0f : (1.0f < m ? 1.0f : m);\n"
        "  }}\n"
        "}}\n\n",
        P, M);
  }
  o += fmt::format("#endif /* {}_H */\n", M);
  return o;
}

}  // namespace foos
