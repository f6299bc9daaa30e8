#include "lift/proposer/openai_client.h"

#include <curl/curl.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "lift/common/logging.h"
#include "lift/common/time.h"

namespace lift::proposer {
namespace {

using Clock = std::chrono::steady_clock;

void GlobalInit() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

size_t WriteBody(char* data, size_t size, size_t n, void* user) {
  static_cast<std::string*>(user)->append(data, size * n);
  return size * n;
}

struct HeaderState {
  double retry_after_s = -1;
};

size_t ReadHeader(char* data, size_t size, size_t n, void* user) {
  std::string line(data, size * n);
  std::string low = line;
  for (char& c : low) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (low.rfind("retry-after:", 0) == 0) {
    char* end = nullptr;
    const double v = std::strtod(line.c_str() + 12, &end);
    if (end != line.c_str() + 12 && v >= 0) static_cast<HeaderState*>(user)->retry_after_s = v;
  }
  return size * n;
}

int Progress(void* user, curl_off_t, curl_off_t, curl_off_t, curl_off_t) {
  return static_cast<std::atomic<bool>*>(user)->load() ? 1 : 0;  // non-zero aborts
}

std::string Snippet(const std::string& s) {
  std::string out = s.substr(0, 200);
  std::replace(out.begin(), out.end(), '\n', ' ');
  return out;
}

}  // namespace

void ValidateOpenAiOptions(const OpenAiOptions& o) {
  if (o.base_url.rfind("http://", 0) != 0 && o.base_url.rfind("https://", 0) != 0) {
    throw std::invalid_argument("openai.base_url '" + o.base_url + "' must start with http:// or https://");
  }
  if (o.endpoint != "chat" && o.endpoint != "completions") {
    throw std::invalid_argument("openai.endpoint '" + o.endpoint + "' must be \"chat\" or \"completions\"");
  }
  if (o.request_timeout_s <= 0) throw std::invalid_argument("openai.request_timeout_s must be > 0");
  if (o.connect_timeout_s <= 0) throw std::invalid_argument("openai.connect_timeout_s must be > 0");
  if (o.deadline_s <= 0) throw std::invalid_argument("openai.deadline_s must be > 0");
  if (o.backoff_initial_s < 0 || o.backoff_max_s < o.backoff_initial_s) {
    throw std::invalid_argument("openai.backoff_initial_s must be >= 0 and <= backoff_max_s");
  }
  if (o.max_retries < 0 || o.max_retries > 100) {
    throw std::invalid_argument("openai.max_retries must be in 0..100");
  }
  if (o.max_concurrent_requests < 1 || o.max_concurrent_requests > 64) {
    throw std::invalid_argument("openai.max_concurrent_requests must be in 1..64");
  }
  if (o.max_tokens < 1 || o.max_tokens > 8192) {
    throw std::invalid_argument("openai.max_tokens must be in 1..8192");
  }
  if (o.temperature < 0 || o.temperature > 2 || o.retry_temperature < 0 || o.retry_temperature > 2) {
    throw std::invalid_argument("openai.temperature and retry_temperature must be in 0..2");
  }
  if (o.stop.size() > 4) throw std::invalid_argument("openai.stop holds at most 4 strings");
  if (o.health_timeout_s < 0) throw std::invalid_argument("openai.health_timeout_s must be >= 0");
  if (!o.extra_body_json.empty()) {
    const auto j = nlohmann::json::parse(o.extra_body_json, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      throw std::invalid_argument("openai.extra_body_json must be a JSON object, got '" + o.extra_body_json + "'");
    }
  }
}

bool SendsApiKeyInTheClear(const OpenAiOptions& o) {
  if (o.api_key.empty() || o.base_url.rfind("http://", 0) != 0) return false;
  std::string host = o.base_url.substr(7);
  host = host.substr(0, host.find('/'));
  if (!host.empty() && host.front() == '[') {
    host = host.substr(1, host.find(']') - 1);  // [::1]:8080
  } else {
    host = host.substr(0, host.find(':'));
  }
  const bool loopback = host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
  return !loopback;
}

OpenAiClient::OpenAiClient(const OpenAiOptions& options, Counters* counters)
    : options_(options), counters_(counters), model_(options.model) {
  ValidateOpenAiOptions(options_);
  while (!options_.base_url.empty() && options_.base_url.back() == '/') options_.base_url.pop_back();
  if (SendsApiKeyInTheClear(options_)) {
    Log("openai")->warn(
        "the API key is sent unencrypted to {} (plain http:// to a host that is not "
        "loopback): use https://, or reach the server over loopback or an SSH tunnel",
        options_.base_url);
  }
  GlobalInit();
}

OpenAiClient::~OpenAiClient() { Cancel(); }

void OpenAiClient::Cancel() {
  cancelled_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  wake_.notify_all();
}

void OpenAiClient::Count(const std::string& name) {
  if (counters_ != nullptr) counters_->Add(name);
}

std::string OpenAiClient::Url(const std::string& path) const {
  if (!path.empty() && path[0] == '/') {
    const size_t scheme = options_.base_url.find("://");
    const size_t slash = options_.base_url.find('/', scheme + 3);
    return options_.base_url.substr(0, slash) + path;
  }
  return options_.base_url + "/" + path;
}

OpenAiClient::HttpResult OpenAiClient::Http(const std::string& method, const std::string& url, const std::string& body,
                                            double timeout_s) {
  HttpResult result;
  CURL* curl = curl_easy_init();
  if (curl == nullptr) {
    result.error = "curl_easy_init failed";
    return result;
  }
  HeaderState headers_in;
  curl_slist* headers = nullptr;
  headers = curl_slist_append(headers, "Content-Type: application/json");
  headers = curl_slist_append(headers, "Accept: application/json");
  if (!options_.api_key.empty()) {
    headers = curl_slist_append(headers, ("Authorization: Bearer " + options_.api_key).c_str());
  }
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  // Loopback servers are never reached through a proxy from the environment.
  curl_easy_setopt(curl, CURLOPT_NOPROXY, "localhost,127.0.0.1,::1");
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS,
                   static_cast<long>(std::min(options_.connect_timeout_s, timeout_s) * 1000));
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, std::max(1L, static_cast<long>(timeout_s * 1000)));
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, WriteBody);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &result.body);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, ReadHeader);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &headers_in);
  curl_easy_setopt(curl, CURLOPT_NOPROGRESS, 0L);
  curl_easy_setopt(curl, CURLOPT_XFERINFOFUNCTION, Progress);
  curl_easy_setopt(curl, CURLOPT_XFERINFODATA, &cancelled_);
  if (method == "POST") {
    curl_easy_setopt(curl, CURLOPT_POST, 1L);
    curl_easy_setopt(curl, CURLOPT_POSTFIELDS, body.c_str());
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE, static_cast<long>(body.size()));
  }
  const CURLcode rc = curl_easy_perform(curl);
  if (rc == CURLE_OK) {
    curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &result.status);
  } else {
    result.error = curl_easy_strerror(rc);
    result.timed_out = rc == CURLE_OPERATION_TIMEDOUT;
  }
  result.retry_after_s = headers_in.retry_after_s;
  curl_slist_free_all(headers);
  curl_easy_cleanup(curl);
  return result;
}

