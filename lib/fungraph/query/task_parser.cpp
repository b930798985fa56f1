#include "fungraph/query/task_parser.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>

#include "fungraph/query/task_lexicon.h"

namespace fungraph::query {
namespace {

using lexicon::ConceptKind;
using lexicon::Phrase;
using lexicon::PhraseKind;
using lexicon::Phrases;
using lexicon::SplitWords;

// Token `t` equals lexicon word `w`, possibly as a regular plural. Sets `plural` when it was one.
bool WordMatches(const std::string& t, const std::string& w, bool& plural) {
  if (t == w) return true;
  if (t == w + "s" || t == w + "es") {
    plural = true;
    return true;
  }
  // shelf -> shelves
  if (w.size() > 1 && w.back() == 'f' && t == w.substr(0, w.size() - 1) + "ves") {
    plural = true;
    return true;
  }
  return false;
}

// Length of the match of `words` at tokens[i..], or 0. Only the last word may be plural.
size_t MatchAt(const std::vector<std::string>& tokens, size_t i,
               const std::vector<std::string>& words, bool& plural) {
  if (words.empty() || i + words.size() > tokens.size()) return 0;
  plural = false;
  for (size_t k = 0; k < words.size(); ++k) {
    bool p = false;
    if (k + 1 < words.size()) {
      if (tokens[i + k] != words[k]) return 0;
    } else if (!WordMatches(tokens[i + k], words[k], p)) {
      return 0;
    }
    plural = p;
  }
  return words.size();
}

struct ConceptPhrase {
  const lexicon::Concept* concept_ptr;
  std::vector<std::string> words;
};

const std::vector<ConceptPhrase>& ConceptPhrases() {
  static const std::vector<ConceptPhrase> kList = [] {
    std::vector<ConceptPhrase> list;
    for (const auto& c : lexicon::Concepts())
      for (const auto& p : c.phrases) list.push_back({&c, SplitWords(p)});
    return list;
  }();
  return kList;
}

struct ConceptMatch {
  const lexicon::Concept* concept_ptr = nullptr;
  size_t length = 0;
  bool plural = false;
};

ConceptMatch LongestConceptAt(const std::vector<std::string>& tokens, size_t i) {
  ConceptMatch best;
  for (const auto& cp : ConceptPhrases()) {
    bool plural = false;
    const size_t n = MatchAt(tokens, i, cp.words, plural);
    if (n > best.length) best = {cp.concept_ptr, n, plural};
  }
  return best;
}

std::string Join(const std::vector<std::string>& tokens, size_t begin, size_t end) {
  std::string out;
  for (size_t k = begin; k < end; ++k) {
    if (k > begin) out += ' ';
    out += tokens[k];
  }
  return out;
}

NounRef MakeNoun(const std::vector<std::string>& tokens, size_t i, const ConceptMatch& m) {
  NounRef n;
  n.concept_name = m.concept_ptr->name;
  std::vector<std::string> words(tokens.begin() + static_cast<std::ptrdiff_t>(i),
                                 tokens.begin() + static_cast<std::ptrdiff_t>(i + m.length));
  if (m.plural) {
    // Write the phrase as the lexicon spells it (singular).
    for (const auto& cp : ConceptPhrases()) {
      bool plural = false;
      if (cp.concept_ptr == m.concept_ptr && cp.words.size() == m.length &&
          MatchAt(tokens, i, cp.words, plural) == m.length) {
        words = cp.words;
        break;
      }
    }
  }
  n.phrase = Join(words, 0, words.size());
  n.plural = m.plural;
  return n;
}

// The next lexicon concept at or after token `i`, skipping articles, qualifiers and attributes;
// nullptr when a relation or the end comes first.
const lexicon::Concept* NextConcept(const std::vector<std::string>& tokens, size_t i) {
  for (; i < tokens.size(); ++i) {
    const ConceptMatch m = LongestConceptAt(tokens, i);
    if (m.concept_ptr) return m.concept_ptr;
    const std::string& w = tokens[i];
    if (w == "the" || w == "a" || w == "an" || w == "its" || w == "their" ||
        lexicon::IsAttribute(w))
      continue;
    bool qualifier = false;
    for (const auto& p : Phrases()) {
      bool plural = false;
      if ((p.kind == PhraseKind::kVertical || p.kind == PhraseKind::kHorizontal ||
           p.kind == PhraseKind::kOrdinal) &&
          MatchAt(tokens, i, p.words, plural) == 1)
        qualifier = true;
    }
    if (!qualifier) return nullptr;
  }
  return nullptr;
}

void AddWeights(std::map<Affordance, double>& into, const std::vector<AffordanceWeight>& w) {
  for (const auto& aw : w) into[aw.affordance] = std::max(into[aw.affordance], aw.weight);
}

// Combines the verb's affordances with what the element (or part) noun and the object imply.
std::vector<AffordanceWeight> ExpectedAffordances(const ParsedTask& t,
                                                  const std::vector<AffordanceWeight>& verb) {
  std::map<Affordance, double> weights;
  std::vector<AffordanceWeight> hints;
  if (t.element) hints = ElementAffordances(t.element->concept_name);
  if (hints.empty() && t.part) hints = lexicon::PartAffordances(t.part->concept_name);
  if (!verb.empty() && !hints.empty()) {
    // Both agree: product, rescaled so the best is 1. Disagreement (product all zero): the
    // noun wins, since "press the knob" names the element more reliably than the verb.
    std::map<Affordance, double> hint_map;
    AddWeights(hint_map, hints);
    double best = 0;
    for (const auto& aw : verb) {
      const auto it = hint_map.find(aw.affordance);
      if (it == hint_map.end()) continue;
      weights[aw.affordance] = aw.weight * it->second;
      best = std::max(best, aw.weight * it->second);
    }
    if (best > 0) {
      for (auto& [a, w] : weights) w /= best;
    } else {
      weights = hint_map;
    }
  } else {
    AddWeights(weights, verb.empty() ? hints : verb);
  }
  for (const auto& prior : lexicon::ObjectPriors()) {
    const bool verb_ok = prior.verbs.empty() || std::find(prior.verbs.begin(), prior.verbs.end(),
                                                          t.verb) != prior.verbs.end();
    if (!verb_ok) continue;
    bool concept_ok = false;
    for (const auto& c : prior.concepts)
      // Priors follow the object acted on and the element, not the part: a wardrobe door is
      // opened by its handle, a room door ("Open the door") by turning its handle.
      for (const auto* n : {&t.target, &t.element})
        if (*n && !(n == &t.target && t.target_from_part && t.element) &&
            lexicon::IsA((*n)->concept_name, c))
          concept_ok = true;
    if (!concept_ok) continue;
    // The object's own mechanism outranks the verb's alternatives: open a bin = its pedal.
    std::map<Affordance, double> prior_map;
    AddWeights(prior_map, prior.affordances);
    for (auto& [a, w] : weights)
      if (!prior_map.count(a)) w *= 0.7;
    AddWeights(weights, prior.affordances);
  }
  std::vector<AffordanceWeight> out;
  for (const auto& [a, w] : weights)
    if (w > 0) out.push_back({a, std::min(1.0, w)});
  std::stable_sort(
      out.begin(), out.end(),
      [](const AffordanceWeight& a, const AffordanceWeight& b) { return a.weight > b.weight; });
  return out;
}

}  // namespace

std::vector<std::string> Tokenize(const std::string& text) {
  std::string clean;
  clean.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    // Possessive 's / s' is dropped: "stovetop's heat" -> "stovetop heat".
    if ((c == '\'' || c == 0xE2) && i + 1 < text.size()) {
      size_t next = i + 1;
      if (c == 0xE2) next = i + 3;  // U+2019 right single quotation mark, 3 bytes in UTF-8
      if (next < text.size() && (text[next] == 's' || text[next] == 'S') &&
          (next + 1 == text.size() || !std::isalnum(static_cast<unsigned char>(text[next + 1])))) {
        i = next;
        clean += ' ';
        continue;
      }
      if (c == 0xE2) {
        i = next - 1;
        clean += ' ';
        continue;
      }
    }
    if (std::isalnum(c) || c == '-') {
      clean += static_cast<char>(std::tolower(c));
    } else {
      clean += ' ';
    }
  }
  std::vector<std::string> tokens;
  for (auto& w : SplitWords(clean)) {
    // Strip stray hyphens at word edges ("-", "left-").
    while (!w.empty() && w.front() == '-') w.erase(w.begin());
    while (!w.empty() && w.back() == '-') w.pop_back();
    if (w.empty()) continue;
    // "left-hand", "right-hand" stay; other hyphenated words split ("light-switch").
    if (w.find('-') != std::string::npos && w != "left-hand" && w != "right-hand") {
      std::replace(w.begin(), w.end(), '-', ' ');
      for (auto& part : SplitWords(w)) tokens.push_back(part);
    } else {
      tokens.push_back(w);
    }
  }
  return tokens;
}

