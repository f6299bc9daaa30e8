#include "lift/bridge/bridge.h"

#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "bridge.pb.h"
#include "lift/bridge/transport.h"
#include "lift/common/check.h"
#include "lift/common/logging.h"
#include "lift/common/time.h"
#include "lift/world/action.h"

namespace lift::bridge {
namespace {

// The Counters field behind FlatNames()[j] (the order of Counters::Flatten).
int32_t& CounterSlot(world::Counters& c, size_t j) {
  const size_t items = world::kNumItems - 1;  // every item but none
  if (j < items) return c.inventory[j + 1];
  j -= items;
  if (j < static_cast<size_t>(world::kNumSpecies)) return c.kill_entity[j];
  j -= world::kNumSpecies;
  if (j < items) return c.use_item[j + 1];
  j -= items;
  return c.mine_block[j + 1];
}

std::string HeadPlace(size_t h, size_t v) {
  return "action_space.heads[" + std::to_string(h) + "] (" + world::ActionHeadNames()[h] + ") value " +
         std::to_string(v);
}

}  // namespace

ActionTable ActionTable::FromActionSpace(const std::string& serialized) {
  ActionSpace space;
  if (!space.ParseFromString(serialized)) throw std::runtime_error("action_space: unparsable");
  ActionTable t;
  auto fail = [](const std::string& m) { throw std::runtime_error("action mapping: " + m); };
  if (space.sizes_size() == 0) fail("action_space.sizes is empty");
  for (int c = 0; c < space.sizes_size(); ++c) {
    if (space.sizes(c) == 0) fail("action_space.sizes[" + std::to_string(c) + "] is 0");
    t.sizes_.push_back(space.sizes(c));
    t.names_.push_back(c < space.names_size() ? space.names(c) : "c" + std::to_string(c));
  }
  const size_t n = t.sizes_.size();
  if (space.names_size() != 0 && static_cast<size_t>(space.names_size()) != n) {
    fail(std::to_string(space.names_size()) + " names for " + std::to_string(n) + " components");
  }
  if (static_cast<size_t>(space.noop_size()) != n) {
    fail("action_space.noop has " + std::to_string(space.noop_size()) + " values for " + std::to_string(n) +
         " components");
  }
  std::vector<uint32_t> noop(space.noop().begin(), space.noop().end());
  for (size_t c = 0; c < n; ++c) {
    if (noop[c] >= t.sizes_[c])
      fail("action_space.noop[" + std::to_string(c) + "] = " + std::to_string(noop[c]) +
           " >= " + std::to_string(t.sizes_[c]));
  }
  const auto& lift_names = world::ActionHeadNames();
  const auto& lift_sizes = world::ActionHeadSizes();
  if (static_cast<size_t>(space.heads_size()) != lift_names.size()) {
    fail(std::to_string(space.heads_size()) + " head mappings; lift has " + std::to_string(lift_names.size()) +
         " heads (move, jump, yaw, pitch, functional)");
  }
  std::map<uint32_t, size_t> owner;  // component -> the lift head that sets it
  // per head, per value: the assignments
  std::vector<std::vector<std::vector<std::pair<uint32_t, uint32_t>>>> heads(lift_names.size());
  for (size_t h = 0; h < lift_names.size(); ++h) {
    const HeadMapping& m = space.heads(static_cast<int>(h));
    if (m.lift_head() != lift_names[h]) {
      fail("action_space.heads[" + std::to_string(h) + "] is '" + m.lift_head() + "', lift's head " +
           std::to_string(h) + " is '" + lift_names[h] + "'");
    }
    if (m.values_size() != lift_sizes[h]) {
      fail("action_space.heads[" + std::to_string(h) + "] (" + lift_names[h] + ") maps " +
           std::to_string(m.values_size()) + " values; the head has " + std::to_string(lift_sizes[h]));
    }
    heads[h].resize(static_cast<size_t>(lift_sizes[h]));
    for (size_t v = 0; v < static_cast<size_t>(lift_sizes[h]); ++v) {
      const Assignment& a = m.values(static_cast<int>(v));
      if (a.components_size() != a.settings_size())
        fail(HeadPlace(h, v) + ": components and settings differ in length");
      for (int i = 0; i < a.components_size(); ++i) {
        const uint32_t c = a.components(i), setting = a.settings(i);
        if (c >= n) fail(HeadPlace(h, v) + " sets component " + std::to_string(c) + " of " + std::to_string(n));
        if (setting >= t.sizes_[c]) {
          fail(HeadPlace(h, v) + " sets " + t.names_[c] + " to " + std::to_string(setting) + " (size " +
               std::to_string(t.sizes_[c]) + ")");
        }
        auto [it, fresh] = owner.emplace(c, h);
        if (!fresh && it->second != h) {
          fail(t.names_[c] + " is set by two heads (" + lift_names[it->second] + " and " + lift_names[h] +
               "): their actions would overwrite each other");
        }
        heads[h][v].emplace_back(c, setting);
      }
    }
  }
  const int num = world::NumActions();
  t.table_.resize(static_cast<size_t>(num));
  for (int flat = 0; flat < num; ++flat) {
    Result<world::Action> a = world::DecodeAction(static_cast<uint16_t>(flat));
    const uint8_t values[] = {a->move, a->jump, a->yaw, a->pitch, a->functional};
    std::vector<uint32_t> env_action = noop;
    for (size_t h = 0; h < heads.size(); ++h) {
      for (const auto& [c, setting] : heads[h][values[h]]) env_action[c] = setting;
    }
    t.table_[static_cast<size_t>(flat)] = std::move(env_action);
  }
  return t;
}

std::string ActionTable::Describe(uint16_t flat_action) const {
  std::string out = world::ActionToString(*world::DecodeAction(flat_action)) + " ->";
  const auto& v = Map(flat_action);
  for (size_t c = 0; c < v.size(); ++c) out += " " + names_[c] + "=" + std::to_string(v[c]);
  return out;
}

struct BridgeEnvironments::Impl {
  struct Env {
    std::vector<uint8_t> frame;
    world::Counters counters;
    world::SceneDescription scene;
    int steps = 0;
    bool lost = false;  // the bridge restarted under a running episode
  };

