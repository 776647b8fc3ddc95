#!/usr/bin/env python3
"""Writes the tiny ONNX models of onnx_models_test.cc into a folder.

  make_tiny_onnx.py OUT_DIR

embedder.onnx      input [1, 3, 8, 8] -> GlobalAveragePool -> Flatten -> [1, 3]
                   (the mean of each normalised RGB channel).
embedder_tokens.onnx
                   input [1, 3, 8, 8] -> GlobalAveragePool -> Reshape [1, 1, 3]
                   -> Concat with a constant token [1, 1, 3] = (0, 0, 5)
                   -> [1, 2, 3]: token 0 is the image's channel means.
detector_v8.onnx   input [1, 3, 64, 64] -> an output [1, 4 + C, N] equal to
                   DETECTIONS (whatever the image): GlobalAveragePool, a 1x1
                   Conv with zero weights and the detections as its bias,
                   Reshape.
detector_v5.onnx   the same boxes as [1, N, 5 + C] with objectness.
text_encoder.onnx  inputs input_ids, attention_mask int64 [1, 8] ->
                   last_hidden_state [1, 8, 3], token t = (id, id^2, 1) times
                   its mask (padding rows zeroed).
text_pooled.onnx   the same, then ReduceMean over the tokens -> [1, 3].
vocab.txt          TEXT_VOCAB, one token per line (the ids are line numbers).

The box table below is mirrored in onnx_models_test.cc; change both together.
"""
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

CLASSES = 2
# cx, cy, w, h in input pixels (64 x 64), class scores.
DETECTIONS = [
    (16, 32, 8, 8, 0.9, 0.1),     # A: kept
    (17, 32, 8, 8, 0.8, 0.0),     # B: IoU with A = 0.78 -> suppressed by NMS
    (48, 32, 8, 8, 0.1, 0.2),     # C: below the 0.25 threshold
    (48, 24, 8, 4, 0.0, 0.7),     # D: class 1, kept unless keep_classes={0}
    (2, 20, 8, 8, 0.6, 0.0),      # E: crosses the left edge -> clipped
    (32, 4, 8, 8, 0.95, 0.0),     # F: entirely in the top padding -> dropped
    (0, 0, 0, 0, 0.0, 0.0),       # padding anchors, score 0
    (0, 0, 0, 0, 0.0, 0.0),
]
N = len(DETECTIONS)

# The text encoder's vocabulary, mirrored in onnx_models_test.cc.
TEXT_VOCAB = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "tata", "salt", "lent",
              "##il", "##s", ",", "laxmi", "##ils"]
TEXT_LENGTH = 8


def save(model, path):
    model.opset_import[0].version = 11
    model.ir_version = 6
    onnx.checker.check_model(model)
    onnx.save(model, path)


def embedder(path):
    x = helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, 8, 8])
    y = helper.make_tensor_value_info("embedding", TensorProto.FLOAT, [1, 3])
    nodes = [
        helper.make_node("GlobalAveragePool", ["images"], ["pooled"]),
        helper.make_node("Flatten", ["pooled"], ["embedding"], axis=1),
    ]
    graph = helper.make_graph(nodes, "tiny_embedder", [x], [y])
    save(helper.make_model(graph), path)


def embedder_tokens(path):
    x = helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, 8, 8])
    y = helper.make_tensor_value_info("tokens", TensorProto.FLOAT, [1, 2, 3])
    shape = numpy_helper.from_array(np.array([1, 1, 3], dtype=np.int64), "shape")
    extra = numpy_helper.from_array(
        np.array([[[0, 0, 5]]], dtype=np.float32), "extra")
    nodes = [
        helper.make_node("GlobalAveragePool", ["images"], ["pooled"]),
        helper.make_node("Reshape", ["pooled", "shape"], ["token0"]),
        helper.make_node("Concat", ["token0", "extra"], ["tokens"], axis=1),
    ]
    graph = helper.make_graph(nodes, "tiny_tokens", [x], [y], [shape, extra])
    save(helper.make_model(graph), path)


