#include "lift/proposer/parser.h"

#include <algorithm>
#include <cctype>
#include <set>

#include <nlohmann/json.hpp>

namespace lift::proposer {
namespace {

enum class Kind { kNone, kTarget, kNegatives, kResponse, kInput };

struct Segment {
  Kind kind = Kind::kNone;
  std::string text;
  bool bulleted = false;  // the line started with a bullet or a number
  bool after_blank = false;  // an empty line came before this one
};

bool IsAlpha(char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; }

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

void ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  size_t pos = 0;
  while ((pos = s->find(from, pos)) != std::string::npos) {
    s->replace(pos, from.size(), to);
    pos += to.size();
  }
}

// Typographic quotes and dashes to ASCII; markdown emphasis removed.
std::string Asciify(std::string s) {
  ReplaceAll(&s, "\xe2\x80\x9c", "\"");  // left double quote
  ReplaceAll(&s, "\xe2\x80\x9d", "\"");  // right double quote
  ReplaceAll(&s, "\xe2\x80\x98", "'");
  ReplaceAll(&s, "\xe2\x80\x99", "'");
  ReplaceAll(&s, "\xe2\x80\x93", " - ");  // en dash
  ReplaceAll(&s, "\xe2\x80\x94", " - ");  // em dash
  ReplaceAll(&s, "\xe2\x80\xa2", "-");    // bullet
  ReplaceAll(&s, "\xef\xbc\x9a", ":");    // full-width colon
  s.erase(std::remove_if(s.begin(), s.end(), [](char c) { return c == '*' || c == '`' || c == '#'; }),
          s.end());
  return s;
}

// Strips "1.", "2)", "-", "+", "a." bullets; true when there was one.
bool StripBullet(std::string* line) {
  std::string s = Trim(*line);
  bool any = false;
  while (!s.empty()) {
    size_t i = 0;
    if (s[0] == '-' || s[0] == '+') {
      i = 1;
    } else if (std::isdigit(static_cast<unsigned char>(s[0]))) {
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      if (i < s.size() && (s[i] == '.' || s[i] == ')' || s[i] == ':')) {
        ++i;
      } else {
        break;
      }
    } else {
      break;
    }
    if (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i])) && s[i - 1] != ')' &&
        s[i - 1] != '.') {
      break;  // "-5" or "3rd": not a bullet
    }
    s = Trim(s.substr(i));
    any = true;
  }
  *line = s;
  return any;
}

struct Label {
  const char* text;
  Kind kind;
};
// Longest first, so "target task" wins over "task".
const Label kLabels[] = {
    {"negative tasks", Kind::kNegatives}, {"negative task", Kind::kNegatives},
    {"negative skills", Kind::kNegatives}, {"negative skill", Kind::kNegatives},
    {"negatives", Kind::kNegatives},      {"target tasks", Kind::kTarget},
    {"target task", Kind::kTarget},       {"target skills", Kind::kTarget},
    {"target skill", Kind::kTarget},      {"proposed task", Kind::kTarget},
    {"interesting task", Kind::kTarget},  {"target", Kind::kTarget},
    {"task", Kind::kTarget},              {"skill", Kind::kTarget},
    {"answer", Kind::kTarget},            {"response", Kind::kResponse},
    {"input", Kind::kInput},
};

// Splits one line at its labels ("Target Task: x. Negative Tasks: y").
std::vector<Segment> SplitLabels(const std::string& line, bool bulleted) {
  const std::string low = Lower(line);
  std::vector<Segment> out;
  Segment current;
  current.bulleted = bulleted;
  size_t text_start = 0;
  for (size_t i = 0; i < low.size(); ++i) {
    if (i > 0 && IsAlpha(low[i - 1])) continue;
    for (const Label& label : kLabels) {
      const std::string l = label.text;
      if (low.compare(i, l.size(), l) != 0) continue;
      size_t j = i + l.size();
      if (j < low.size() && IsAlpha(low[j])) continue;  // "tasks" vs "task"
      while (j < low.size() && (low[j] == ' ' || low[j] == '"' || low[j] == '\'')) ++j;
      if (j >= low.size() || low[j] != ':') continue;
      current.text = line.substr(text_start, i - text_start);
      out.push_back(current);
      current = Segment{label.kind, "", bulleted};
      text_start = j + 1;
      i = j;
      break;
    }
  }
  current.text = line.substr(text_start);
  out.push_back(current);
  return out;
}