  Impl(const BridgeOptions& o, Counters* c) : options(o), counters(c) {
    envs.resize(static_cast<size_t>(o.num_envs));
    for (Env& e : envs) e.frame.assign(static_cast<size_t>(o.height) * o.width * 3, 0);
  }

  // Starts or connects and handshakes; throws on what no restart can fix.
  void Start();
  // After a transport failure: counts it, restarts, marks running episodes
  // lost. Throws when max_restarts in a row are used up.
  void Fail(const std::string& counter, const Status& why, const std::string& during);
  // One request and its reply; Ok or the failure (not yet handled).
  Status Call(Request* request, Reply* reply, double timeout_s, std::string* counter);
  // Checks one observation for env k; fills it in when valid.
  Status Accept(const Observation& o, size_t k);

  BridgeOptions options;
  Counters* counters;
  std::unique_ptr<ChildProcess> child;
  Fd connection;  // socket mode
  int fd = -1;
  uint64_t seq = 0;
  std::string environment;
  ActionTable table;
  std::vector<size_t> counter_slots;  // HelloReply.counter_names -> FlatNames index
  std::vector<Env> envs;
  int restarts = 0;
  int restarts_in_a_row = 0;
  int64_t malformed_logged = 0;
};

void BridgeEnvironments::Impl::Start() {
  const auto deadline = Clock::now() + FromSeconds(options.start_timeout_s);
  child.reset();
  connection.Reset();
  if (!options.command.empty()) {
    child = std::make_unique<ChildProcess>(options.command);
    fd = child->socket();
    Log()->info("environment bridge: started '{}' (pid {})", options.command, child->pid());
  } else {
    Result<Fd> c = ConnectUnix(options.socket, deadline);
    if (!c.ok()) throw std::runtime_error("environment bridge: " + c.status().message());
    connection = std::move(c).value();
    fd = connection.get();
  }
  seq = 0;
  Request request;
  Hello* hello = request.mutable_hello();
  hello->set_protocol_version(kProtocolVersion);
  hello->set_num_envs(static_cast<uint32_t>(options.num_envs));
  hello->set_height(static_cast<uint32_t>(options.height));
  hello->set_width(static_cast<uint32_t>(options.width));
  hello->set_max_steps(static_cast<uint32_t>(options.max_steps));
  for (const auto& n : world::ActionHeadNames()) hello->add_lift_head_names(n);
  for (int s : world::ActionHeadSizes()) hello->add_lift_head_sizes(static_cast<uint32_t>(s));
  for (const auto& n : world::Counters::FlatNames()) hello->add_lift_counter_names(n);
  Reply reply;
  std::string counter;
  const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
  if (Status s = Call(&request, &reply, std::max(0.0, left), &counter); !s.ok()) {
    throw std::runtime_error("environment bridge: no hello from '" +
                             (options.command.empty() ? options.socket : options.command) + "' (start_timeout_s " +
                             std::to_string(static_cast<int>(options.start_timeout_s)) + " s): " + s.message());
  }
  if (!reply.has_hello()) throw std::runtime_error("environment bridge: the reply to hello is no HelloReply");
  const HelloReply& h = reply.hello();
  auto refuse = [&](const std::string& m) {
    throw std::runtime_error("environment bridge handshake with '" + h.environment() + "': " + m);
  };
  if (!h.error().empty()) refuse("the environment refused: " + h.error());
  if (h.protocol_version() != kProtocolVersion) {
    refuse("protocol version " + std::to_string(h.protocol_version()) + ", this actor speaks " +
           std::to_string(kProtocolVersion));
  }
  if (h.num_envs() != static_cast<uint32_t>(options.num_envs)) {
    refuse(std::to_string(h.num_envs()) + " envs, the actor has " + std::to_string(options.num_envs));
  }
  if (h.height() != static_cast<uint32_t>(options.height) || h.width() != static_cast<uint32_t>(options.width)) {
    refuse("frames " + std::to_string(h.height()) + "x" + std::to_string(h.width()) + ", world.height x width is " +
           std::to_string(options.height) + "x" + std::to_string(options.width));
  }
  try {
    table = ActionTable::FromActionSpace(h.action_space().SerializeAsString());
  } catch (const std::runtime_error& e) {
    refuse(e.what());
  }
  const auto& names = world::Counters::FlatNames();
  counter_slots.clear();
  std::set<std::string> seen;
  for (const std::string& name : h.counter_names()) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) refuse("unknown counter '" + name + "' (lift's are world::Counters::FlatNames())");
    if (!seen.insert(name).second) refuse("counter '" + name + "' listed twice");
    counter_slots.push_back(static_cast<size_t>(it - names.begin()));
  }
  environment = h.environment();
  Log()->info("environment bridge: '{}', protocol {}, {} envs of {}x{}, {} action components, {} counters", environment,
              h.protocol_version(), h.num_envs(), h.height(), h.width(), table.components(), counter_slots.size());
}

