#include "lift/eval/config.h"

#include <stdexcept>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/reflection.h>
#include <google/protobuf/text_format.h>

#include "lift/world/setup.h"
#include "run_config.pb.h"

namespace lift::eval {
namespace pb = google::protobuf;

void ValidateEvalConfig(const lift::config::RunConfig& cfg, const ConfigSource* source) {
  auto where = [&](const std::string& path) { return source ? source->Where(path) : path; };
  const auto& e = cfg.eval();
  if (e.episodes() < 1 || e.episodes() > 10000) throw ConfigError(where("eval.episodes"), "must be in 1..10000");
  if (e.parallel_envs() < 1 || e.parallel_envs() > 256) {
    throw ConfigError(where("eval.parallel_envs"), "must be in 1..256");
  }
  if (e.threads() < 1 || e.threads() > 64) throw ConfigError(where("eval.threads"), "must be in 1..64");
  if (e.max_steps() > 100000) throw ConfigError(where("eval.max_steps"), "must be <= 100000");
  if (e.gif_delay_cs() < 1) throw ConfigError(where("eval.gif_delay_cs"), "must be >= 1");
  for (int i = 0; i < e.tasks_size(); ++i) {
    try {
      lift::world::ParseSetup(e.tasks(i));
    } catch (const std::invalid_argument& ex) {
      throw ConfigError(where("eval.tasks"), ex.what());
    }
  }
}

void OverlayMessage(const pb::Message& overlay, pb::Message* base) {
  const pb::Reflection* src = overlay.GetReflection();
  const pb::Reflection* dst = base->GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  src->ListFields(overlay, &fields);
  for (const pb::FieldDescriptor* f : fields) {
    if (f->is_repeated()) {
      dst->ClearField(base, f);
      for (int i = 0; i < src->FieldSize(overlay, f); ++i) {
        switch (f->cpp_type()) {
          case pb::FieldDescriptor::CPPTYPE_MESSAGE:
            dst->AddMessage(base, f)->CopyFrom(src->GetRepeatedMessage(overlay, f, i));
            break;
          case pb::FieldDescriptor::CPPTYPE_STRING:
            dst->AddString(base, f, src->GetRepeatedString(overlay, f, i));
            break;
          case pb::FieldDescriptor::CPPTYPE_INT32: dst->AddInt32(base, f, src->GetRepeatedInt32(overlay, f, i)); break;
          case pb::FieldDescriptor::CPPTYPE_INT64: dst->AddInt64(base, f, src->GetRepeatedInt64(overlay, f, i)); break;
          case pb::FieldDescriptor::CPPTYPE_UINT32:
            dst->AddUInt32(base, f, src->GetRepeatedUInt32(overlay, f, i));
            break;
          case pb::FieldDescriptor::CPPTYPE_UINT64:
            dst->AddUInt64(base, f, src->GetRepeatedUInt64(overlay, f, i));
            break;
          case pb::FieldDescriptor::CPPTYPE_DOUBLE:
            dst->AddDouble(base, f, src->GetRepeatedDouble(overlay, f, i));
            break;
          case pb::FieldDescriptor::CPPTYPE_FLOAT: dst->AddFloat(base, f, src->GetRepeatedFloat(overlay, f, i)); break;
          case pb::FieldDescriptor::CPPTYPE_BOOL: dst->AddBool(base, f, src->GetRepeatedBool(overlay, f, i)); break;
          case pb::FieldDescriptor::CPPTYPE_ENUM: dst->AddEnum(base, f, src->GetRepeatedEnum(overlay, f, i)); break;
        }
      }
      continue;
    }
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_MESSAGE:
        OverlayMessage(src->GetMessage(overlay, f), dst->MutableMessage(base, f));
        break;
      case pb::FieldDescriptor::CPPTYPE_STRING: dst->SetString(base, f, src->GetString(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_INT32: dst->SetInt32(base, f, src->GetInt32(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_INT64: dst->SetInt64(base, f, src->GetInt64(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_UINT32: dst->SetUInt32(base, f, src->GetUInt32(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_UINT64: dst->SetUInt64(base, f, src->GetUInt64(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: dst->SetDouble(base, f, src->GetDouble(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_FLOAT: dst->SetFloat(base, f, src->GetFloat(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_BOOL: dst->SetBool(base, f, src->GetBool(overlay, f)); break;
      case pb::FieldDescriptor::CPPTYPE_ENUM: dst->SetEnum(base, f, src->GetEnum(overlay, f)); break;
    }
  }
}

lift::config::RunConfig ComposeConfig(const std::string& base_path, const std::string& overlay_path,
                                      const std::vector<std::string>& overrides) {
  lift::config::RunConfig base, overlay;
  LoadTextConfig(base_path, {}, &base);
  if (!overlay_path.empty()) LoadTextConfig(overlay_path, {}, &overlay);
  OverlayMessage(overlay, &base);
  for (const auto& o : overrides) ApplyOverride(o, &base);
  return base;
}

std::string ComposedConfigText(const lift::config::RunConfig& cfg, const std::string& base_path,
                               const std::string& overlay_path, const std::vector<std::string>& overrides) {
  std::string text;
  pb::TextFormat::PrintToString(cfg, &text);
  std::string header = "# Composed by lift-eval compose: base " + (base_path.empty() ? "<defaults>" : base_path) +
                       ", method overlay " + (overlay_path.empty() ? "<none>" : overlay_path);
  for (const auto& o : overrides) header += ", --set " + o;
  return header + "\n" + text;
}

const std::vector<std::string>& MethodNames() {
  static const std::vector<std::string> kNames = {
      "prior", "apt", "apt_vlm", "lift", "lift_oracle", "lift_no_stabilization", "lift_no_prior", "lift_softmax"};
  return kNames;
}

std::string PaperLabel(const std::string& method) {
  if (method == "prior") return "VPT (prior only)";
  if (method == "apt") return "APT";
  if (method == "apt_vlm") return "APT w/ MineCLIP";
  if (method == "lift") return "LiFT";
  if (method == "lift_oracle") return "LiFT w/ Oracle Tasks";
  if (method == "lift_no_stabilization") return "LiFT w/o reward stabilization";
  if (method == "lift_no_prior") return "LiFT w/o prior initialization";
  if (method == "lift_softmax") return "LiFT, softmax reward";
  throw std::invalid_argument("unknown method '" + method + "'");
}

}  // namespace lift::eval
