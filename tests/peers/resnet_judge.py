#!/usr/bin/env python3
"""Independent judge of the model's ResNet-18 encoders and of `train --init`: a ResNet-18 graph
built here with the onnx package's helpers after torchvision's definition (conv1 7x7/2, bn1,
relu, maxpool 3/2/1, four layers of two BasicBlocks with strides 1, 2, 2, 2, a 1x1/stride
downsample on the first block of layers 2-4, global average pool, flatten; BatchNorm eps 1e-5),
its weights read from a safetensors file, run by ONNX Runtime.

    resnet_judge.py torchvision OUT.safetensors SEED
        writes random weights in the layout of torchvision's resnet18().state_dict() (fc.* and
        the int64 num_batches_tracked included) with safetensors.numpy, as a user would.
    resnet_judge.py check WEIGHTS.safetensors PREFIX CHANNELS INPUT.npy FEATURES.npy
        the encoder under PREFIX ('' for a torchvision file, 'rgb.' or 'ir.' for a model)
        on INPUT (normalised patches [N, CHANNELS, H, W]); when CHANNELS is 1 and conv1 has
        three input channels, conv1 is their mean (the rule of --init for the IR encoder).
        Prints one JSON object: the largest differences from FEATURES ([N, 8w]).
"""
import json
import sys

import numpy as np
import onnx
import onnxruntime as ort
from onnx import TensorProto, helper, numpy_helper
from safetensors.numpy import load_file, save_file

EPS = 1e-5
LAYERS = [(1, 1), (2, 2), (3, 2), (4, 2)]  # (layer, stride of its first block)


def torchvision(out, seed):
    rng = np.random.default_rng(seed)
    w = {}

    def conv(name, cout, cin, k):
        w[f'{name}.weight'] = (rng.standard_normal((cout, cin, k, k)) * np.sqrt(2.0 / (cin * k * k))).astype(np.float32)

    def bn(name, c):
        w[f'{name}.weight'] = rng.uniform(0.5, 1.5, c).astype(np.float32)
        w[f'{name}.bias'] = (rng.standard_normal(c) * 0.1).astype(np.float32)
        w[f'{name}.running_mean'] = (rng.standard_normal(c) * 0.1).astype(np.float32)
        w[f'{name}.running_var'] = rng.uniform(0.5, 2.0, c).astype(np.float32)
        w[f'{name}.num_batches_tracked'] = np.array(1000, dtype=np.int64)

    conv('conv1', 64, 3, 7)
    bn('bn1', 64)
    cin = 64
    for layer, stride in LAYERS:
        cout = 64 * 2 ** (layer - 1)
        for b in range(2):
            name = f'layer{layer}.{b}'
            conv(f'{name}.conv1', cout, cin if b == 0 else cout, 3)
            bn(f'{name}.bn1', cout)
            conv(f'{name}.conv2', cout, cout, 3)
            bn(f'{name}.bn2', cout)
            if b == 0 and (stride != 1 or cin != cout):
                conv(f'{name}.downsample.0', cout, cin, 1)
                bn(f'{name}.downsample.1', cout)
        cin = cout
    w['fc.weight'] = (rng.standard_normal((1000, 512)) * 0.01).astype(np.float32)
    w['fc.bias'] = np.zeros(1000, dtype=np.float32)
    save_file(w, out)


class Graph:
    def __init__(self, weights, prefix, channels):
        self.w, self.prefix, self.channels = weights, prefix, channels
        self.nodes, self.inits, self.n = [], [], 0

    def tensor(self, key):
        t = self.w[self.prefix + key].astype(np.float32)
        if key == 'conv1.weight' and self.channels == 1 and t.shape[1] == 3:
            t = t.mean(axis=1, keepdims=True)
        name = f'w{len(self.inits)}'
        self.inits.append(numpy_helper.from_array(t, name))
        return name

    def op(self, kind, inputs, **attrs):
        self.n += 1
        out = f'{kind}{self.n}'
        self.nodes.append(helper.make_node(kind, inputs, [out], **attrs))
        return out

    def conv(self, x, key, k, stride, pad):
        return self.op('Conv', [x, self.tensor(f'{key}.weight')], kernel_shape=[k, k], strides=[stride, stride], pads=[pad] * 4)

    def bn(self, x, key):
        ins = [self.tensor(f'{key}.{p}') for p in ('weight', 'bias', 'running_mean', 'running_var')]
        return self.op('BatchNormalization', [x] + ins, epsilon=EPS)

    def block(self, x, name, stride):
        y = self.op('Relu', [self.bn(self.conv(x, f'{name}.conv1', 3, stride, 1), f'{name}.bn1')])
        y = self.bn(self.conv(y, f'{name}.conv2', 3, 1, 1), f'{name}.bn2')
        skip = x
        if f'{self.prefix}{name}.downsample.0.weight' in self.w:
            skip = self.bn(self.conv(x, f'{name}.downsample.0', 1, stride, 0), f'{name}.downsample.1')
        return self.op('Relu', [self.op('Add', [y, skip])])

    def model(self):
        y = self.op('Relu', [self.bn(self.conv('x', 'conv1', 7, 2, 3), 'bn1')])
        y = self.op('MaxPool', [y], kernel_shape=[3, 3], strides=[2, 2], pads=[1, 1, 1, 1])
        for layer, stride in LAYERS:
            y = self.block(y, f'layer{layer}.0', stride)
            y = self.block(y, f'layer{layer}.1', 1)
        y = self.op('Flatten', [self.op('GlobalAveragePool', [y])], axis=1)
        graph = helper.make_graph(
            self.nodes, 'resnet18',
            [helper.make_tensor_value_info('x', TensorProto.FLOAT, ['N', self.channels, 'H', 'W'])],
            [helper.make_tensor_value_info(y, TensorProto.FLOAT, ['N', 'F'])],
            self.inits)
        m = helper.make_model(graph, opset_imports=[helper.make_opsetid('', 13)])
        m.ir_version = 7
        onnx.checker.check_model(m)
        return m, y


def check(weights, prefix, channels, inputs, features):
    w = load_file(weights)
    m, out = Graph(w, prefix, channels).model()
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(m.SerializeToString(), opts, providers=['CPUExecutionProvider'])
    x = np.load(inputs).astype(np.float32)
    want = np.load(features).astype(np.float64)
    got = sess.run([out], {'x': x})[0].astype(np.float64)
    diff = np.abs(got - want) if got.shape == want.shape else np.array([np.inf])
    print(json.dumps({
        'shape': list(got.shape), 'expected_shape': list(want.shape),
        'max_abs_diff': float(diff.max()), 'max_abs_feature': float(np.abs(want).max()),
        'mean_abs_feature': float(np.abs(want).mean()),
        'keys': sum(1 for k in w if k.startswith(prefix)),
    }))


def main():
    if sys.argv[1] == 'torchvision':
        torchvision(sys.argv[2], int(sys.argv[3]))
    elif sys.argv[1] == 'check':
        check(sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5], sys.argv[6])
    else:
        sys.exit(f'unknown command {sys.argv[1]}')


if __name__ == '__main__':
    main()