std::string_view RelationName(Relation r) {
  switch (r) {
    case Relation::kNear:
      return "near";
    case Relation::kAbove:
      return "above";
    case Relation::kBelow:
      return "below";
    case Relation::kOn:
      return "on";
    case Relation::kSupports:
      return "supports";
    case Relation::kBetween:
      return "between";
    case Relation::kLeftOf:
      return "left_of";
    case Relation::kRightOf:
      return "right_of";
  }
  return "near";
}

std::vector<AffordanceWeight> ElementAffordances(const std::string& element_concept) {
  using A = Affordance;
  static const std::map<std::string, std::vector<AffordanceWeight>> kHints = {
      {"handle", {{A::kHookPull, 1}, {A::kPinchPull, 0.9}, {A::kHookTurn, 0.8}}},
      {"knob", {{A::kRotate, 1}, {A::kPinchPull, 0.9}, {A::kHookTurn, 0.3}}},
      {"dial", {{A::kRotate, 1}}},
      {"button", {{A::kKeyPress, 1}, {A::kTipPush, 1}}},
      {"switch", {{A::kTipPush, 1}, {A::kKeyPress, 0.7}, {A::kRotate, 0.3}}},
      {"pedal", {{A::kFootPush, 1}}},
      {"socket", {{A::kPlugIn, 1}, {A::kUnplug, 0.6}}},
      {"plug", {{A::kUnplug, 1}, {A::kPlugIn, 0.6}}},
      {"lever", {{A::kHookTurn, 1}, {A::kHookPull, 0.6}, {A::kTipPush, 0.5}}},
      {"key", {{A::kKeyPress, 1}}},
  };
  const auto it = kHints.find(element_concept);
  return it == kHints.end() ? std::vector<AffordanceWeight>{} : it->second;
}

