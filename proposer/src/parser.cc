#include "lift/proposer/parser.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <set>

#include <nlohmann/json.hpp>

namespace lift::proposer {
namespace {

enum class Kind { kNone, kTarget, kNegatives, kResponse, kInput };

struct Segment {
  Kind kind = Kind::kNone;
  std::string text;
  bool bulleted = false;     // the line started with a bullet or a number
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

// What a chat-template or end-of-sequence token means for the reply around it.
enum class TokenEffect {
  kSeparator,    // <s>, <|begin_of_text|>, <|end_header_id|>: a space
  kEndOfTurn,    // </s>, <|eot_id|>, <|im_end|>: the answer ends here
  kAnswerTurn,   // [/INST], <|assistant|>, <|im_start|>assistant: the answer follows
  kPromptTurn,   // [INST], <|user|>, <|im_start|>system: prompt text follows
  kRoleFollows,  // <|im_start|>, <start_of_turn>: the role is the next word
};

struct BareToken {
  const char* text;
  TokenEffect effect;
};
// Tokens without "<|...|>" pipes, as llama.cpp prints them (Llama 2,
// Mistral, Gemma, SentencePiece models).
const BareToken kBareTokens[] = {
    {"</s>", TokenEffect::kEndOfTurn},
    {"<eos>", TokenEffect::kEndOfTurn},
    {"<eot>", TokenEffect::kEndOfTurn},
    {"<end_of_turn>", TokenEffect::kEndOfTurn},
    {"<s>", TokenEffect::kSeparator},
    {"<bos>", TokenEffect::kSeparator},
    {"<pad>", TokenEffect::kSeparator},
    {"<unk>", TokenEffect::kSeparator},
    {"<start_of_turn>", TokenEffect::kRoleFollows},
    {"[INST]", TokenEffect::kPromptTurn},
    {"[/INST]", TokenEffect::kAnswerTurn},
    {"<<SYS>>", TokenEffect::kPromptTurn},
    {"<</SYS>>", TokenEffect::kPromptTurn},
};

const std::string kFullWidthBar = "\xef\xbd\x9c";  // DeepSeek writes <｜end▁of▁sentence｜>

// The effect of a "<|name|>" or unknown "<name>" token by its name (lower
// case, '▁' as '_', a "_token" suffix dropped: Cohere's
// <|END_OF_TURN_TOKEN|>, <|CHATBOT_TOKEN|>). Names outside the tables are
// classified by their shape, so that templates not listed here still end the
// answer ("<end_of_utterance>", "<|eos_id|>") or open a turn ("<|user_token|>").
TokenEffect PipedTokenEffect(std::string name) {
  static const std::set<std::string> kEnd = {"eot_id",      "im_end",    "end",    "endoftext", "end_of_text",
                                             "eos",         "eot",       "eom_id", "return",    "end_of_sentence",
                                             "end_of_turn", "endofturn", "stop",   "eom"};
  static const std::set<std::string> kRole = {"im_start", "start_header_id", "start", "start_of_turn"};
  static const std::set<std::string> kPrompt = {"user",     "system",      "human", "tool", "developer",
                                                "prompter", "instruction", "inst",  "sys"};
  static const std::set<std::string> kAnswer = {"assistant", "chatbot", "bot", "model", "gpt", "response", "answer"};
  constexpr const char* kSuffix = "_token";
  if (name.size() > 6 && name.compare(name.size() - 6, 6, kSuffix) == 0) name.resize(name.size() - 6);
  if (kEnd.count(name)) return TokenEffect::kEndOfTurn;
  if (kRole.count(name)) return TokenEffect::kRoleFollows;
  if (kAnswer.count(name)) return TokenEffect::kAnswerTurn;
  if (kPrompt.count(name)) return TokenEffect::kPromptTurn;
  for (const char* prefix : {"end_of_", "endof", "eos", "eot", "eom"}) {
    if (name.rfind(prefix, 0) == 0) return TokenEffect::kEndOfTurn;
  }
  return TokenEffect::kSeparator;
}

// A bare "<name>" or "</name>" (letters, digits, '_'; at most 48 bytes) that
// no table knows: a closing tag ("</b>", "</answer>") or an HTML emphasis
// tag is a space; an opening tag counts only when it reads as a special
// token (a '_' in the name, or a name the tables classify), so that text
// such as "walk to the <left> side" stays.
bool MatchGenericTag(const std::string& s, size_t pos, size_t* end, TokenEffect* effect) {
  size_t i = pos + 1;
  const bool closing = i < s.size() && s[i] == '/';
  if (closing) ++i;
  const size_t name_start = i;
  constexpr size_t kMaxNameBytes = 48;
  while (i < s.size() && i - name_start <= kMaxNameBytes &&
         (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) {
    ++i;
  }
  if (i == name_start || i >= s.size() || s[i] != '>' || !IsAlpha(s[name_start])) return false;
  const std::string name = Lower(s.substr(name_start, i - name_start));
  static const std::set<std::string> kHtml = {"b", "i", "em", "strong", "u", "code", "p", "br"};
  *end = i + 1;
  *effect = closing ? TokenEffect::kSeparator : PipedTokenEffect(name);
  if (*effect == TokenEffect::kRoleFollows) *effect = TokenEffect::kSeparator;
  return closing || *effect != TokenEffect::kSeparator || kHtml.count(name) || name.find('_') != std::string::npos;
}

// A chat token starting at s[pos]: its length and effect (a role word after
// <|im_start|> and the like is part of the token).
bool MatchChatToken(const std::string& s, size_t pos, size_t* length, TokenEffect* effect) {
  size_t end = std::string::npos;
  for (const BareToken& t : kBareTokens) {
    if (s.compare(pos, std::strlen(t.text), t.text) == 0) {
      end = pos + std::strlen(t.text);
      *effect = t.effect;
      break;
    }
  }
  if (end == std::string::npos) {
    std::string bar;
    if (s.compare(pos, 2, "<|") == 0) bar = "|";
    if (s.compare(pos, 1 + kFullWidthBar.size(), "<" + kFullWidthBar) == 0) bar = kFullWidthBar;
    if (bar.empty()) {
      if (s[pos] != '<' || !MatchGenericTag(s, pos, &end, effect)) return false;
      *length = end - pos;
      return true;
    }
    const size_t name_start = pos + 1 + bar.size();
    constexpr size_t kMaxNameBytes = 48;
    // Searched in a bounded window: a reply full of "<|" stays linear.
    const size_t close = s.substr(name_start, kMaxNameBytes + bar.size() + 1).find(bar + ">");
    if (close == std::string::npos || close > kMaxNameBytes) return false;
    std::string name = Lower(s.substr(name_start, close));
    if (name.empty() || std::any_of(name.begin(), name.end(), [](char c) {
          return std::isspace(static_cast<unsigned char>(c)) || c == '<' || c == '>';
        })) {
      return false;
    }
    ReplaceAll(&name, "\xe2\x96\x81", "_");  // SentencePiece's '▁'
    end = name_start + close + bar.size() + 1;
    *effect = PipedTokenEffect(name);
  }
  if (*effect == TokenEffect::kRoleFollows) {
    size_t role_end = end;
    while (role_end < s.size() && IsAlpha(s[role_end])) ++role_end;
    const std::string role = Lower(s.substr(end, role_end - end));
    if (role.empty()) {
      *effect = TokenEffect::kSeparator;
    } else {
      const bool answer = role == "assistant" || role == "model" || role == "bot" || role == "gpt";
      *effect = answer ? TokenEffect::kAnswerTurn : TokenEffect::kPromptTurn;
    }
    end = role_end;
  }
  *length = end - pos;
  return true;
}

// Start of a token cut off at the end of the reply ("milk a cow</s",
// "<|eot_id", "[/INST"): a stop string or max_tokens ended the reply inside
// it. npos when the reply does not end in one.
size_t TruncatedTokenStart(const std::string& s) {
  size_t end = s.size();
  while (end > 0 && std::isspace(static_cast<unsigned char>(s[end - 1]))) --end;
  const size_t start = s.find_last_of("<[", end == 0 ? 0 : end - 1);
  constexpr size_t kMaxTokenBytes = 48;
  if (start == std::string::npos || end - start > kMaxTokenBytes) return std::string::npos;
  const std::string fragment = s.substr(start, end - start);
  if (fragment.find_first_of(">] \t\n") != std::string::npos) return std::string::npos;
  if (fragment.compare(0, 2, "<|") == 0 || fragment.compare(0, 4, "<" + kFullWidthBar) == 0) {
    return start;
  }
  // "<end_of_utt", "</answ": a task has no '<', so any unclosed tag is a cut token.
  if (fragment[0] == '<' && fragment.size() > 1 && std::all_of(fragment.begin() + 1, fragment.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/';
      })) {
    return start;
  }
  for (const BareToken& t : kBareTokens) {
    if (std::string(t.text).compare(0, fragment.size(), fragment) == 0) return start;
  }
  return std::string::npos;
}

// The answer without chat-template and end-of-sequence tokens: a server
// that prints special tokens (llama.cpp, raw completions) may send the
// template around the answer, an echoed prompt turn before it, or a new
// turn after it. Prompt turns are dropped; the answer ends at the first
// end-of-turn token or new prompt turn after it; an answer-turn opener is a
// line break, other tokens are spaces.
std::string StripChatTokens(const std::string& reply) {
  std::string text = reply;
  if (const size_t cut = TruncatedTokenStart(text); cut != std::string::npos) text.erase(cut);
  std::string answer;
  bool in_answer = true;  // a reply without a template is all answer
  for (size_t i = 0; i < text.size();) {
    size_t length = 0;
    TokenEffect effect = TokenEffect::kSeparator;
    if (!MatchChatToken(text, i, &length, &effect)) {
      if (in_answer) answer += text[i];
      ++i;
      continue;
    }
    i += length;
    const bool answered = !Trim(answer).empty();
    switch (effect) {
      case TokenEffect::kEndOfTurn:
        if (answered) return answer;
        in_answer = true;  // a prompt turn ended; the reply comes next
        break;
      case TokenEffect::kPromptTurn:
        if (answered) return answer;
        in_answer = false;
        break;
      case TokenEffect::kAnswerTurn:
        in_answer = true;
        answer += '\n';
        break;
      case TokenEffect::kSeparator:
      case TokenEffect::kRoleFollows:
        if (in_answer) answer += ' ';
        break;
    }
  }
  return answer;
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
  // Arrows as separators ("Target task \u2192 shear a sheep"): -> and =>.
  for (const char* arrow : {"\xe2\x86\x92", "\xe2\x9e\x9c", "\xe2\x9e\x94", "\xe2\x9f\xb6"})
    ReplaceAll(&s, arrow, " -> ");
  for (const char* arrow : {"\xe2\x87\x92", "\xe2\x9f\xb9"}) ReplaceAll(&s, arrow, " => ");
  ReplaceAll(&s, "\xef\xbc\x9a", ":");  // full-width colon
  for (const char* quote :
       {"\xc2\xab", "\xc2\xbb", "\xe2\x80\x9e", "\xe2\x80\xb9", "\xe2\x80\xba", "\xe3\x80\x8c", "\xe3\x80\x8d"}) {
    ReplaceAll(&s, quote, "\"");  // guillemets, low-9 and CJK corner quotes
  }
  ReplaceAll(&s, "__", "");  // markdown bold as "__Target Task__"
  ReplaceAll(&s, "~~", "");
  s.erase(std::remove_if(s.begin(), s.end(), [](char c) { return c == '*' || c == '`' || c == '#'; }), s.end());
  return s;
}

// Strips "1.", "2)", "-", "+", "a)", "b." bullets; true when there was one.
// A markdown quote marker ("> ") goes too, without counting as a bullet.
bool StripBullet(std::string* line) {
  std::string s = Trim(*line);
  while (!s.empty() && s[0] == '>') s = Trim(s.substr(1));
  bool any = false;
  while (!s.empty()) {
    size_t i = 0;
    if (s[0] == '-' || s[0] == '+') {
      i = 1;
    } else if (IsAlpha(s[0]) && s.size() > 2 && (s[1] == ')' || s[1] == '.') && s[2] == ' ') {
      i = 2;  // "a) milk the cow", "b. shear a sheep"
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
    if (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i])) && s[i - 1] != ')' && s[i - 1] != '.') {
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
    {"negative tasks", Kind::kNegatives},
    {"negative task", Kind::kNegatives},
    {"negative skills", Kind::kNegatives},
    {"negative skill", Kind::kNegatives},
    {"negatives", Kind::kNegatives},
    {"target tasks", Kind::kTarget},
    {"target task", Kind::kTarget},
    {"target skills", Kind::kTarget},
    {"target skill", Kind::kTarget},
    {"proposed task", Kind::kTarget},
    {"interesting task", Kind::kTarget},
    {"assistant", Kind::kResponse},
    {"target", Kind::kTarget},
    {"option", Kind::kTarget},
    {"task", Kind::kTarget},
    {"skill", Kind::kTarget},
    {"answer", Kind::kTarget},
    {"response", Kind::kResponse},
    {"input", Kind::kInput},
    {"user", Kind::kInput},
    {"human", Kind::kInput},  // a new prompt turn the server did not stop at ("USER: thanks")
};

// Where the text after a label starts, npos when no separator follows it:
//   ':' anywhere in a line ("Target Task: x", "Task 2: x");
//   '-', '=', '->', '=>' (also em dashes) when the label leads the line
//     ("Target task - shear a sheep"): mid-line, " - " starts explanations;
//   nothing, for a two-word label alone on its line (a heading);
//   "is"/"are"/"be" within six words, then ':' or '-' ("The target task for
//     this scene is: x"), or "to x" ("the best task would be to x"); a bare
//     "is" only after two-word labels ("Target task is milk a cow"), so that
//     "the task is simple" stays prose.
size_t TextAfterLabel(const std::string& low, size_t j, const Label& label, bool leads) {
  auto skip_spaces_and_quotes = [&](size_t k) {
    while (k < low.size() && (low[k] == ' ' || low[k] == '"' || low[k] == '\'')) ++k;
    return k;
  };
  j = skip_spaces_and_quotes(j);
  size_t digits = j < low.size() && low[j] == '#' ? j + 1 : j;  // "Option #2:", "Task 1:"
  const size_t digits_start = digits;
  while (digits < low.size() && std::isdigit(static_cast<unsigned char>(low[digits]))) ++digits;
  if (digits > digits_start) j = skip_spaces_and_quotes(digits);
  const bool two_words = std::strchr(label.text, ' ') != nullptr;
  if (j >= low.size()) {
    // A heading ("**Target Task**" alone on its line): the answer is below.
    const bool heading = leads && two_words && label.kind != Kind::kResponse;
    return heading ? low.size() : std::string::npos;
  }
  if (low[j] == ':') return j + 1;
  if (leads) {
    if (low.compare(j, 2, "->") == 0 || low.compare(j, 2, "=>") == 0) return j + 2;
    if (low[j] == '-' || low[j] == '=') return j + 1;
  }
  if (label.kind != Kind::kTarget && label.kind != Kind::kNegatives) return std::string::npos;
  size_t w = j;
  for (int words = 0; words <= 6 && w < low.size(); ++words) {
    size_t end = w;
    while (end < low.size() && (IsAlpha(low[end]) || low[end] == '\'')) ++end;
    if (end == w) return std::string::npos;  // punctuation: another shape
    const std::string word = low.substr(w, end - w);
    const size_t next = skip_spaces_and_quotes(end);
    if (word == "is" || word == "are" || word == "be") {  // "... would be to x"
      if (next < low.size() && (low[next] == ':' || low[next] == '-')) return next + 1;
      if (low.compare(next, 3, "to ") == 0 || two_words) return next;
      return std::string::npos;
    }
    if (next == end) return std::string::npos;  // "task." or "task,": no separator
    w = next;
  }
  return std::string::npos;
}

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
      const size_t j = i + l.size();
      if (j < low.size() && IsAlpha(low[j])) continue;  // "tasks" vs "task"
      const bool leads = Trim(line.substr(text_start, i - text_start)).empty();
      const size_t text = TextAfterLabel(low, j, label, leads);
      if (text == std::string::npos) continue;
      current.text = line.substr(text_start, i - text_start);
      out.push_back(current);
      current = Segment{label.kind, "", bulleted};
      text_start = text;
      i = text - 1;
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
  for (const char* marker :
       {" - ", " because ", " since ", " as it ", " as this ", " which ", " so that ", " in order to "}) {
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

bool CouldStartAction(const std::string& word);  // below, with the word lists

// "milk a cow or shear a sheep" -> {"milk a cow", "shear a sheep"}: an "or"
// between two phrases of two words or more, the second led by a possible
// action; "kill a zombie or a spider" and "collect wood or stone" stay one.
std::vector<std::string> SplitAlternatives(const std::string& part) {
  std::vector<std::string> out;
  std::string rest = part;
  for (size_t pos = Lower(rest).find(" or "); pos != std::string::npos; pos = Lower(rest).find(" or ", pos + 1)) {
    const std::string left = Trim(rest.substr(0, pos));
    const std::string right = Trim(rest.substr(pos + 4));
    const size_t space = right.find(' ');
    const std::string next = Lower(right.substr(0, space));
    if (left.find(' ') == std::string::npos || space == std::string::npos || !CouldStartAction(next)) {
      continue;
    }
    out.push_back(left);
    rest = right;
    pos = 0;
  }
  out.push_back(rest);
  return out;
}

// Candidate tasks in one piece of text: quoted part, inline enumeration,
// explanation cut, then split at ',' and ';' (a leading "and"/"or" of the
// last item dropped) and at an "or" between alternatives.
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
        if (!part.empty()) {
          for (std::string& alternative : SplitAlternatives(part)) out.push_back(std::move(alternative));
        }
        start = i + 1;
      }
    }
  }
  return out;
}

