#!/usr/bin/env python3
"""Times the official UniMatch implementation as `sfvo_bench match` times ours.

Usage: bench_unimatch_official.py UNIMATCH_SRC [--sizes 480x640,384x1248] [--iters 10] [--warmup 3]
                                  [--precisions fp32,bf16,fp16] [--tf32] [--flow-checkpoint F] [--stereo-checkpoint S]

UNIMATCH_SRC is a checkout of autonomousvision/unimatch (fetched separately, never committed). The
script only imports its `unimatch` package; it builds the scale-1 flow and stereo models, runs
bidirectional flow (attn_type 'swin') and stereo ('self_swin2d_cross_1d'), attn_splits 2, global
matching and propagation, and prints median milliseconds and peak GPU memory per size/precision.
"""
import argparse
import statistics
import sys
import time

import torch
import torch.nn.functional as F


def parse_sizes(text):
    sizes = []
    for item in text.split(','):
        h, w = item.split('x')
        sizes.append((int(h), int(w)))
    return sizes


def texture(h, w, device):
    noise = torch.rand(1, 3, h // 4, w // 4)
    return (F.interpolate(noise, size=(h, w), mode='bilinear', align_corners=False) * 255).to(device)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('unimatch_src')
    parser.add_argument('--sizes', default='480x640,384x1248')
    parser.add_argument('--iters', type=int, default=10)
    parser.add_argument('--warmup', type=int, default=3)
    parser.add_argument('--precisions', default='fp32,bf16,fp16')
    parser.add_argument('--device', default='cuda')
    parser.add_argument('--tf32', action='store_true')
    parser.add_argument('--flow-checkpoint', default='')
    parser.add_argument('--stereo-checkpoint', default='')
    args = parser.parse_args()

    sys.path.insert(0, args.unimatch_src)
    from unimatch.unimatch import UniMatch  # noqa: E402  (the official implementation)
    from unimatch.utils import normalize_img  # noqa: E402

    device = torch.device(args.device)
    torch.backends.cuda.matmul.allow_tf32 = args.tf32
    torch.backends.cudnn.allow_tf32 = args.tf32
    torch.backends.cudnn.benchmark = True
    print(f'official UniMatch: PyTorch {torch.__version__}, TF32 {"on" if args.tf32 else "off"}')

    def make(task, checkpoint):
        model = UniMatch(feature_channels=128, num_scales=1, upsample_factor=8, num_head=1, ffn_dim_expansion=4,
                         num_transformer_layers=6, reg_refine=False, task=task)
        if checkpoint:
            state = torch.load(checkpoint, map_location='cpu')
            model.load_state_dict(state['model'] if 'model' in state else state)
        return model.eval().to(device)

    models = {'flow': make('flow', args.flow_checkpoint), 'stereo': make('stereo', args.stereo_checkpoint)}
    kwargs = {
        'flow': dict(attn_type='swin', attn_splits_list=[2], corr_radius_list=[-1], prop_radius_list=[-1],
                     pred_bidir_flow=True, task='flow'),
        'stereo': dict(attn_type='self_swin2d_cross_1d', attn_splits_list=[2], corr_radius_list=[-1],
                       prop_radius_list=[-1], task='stereo'),
    }
    for h, w in parse_sizes(args.sizes):
        torch.manual_seed(0)
        a, b = texture(h, w, device), texture(h, w, device)
        inputs = {'flow': (a, b), 'stereo': normalize_img(a, b)}
        reference = {}
        for precision in args.precisions.split(','):
            dtype = {'fp32': None, 'bf16': torch.bfloat16, 'fp16': torch.float16}[precision]
            if dtype is not None and device.type != 'cuda':
                continue
            for task in ('flow', 'stereo'):
                name = 'flow-bidir' if task == 'flow' else 'stereo'
                times = []
                if device.type == 'cuda':
                    torch.cuda.reset_peak_memory_stats(device)
                with torch.no_grad():
                    for i in range(args.warmup + args.iters):
                        if device.type == 'cuda':
                            torch.cuda.synchronize(device)
                        start = time.perf_counter()
                        with torch.autocast('cuda', dtype=dtype, enabled=dtype is not None):
                            out = models[task](*inputs[task], **kwargs[task])['flow_preds'][-1]
                        if device.type == 'cuda':
                            torch.cuda.synchronize(device)
                        if i >= args.warmup:
                            times.append((time.perf_counter() - start) * 1e3)
                line = f'{name:12s} {h:4d}x{w:<5d} {device.type:4s} {precision:4s} {statistics.median(times):9.2f} ms'
                if device.type == 'cuda':
                    line += f'  peak {torch.cuda.max_memory_allocated(device) / 2**20:8.1f} MiB'
                out = out.float().cpu()
                if dtype is None:
                    reference[task] = out
                elif task in reference:
                    diff = (out - reference[task]).abs()
                    line += f'  vs fp32: full max {diff.max().item():.3g} mean {diff.mean().item():.3g} px'
                print(line, flush=True)


if __name__ == '__main__':
    main()
