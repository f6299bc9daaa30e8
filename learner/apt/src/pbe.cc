#include "lift/apt/pbe.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace lift::apt {

double RunningMeanStd::Update(const torch::Tensor& values) {
  const auto v = values.to(torch::kFloat64).reshape({-1});
  const double n = static_cast<double>(v.numel());
  if (n == 0) return mean_;
  const double batch_mean = v.mean().item<double>();
  // torch.var in PBE is the unbiased variance; a single value has none.
  const double batch_var = n > 1 ? v.var(/*unbiased=*/true).item<double>() : 0.0;
  const double delta = batch_mean - mean_;
  const double total = count_ + n;
  const double new_mean = mean_ + delta * n / total;
  const double new_var = (var_ * count_ + batch_var * n + delta * delta * count_ * n / total) / total;
  mean_ = new_mean;
  var_ = new_var;
  count_ = total;
  return mean_;
}

ParticleEntropy::ParticleEntropy(const PbeOptions& options) : options_(options) {
  if (options_.k < 1) throw std::invalid_argument("apt: k must be >= 1, got " + std::to_string(options_.k));
  if (options_.clip < 0) throw std::invalid_argument("apt: clip must be >= 0");
}

torch::Tensor ParticleEntropy::Reward(const torch::Tensor& source, const torch::Tensor& particles) {
  torch::NoGradGuard no_grad;
  if (source.dim() != 2 || particles.dim() != 2 || source.size(1) != particles.size(1)) {
    throw std::invalid_argument("apt: source and particles must be [N,D] and [M,D]");
  }
  if (source.size(0) == 0) return torch::zeros({0});
  if (particles.size(0) == 0) throw std::invalid_argument("apt: empty particle set");
  // ||a-b||^2 = |a|^2 + |b|^2 - 2ab: one matrix product instead of an
  // [N,M,D] difference tensor; in double so the self distance stays ~0
  // (in float the cancellation leaves sqrt(eps * |a|^2), not 0).
  const auto src = source.to(torch::kFloat64).contiguous();
  const auto tgt = particles.to(torch::kFloat64).contiguous();
  const auto sq =
      (src.pow(2).sum(1, true) + tgt.pow(2).sum(1).unsqueeze(0) - 2.0 * torch::matmul(src, tgt.t())).clamp_min(0.0);
  const int64_t k = std::min<int64_t>(options_.k, tgt.size(0));
  auto knn = std::get<0>(sq.topk(k, /*dim=*/1, /*largest=*/false, /*sorted=*/true)).sqrt();
  last_mean_distance_ = knn.mean().item<double>();
  if (options_.normalize) {
    const double mean = rms_.Update(knn);
    if (mean > 0) knn = knn / mean;
  }
  knn = (knn - options_.clip).clamp_min(0.0);
  return torch::log1p(knn.mean(1)).to(torch::kFloat32);
}

}  // namespace lift::apt