bool ParsedTask::Complete() const { return !affordances.empty() && (target || element || part); }

std::string ParsedTask::Summary() const {
  std::ostringstream out;
  out << "verb=" << (verb.empty() ? "?" : verb) << " aff=";
  for (size_t i = 0; i < affordances.size(); ++i)
    out << (i ? "," : "") << AffordanceName(affordances[i].affordance) << ':'
        << affordances[i].weight;
  if (affordances.empty()) out << '?';
  auto noun = [&](const char* name, const std::optional<NounRef>& n) {
    if (n) out << ' ' << name << '=' << n->concept_name << (n->plural ? "(pl)" : "");
  };
  noun("target", target);
  noun("goal", goal);
  noun("part", part);
  noun("element", element);
  static const char* kV[] = {"", "top", "bottom", "middle"};
  static const char* kH[] = {"", "left", "right", "middle"};
  if (vertical != Vertical::kNone) out << " v=" << kV[static_cast<int>(vertical)];
  if (horizontal != Horizontal::kNone) out << " h=" << kH[static_cast<int>(horizontal)];
  if (ordinal != 0) out << " ordinal=" << ordinal;
  for (const auto& a : attributes) out << " attr=" << a;
  for (const auto& r : references) {
    out << ' ' << RelationName(r.relation) << '(';
    for (size_t i = 0; i < r.nouns.size(); ++i) out << (i ? "," : "") << r.nouns[i].concept_name;
    out << ')';
  }
  if (want_all) out << " all";
  return out.str();
}

