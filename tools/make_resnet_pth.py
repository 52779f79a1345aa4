#!/usr/bin/python3
"""Writes torchvision ResNet state dicts with seeded random weights and the
reference output on a fixed input, for tests/models/resnet_test.cpp.

Usage: /usr/bin/python3 tools/make_resnet_pth.py OUT_DIR [resnet18 resnet50 ...]

For each model NAME it writes OUT_DIR/NAME.pth (torch.save of state_dict(),
zip format), OUT_DIR/NAME_input.pt and OUT_DIR/NAME_output.pt (tensors saved
with torch.save, input [1, 3, 64, 96] = arange-based pattern, output = layer4
features in eval mode) and OUT_DIR/NAME_output_f64.pt (the same forward in
float64, the reference that is free of float32 rounding: with these weights
ResNet-50's layer4 reaches ~1.2e3, where torchvision's own float32 result is
already ~1.3e-3 away from its float64 one). BN running statistics are
randomised so that the test exercises every buffer.
"""
import copy
import os
import sys

import torch
import torchvision


def layer4_features(model, x):
    x = model.maxpool(model.relu(model.bn1(model.conv1(x))))
    x = model.layer1(x)
    x = model.layer2(x)
    x = model.layer3(x)
    return model.layer4(x)


def main():
    out_dir = sys.argv[1]
    names = sys.argv[2:] or ["resnet18", "resnet50"]
    os.makedirs(out_dir, exist_ok=True)
    for i, name in enumerate(names):
        torch.manual_seed(1234 + i)
        model = getattr(torchvision.models, name)()
        with torch.no_grad():
            for m in model.modules():
                if isinstance(m, torch.nn.BatchNorm2d):
                    m.running_mean.uniform_(-0.2, 0.2)
                    m.running_var.uniform_(0.5, 1.5)
                    m.weight.uniform_(0.5, 1.5)
                    m.bias.uniform_(-0.2, 0.2)
        model.eval()
        n = 3 * 64 * 96
        x = (torch.arange(n, dtype=torch.float32).reshape(1, 3, 64, 96) * 0.37).sin()
        with torch.no_grad():
            y = layer4_features(model, x)
            y64 = layer4_features(copy.deepcopy(model).double(), x.double())
        torch.save(model.state_dict(), os.path.join(out_dir, name + ".pth"))
        # Plain tensors are read back with torch::pickle_load as well.
        torch.save(x, os.path.join(out_dir, name + "_input.pt"))
        torch.save(y, os.path.join(out_dir, name + "_output.pt"))
        torch.save(y64, os.path.join(out_dir, name + "_output_f64.pt"))


if __name__ == "__main__":
    main()