bool OpenAiClient::AcquireSlot(Clock::time_point until) {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool got = wake_.wait_until(
      lock, until, [this] { return cancelled_.load() || in_flight_ < options_.max_concurrent_requests; });
  if (!got || cancelled_) return false;
  ++in_flight_;
  return true;
}

void OpenAiClient::ReleaseSlot() {
  std::lock_guard<std::mutex> lock(mutex_);
  --in_flight_;
  wake_.notify_all();
}

bool OpenAiClient::SleepFor(double seconds) {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_for(lock, std::chrono::duration<double>(seconds), [this] { return cancelled_.load(); });
  return !cancelled_;
}

Status OpenAiClient::CheckHealth(const StopToken* stop) {
  if (options_.health_path.empty() && !model_.empty()) return Status::Ok();
  // Without a model name the list of models is needed anyway.
  const std::string path = options_.health_path.empty() ? "models" : options_.health_path;
  const std::string url = Url(path);
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(options_.health_timeout_s));
  std::string last;
  int polls = 0;
  auto stopped = [&] { return cancelled_.load() || (stop != nullptr && stop->requested()); };
  while (!stopped()) {
    ++polls;
    const HttpResult r = Http("GET", url, "", std::max(0.5, options_.connect_timeout_s));
    if (r.status >= 200 && r.status < 300) {
      if (model_.empty()) {
        const auto j = nlohmann::json::parse(r.body, nullptr, false);
        if (j.is_object() && j.contains("data") && j["data"].is_array() && !j["data"].empty() &&
            j["data"][0].contains("id") && j["data"][0]["id"].is_string()) {
          model_ = j["data"][0]["id"].get<std::string>();
          Log("openai")->info("model not configured: using '{}', the first listed by {}", model_, url);
        } else if (path == "models") {
          return Status::Unavailable("LLM server at " + options_.base_url + ": GET " + url +
                                     " lists no model (body: '" + Snippet(r.body) + "'); set proposer.openai.model");
        } else {
          return Status::Unavailable("proposer.openai.model is empty and " + url +
                                     " does not list models; set proposer.openai.model");
        }
      }
      Log("openai")->info("LLM server {} is up (GET {} -> {}, model '{}')", options_.base_url, url, r.status, model_);
      return Status::Ok();
    }
    if (r.status == 0) {
      last = r.error;
    } else {
      last = "HTTP " + std::to_string(r.status) + " '" + Snippet(r.body) + "'";
      // 503 = still loading the model (llama.cpp); anything else will not heal.
      if (r.status != 503 && r.status != 502 && r.status != 504) break;
    }
    if (Clock::now() >= until) break;
    if (polls == 1) {
      Log("openai")->warn("LLM server {} not ready ({}); polling for up to {:.1f} s", options_.base_url, last,
                          options_.health_timeout_s);
    }
    // Short sleeps so a stop request is seen within 0.1 s.
    const auto next = Clock::now() + std::chrono::seconds(1);
    while (Clock::now() < std::min(next, until) && !stopped()) {
      if (!SleepFor(0.1)) break;
    }
  }
  if (stopped()) return Status::Closed("health check stopped");
  return Status::Unavailable("LLM server unreachable: GET " + url + " failed after " + std::to_string(polls) +
                             " tries within " + std::to_string(static_cast<int>(options_.health_timeout_s)) +
                             " s: " + last +
                             ". Is the server running (e.g. llama-server --port "
                             "8080, vllm serve, ollama serve) and proposer.openai.base_url right?");
}