namespace {

// ParseTask's state over one description: the tokens left to right, what they have said so far.
class TaskParser {
 public:
  explicit TaskParser(const std::string& text) : tokens_(Tokenize(text)), used_(tokens_.size()) {
    t_.text = text;
  }

  ParsedTask Run() {
    ParseVerb();
    for (size_t i = 0; i < tokens_.size();) i = ParseAt(i);
    Finish();
    return std::move(t_);
  }

 private:
  enum class State { kMain, kReference, kInstrument };

  // 1. The verb: the first content word (SceneFun3D descriptions are imperatives), with its
  //    particle right after it or at the end ("turn the light on").
  void ParseVerb() {
    size_t start = 0;
    while (start < tokens_.size() &&
           (tokens_[start] == "please" || tokens_[start] == "now" || tokens_[start] == "can" ||
            tokens_[start] == "you" || tokens_[start] == "go" || tokens_[start] == "and"))
      used_[start++] = true;
    if (start >= tokens_.size()) return;
    size_t particle_idx = tokens_.size();
    const lexicon::Verb* chosen = VerbAt(start, particle_idx);
    if (!chosen) return;
    t_.verb = chosen->name;
    verb_weights_ = chosen->affordances;
    used_[start] = true;
    if (particle_idx < tokens_.size()) used_[particle_idx] = true;
    // "step on the pedal": the preposition belongs to the verb.
    if (chosen->name == "step on" && start + 1 < tokens_.size() && tokens_[start + 1] == "on")
      used_[start + 1] = true;
  }

  // The lexicon verb whose first word is tokens_[start] (and whose particle, if any, follows it
  // or ends the text, at `particle_idx`).
  const lexicon::Verb* VerbAt(size_t start, size_t& particle_idx) const {
    const std::string& w = tokens_[start];
    for (const auto& v : lexicon::Verbs()) {
      if (std::find(v.first.begin(), v.first.end(), w) == v.first.end()) continue;
      if (v.particle.empty()) return &v;
      size_t p = tokens_.size();
      if (start + 1 < tokens_.size() && tokens_[start + 1] == v.particle)
        p = start + 1;
      else if (start + 2 < tokens_.size() && tokens_.back() == v.particle)
        p = tokens_.size() - 1;
      if (p == tokens_.size()) continue;
      particle_idx = p;
      return &v;
    }
    return nullptr;
  }

  // 2. Left to right: nouns, qualifiers, relations. Nouns before any relation describe the
  //    target; after a relation they are its references; after "using" they are the instrument.
  //    Returns the position after what token i started.
  size_t ParseAt(size_t i) {
    if (used_[i]) return i + 1;
    if (tokens_[i] == "of" && state_ == State::kMain && (t_.part || t_.element) && !t_.target) {
      after_of_ = true;
      return i + 1;
    }
    // Longest phrase or noun at i; nouns win ties (so "top" in "on top of" stays a relation).
    const Phrase* best_phrase = nullptr;
    size_t best_len = 0;
    for (const auto& p : Phrases()) {
      bool plural = false;
      const size_t n = MatchAt(tokens_, i, p.words, plural);
      if (n > best_len && !plural) {
        best_len = n;
        best_phrase = &p;
      }
    }
    const ConceptMatch cm = LongestConceptAt(tokens_, i);
    if (cm.length > 0 && cm.length >= best_len) {
      TakeNoun(i, cm);
      return i + cm.length;
    }
    if (best_phrase) {
      TakePhrase(i, best_len, *best_phrase);
      return i + best_len;
    }
    const std::string& w = tokens_[i];
    if (lexicon::IsAttribute(w)) {
      if (state_ != State::kReference) t_.attributes.push_back(w);
    } else if (!lexicon::IsStopWord(w)) {
      t_.unknown_words.push_back(w);
    }
    return i + 1;
  }

