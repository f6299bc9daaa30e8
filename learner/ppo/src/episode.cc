#include "lift/ppo/episode.h"

#include <algorithm>
#include <cmath>

#include "lift/common/check.h"
#include "lift/world/action.h"

namespace lift::ppo {

Status ValidateEpisode(const Episode& e, int instruction_dim, int height, int width) {
  const size_t n = e.actions.size();
  auto bad = [&](const std::string& what) { return Status::InvalidArgument("episode " + e.task_id + ": " + what); };
  if (n == 0) return bad("no steps");
  if (int(e.instruction.size()) != instruction_dim) {
    return bad("instruction has " + std::to_string(e.instruction.size()) + " floats, policy wants " +
               std::to_string(instruction_dim));
  }
  if (e.height != height || e.width != width) {
    return bad("frames " + std::to_string(e.height) + "x" + std::to_string(e.width) + ", policy wants " +
               std::to_string(height) + "x" + std::to_string(width));
  }
  if (e.observations.size() != n * size_t(height) * width * 3) {
    return bad("observations hold " + std::to_string(e.observations.size()) + " bytes for " + std::to_string(n) +
               " steps");
  }
  if (e.behaviour_log_probs.size() != n || e.values.size() != n || e.rewards.size() != n) {
    return bad("behaviour_log_probs, values and rewards need one entry per step");
  }
  if (!e.raw_rewards.empty() && e.raw_rewards.size() != n) return bad("raw_rewards size");
  if (e.terminal && e.truncated) return bad("both terminal and truncated");
  for (size_t i = 0; i < n; ++i) {
    if (e.actions[i] >= lift::world::NumActions()) return bad("action out of range");
    if (!std::isfinite(e.behaviour_log_probs[i]) || !std::isfinite(e.values[i]) || !std::isfinite(e.rewards[i])) {
      return bad("non-finite log-prob, value or reward at step " + std::to_string(i));
    }
  }
  if (!std::isfinite(e.bootstrap_value)) return bad("non-finite bootstrap_value");
  return Status::Ok();
}

void ComputeGae(const std::vector<float>& rewards, const std::vector<float>& values, bool truncated,
                float bootstrap_value, double gamma, double lambda, std::vector<float>* advantages,
                std::vector<float>* returns) {
  LIFT_CHECK(rewards.size() == values.size());
  const size_t n = rewards.size();
  advantages->assign(n, 0.f);
  returns->assign(n, 0.f);
  // V(s_L): the time limit cut the episode, so the future is estimated;
  // otherwise the episode really ended and there is no future.
  double next_value = truncated ? bootstrap_value : 0.0;
  double gae = 0;
  for (size_t i = n; i-- > 0;) {
    const double delta = rewards[i] + gamma * next_value - values[i];
    gae = delta + gamma * lambda * gae;
    (*advantages)[i] = float(gae);
    (*returns)[i] = float(gae + values[i]);
    next_value = values[i];
  }
}

void ComputeGae(const Episode& e, double gamma, double lambda, std::vector<float>* advantages,
                std::vector<float>* returns) {
  ComputeGae(e.rewards, e.values, e.truncated, e.bootstrap_value, gamma, lambda, advantages, returns);
}

BatchGae ComputeBatchGae(const std::vector<Episode>& episodes, const std::vector<std::vector<float>>* values,
                         double gamma, double lambda, bool normalize) {
  BatchGae out;
  double n = 0, sum = 0, sq = 0, ret_sum = 0, ret_sq = 0, res_sum = 0, res_sq = 0;
  bool any_reward = false;
  for (size_t i = 0; i < episodes.size(); ++i) {
    const Episode& e = episodes[i];
    for (float r : e.rewards) any_reward |= r != 0.0f;
    const std::vector<float>& v = values ? (*values)[i] : e.values;
    std::vector<float> adv, ret;
    ComputeGae(e.rewards, v, e.truncated, e.bootstrap_value, gamma, lambda, &adv, &ret);
    for (size_t t = 0; t < adv.size(); ++t) {
      n += 1;
      sum += adv[t];
      sq += double(adv[t]) * adv[t];
      ret_sum += ret[t];
      ret_sq += double(ret[t]) * ret[t];
      const double r = double(ret[t]) - v[t];
      res_sum += r;
      res_sq += r * r;
    }
    out.advantages.push_back(std::move(adv));
    out.returns.push_back(std::move(ret));
  }
  if (n == 0) return out;
  out.mean = sum / n;
  out.stddev = std::sqrt(std::max(0.0, sq / n - out.mean * out.mean));
  const double ret_var = std::max(0.0, ret_sq / n - (ret_sum / n) * (ret_sum / n));
  const double res_var = std::max(0.0, res_sq / n - (res_sum / n) * (res_sum / n));
  out.explained_variance = ret_var > 1e-12 ? 1.0 - res_var / ret_var : 0.0;
  out.no_reward = !any_reward;
  if (normalize && out.no_reward) {
    for (auto& a : out.advantages) std::fill(a.begin(), a.end(), 0.0f);
  } else if (normalize) {
    const double scale = 1.0 / (out.stddev + 1e-8);
    for (auto& a : out.advantages) {
      for (float& x : a) x = float((x - out.mean) * scale);
    }
  }
  return out;
}

}  // namespace lift::ppo