def constant_detector(path, table, out_shape):
    flat = np.asarray(table, dtype=np.float32).reshape(-1)
    k = flat.size
    x = helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, 64, 64])
    y = helper.make_tensor_value_info("output0", TensorProto.FLOAT, out_shape)
    w = numpy_helper.from_array(np.zeros((k, 3, 1, 1), dtype=np.float32), "w")
    b = numpy_helper.from_array(flat, "b")
    shape = numpy_helper.from_array(np.array(out_shape, dtype=np.int64), "shape")
    nodes = [
        helper.make_node("GlobalAveragePool", ["images"], ["pooled"]),
        helper.make_node("Conv", ["pooled", "w", "b"], ["conv"],
                         kernel_shape=[1, 1]),
        helper.make_node("Reshape", ["conv", "shape"], ["output0"]),
    ]
    graph = helper.make_graph(nodes, "tiny_detector", [x], [y], [w, b, shape])
    save(helper.make_model(graph), path)


def text_encoder(path, pooled):
    # OpenCV 4.6's ONNX importer takes Gather only with constant indices, so
    # the token features are computed from the ids elementwise: token t's
    # row is (id, id^2, 1) times its mask.
    shape = [1, TEXT_LENGTH]
    ids = helper.make_tensor_value_info("input_ids", TensorProto.INT64, shape)
    mask = helper.make_tensor_value_info("attention_mask", TensorProto.INT64,
                                         shape)
    out = "hidden" if pooled else "last_hidden_state"
    nodes = [
        helper.make_node("Cast", ["input_ids"], ["ids_f"], to=TensorProto.FLOAT),
        helper.make_node("Cast", ["attention_mask"], ["mask_f"],
                         to=TensorProto.FLOAT),
        helper.make_node("Unsqueeze", ["ids_f"], ["a"], axes=[2]),
        helper.make_node("Unsqueeze", ["mask_f"], ["m"], axes=[2]),
        helper.make_node("Mul", ["a", "a"], ["sq"]),
        helper.make_node("Concat", ["a", "sq", "m"], ["h"], axis=2),
        helper.make_node("Concat", ["m", "m", "m"], ["mm"], axis=2),
        helper.make_node("Mul", ["h", "mm"], [out]),
    ]
    if pooled:
        nodes.append(helper.make_node("ReduceMean", ["hidden"], ["pooled"],
                                      axes=[1], keepdims=0))
        y = helper.make_tensor_value_info("pooled", TensorProto.FLOAT, [1, 3])
    else:
        y = helper.make_tensor_value_info("last_hidden_state", TensorProto.FLOAT,
                                          [1, TEXT_LENGTH, 3])
    graph = helper.make_graph(nodes, "tiny_text", [ids, mask], [y])
    save(helper.make_model(graph), path)


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    embedder(os.path.join(out, "embedder.onnx"))
    embedder_tokens(os.path.join(out, "embedder_tokens.onnx"))
    table = np.asarray(DETECTIONS, dtype=np.float32)  # [N, 4 + C]
    # YOLOv8: [1, 4 + C, N], channel-major.
    constant_detector(os.path.join(out, "detector_v8.onnx"), table.T,
                      [1, 4 + CLASSES, N])
    # YOLOv5: [1, N, 5 + C]; objectness 0.5 and class scores doubled keep
    # the same products (capped at 1 by construction: 2 * 0.95 * 0.5 < 1).
    v5 = np.concatenate(
        [table[:, :4], np.full((N, 1), 0.5, np.float32), 2 * table[:, 4:]],
        axis=1)
    constant_detector(os.path.join(out, "detector_v5.onnx"), v5,
                      [1, N, 5 + CLASSES])
    text_encoder(os.path.join(out, "text_encoder.onnx"), pooled=False)
    text_encoder(os.path.join(out, "text_pooled.onnx"), pooled=True)
    with open(os.path.join(out, "vocab.txt"), "w") as f:
        f.write("\n".join(TEXT_VOCAB) + "\n")


if __name__ == "__main__":
    main()