  void TakeNoun(size_t i, const ConceptMatch& cm) {
    const auto kind = cm.concept_ptr->kind;
    NounRef noun = MakeNoun(tokens_, i, cm);
    if (kind == ConceptKind::kRoom || kind == ConceptKind::kFiller) return;  // no information
    if (state_ == State::kReference && kind == ConceptKind::kElement && !t_.element &&
        noun.concept_name != "socket") {
      // "the number pad of the keyboard": an element noun names what to act on.
      t_.element = noun;
    } else if (state_ == State::kReference) {
      auto& ref = t_.references.back();
      const size_t max_nouns = ref.relation == Relation::kBetween ? 2 : (with_relation_ ? 4 : 1);
      if (ref.nouns.size() < max_nouns) ref.nouns.push_back(noun);
      reference_has_noun_ = true;
    } else {
      if (kind == ConceptKind::kObject)
        TakeObjectNoun(i, cm.length, noun);
      else if (kind == ConceptKind::kPart && (!t_.part || state_ == State::kInstrument))
        t_.part = noun;
      else if (kind == ConceptKind::kElement)
        TakeElementNoun(noun);
      if (noun.plural && kind != ConceptKind::kObject) t_.want_all = true;
      if (noun.plural && kind == ConceptKind::kObject && !t_.part && !t_.element)
        t_.want_all = true;
    }
  }

  void TakeObjectNoun(size_t i, size_t length, const NounRef& noun) {
    if (state_ == State::kInstrument) {
      if (t_.target && !t_.goal) t_.goal = t_.target;
      t_.target = noun;
    } else if (!t_.target) {
      t_.target = noun;
    } else if (last_target_end_ == i) {
      // Compound "toilet paper holder"-like: the first noun becomes a modifier.
      t_.attributes.push_back(t_.target->phrase);
      t_.target = noun;
    }
    last_target_end_ = i + length;
  }

  void TakeElementNoun(const NounRef& noun) {
    const bool socket_for_plug = t_.verb == "plug in" && noun.concept_name == "socket";
    if (!t_.element || state_ == State::kInstrument || socket_for_plug) t_.element = noun;
    // "Plug the phone charger into the socket": the phone is what is plugged, not the object
    // acted on.
    if (socket_for_plug && t_.target && !t_.goal) {
      t_.goal = t_.target;
      t_.target.reset();
    }
  }

  void TakePhrase(size_t i, size_t len, const Phrase& phrase) {
    switch (phrase.kind) {
      case PhraseKind::kRelation:
        TakeRelation(i, len, phrase);
        break;
      case PhraseKind::kInstrument:
        state_ = State::kInstrument;
        after_of_ = false;
        break;
      case PhraseKind::kOnTop:
        if (state_ == State::kReference && with_relation_)
          t_.references.back().relation = Relation::kSupports;
        else if (t_.vertical == Vertical::kNone)
          t_.vertical = Vertical::kTop;
        break;
      case PhraseKind::kVertical:
      case PhraseKind::kHorizontal:
      case PhraseKind::kOrdinal:
      case PhraseKind::kOrdinalFrom:
        TakeQualifier(i, len, phrase);
        break;
      case PhraseKind::kAll:
        if (state_ != State::kReference) t_.want_all = true;
        break;
      case PhraseKind::kOneOf:
        one_of_ = true;
        break;
    }
  }

  void TakeRelation(size_t i, size_t len, const Phrase& phrase) {
    with_relation_ = phrase.words.front() == "with" || phrase.words.back() == "has" ||
                     phrase.words[0] == "having";
    // "with the foot pedal", "with the remote": a tool, not a neighbour.
    if (with_relation_ && phrase.words.size() == 1) {
      const lexicon::Concept* next = NextConcept(tokens_, i + len);
      if (next && (next->kind == ConceptKind::kElement || lexicon::IsInstrument(next->name))) {
        state_ = State::kInstrument;
        after_of_ = false;
        return;
      }
    }
    t_.references.push_back({static_cast<Relation>(phrase.value), {}});
    state_ = State::kReference;
    reference_has_noun_ = false;
  }