// Cuts a trailing explanation: the first sentence end, " - ", "(",
// " because", ...
std::string CutExplanation(const std::string& text) {
  std::string s = text;
  size_t cut = std::string::npos;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if ((c == '.' || c == '!' || c == '?') && (i + 1 == s.size() || s[i + 1] == ' ')) {
      cut = i;
      break;
    }
    if (c == '(' && i > 0) {
      cut = i;
      break;
    }
  }
  if (cut != std::string::npos) s = s.substr(0, cut);
  const std::string low = Lower(s);
  for (const char* marker : {" - ", " because ", " since ", " as it ", " as this ", " which ",
                             " so that ", " in order to "}) {
    const size_t pos = low.find(marker);
    if (pos != std::string::npos && pos > 0) {
      s = s.substr(0, pos);
      break;
    }
  }
  return s;
}

// The content of the first "..." pair, if any.
bool QuotedPart(const std::string& s, std::string* inner) {
  const size_t a = s.find('"');
  if (a == std::string::npos) return false;
  const size_t b = s.find('"', a + 1);
  if (b == std::string::npos || b == a + 1) return false;
  *inner = s.substr(a + 1, b - a - 1);
  return true;
}

// "1. a 2. b" / "1) a; 2) b" -> {"a", "b"}: an inline enumeration (digits
// and '.' or ')' at the start or after a space, then a space or the end).
// Without this the explanation cut would stop at "1." and keep nothing.
std::vector<std::string> SplitEnumeration(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(s[i])) || (i > 0 && s[i - 1] != ' ')) continue;
    size_t j = i;
    while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
    if (j >= s.size() || (s[j] != '.' && s[j] != ')') || (j + 1 < s.size() && s[j + 1] != ' ')) continue;
    out.push_back(s.substr(start, i - start));
    start = j + 1;
    i = j;
  }
  out.push_back(s.substr(start));
  return out;
}

// Candidate tasks in one piece of text: quoted part, inline enumeration,
// explanation cut, then split at ',' and ';' (a leading "and"/"or" of the
// last item dropped).
std::vector<std::string> Candidates(const std::string& text, bool prefer_quoted) {
  std::string whole = text;
  std::string inner;
  if (prefer_quoted && QuotedPart(whole, &inner)) whole = inner;
  std::vector<std::string> out;
  for (const std::string& item : SplitEnumeration(whole)) {
    const std::string s = CutExplanation(item);
    size_t start = 0;
    for (size_t i = 0; i <= s.size(); ++i) {
      if (i == s.size() || s[i] == ',' || s[i] == ';') {
        std::string part = Trim(s.substr(start, i - start));
        for (const char* conjunction : {"and ", "or "}) {
          if (Lower(part).rfind(conjunction, 0) == 0) part = Trim(part.substr(std::string(conjunction).size()));
        }
        if (!part.empty()) out.push_back(part);
        start = i + 1;
      }
    }
  }
  return out;
}

bool IsIntro(const std::string& line) {
  const std::string low = Lower(Trim(line));
  if (!low.empty() && low.back() == ':') return true;
  for (const char* p : {"sure", "here", "okay", "ok,", "certainly", "of course", "great",
                        "i propose", "i suggest", "i would", "based on", "given"}) {
    if (low.rfind(p, 0) == 0) return true;
  }
  return false;
}

void AddUnique(std::vector<std::string>* out, const std::string& s) {
  if (std::find(out->begin(), out->end(), s) == out->end()) out->push_back(s);
}

std::vector<std::string> JsonStrings(const nlohmann::json& v) {
  std::vector<std::string> out;
  if (v.is_string()) {
    out.push_back(v.get<std::string>());
  } else if (v.is_array()) {
    for (const auto& e : v) {
      if (e.is_string()) out.push_back(e.get<std::string>());
      if (e.is_object()) {
        for (const char* k : {"instruction", "task", "target"}) {
          if (e.contains(k) && e[k].is_string()) {
            out.push_back(e[k].get<std::string>());
            break;
          }
        }
      }
    }
  }
  return out;
}

