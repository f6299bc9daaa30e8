#include <set>

#include <google/protobuf/text_format.h>

#include "lift/common/check.h"
#include "lift/common/config.h"
#include "lift/policy/policy.h"

namespace lift::policy {

namespace {
constexpr const char* kKind = "lift.policy";
}

std::string PolicyConfigToText(const lift::config::PolicyConfig& cfg) {
  // Every field explicitly (defaults included), so a receiver built from an
  // older schema default cannot silently differ.
  return lift::ConfigToText(cfg);
}

Result<lift::config::PolicyConfig> PolicyConfigFromText(const std::string& text) {
  lift::config::PolicyConfig cfg;
  if (!google::protobuf::TextFormat::ParseFromString(text, &cfg)) {
    return Status::InvalidArgument("policy config text does not parse");
  }
  if (Status s = ValidatePolicyConfig(cfg); !s.ok()) return s;
  return cfg;
}

lift::TensorBlob EncodePolicy(PolicyNet& net, const std::map<std::string, std::string>& meta) {
  std::map<std::string, std::string> all = meta;
  all["kind"] = kKind;
  all["policy_config"] = PolicyConfigToText(net->config());
  lift::NamedTensors tensors;
  for (auto& p : net->named_parameters(true)) tensors.emplace_back(p.key(), p.value());
  return lift::EncodeTensors(tensors, all);
}

void SavePolicy(PolicyNet& net, const std::string& path, const std::map<std::string, std::string>& meta) {
  lift::WriteBlobFile(path, EncodePolicy(net, meta));
}

namespace {

Result<PolicyNet> Rebuild(const lift::NamedTensors& tensors, const std::map<std::string, std::string>& meta) {
  auto kind = meta.find("kind");
  if (kind == meta.end() || kind->second != kKind) {
    return Status::InvalidArgument("not a policy blob (meta kind != lift.policy)");
  }
  auto text = meta.find("policy_config");
  if (text == meta.end()) return Status::InvalidArgument("policy blob without policy_config");
  auto cfg = PolicyConfigFromText(text->second);
  if (!cfg.ok()) return cfg.status();
  PolicyNet net(*cfg);
  lift::NamedTensors trainable, frozen;
  std::set<std::string> names;
  for (auto& p : net->named_parameters(true)) names.insert(p.key());
  auto trainable_names = net->TrainableNamed();
  std::set<std::string> tn;
  for (auto& [n, t] : trainable_names) tn.insert(n);
  for (const auto& entry : tensors) {
    if (!names.count(entry.first)) {
      return Status::InvalidArgument("policy blob has unknown parameter '" + entry.first + "'");
    }
    (tn.count(entry.first) ? trainable : frozen).push_back(entry);
  }
  if (Status s = net->LoadFrozen(frozen); !s.ok()) return s;
  if (Status s = net->LoadTrainable(trainable); !s.ok()) return s;
  return net;
}

}  // namespace

Result<PolicyNet> DecodePolicy(const void* data, size_t size, std::map<std::string, std::string>* meta) {
  std::map<std::string, std::string> m;
  auto tensors = lift::DecodeTensors(data, size, &m);
  if (!tensors.ok()) return tensors.status();
  if (meta != nullptr) *meta = m;
  return Rebuild(*tensors, m);
}

Result<PolicyNet> LoadPolicy(const std::string& path, std::map<std::string, std::string>* meta) {
  std::map<std::string, std::string> m;
  auto tensors = lift::ReadBlobFile(path, &m);
  if (!tensors.ok()) return tensors.status();
  if (meta != nullptr) *meta = m;
  auto net = Rebuild(*tensors, m);
  if (!net.ok()) return Status::InvalidArgument(path + ": " + net.status().message());
  return net;
}

Result<PolicyNet> BuildFromPrior(const std::string& config_text, const lift::NamedTensors& frozen) {
  auto cfg = PolicyConfigFromText(config_text);
  if (!cfg.ok()) return cfg.status();
  PolicyNet net(*cfg);
  if (Status s = net->LoadFrozen(frozen); !s.ok()) return s;
  return net;
}

}  // namespace lift::policy