Status BridgeEnvironments::Impl::Call(Request* request, Reply* reply, double timeout_s, std::string* counter) {
  request->set_seq(++seq);
  const auto deadline = Clock::now() + FromSeconds(timeout_s);
  auto classify = [&](const Status& s) {
    std::string exit;
    const auto grace = std::chrono::milliseconds(s.IsTimeout() ? 0 : 500);
    if (child && child->WaitExited(grace, &exit)) {
      *counter = "bridge.died";
      return Status::Closed("the environment process ended (" + exit + "): " + s.message());
    }
    *counter = s.IsTimeout() ? "bridge.timeout" : s.IsClosed() ? "bridge.died" : "bridge.malformed_reply";
    return s;
  };
  if (Status s = WriteMessage(fd, *request, deadline); !s.ok()) return classify(s);
  if (Status s = ReadMessage(fd, reply, deadline); !s.ok()) return classify(s);
  if (reply->seq() != request->seq()) {
    *counter = "bridge.malformed_reply";
    return Status::InvalidArgument("reply seq " + std::to_string(reply->seq()) + " to request " +
                                   std::to_string(request->seq()));
  }
  if (!reply->error().empty()) {
    *counter = "bridge.error";
    return Status::Internal("the environment says: " + reply->error());
  }
  return Status::Ok();
}