// {"target": ..., "negatives": [...]} or {"tasks": [...]} somewhere in text.
bool ParseJson(const std::string& text, std::vector<std::string>* targets,
               std::vector<std::string>* negatives) {
  const size_t a = text.find('{');
  const size_t b = text.rfind('}');
  if (a == std::string::npos || b == std::string::npos || b < a) return false;
  const nlohmann::json j = nlohmann::json::parse(text.substr(a, b - a + 1), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return false;
  nlohmann::json low = nlohmann::json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    std::string key = Lower(it.key());
    std::replace(key.begin(), key.end(), ' ', '_');
    low[key] = it.value();
  }
  for (const char* k : {"target", "target_task", "target_skill", "task", "instruction"}) {
    if (low.contains(k)) {
      for (const auto& s : JsonStrings(low[k])) targets->push_back(s);
      break;
    }
  }
  for (const char* k : {"negatives", "negative_tasks", "negative_task", "negative_skills"}) {
    if (low.contains(k)) {
      for (const auto& s : JsonStrings(low[k])) negatives->push_back(s);
      break;
    }
  }
  if (targets->empty() && low.contains("tasks")) {
    const auto all = JsonStrings(low["tasks"]);
    for (size_t i = 0; i < all.size(); ++i) (i == 0 ? targets : negatives)->push_back(all[i]);
  }
  return !targets->empty();
}

}  // namespace

std::string NormalizeTask(const std::string& text) {
  std::string s = Lower(Asciify(text));
  std::string collapsed;
  for (char c : s) {
    const bool space = std::isspace(static_cast<unsigned char>(c)) != 0;
    if (space) {
      if (!collapsed.empty() && collapsed.back() != ' ') collapsed += ' ';
    } else {
      collapsed += c;
    }
  }
  s = collapsed;
  auto strip_char = [](char c) {
    return c == ' ' || c == '"' || c == '\'' || c == '.' || c == ',' || c == ';' || c == ':' ||
           c == '!' || c == '?' || c == '(' || c == ')' || c == '[' || c == ']' || c == '-' ||
           c == '_' || c == '<' || c == '>';
  };
  size_t b = 0, e = s.size();
  while (b < e && strip_char(s[b])) ++b;
  while (e > b && strip_char(s[e - 1])) --e;
  s = s.substr(b, e - b);
  if (s.rfind("to ", 0) == 0) s = s.substr(3);
  return s;
}

Status CheckTask(const std::string& task, const ParseOptions& options) {
  if (task.empty() || std::none_of(task.begin(), task.end(), IsAlpha)) {
    return Status::InvalidArgument("empty: no task text");
  }
  static const std::set<std::string> kNothing = {"nothing", "none", "n/a", "na", "null",
                                                 "no task", "nil", "empty", "unknown"};
  if (kNothing.count(task)) return Status::InvalidArgument("nothing: '" + task + "'");
  int words = 0;
  bool in_word = false;
  for (char c : task) {
    const bool space = c == ' ';
    if (!space && !in_word) ++words;
    in_word = !space;
  }
  if (words > options.max_words) {
    return Status::InvalidArgument("too_long: " + std::to_string(words) + " words (max " +
                                   std::to_string(options.max_words) + "): '" + task + "'");
  }
  if (static_cast<int>(task.size()) > options.max_chars) {
    return Status::InvalidArgument("too_long: " + std::to_string(task.size()) +
                                   " characters (max " + std::to_string(options.max_chars) +
                                   "): '" + task + "'");
  }
  return Status::Ok();
}

