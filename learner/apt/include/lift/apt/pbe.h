// APT's particle-based entropy estimate (url_benchmark utils.PBE), the
// reward of the `apt` and `apt_vlm` baselines:
//
//   d_ij  = || source_i - particle_j ||_2
//   D_i   = the k smallest d_ij over j (the particle set contains source_i
//           itself, so one of them is 0: "k includes self")
//   D_i  /= running mean of all D values seen so far (normalize = true;
//           the running mean is updated with this batch first, as PBE does)
//   D_i   = max(D_i - clip, 0)
//   r_i   = log(1 + mean_k D_i)
//
// The reward scale is applied by the caller (IntrinsicReward). Not
// thread-safe: one estimator per learner.
#pragma once

#include <cstdint>

#include <torch/torch.h>

namespace lift::apt {

struct PbeOptions {
  int k = 12;             // neighbours, self included (>= 1)
  double clip = 1e-4;     // url_benchmark knn_clip
  bool normalize = true;  // url_benchmark knn_rms
};

// url_benchmark's RMS: running mean and variance of a scalar stream, with
// the initial count epsilon = 1e-4 (so the first batch sets the mean).
class RunningMeanStd {
 public:
  // Adds a batch of values; returns the updated mean.
  double Update(const torch::Tensor& values);
  double mean() const { return mean_; }
  double var() const { return var_; }
  double count() const { return count_; }
  void Restore(double mean, double var, double count) {
    mean_ = mean;
    var_ = var;
    count_ = count;
  }

 private:
  double mean_ = 0.0;
  double var_ = 1.0;
  double count_ = 1e-4;
};

class ParticleEntropy {
 public:
  // Throws std::invalid_argument on k < 1 or clip < 0.
  explicit ParticleEntropy(const PbeOptions& options);
  // source [N,D], particles [M,D] float; M >= 1. Uses min(k, M) neighbours.
  // Returns r [N] (before the caller's scale).
  torch::Tensor Reward(const torch::Tensor& source, const torch::Tensor& particles);
  // Mean kNN distance of the last batch before normalization.
  double last_mean_distance() const { return last_mean_distance_; }
  const RunningMeanStd& rms() const { return rms_; }
  RunningMeanStd& mutable_rms() { return rms_; }
  const PbeOptions& options() const { return options_; }

 private:
  PbeOptions options_;
  RunningMeanStd rms_;
  double last_mean_distance_ = 0.0;
};

}  // namespace lift::apt