void BridgeEnvironments::Impl::Fail(const std::string& counter, const Status& why, const std::string& during) {
  counters->Add(counter);
  Log()->error("environment bridge ({}): {} during {}: restarting it ({} of at most {} in a row)", environment,
               why.ToString(), during, restarts_in_a_row + 1, options.max_restarts);
  if (restarts_in_a_row >= options.max_restarts) {
    throw std::runtime_error("environment bridge: gave up after " + std::to_string(options.max_restarts) +
                             " restarts in a row (bridge.max_restarts); the last failure: " + why.ToString() +
                             " during " + during);
  }
  ++restarts_in_a_row;
  ++restarts;
  counters->Add("bridge.restarts");
  for (Env& e : envs) e.lost = true;
  Start();
}

Status BridgeEnvironments::Impl::Accept(const Observation& o, size_t k) {
  if (o.env() != k)
    return Status::InvalidArgument("an observation of env " + std::to_string(o.env()) + " for env " +
                                   std::to_string(k));
  Env& e = envs[k];
  if (o.frame().size() != e.frame.size()) {
    return Status::InvalidArgument("env " + std::to_string(k) + ": a frame of " + std::to_string(o.frame().size()) +
                                   " bytes, " + std::to_string(options.height) + "x" + std::to_string(options.width) +
                                   "x3 = " + std::to_string(e.frame.size()) + " expected");
  }
  if (static_cast<size_t>(o.counters_size()) != counter_slots.size()) {
    return Status::InvalidArgument("env " + std::to_string(k) + ": " + std::to_string(o.counters_size()) +
                                   " counters, the hello named " + std::to_string(counter_slots.size()));
  }
  std::copy(o.frame().begin(), o.frame().end(), e.frame.begin());
  world::Counters c;
  for (size_t i = 0; i < counter_slots.size(); ++i) CounterSlot(c, counter_slots[i]) = o.counters(static_cast<int>(i));
  e.counters = c;
  if (o.has_scene()) {
    const Scene& s = o.scene();
    e.scene = world::SceneDescription{};
    e.scene.blocks_seen.assign(s.blocks_seen().begin(), s.blocks_seen().end());
    e.scene.entities_faced.assign(s.entities_faced().begin(), s.entities_faced().end());
    e.scene.entity_distances.assign(s.entity_distances().begin(), s.entity_distances().end());
    e.scene.item_in_hand = s.item_in_hand();
    e.scene.night = s.night();
  }
  return Status::Ok();
}

BridgeEnvironments::BridgeEnvironments(const BridgeOptions& options, Counters* counters)
    : impl_(std::make_unique<Impl>(options, counters)), options_(options) {
  if (options.command.empty() == options.socket.empty()) {
    throw std::invalid_argument("environment bridge: set exactly one of command and socket");
  }
  if (options.num_envs < 1) throw std::invalid_argument("environment bridge: num_envs must be >= 1");
  impl_->Start();
}

BridgeEnvironments::~BridgeEnvironments() {
  Impl& m = *impl_;
  if (m.fd < 0) return;
  // A polite close, briefly: the process group is stopped anyway.
  Request request;
  request.mutable_close();
  Reply reply;
  std::string counter;
  (void)m.Call(&request, &reply, 2.0, &counter);
}

std::string BridgeEnvironments::Name() const { return "bridge:" + impl_->environment; }

void BridgeEnvironments::Reset(int env, world::Setup setup, uint32_t world_seed, uint64_t episode_seed) {
  Impl& m = *impl_;
  LIFT_CHECK_MSG(env >= 0 && env < options_.num_envs, "env " << env);
  const size_t k = static_cast<size_t>(env);
  while (true) {  // a failed reset restarts the bridge and is tried again (Fail bounds it)
    Request request;
    lift::bridge::Reset* r = request.mutable_reset();
    r->set_env(static_cast<uint32_t>(env));
    r->set_setup(world::SetupName(setup));
    r->set_world_seed(world_seed);
    r->set_episode_seed(episode_seed);
    Reply reply;
    std::string counter;
    Status s = m.Call(&request, &reply, options_.timeout_s, &counter);
    if (s.ok() && (!reply.has_observations() || reply.observations().observations_size() != 1)) {
      counter = "bridge.malformed_reply";
      s = Status::InvalidArgument("the reply to reset is not one observation");
    }
    if (s.ok()) {
      s = m.Accept(reply.observations().observations(0), k);
      if (!s.ok()) counter = "bridge.malformed_frame";
    }
    if (s.ok()) {  // (only a good step ends a run of restarts: a bridge may reset fine and die at steps)
      m.envs[k].steps = 0;
      m.envs[k].lost = false;
      return;
    }
    m.Fail(counter, s, "reset of env " + std::to_string(env));
  }
}