Result<ParsedReply> ParseReply(const std::string& reply, const ParseOptions& options) {
  std::string text = reply;
  text.erase(std::remove(text.begin(), text.end(), '\r'), text.end());
  // Reasoning models put their deliberation in <think>...</think> first.
  for (size_t open = text.find("<think>"); open != std::string::npos; open = text.find("<think>")) {
    const size_t close = text.find("</think>", open);
    text.erase(open, close == std::string::npos ? std::string::npos : close + 8 - open);
  }
  if (Trim(text).empty()) return Status::InvalidArgument("empty: the reply is empty");

  std::vector<std::string> target_texts;  // raw candidate targets, in order
  std::vector<std::string> negative_texts;
  if (!ParseJson(text, &target_texts, &negative_texts)) {
    // Lines -> labelled segments.
    std::vector<Segment> segments;
    size_t start = 0;
    bool blank = false;  // since the last non-empty line
    while (start <= text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      std::string line = Asciify(text.substr(start, end - start));
      start = end + 1;
      if (Trim(line).rfind("---", 0) == 0) {
        segments.push_back({Kind::kInput, "", false});  // separator: an echoed example follows
        continue;
      }
      const bool bulleted = StripBullet(&line);
      if (Trim(line).empty()) {
        blank = true;
        continue;
      }
      std::vector<Segment> line_segments = SplitLabels(line, bulleted);
      line_segments.front().after_blank = blank;
      blank = false;
      for (Segment& s : line_segments) segments.push_back(std::move(s));
    }
    const bool has_target_label =
        std::any_of(segments.begin(), segments.end(),
                    [](const Segment& s) { return s.kind == Kind::kTarget; });
    Kind mode = Kind::kNone;
    bool unlabeled_taken = false;
    bool target_label_open = false;  // "Target Task:" with the answer on the next line
    bool negatives_label_had_text = false;  // "Negative Tasks: a, b" (not a list below it)
    int negatives_in_block = 0;
    for (const Segment& seg : segments) {
      if (seg.kind == Kind::kInput) {
        // What follows "Input:" or a separator is an echoed prompt; stop once
        // the answer is known, else start over after it.
        if (!target_texts.empty()) break;
        mode = Kind::kInput;
        continue;
      }
      if (seg.kind == Kind::kResponse) {
        mode = Kind::kNone;
        unlabeled_taken = false;
      } else if (seg.kind != Kind::kNone) {
        mode = seg.kind;
      }
      const std::string body = Trim(seg.text);
      if (seg.kind == Kind::kNegatives) {
        negatives_label_had_text = !body.empty();
        negatives_in_block = 0;
      }
      if (body.empty()) {
        target_label_open = seg.kind == Kind::kTarget;
        continue;
      }
      if (mode == Kind::kTarget) {
        // A continuation line of a target block counts only as a list item,
        // or as the answer when the label line itself was empty.
        if (seg.kind == Kind::kTarget || seg.bulleted || target_label_open) {
          for (const auto& c : Candidates(body, true)) target_texts.push_back(c);
        }
        target_label_open = false;
      } else if (mode == Kind::kNegatives) {
        // Unbulleted text below the list (after a blank line, or below a
        // label that had its list on the same line) is an explanation.
        const bool continuation = seg.kind == Kind::kNone;
        if (continuation && !seg.bulleted &&
            (negatives_label_had_text || (seg.after_blank && negatives_in_block > 0))) {
          mode = Kind::kNone;
          continue;
        }
        for (const auto& c : Candidates(body, false)) {
          negative_texts.push_back(c);
          ++negatives_in_block;
        }
      } else if (mode == Kind::kNone && !has_target_label) {
        // Unlabelled reply: a completion of "Target Task:" or free text.
        std::string line = body;
        if (IsIntro(line)) {
          const size_t colon = line.find(": ");
          if (colon == std::string::npos) continue;
          line = line.substr(colon + 2);
        }
        if (!unlabeled_taken || seg.bulleted) {
          for (const auto& c : Candidates(line, true)) target_texts.push_back(c);
          unlabeled_taken = true;
        }
      }
    }
  }

  ParsedReply out;
  Status first_rejection;
  for (const std::string& raw : target_texts) {
    const std::string task = NormalizeTask(raw);
    out.candidates.push_back(task);
    const Status s = CheckTask(task, options);
    if (s.ok()) {
      if (out.target.empty()) out.target = task;
    } else if (first_rejection.ok()) {
      first_rejection = s;
    }
  }
  if (out.target.empty()) {
    if (!first_rejection.ok()) return first_rejection;
    return Status::InvalidArgument("no_target: no target task found in the reply");
  }
  for (const std::string& raw : negative_texts) {
    if (static_cast<int>(out.negatives.size()) >= options.max_negatives) break;
    const std::string task = NormalizeTask(raw);
    if (task == out.target || !CheckTask(task, options).ok()) continue;
    AddUnique(&out.negatives, task);
  }
  return out;
}

std::string RejectReason(const Status& status) {
  const std::string& m = status.message();
  const size_t colon = m.find(':');
  const std::string key = colon == std::string::npos ? m : m.substr(0, colon);
  for (const char* k : {"empty", "nothing", "too_long", "no_target"}) {
    if (key == k) return key;
  }
  return "other";
}

std::string ToJson(const ParsedReply& reply) {
  nlohmann::ordered_json j;
  j["target"] = reply.target;
  j["negatives"] = reply.negatives;
  return j.dump();
}

}  // namespace lift::proposer
