// foos export --format onnx: the policy as an ONNX ModelProto, written straight in protobuf's
// wire format (onnx/onnx.proto's field numbers; no protobuf library): every message is a
// sequence of (field << 3 | wire type) keys, each followed by a varint (type 0), a
// length-prefixed byte string or sub-message (type 2) or 4 little-endian bytes (type 5).
//
// The graph (opset 13), one node per operation of FrozenPolicy::act:
//   observation -> Sub(obs_shift) -> Mul(obs_scale) -> Clip(-clip, clip)        (the normaliser)
//   -> Gemm(actor.l.weight, actor.l.bias, transB) -> Tanh  ...  -> Gemm -> head
//   multi_discrete: Slice(head, axis d's logits) -> ArgMax(keepdims) ... -> Concat -> bins
//   continuous:     Clip(head, -1, 1) -> command
#include <fmt/format.h>

#include <cstring>
#include <string>
#include <string_view>

#include "rl/agents/export.h"

namespace foos {

namespace {

// One protobuf message being written.
class Pb {
 public:
  Pb& varint(int field, uint64_t v) {
    key(field, 0);
    put_varint(v);
    return *this;
  }
  Pb& bytes(int field, std::string_view b) {
    key(field, 2);
    put_varint(b.size());
    buf_.append(b);
    return *this;
  }
  Pb& message(int field, const Pb& m) { return bytes(field, m.buf_); }
  Pb& fixed32(int field, float f) {
    key(field, 5);
    uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int i = 0; i < 4; ++i) buf_.push_back(char((u >> (8 * i)) & 0xff));
    return *this;
  }
  const std::string& str() const { return buf_; }

 private:
  void key(int field, int wire) { put_varint(uint64_t(field) << 3 | uint64_t(wire)); }
  void put_varint(uint64_t v) {
    while (v >= 0x80) {
      buf_.push_back(char((v & 0x7f) | 0x80));
      v >>= 7;
    }
    buf_.push_back(char(v));
  }
  std::string buf_;
};

// onnx.proto: TensorProto.DataType and AttributeProto.AttributeType
constexpr int kFloat = 1, kInt64 = 7;
constexpr int kAttrInt = 2;

// TensorProto: dims 1, data_type 2, name 8, raw_data 9 (little-endian, as this machine)
Pb tensor(const std::string& name, const std::vector<int64_t>& dims, int type, const void* data,
          size_t bytes) {
  Pb t;
  for (int64_t d : dims) t.varint(1, uint64_t(d));
  t.varint(2, uint64_t(type));
  t.bytes(8, name);
  t.bytes(9, std::string_view(static_cast<const char*>(data), bytes));
  return t;
}
Pb float_tensor(const std::string& name, const std::vector<int64_t>& dims,
                const std::vector<float>& v) {
  return tensor(name, dims, kFloat, v.data(), v.size() * sizeof(float));
}
Pb int64_tensor(const std::string& name, const std::vector<int64_t>& v) {
  return tensor(name, {int64_t(v.size())}, kInt64, v.data(), v.size() * sizeof(int64_t));
}

// ValueInfoProto {name 1, type 2: TypeProto {tensor_type 1: {elem_type 1, shape 2:
// TensorShapeProto {dim 1: {dim_value 1 | dim_param 2}}}}}; a dim of -1 is "batch".
Pb value_info(const std::string& name, int type, const std::vector<int64_t>& dims) {
  Pb shape;
  for (int64_t d : dims) {
    Pb dim;
    if (d < 0)
      dim.bytes(2, "batch");
    else
      dim.varint(1, uint64_t(d));
    shape.message(1, dim);
  }
  Pb tt;
  tt.varint(1, uint64_t(type)).message(2, shape);
  Pb tp;
  tp.message(1, tt);
  Pb vi;
  vi.bytes(1, name).message(2, tp);
  return vi;
}

// AttributeProto {name 1, i 3, type 20}
Pb int_attr(const std::string& name, int64_t v) {
  Pb a;
  a.bytes(1, name).varint(3, uint64_t(v)).varint(20, kAttrInt);
  return a;
}

// NodeProto {input 1, output 2, name 3, op_type 4, attribute 5}
Pb node(const std::string& op, const std::vector<std::string>& in, const std::string& out,
        const std::vector<Pb>& attrs = {}) {
  Pb n;
  for (const std::string& i : in) n.bytes(1, i);
  n.bytes(2, out).bytes(3, out).bytes(4, op);
  for (const Pb& a : attrs) n.message(5, a);
  return n;
}

}  // namespace