bool IsIntro(const std::string& line) {
  const std::string low = Lower(Trim(line));
  if (!low.empty() && low.back() == ':') return true;
  for (const char* p : {"sure", "here", "okay", "ok,", "certainly", "of course", "great", "i propose", "i suggest",
                        "i would", "based on", "given"}) {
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
bool ParseJson(const std::string& text, std::vector<std::string>* targets, std::vector<std::string>* negatives) {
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

namespace {

// Valid UTF-8 sequences kept, every other byte and every control character
// dropped: a task travels in DDS strings and JSON caches, and a JSON writer
// throws on invalid UTF-8 (an LLM reply with a stray 0xFF ended
// `lift-proposer parse`; found by lift_fuzz_reply).
std::string ValidUtf8(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  for (size_t i = 0; i < in.size();) {
    const auto c = static_cast<unsigned char>(in[i]);
    // RFC 3629: lead bytes C2-F4; the second byte's range excludes
    // overlong forms (E0, F0), surrogates (ED) and code points past U+10FFFF
    // (F4), as a strict JSON writer checks.
    const size_t n = c < 0x80 ? 1 : c < 0xc2 ? 0 : c < 0xe0 ? 2 : c < 0xf0 ? 3 : c < 0xf5 ? 4 : 0;
    bool ok = n > 0 && i + n <= in.size();
    if (ok && n > 1) {
      const auto second = static_cast<unsigned char>(in[i + 1]);
      const unsigned char lo = c == 0xe0 ? 0xa0 : c == 0xf0 ? 0x90 : 0x80;
      const unsigned char hi = c == 0xed ? 0x9f : c == 0xf4 ? 0x8f : 0xbf;
      ok = second >= lo && second <= hi;
    }
    for (size_t k = 2; ok && k < n; ++k) ok = (static_cast<unsigned char>(in[i + k]) & 0xc0) == 0x80;
    if (!ok) {
      ++i;
      continue;
    }
    if (n > 1 || (c >= 0x20 && c != 0x7f)) {
      out.append(in, i, n);
    } else if (c == '\t' || c == '\n') {
      out += ' ';  // other control characters go
    }
    i += n;
  }
  return out;
}

}  // namespace

std::string NormalizeTask(const std::string& text) {
  std::string s = Lower(Asciify(ValidUtf8(text)));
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
    return c == ' ' || c == '"' || c == '\'' || c == '.' || c == ',' || c == ';' || c == ':' || c == '!' || c == '?' ||
           c == '(' || c == ')' || c == '[' || c == ']' || c == '-' || c == '_' || c == '<' || c == '>';
  };
  // Strip and drop a leading "to " until neither changes anything: what is
  // left after "to " may start with punctuation again ("to 'cut' grass"),
  // and the normal form must be a fixed point (the fuzzer found it was not).
  while (true) {
    size_t b = 0, e = s.size();
    while (b < e && strip_char(s[b])) ++b;
    while (e > b && strip_char(s[e - 1])) --e;
    s = s.substr(b, e - b);
    if (s.rfind("to ", 0) != 0) return s;
    s = s.substr(3);
  }
}

Status CheckTask(const std::string& task, const ParseOptions& options) {
  if (task.empty() || std::none_of(task.begin(), task.end(), IsAlpha)) {
    return Status::InvalidArgument("empty: no task text");
  }
  static const std::set<std::string> kNothing = {"nothing", "none", "n/a",   "na",     "null",
                                                 "no task", "nil",  "empty", "unknown"};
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
    return Status::InvalidArgument("too_long: " + std::to_string(task.size()) + " characters (max " +
                                   std::to_string(options.max_chars) + "): '" + task + "'");
  }
  return Status::Ok();
}

namespace {

// Words of a text: lower-case runs of letters, digits and apostrophes.
std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> out;
  std::string word;
  for (char c : Lower(Asciify(text)) + " ") {
    if (IsAlpha(c) || std::isdigit(static_cast<unsigned char>(c)) || c == '\'') {
      word += c;
    } else if (!word.empty()) {
      out.push_back(word);
      word.clear();
    }
  }
  return out;
}

// True when the words contain the phrase (space-separated words) in a row.
bool HasPhrase(const std::vector<std::string>& words, const std::string& phrase) {
  const std::vector<std::string> p = Words(phrase);
  if (p.empty() || p.size() > words.size()) return false;
  for (size_t i = 0; i + p.size() <= words.size(); ++i) {
    if (std::equal(p.begin(), p.end(), words.begin() + static_cast<std::ptrdiff_t>(i))) return true;
  }
  return false;
}

// What models say when they decline ("I'm sorry, I cannot help with that.",
// "As an AI language model, ...").
const char* const kRefusalPhrases[] = {"sorry",
                                       "apologize",
                                       "apologise",
                                       "apologies",
                                       "i cannot",
                                       "i can't",
                                       "i cant",
                                       "i can not",
                                       "i'm unable",
                                       "i am unable",
                                       "unable to",
                                       "i'm not able",
                                       "i am not able",
                                       "as an ai",
                                       "language model",
                                       "cannot help",
                                       "can't help",
                                       "cannot assist",
                                       "can't assist",
                                       "cannot comply",
                                       "can't comply",
                                       "i won't",
                                       "i will not",
                                       "i'm afraid",
                                       "i don't know",
                                       "i do not know",
                                       "i'm not sure",
                                       "i am not sure",
                                       "not enough information",
                                       "insufficient information",
                                       "cannot determine",
                                       "can't determine",
                                       "cannot provide",
                                       "can't provide",
                                       "i refuse"};

// Asking back instead of answering.
const char* const kQuestionPhrases[] = {
    "clarify",      "clarification",  "more details",   "more detail",    "more information", "more info",
    "more context", "please specify", "please provide", "please explain", "let me know",      "elaborate",
    "could you",    "can you",        "would you",      "do you",         "did you",          "should i",
    "shall i",      "may i",          "is there",       "are there"};
const std::set<std::string> kInterrogatives = {"what", "which", "how", "why", "where", "when", "who", "whom", "whose"};

// First words that cannot start an instruction: articles, pronouns,
// auxiliaries, conjunctions, prepositions, interjections, sentence adverbs.
// An instruction starts with its action ("milk a cow", "watering plants").
const std::set<std::string> kNotAnAction = {
    "a",          "an",      "the",       "this",     "that",      "these",      "those",
    "my",         "your",    "our",       "their",    "his",       "her",        "its",
    "some",       "any",     "every",     "each",     "all",       "no",         "another",
    "such",       "i",       "i'm",       "i'd",      "i'll",      "i've",       "me",
    "you",        "you're",  "you'll",    "we",       "we're",     "they",       "he",
    "she",        "it",      "it's",      "there",    "there's",   "here",       "here's",
    "that's",     "what's",  "is",        "are",      "am",        "was",        "were",
    "be",         "been",    "can",       "could",    "would",     "will",       "should",
    "shall",      "may",     "might",     "must",     "does",      "did",        "cannot",
    "can't",      "won't",   "don't",     "doesn't",  "isn't",     "aren't",     "as",
    "at",         "in",      "on",        "of",       "for",       "with",       "without",
    "by",         "from",    "into",      "about",    "but",       "and",        "or",
    "so",         "because", "if",        "then",     "than",      "while",      "although",
    "though",     "however", "therefore", "not",      "yes",       "ok",         "okay",
    "sure",       "hello",   "hi",        "hey",      "thanks",    "thank",      "unfortunately",
    "probably",   "maybe",   "perhaps",   "actually", "basically", "honestly",   "well",
    "hmm",        "um",      "uh",        "oh",       "certainly", "absolutely", "indeed",
    "also",       "very",    "really",    "none",     "nothing",   "something",  "anything",
    "everything", "nobody",  "either",    "neither",  "let's",     "lets"};

// Actions that are a task without an object (the paper's table has
// "explore" and "observe"); any other single word is no instruction.
const std::set<std::string> kStandaloneActions = {
    "explore",  "observe",  "swim",      "jump",      "run",      "walk",      "wander",    "sleep",
    "hide",     "fish",     "mine",      "farm",      "build",    "craft",     "fight",     "hunt",
    "survive",  "dig",      "sprint",    "sneak",     "climb",    "rest",      "eat",       "drink",
    "wait",     "gather",   "harvest",   "attack",    "defend",   "escape",    "flee",      "patrol",
    "scout",    "forage",   "exploring", "observing", "swimming", "fishing",   "mining",    "farming",
    "building", "crafting", "fighting",  "hunting",   "digging",  "gathering", "harvesting"};

// A copula right after the subject makes a statement ("milking cows is
// fun", "cows are animals"); later it is a clause of an instruction ("milk
// the cow you are facing").
const std::set<std::string> kCopulas = {"is", "are", "am", "was", "were"};
constexpr size_t kMaxSubjectWords = 2;

bool CouldStartAction(const std::string& word) {
  return !word.empty() && !kNotAnAction.count(word) && IsAlpha(word[0]);
}

// A suggestion's lead-in before the instruction, removed so that the action
// leads: "let's kill the zombie", "you could collect logs", "i think you
// should milk the cow", "i would suggest to shear the sheep", "i suggest
// milking the cow", "i would chop a tree", "either milk a cow". Only a
// subject with a modal or a verb of suggesting goes; "i like cows" and
// "you are near a cow" stay (and fail the shape check).
std::string StripLeadIn(const std::string& task) {
  std::vector<std::string> w;
  for (size_t start = 0; start <= task.size();) {
    size_t end = task.find(' ', start);
    if (end == std::string::npos) end = task.size();
    w.push_back(Lower(task.substr(start, end - start)));
    start = end + 1;
  }
  auto is = [&](size_t k, std::initializer_list<const char*> set) {
    return k < w.size() && std::any_of(set.begin(), set.end(), [&](const char* x) { return w[k] == x; });
  };
  size_t i = 0;
  bool lead = false;
  if (is(0, {"let's", "lets"})) {
    i = 1;
    lead = true;
  } else if (is(0, {"let"}) && is(1, {"us"})) {
    i = 2;
    lead = true;
  } else if (is(0, {"either"})) {
    i = 1;
    lead = true;
  } else {
    bool suggesting = false;
    bool hedged = false;
    if (is(i, {"i", "we", "i'd", "we'd", "i'll", "we'll"})) {
      size_t j = i + 1;
      while (is(j, {"think", "believe", "guess", "feel", "would", "will", "strongly", "really", "personally",
                    "definitely", "then", "that"})) {
        ++j;
      }
      if (is(j, {"suggest", "recommend", "propose", "advise"})) {
        suggesting = true;
        ++j;
        if (is(j, {"that"})) ++j;
      }
      hedged = j > i + 1 || w[0].find('\'') != std::string::npos;  // "i'd milk a cow"
      i = j;
    }
    size_t j = i;
    if (is(j, {"you", "we", "one"})) {
      ++j;
    } else if (is(j, {"the"}) && is(j + 1, {"player", "agent"})) {
      j += 2;
    }
    const bool subject = j > i;
    if (is(j, {"should", "could", "can", "might", "must", "may", "shall", "would", "will"})) {
      ++j;
      lead = true;
    } else if (is(j, {"need", "ought", "have", "want"}) && is(j + 1, {"to"})) {
      j += 2;
      lead = true;
    } else {
      lead = suggesting || (!subject && hedged);
    }
    i = j;
  }
  if (!lead) return task;
  while (is(i, {"try", "want", "go", "like"}) && is(i + 1, {"to"})) i += 2;
  if (is(i, {"to"})) ++i;
  if (i >= w.size()) return task;
  std::string out;
  for (size_t k = i; k < w.size(); ++k) out += (out.empty() ? "" : " ") + w[k];
  return out;
}

Status Rejected(const std::string& reason, const std::string& why, const std::string& task) {
  return Status::InvalidArgument(reason + ": " + why + ": '" + task + "'");
}

// The reason of a reply without an acceptable target. A refusal or a
// question anywhere in the reply explains the rest ("I'm sorry." then a
// fragment), so it wins over the first candidate's reason.
Status WhyNoTarget(const std::string& text, const std::vector<Status>& rejections) {
  auto with_reason = [&](const std::string& key) -> const Status* {
    for (const Status& s : rejections) {
      if (RejectReason(s) == key) return &s;
    }
    return nullptr;
  };
  size_t cut = std::min<size_t>(text.size(), 80);
  while (cut < text.size() && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  const std::string excerpt = NormalizeTask(text.substr(0, cut)) + (cut < text.size() ? " ..." : "");
  if (const Status* s = with_reason("refusal")) return *s;
  const std::vector<std::string> words = Words(text);
  for (const char* phrase : kRefusalPhrases) {
    if (HasPhrase(words, phrase)) return Rejected("refusal", "the reply declines to propose", excerpt);
  }
  if (const Status* s = with_reason("question")) return *s;
  if (Trim(text).back() == '?') {
    return Rejected("question", "the reply asks back instead of proposing", excerpt);
  }
  if (!rejections.empty()) return rejections.front();
  return Status::InvalidArgument("no_target: no target task found in the reply");
}

}  // namespace

Status CheckTaskShape(const std::string& task) {
  const std::vector<std::string> words = Words(task);
  if (words.empty()) return Status::InvalidArgument("empty: no task text");
  for (const char* phrase : kRefusalPhrases) {
    if (HasPhrase(words, phrase)) return Rejected("refusal", "the reply declines to propose", task);
  }
  if (kInterrogatives.count(words.front())) {
    return Rejected("question", "the reply asks back instead of proposing", task);
  }
  for (const char* phrase : kQuestionPhrases) {
    if (HasPhrase(words, phrase)) {
      return Rejected("question", "the reply asks back instead of proposing", task);
    }
  }
  const std::string& first = words.front();
  if (kNotAnAction.count(first) || std::none_of(first.begin(), first.end(), IsAlpha)) {
    return Rejected("no_action", "'" + first + "' does not start an action", task);
  }
  if (words.size() == 1 && !kStandaloneActions.count(first)) {
    return Rejected("no_action", "a single word that is not an action", task);
  }
  for (size_t i = 1; i < words.size() && i <= kMaxSubjectWords; ++i) {
    if (kCopulas.count(words[i])) {
      return Rejected("no_action", "a statement ('" + words[i] + "'), not an instruction", task);
    }
  }
  return Status::Ok();
}

namespace {

// One raw candidate target -> its normal form (lead-in removed) and
// whether it is acceptable. A refusal or question is judged before the
// lead-in goes ("i will not help" must not become "not help").
Status CheckCandidate(const std::string& raw, const ParseOptions& options, std::string* task) {
  *task = NormalizeTask(raw);
  // The lead-in's remainder is normalized again: it may start with
  // punctuation ("i would 'cut' grass"; found by lift_fuzz_reply).
  const std::string stripped = NormalizeTask(StripLeadIn(*task));
  if (stripped != *task) {
    const std::string before = RejectReason(CheckTaskShape(*task));
    if (before != "refusal" && before != "question") *task = stripped;
  }
  Status s = CheckTask(*task, options);
  // Prose is usually long too; "not an instruction" says more than its length.
  if (s.ok() || RejectReason(s) == "too_long") {
    const Status shape = CheckTaskShape(*task);
    if (!shape.ok()) s = shape;
  }
  return s;
}

}  // namespace

Result<ParsedReply> ParseReply(const std::string& reply, const ParseOptions& options) {
  if (reply.size() > kMaxReplyBytes) {
    return Status::InvalidArgument("too_long: the reply has " + std::to_string(reply.size()) + " bytes (max " +
                                   std::to_string(kMaxReplyBytes) + ")");
  }
  std::string text = reply;
  text.erase(std::remove(text.begin(), text.end(), '\r'), text.end());
  // Reasoning models put their deliberation in <think>...</think> first.
  for (size_t open = text.find("<think>"); open != std::string::npos; open = text.find("<think>", open)) {
    const size_t close = text.find("</think>", open);
    text.erase(open, close == std::string::npos ? std::string::npos : close + 8 - open);
  }
  text = StripChatTokens(text);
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
        std::any_of(segments.begin(), segments.end(), [](const Segment& s) { return s.kind == Kind::kTarget; });
    Kind mode = Kind::kNone;
    bool unlabeled_taken = false;
    bool target_label_open = false;         // "Target Task:" with the answer on the next line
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
          if (colon == std::string::npos) {
            // "I would suggest to shear the sheep.": an intro that holds the
            // task; one that does not ("Sure!") leaves the slot to the next line.
            bool any = false;
            std::string task;
            for (const auto& c : Candidates(line, true)) {
              if (!unlabeled_taken && CheckCandidate(c, options, &task).ok()) {
                target_texts.push_back(c);
                any = true;
              }
            }
            unlabeled_taken = unlabeled_taken || any;
            continue;
          }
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
  std::vector<Status> rejections;
  for (const std::string& raw : target_texts) {
    std::string task;
    const Status s = CheckCandidate(raw, options, &task);
    out.candidates.push_back(task);
    if (!s.ok()) {
      rejections.push_back(s);
    } else if (out.target.empty()) {
      out.target = task;
    }
  }
  if (out.target.empty()) return WhyNoTarget(text, rejections);
  for (const std::string& raw : negative_texts) {
    if (static_cast<int>(out.negatives.size()) >= options.max_negatives) break;
    std::string task;
    if (!CheckCandidate(raw, options, &task).ok() || task == out.target) continue;
    AddUnique(&out.negatives, task);
  }
  return out;
}

std::string RejectReason(const Status& status) {
  const std::string& m = status.message();
  const size_t colon = m.find(':');
  const std::string key = colon == std::string::npos ? m : m.substr(0, colon);
  for (const char* k : {"empty", "nothing", "too_long", "refusal", "question", "no_action", "no_target"}) {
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
