// Internal: multi-head attention core shared by the full-sequence and the
// incremental (KV cache) paths, so both run the same arithmetic.
#pragma once

#include <torch/torch.h>

namespace lift::policy::internal {

// Additive mask value for disallowed keys: exp underflows to exactly 0, and
// a query whose keys are all masked still gets finite (uniform) weights.
inline constexpr float kMaskValue = -1e9f;

// q [B,Tq,hidden], k/v [B,Tk,hidden], bias broadcastable to [B,heads,Tq,Tk]
// -> [B,Tq,hidden]. Scores are q.k / sqrt(d_head) + bias.
torch::Tensor Attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, const torch::Tensor& bias,
                     int heads);

}  // namespace lift::policy::internal
