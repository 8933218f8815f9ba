"""foos export --format onnx: onnx.checker accepts the model, and a NumPy evaluator of its nodes
gives the foos policy's actions on 10 000 observations of episodes the agent plays (foos export
--test-vectors), as foos.load_agent does. Debian's python3-onnx (1.12) has no reference
evaluator, so the test has its own."""

import json

import numpy as np
import pytest

import foos
from conftest import TINY_TRAIN, _train, run_foos

try:
    import onnx
    from onnx import helper, numpy_helper
except ImportError:  # fails loudly rather than hiding as skipped
    onnx = None

# the paper's actor and critic, trained for a second: its normaliser has real statistics
PAPER_SHAPE = dict(TINY_TRAIN, actor_layers=[128, 128], critic_layers=[128, 128])


@pytest.fixture(scope="module")
def agents(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    return {
        "striker": _train(tmp, "striker", "--role", "striker", "--opponent", "tracker",
                          config=PAPER_SHAPE),
        "continuous": _train(tmp, "continuous", "--role", "striker",
                             config=dict(PAPER_SHAPE, action_space="continuous")),
        "goalkeeper": _train(tmp, "goalkeeper", "--role", "goalkeeper", config=PAPER_SHAPE),
    }


def evaluate(model, obs):
    """Every node of the graph in order (ONNX keeps them topologically sorted), in float32
    NumPy; the operators foos export writes, with the semantics of the ONNX operator docs."""
    values = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    values[model.graph.input[0].name] = obs
    for node in model.graph.node:
        x = [values[i] for i in node.input]
        attr = {a.name: helper.get_attribute_value(a) for a in node.attribute}
        op = node.op_type
        if op == "Sub":
            y = x[0] - x[1]
        elif op == "Mul":
            y = x[0] * x[1]
        elif op == "Clip":  # min(max(x, low), high)
            y = np.minimum(np.maximum(x[0], x[1]), x[2])
        elif op == "Gemm":  # alpha = beta = 1
            a, b, c = x
            if attr.get("transA", 0):
                a = a.T
            if attr.get("transB", 0):
                b = b.T
            y = a @ b + c
        elif op == "Tanh":
            y = np.tanh(x[0])
        elif op == "Slice":
            data, starts, ends, axes = x
            index = [slice(None)] * data.ndim
            for s, e, ax in zip(starts, ends, axes):
                index[int(ax)] = slice(int(s), int(e))
            y = data[tuple(index)]
        elif op == "ArgMax":  # ties: the first index (select_last_index = 0)
            assert attr.get("select_last_index", 0) == 0
            y = np.argmax(x[0], axis=attr.get("axis", 0)).astype(np.int64)
            if attr.get("keepdims", 1):
                y = np.expand_dims(y, attr.get("axis", 0))
        elif op == "Concat":
            y = np.concatenate(x, axis=attr["axis"])
        else:
            raise AssertionError(f"the evaluator has no {op}")
        values[node.output[0]] = y
    return {o.name: values[o.name] for o in model.graph.output}


def export(agent, tmp_path, n=10000):
    out, vec = tmp_path / "policy.onnx", tmp_path / "vectors"
    r = run_foos("export", agent, "--format", "onnx", "--out", out, "--test-vectors", vec,
                 "--vectors", n, "--threads", 1, "--json")
    assert json.loads(r.stdout)["test_vectors"]["count"] == n
    return out, {f.stem: np.load(f) for f in vec.glob("*.npy")}


def checked_model(path):
    assert onnx is not None, "/usr/bin/python3 has no onnx: install python3-onnx (scripts/setup)"
    model = onnx.load(str(path))
    onnx.checker.check_model(model, full_check=True)  # with shape inference
    return model


def rows_whose_top_two_are_apart(head, nvec, margin):
    """Observations whose largest logit of every axis beats the second by more than margin:
    there the argmax cannot flip within float rounding."""
    ok = np.ones(len(head), bool)
    first = 0
    for n in nvec:
        top2 = np.sort(head[:, first:first + n], axis=1)[:, -2:]
        ok &= top2[:, 1] - top2[:, 0] > margin
        first += n
    return ok


@pytest.mark.parametrize("name", ["striker", "goalkeeper"])
def test_onnx_bins_are_the_policys_on_10000_observations(agents, tmp_path, name):
    path, v = export(agents[name], tmp_path)
    model = checked_model(path)
    meta = {p.key: p.value for p in model.metadata_props}
    assert meta["foos.role"] == name
    assert int(meta["foos.obs_dim"]) == v["obs"].shape[1]
    assert model.opset_import[0].version == 13
    got = evaluate(model, v["obs"])
    # within float rounding of the foos policy's outputs (NumPy sums in another order)
    scale = max(1.0, float(np.abs(v["head"]).max()))
    np.testing.assert_allclose(got["head"], v["head"], rtol=0, atol=1e-5 * scale)
    assert got["bins"].dtype == np.int64 and got["bins"].shape == v["bins"].shape
    same = (got["bins"] == v["bins"]).all(axis=1)
    apart = rows_whose_top_two_are_apart(v["head"], [11, 11], 1e-5 * scale)
    assert same[apart].all()
    assert same.sum() >= 9990, f"ONNX bins equal on {same.sum()} of 10000"
    print(f"{name}: ONNX bins equal on {same.sum()} of {len(same)}; head max |difference| "
          f"{np.abs(got['head'] - v['head']).max():.3g} (largest |logit| "
          f"{np.abs(v['head']).max():.3g})")
    # the vectors are what the Python module's agent does with these observations
    np.testing.assert_array_equal(foos.load_agent(agents[name]).act(v["obs"]), v["bins"])


def test_onnx_continuous_commands_within_rounding(agents, tmp_path):
    path, v = export(agents["continuous"], tmp_path)
    model = checked_model(path)
    got = evaluate(model, v["obs"])
    assert set(got) == {"head", "command"}
    np.testing.assert_allclose(got["command"], v["commands"], rtol=0, atol=1e-5)
    assert (np.abs(got["command"]) <= 1).all()
    np.testing.assert_array_equal(foos.load_agent(agents["continuous"]).act(v["obs"]),
                                  v["commands"])


def test_onnx_normaliser_is_foos_bit_for_bit(agents, tmp_path):
    """Sub, Mul and Clip in float32 are exactly the normaliser's float operations."""
    path, v = export(agents["striker"], tmp_path, n=500)
    model = checked_model(path)
    values = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    x = np.minimum(np.maximum((v["obs"] - values["obs_shift"]) * values["obs_scale"],
                              values["obs_clip_low"]), values["obs_clip_high"])
    assert x.dtype == np.float32
    np.testing.assert_array_equal(x.view(np.uint32), v["normalized"].view(np.uint32))


def test_onnx_shapes_infer_with_a_symbolic_batch(agents, tmp_path):
    path, _ = export(agents["goalkeeper"], tmp_path, n=64)
    model = onnx.shape_inference.infer_shapes(checked_model(path))
    dims = {o.name: [d.dim_param or d.dim_value for d in o.type.tensor_type.shape.dim]
            for o in model.graph.output}
    assert dims["head"] == ["batch", 22]
    assert dims["bins"] == ["batch", 2]