std::vector<uint8_t> onnx_model_bytes(const ExportedPolicy& p) {
  if (p.layers.empty()) throw std::invalid_argument(p.source + ": the agent has no actor layers");
  // GraphProto: node 1, name 2, initializer 5, doc_string 10, input 11, output 12
  Pb g;
  std::vector<Pb> inits;
  std::string x = "observation";
  if (p.obs_norm) {
    const int64_t D = p.obs_dim;
    inits.push_back(float_tensor("obs_shift", {D}, p.obs_shift));
    inits.push_back(float_tensor("obs_scale", {D}, p.obs_scale));
    inits.push_back(float_tensor("obs_clip_low", {}, {-p.obs_clip}));
    inits.push_back(float_tensor("obs_clip_high", {}, {p.obs_clip}));
    g.message(1, node("Sub", {x, "obs_shift"}, "obs_centred"));
    g.message(1, node("Mul", {"obs_centred", "obs_scale"}, "obs_scaled"));
    g.message(1, node("Clip", {"obs_scaled", "obs_clip_low", "obs_clip_high"}, "normalized"));
    x = "normalized";
  }
  const int L = int(p.layers.size());
  for (int l = 0; l < L; ++l) {
    const ExportedLayer& e = p.layers[size_t(l)];
    const std::string w = fmt::format("actor.{}.weight", l), b = fmt::format("actor.{}.bias", l);
    inits.push_back(float_tensor(w, {e.out, e.in}, e.weight));
    inits.push_back(float_tensor(b, {e.out}, e.bias));
    const std::string lin = l + 1 == L ? "head" : fmt::format("actor.{}.linear", l);
    g.message(1, node("Gemm", {x, w, b}, lin, {int_attr("transB", 1)}));
    x = lin;
    if (l + 1 < L) {
      x = fmt::format("actor.{}.tanh", l);
      g.message(1, node("Tanh", {lin}, x));
    }
  }
  const int64_t A = p.action_dims;
  std::string action;
  if (p.multi_discrete) {
    inits.push_back(int64_tensor("logits_axes", {1}));
    std::vector<std::string> bins;
    int64_t first = 0;
    for (size_t d = 0; d < p.nvec.size(); ++d) {
      const std::string s = fmt::format("axis{}.", d);
      inits.push_back(int64_tensor(s + "start", {first}));
      inits.push_back(int64_tensor(s + "end", {first + p.nvec[d]}));
      g.message(1, node("Slice", {"head", s + "start", s + "end", "logits_axes"}, s + "logits"));
      // ties: the first index (select_last_index = 0), as Eigen's maxCoeff
      g.message(1, node("ArgMax", {s + "logits"}, s + "bin",
                        {int_attr("axis", 1), int_attr("keepdims", 1)}));
      bins.push_back(s + "bin");
      first += p.nvec[d];
    }
    g.message(1, node("Concat", bins, "bins", {int_attr("axis", 1)}));
    action = "bins";
  } else {
    inits.push_back(float_tensor("command_low", {}, {-1.0f}));
    inits.push_back(float_tensor("command_high", {}, {1.0f}));
    g.message(1, node("Clip", {"head", "command_low", "command_high"}, "command"));
    action = "command";
  }
  g.bytes(2, "foos_" + p.role + "_policy");
  for (const Pb& t : inits) g.message(5, t);
  g.bytes(10, p.multi_discrete
                  ? "The deterministic policy of a foos agent: raw observation -> bins "
                    "(argmax per axis; command = (bin - c) / c, c = (bins - 1) / 2)"
                  : "The deterministic policy of a foos agent: raw observation -> command "
                    "(the Gaussian's mean clipped to [-1, 1])");
  g.message(11, value_info("observation", kFloat, {-1, p.obs_dim}));
  g.message(12, value_info("head", kFloat, {-1, p.head_outputs()}));
  g.message(12, value_info(action, p.multi_discrete ? kInt64 : kFloat, {-1, A}));

  // ModelProto: ir_version 1, producer_name 2, doc_string 6, graph 7, opset_import 8
  // {domain 1, version 2}, metadata_props 14 {key 1, value 2}
  Pb m;
  m.varint(1, 7);  // IR version 7: the one of opset 13 (ONNX 1.8)
  m.bytes(2, "foos export");
  m.bytes(6, fmt::format("{} agent exported from {}", p.role, p.source));
  m.message(7, g);
  Pb opset;
  opset.bytes(1, "").varint(2, 13);
  m.message(8, opset);
  std::string channels, nvec;
  for (const std::string& c : p.channels) channels += (channels.empty() ? "" : ",") + c;
  for (int n : p.nvec) nvec += (nvec.empty() ? "" : ",") + std::to_string(n);
  const std::pair<std::string, std::string> meta[] = {
      {"foos.role", p.role},
      {"foos.channels", channels},
      {"foos.obs_dim", std::to_string(p.obs_dim)},
      {"foos.action_space", p.multi_discrete ? "multi_discrete" : "continuous"},
      {"foos.action_nvec", p.multi_discrete ? nvec : std::to_string(p.action_dims)},
      {"foos.source", p.source},
      {"foos.source_sha256", p.source_sha256},
  };
  for (const auto& [k, v] : meta) {
    Pb e;
    e.bytes(1, k).bytes(2, v);
    m.message(14, e);
  }
  const std::string& s = m.str();
  return std::vector<uint8_t>(s.begin(), s.end());
}

}  // namespace foos