  void TakeQualifier(size_t i, size_t len, const Phrase& phrase) {
    // Inside a reference, before its noun, a qualifier describes the reference: ignore.
    if (state_ == State::kReference && !reference_has_noun_) return;
    // "the top drawer of the left nightstand": "left" names the nightstand; keep it as a word to
    // find in labels.
    if (after_of_ && state_ == State::kMain && phrase.kind != PhraseKind::kOrdinalFrom) {
      t_.attributes.push_back(Join(tokens_, i, i + len));
      return;
    }
    if (phrase.kind == PhraseKind::kVertical) {
      const auto v = static_cast<Vertical>(phrase.value);
      if (v == Vertical::kMiddle && t_.vertical != Vertical::kNone)
        t_.horizontal = Horizontal::kMiddle;  // "top middle drawer"
      else if (t_.vertical == Vertical::kNone)
        t_.vertical = v;
    } else if (phrase.kind == PhraseKind::kHorizontal) {
      if (t_.horizontal == Horizontal::kNone) t_.horizontal = static_cast<Horizontal>(phrase.value);
    } else if (phrase.kind == PhraseKind::kOrdinal) {
      t_.ordinal = phrase.value;
    } else {
      t_.ordinal_from = static_cast<OrdinalFrom>(phrase.value);
    }
  }

  void Finish() {
    // Drop references whose noun the lexicon did not know.
    std::erase_if(t_.references, [](const SpatialReference& r) { return r.nouns.empty(); });
    if (one_of_) t_.want_all = false;
    // "Open the door": the part is what is acted on.
    if (!t_.target && t_.part && t_.part->concept_name != "part") {
      t_.target = t_.part;
      t_.target_from_part = true;
    }
    t_.affordances = ExpectedAffordances(t_, verb_weights_);
  }

  const std::vector<std::string> tokens_;
  std::vector<bool> used_;
  ParsedTask t_;
  std::vector<AffordanceWeight> verb_weights_;
  State state_ = State::kMain;
  bool reference_has_noun_ = false;
  bool one_of_ = false;
  bool with_relation_ = false;  // the current reference came from "with"
  size_t last_target_end_ = std::string::npos;
  bool after_of_ = false;  // an "of" followed the part/element noun: "drawer of the ..."
};

}  // namespace

ParsedTask ParseTask(const std::string& text) { return TaskParser(text).Run(); }

std::string ConceptOf(const std::string& phrase) {
  const auto tokens = Tokenize(phrase);
  const ConceptMatch m = LongestConceptAt(tokens, 0);
  return m.concept_ptr && m.length == tokens.size() ? m.concept_ptr->name : std::string();
}

double LabelMatch(const NounRef& noun, const std::string& label) {
  std::string text = label;
  std::replace(text.begin(), text.end(), '_', ' ');
  const auto tokens = Tokenize(text);
  const auto words = SplitWords(noun.phrase);
  for (size_t i = 0; i < tokens.size(); ++i) {
    bool plural = false;
    if (!words.empty() && MatchAt(tokens, i, words, plural) == words.size()) return 1.0;
  }
  double best = 0;
  const auto* noun_concept = lexicon::FindConcept(noun.concept_name);
  for (size_t i = 0; i < tokens.size(); ++i) {
    const ConceptMatch m = LongestConceptAt(tokens, i);
    if (!m.concept_ptr) continue;
    const std::string& c = m.concept_ptr->name;
    if (c == noun.concept_name) {
      best = std::max(best, 0.85);
    } else if (lexicon::IsA(c, noun.concept_name) || lexicon::IsA(noun.concept_name, c)) {
      best = std::max(best, 0.6);
    } else if (noun_concept) {
      // Siblings under one broader concept (nightstand vs dresser, both cabinets).
      for (const auto& b : noun_concept->broader)
        if (lexicon::IsA(c, b)) best = std::max(best, 0.3);
    }
  }
  return best;
}

}  // namespace fungraph::query