std::string OpenAiClient::RequestBody(const std::string& prompt, int attempt) const {
  nlohmann::json body = nlohmann::json::object();
  if (!options_.extra_body_json.empty()) body = nlohmann::json::parse(options_.extra_body_json);
  body["model"] = model_.empty() ? "default" : model_;
  if (options_.endpoint == "chat") {
    nlohmann::json messages = nlohmann::json::array();
    if (!options_.system_prompt.empty()) {
      messages.push_back({{"role", "system"}, {"content", options_.system_prompt}});
    }
    messages.push_back({{"role", "user"}, {"content", prompt}});
    body["messages"] = messages;
  } else {
    body["prompt"] = prompt;
  }
  body["temperature"] = attempt == 0 ? options_.temperature : options_.retry_temperature;
  body["max_tokens"] = options_.max_tokens;
  body["seed"] = options_.seed + attempt;
  if (!options_.stop.empty()) body["stop"] = options_.stop;
  body["stream"] = false;
  body["n"] = 1;
  return body.dump();
}

Result<std::string> OpenAiClient::Complete(const std::string& prompt, int attempt) {
  const auto start = Clock::now();
  const auto until =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.deadline_s));
  if (cancelled_) return Status::Closed("client cancelled");
  if (!AcquireSlot(until)) {
    if (cancelled_) return Status::Closed("client cancelled");
    Count("http.error.no_slot");
    return Status::Timeout("no free request slot within the deadline (" +
                           std::to_string(options_.max_concurrent_requests) + " in flight)");
  }
  struct SlotGuard {
    OpenAiClient* c;
    ~SlotGuard() { c->ReleaseSlot(); }
  } guard{this};

  const std::string url = Url(options_.endpoint == "chat" ? "chat/completions" : "completions");
  const std::string body = RequestBody(prompt, attempt);
  std::string last_error;
  double backoff = options_.backoff_initial_s;
  for (int retry = 0; retry <= options_.max_retries; ++retry) {
    if (retry > 0) Count("http.retries");
    const double left = Seconds(until - Clock::now());
    if (left <= 0) break;
    Count("http.requests");
    const HttpResult r = Http("POST", url, body, std::min(options_.request_timeout_s, left));
    if (cancelled_) return Status::Closed("client cancelled");
    double wait = backoff;
    if (r.status == 200) {
      const auto j = nlohmann::json::parse(r.body, nullptr, false);
      if (j.is_discarded() || !j.is_object()) {
        Count("http.error.bad_json");
        return Status::InvalidArgument("bad_json: " + url +
                                       " answered 200 with a body that is "
                                       "not a JSON object: '" +
                                       Snippet(r.body) + "'");
      }
      if (!j.contains("choices") || !j["choices"].is_array()) {
        Count("http.error.bad_json");
        return Status::InvalidArgument("bad_json: no 'choices' array in the reply of " + url + ": '" + Snippet(r.body) +
                                       "'");
      }
      if (j["choices"].empty()) {
        Count("http.error.empty_choices");
        return Status::InvalidArgument("empty_choices: " + url + " returned no choices");
      }
      const auto& c = j["choices"][0];
      std::string text;
      if (c.is_object() && c.contains("message") && c["message"].is_object() && c["message"].contains("content") &&
          c["message"]["content"].is_string()) {
        text = c["message"]["content"].get<std::string>();
      } else if (c.is_object() && c.contains("text") && c["text"].is_string()) {
        text = c["text"].get<std::string>();
      } else {
        Count("http.error.empty_choices");
        return Status::InvalidArgument("empty_choices: choices[0] of " + url + " has no text or message.content");
      }
      Count("http.ok");
      return text;
    }
    if (r.status == 0) {
      if (r.timed_out) {
        Count("http.error.timeout");
        last_error = "timeout after " + std::to_string(Seconds(Clock::now() - start)) + " s";
      } else {
        Count("http.error.connect");
        last_error = r.error;
      }
    } else if (r.status == 429 || r.status == 408) {
      Count("http.error.http_429");
      last_error = "HTTP " + std::to_string(r.status) + " '" + Snippet(r.body) + "'";
      if (r.retry_after_s >= 0) wait = r.retry_after_s;
    } else if (r.status >= 500) {
      Count("http.error.http_5xx");
      last_error = "HTTP " + std::to_string(r.status) + " '" + Snippet(r.body) + "'";
      if (r.retry_after_s >= 0) wait = r.retry_after_s;
    } else {
      Count("http.error.http_4xx");
      return Status::InvalidArgument("http_4xx: POST " + url + " -> HTTP " + std::to_string(r.status) + " '" +
                                     Snippet(r.body) + "'");
    }
    if (retry == options_.max_retries) break;
    const double remaining = Seconds(until - Clock::now());
    if (remaining <= 0) break;
    Log("openai")->warn("POST {} failed ({}); retry {}/{} in {:.2f} s", url, last_error, retry + 1,
                        options_.max_retries, std::min(wait, remaining));
    if (!SleepFor(std::min(wait, remaining))) return Status::Closed("client cancelled");
    backoff = std::min(backoff * 2, options_.backoff_max_s);
  }
  if (Clock::now() >= until) {
    return Status::Timeout("deadline of " + std::to_string(options_.deadline_s) + " s passed for " + url + ": " +
                           last_error);
  }
  return Status::Unavailable("POST " + url + " failed after " + std::to_string(options_.max_retries) +
                             " retries: " + last_error);
}

OpenAiBackend::OpenAiBackend(const OpenAiOptions& options, Counters* counters)
    : options_(options), client_(options, counters) {}

std::string OpenAiBackend::Key() const {
  std::ostringstream os;
  os << "openai:" << client_.model() << "@" << options_.base_url << ":" << options_.endpoint
     << ":t=" << options_.temperature << ":seed=" << options_.seed << ":max=" << options_.max_tokens;
  return os.str();
}

Result<BackendReply> OpenAiBackend::Ask(const ProposalRequest& request) {
  Result<std::string> text = client_.Complete(request.prompt, request.attempt);
  if (!text.ok()) return text.status();
  BackendReply reply;
  reply.text = std::move(text).value();
  return reply;
}

}  // namespace lift::proposer
