"""A small Mask R-CNN: torchvision's MaskRCNN (RPN, RoIAlign box and mask
heads, the same post-processing and ONNX export) on a light backbone (five
conv stages, one 64-channel stride-8 feature map) with slim heads, sized
for CPU training on synthetic scans and for the 25 MB limit."""
import torch.nn as nn
from torchvision.models.detection import MaskRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.models.detection.mask_rcnn import MaskRCNNHeads, MaskRCNNPredictor
from torchvision.ops import MultiScaleRoIAlign


def conv_bn(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class LightBackbone(nn.Sequential):
    def __init__(self, width=64):
        super().__init__(conv_bn(3, 16, 2), conv_bn(16, 24), conv_bn(24, 32, 2), conv_bn(32, 32),
                         conv_bn(32, width, 2), conv_bn(width, width), conv_bn(width, width))
        self.out_channels = width


def maskrcnn_lite(num_classes, min_size=240, max_size=320, width=64, representation=256, mask_width=32,
                  detections=30):
    """num_classes counts the background (label 0), as torchvision's do."""
    anchors = AnchorGenerator(sizes=((16, 32, 64, 128, 256),), aspect_ratios=((0.5, 1.0, 2.0),))
    return MaskRCNN(
        LightBackbone(width), num_classes=None, min_size=min_size, max_size=max_size,
        image_mean=[0.5, 0.5, 0.5], image_std=[0.25, 0.25, 0.25],
        rpn_anchor_generator=anchors, rpn_pre_nms_top_n_train=600, rpn_post_nms_top_n_train=300,
        rpn_pre_nms_top_n_test=300, rpn_post_nms_top_n_test=100, rpn_batch_size_per_image=128,
        box_roi_pool=MultiScaleRoIAlign(["0"], 7, 2), mask_roi_pool=MultiScaleRoIAlign(["0"], 14, 2),
        box_head=TwoMLPHead(width * 7 * 7, representation), box_predictor=FastRCNNPredictor(representation, num_classes),
        box_batch_size_per_image=128, box_detections_per_img=detections, box_score_thresh=0.05,
        mask_head=MaskRCNNHeads(width, (mask_width, mask_width), 1),
        mask_predictor=MaskRCNNPredictor(mask_width, mask_width, num_classes))


def maskrcnn_contract(width, height, description, score_threshold, class_ids, class_names):
    """The model contract (docs/sidecar.md) of a maskrcnn_lite ONNX export:
    one CHW RGB image in 0..255, torchvision's four detection outputs, label 0
    the background and 1.. the given classes."""
    return {
        "semfuse_model_contract": 1,
        "task": "instance",
        "description": description,
        "size": [width, height],
        "inputs": [{"name": "image", "kind": "rgb", "layout": "CHW", "channel_order": "RGB", "scale": 255,
                    "mean": [0, 0, 0], "std": [1, 1, 1]}],
        "outputs": {"boxes": "boxes", "classes": "labels", "scores": "scores", "masks": "masks"},
        "score_threshold": score_threshold,
        "mask_threshold": 0.5,
        "classes": [{"id": 0, "name": "background"}] + [{"id": i, "name": n} for i, n in zip(class_ids, class_names)],
    }