void BridgeEnvironments::Step(const std::vector<uint16_t>& actions, const std::vector<bool>& active,
                              std::vector<world::EnvOutcome>* out) {
  Impl& m = *impl_;
  const size_t n = m.envs.size();
  LIFT_CHECK(actions.size() == n && active.size() == n);
  out->assign(n, world::EnvOutcome{});
  Request request;
  lift::bridge::Step* step = request.mutable_step();
  std::vector<size_t> sent;
  for (size_t k = 0; k < n; ++k) {
    if (!active[k]) continue;
    if (m.envs[k].lost) {
      (*out)[k].failed = true;  // its episode ran in a bridge that was restarted
      m.envs[k].lost = false;
      continue;
    }
    EnvAction* a = step->add_actions();
    a->set_env(static_cast<uint32_t>(k));
    a->set_lift_action(actions[k]);
    for (uint32_t v : m.table.Map(actions[k])) a->add_action(v);
    sent.push_back(k);
  }
  if (sent.empty()) return;
  Reply reply;
  std::string counter;
  Status s = m.Call(&request, &reply, options_.timeout_s, &counter);
  if (s.ok() &&
      (!reply.has_observations() || static_cast<size_t>(reply.observations().observations_size()) != sent.size())) {
    counter = "bridge.malformed_reply";
    s = Status::InvalidArgument("the reply to a step of " + std::to_string(sent.size()) + " envs has " +
                                std::to_string(reply.observations().observations_size()) + " observations");
  }
  if (!s.ok()) {
    for (size_t k : sent) (*out)[k].failed = true;
    m.Fail(counter, s, "a step of " + std::to_string(sent.size()) + " envs");
    for (size_t k : sent) m.envs[k].lost = false;  // reported failed now
    return;
  }
  m.restarts_in_a_row = 0;
  for (size_t i = 0; i < sent.size(); ++i) {
    const size_t k = sent[i];
    const Observation& o = reply.observations().observations(static_cast<int>(i));
    world::EnvOutcome& r = (*out)[k];
    if (Status a = m.Accept(o, k); !a.ok()) {
      r.failed = true;
      m.counters->Add("bridge.malformed_frame");
      if (m.malformed_logged++ < 10 || m.malformed_logged % 100 == 0) {
        Log()->warn("environment bridge ({}): observation dropped, the episode of env {} is lost: {} ({} so far)",
                    m.environment, k, a.message(), m.malformed_logged);
      }
      continue;
    }
    Impl::Env& e = m.envs[k];
    ++e.steps;
    r.stepped = true;
    r.terminal = o.terminal();
    r.truncated = !r.terminal && (o.truncated() || e.steps >= options_.max_steps);
  }
}

const uint8_t* BridgeEnvironments::frame(int env) const {
  return impl_->envs.at(static_cast<size_t>(env)).frame.data();
}
const world::Counters& BridgeEnvironments::counters(int env) const {
  return impl_->envs.at(static_cast<size_t>(env)).counters;
}
world::SceneDescription BridgeEnvironments::scene(int env) const {
  return impl_->envs.at(static_cast<size_t>(env)).scene;
}

world::SceneDescription BridgeEnvironments::DescribeStartState(world::Setup setup, uint32_t world_seed) {
  Reset(0, setup, world_seed, 0);
  return scene(0);
}

const ActionTable& BridgeEnvironments::action_table() const { return impl_->table; }
int BridgeEnvironments::restarts() const { return impl_->restarts; }

}  // namespace lift::bridge
