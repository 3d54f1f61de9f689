#pragma once

#include <torch/torch.h>

namespace sfvo::unimatch {

/// DETR-style normalised sine position encoding of one h x w window (UniMatch's
/// PositionEmbeddingSine, num_pos_feats = channels / 2, temperature 1e4, scale 2 pi).
/// Shapes: returns [channels, h, w], float32 on `device`; channels 0..C/2-1 encode y, the rest x.
torch::Tensor sine_position_encoding(int64_t channels, int64_t h, int64_t w, const torch::Device& device);

/// The encoding that UniMatch adds before the transformer: one window's encoding repeated over the
/// attn_splits x attn_splits windows of an [.., H, W] feature map (identical to adding it to each
/// split window). Shapes: returns [channels, H, W] (H, W divisible by attn_splits).
torch::Tensor windowed_position_encoding(int64_t channels, int64_t height, int64_t width, int64_t attn_splits,
                                         const torch::Device& device);

}  // namespace sfvo::unimatch
