"""A small RGB-D semantic segmentation network in the spirit of RDFNet
(Park, Hong and Lee, ICCV 2017): two encoder branches, one for colour and
one for depth, whose features are fused at three scales by multi-modal
feature fusion blocks (per-modality convolutions summed, then residual pooling)
and refined top-down, RefineNet style. Sized for CPU training on synthetic
scans (about 0.4 M parameters); outputs logits at 1/4 of the input size."""
import torch
import torch.nn as nn
import torch.nn.functional as F


def conv_bn(cin, cout, stride=1, kernel=3):
    return nn.Sequential(nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


class Branch(nn.Module):
    """Four stages at strides 2, 4, 8 and 16."""

    def __init__(self, cin, widths):
        super().__init__()
        stages, c = [], cin
        for w in widths:
            stages.append(nn.Sequential(conv_bn(c, w, 2), conv_bn(w, w)))
            c = w
        self.stages = nn.ModuleList(stages)

    def forward(self, x):
        out = []
        for s in self.stages:
            x = s(x)
            out.append(x)
        return out


class ResidualPool(nn.Module):
    """RefineNet's chained residual pooling, one link."""

    def __init__(self, c):
        super().__init__()
        self.pool = nn.MaxPool2d(5, 1, 2)
        self.conv = nn.Conv2d(c, c, 3, 1, 1, bias=False)

    def forward(self, x):
        return x + self.conv(self.pool(x))


class MultiModalFusion(nn.Module):
    """RDFNet's MMF block: each modality reduced and convolved, summed, pooled."""

    def __init__(self, c_rgb, c_depth, c):
        super().__init__()
        self.rgb = nn.Sequential(conv_bn(c_rgb, c, kernel=1), nn.Conv2d(c, c, 3, 1, 1, bias=False))
        self.depth = nn.Sequential(conv_bn(c_depth, c, kernel=1), nn.Conv2d(c, c, 3, 1, 1, bias=False))
        self.pool = ResidualPool(c)

    def forward(self, rgb, depth):
        return self.pool(F.relu(self.rgb(rgb) + self.depth(depth)))


class Refine(nn.Module):
    """Top-down: the coarser map upsampled and added to the finer one."""

    def __init__(self, c):
        super().__init__()
        self.coarse = nn.Conv2d(c, c, 1, bias=False)
        self.fine = nn.Conv2d(c, c, 3, 1, 1, bias=False)
        self.pool = ResidualPool(c)

    def forward(self, coarse, fine):
        up = F.interpolate(self.coarse(coarse), size=fine.shape[2:], mode="bilinear", align_corners=False)
        return self.pool(F.relu(up + self.fine(fine)))


class RDFNetLite(nn.Module):
    def __init__(self, classes, rgb_widths=(16, 32, 64, 128), depth_widths=(8, 16, 32, 64), width=64):
        super().__init__()
        self.rgb = Branch(3, rgb_widths)
        self.depth = Branch(1, depth_widths)
        self.fuse = nn.ModuleList(MultiModalFusion(r, d, width) for r, d in zip(rgb_widths[1:], depth_widths[1:]))
        self.refine = nn.ModuleList(Refine(width) for _ in range(2))
        self.head = nn.Sequential(conv_bn(width, width), nn.Conv2d(width, classes, 1))

    def forward(self, rgb, depth):
        r = self.rgb(rgb)[1:]  # strides 4, 8, 16
        d = self.depth(depth)[1:]
        f4, f8, f16 = (m(a, b) for m, a, b in zip(self.fuse, r, d))
        x = self.refine[0](f16, f8)
        x = self.refine[1](x, f4)
        return self.head(x)  # logits at stride 4
