#include "fungraph/query/task_parser.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>

#include "fungraph/query/task_lexicon.h"

namespace fungraph::query {
namespace {

using lexicon::ConceptKind;

std::vector<std::string> SplitWords(const std::string& phrase) {
  std::vector<std::string> words;
  std::istringstream in(phrase);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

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

// Phrases the parser recognises besides nouns, in priority order for equal lengths.
enum class PhraseKind {
  kRelation,
  kInstrument,
  kVertical,
  kHorizontal,
  kOrdinal,
  kOrdinalFrom,
  kAll,
  kOneOf,
  kOnTop,
};

struct Phrase {
  PhraseKind kind;
  std::vector<std::string> words;
  int value = 0;  // Relation / Vertical / Horizontal / ordinal / OrdinalFrom as int
};

const std::vector<Phrase>& Phrases() {
  static const std::vector<Phrase> kPhrases = [] {
    std::vector<Phrase> p;
    auto add = [&](PhraseKind k, std::initializer_list<const char*> list, int value) {
      for (const char* s : list) p.push_back({k, SplitWords(s), value});
    };
    using R = Relation;
    add(PhraseKind::kRelation,
        {"next to",     "beside",     "besides",     "by",          "near",        "nearby",
         "close to",    "closest to", "nearest to",  "nearest",     "adjacent to", "behind",
         "in front of", "opposite",   "opposite to", "across from", "from",        "at",
         "facing",      "alongside",  "along",       "against"},
        static_cast<int>(R::kNear));
    add(PhraseKind::kRelation, {"above", "over"}, static_cast<int>(R::kAbove));
    add(PhraseKind::kRelation, {"below", "under", "beneath", "underneath"},
        static_cast<int>(R::kBelow));
    add(PhraseKind::kRelation, {"on", "on top of", "atop", "onto", "upon"},
        static_cast<int>(R::kOn));
    add(PhraseKind::kRelation, {"with", "that has", "which has", "having"},
        static_cast<int>(R::kNear));  // becomes kSupports when "on top" follows
    add(PhraseKind::kRelation, {"between", "in between"}, static_cast<int>(R::kBetween));
    add(PhraseKind::kRelation,
        {"to the left of", "left of", "on the left side of", "on the left of", "at the left of",
         "to the left side of", "left side of", "on the left hand side of", "left from"},
        static_cast<int>(R::kLeftOf));
    add(PhraseKind::kRelation,
        {"to the right of", "right of", "on the right side of", "on the right of",
         "at the right of", "to the right side of", "right side of", "on the right hand side of",
         "right from"},
        static_cast<int>(R::kRightOf));
    add(PhraseKind::kInstrument, {"using", "with the help of", "via", "by using", "by means of"},
        0);
    add(PhraseKind::kVertical,
        {"top", "upper", "uppermost", "topmost", "highest", "upmost", "higher", "top most",
         "at the top", "on the top"},
        static_cast<int>(Vertical::kTop));
    add(PhraseKind::kVertical,
        {"bottom", "lower", "lowest", "bottommost", "at the bottom", "on the bottom"},
        static_cast<int>(Vertical::kBottom));
    add(PhraseKind::kVertical, {"middle", "center", "centre", "central", "in the middle"},
        static_cast<int>(Vertical::kMiddle));
    add(PhraseKind::kHorizontal,
        {"left", "leftmost", "left hand", "left-hand", "on the left", "to the left", "far left"},
        static_cast<int>(Horizontal::kLeft));
    add(PhraseKind::kHorizontal,
        {"right", "rightmost", "right hand", "right-hand", "on the right", "to the right",
         "far right"},
        static_cast<int>(Horizontal::kRight));
    const char* ordinals[][2] = {{"first", "1st"},  {"second", "2nd"}, {"third", "3rd"},
                                 {"fourth", "4th"}, {"fifth", "5th"},  {"sixth", "6th"}};
    for (int k = 0; k < 6; ++k) add(PhraseKind::kOrdinal, {ordinals[k][0], ordinals[k][1]}, k + 1);
    add(PhraseKind::kOrdinal, {"last", "final"}, -1);
    add(PhraseKind::kOrdinalFrom, {"from the top", "from top", "from above"},
        static_cast<int>(OrdinalFrom::kTop));
    add(PhraseKind::kOrdinalFrom, {"from the bottom", "from bottom", "from below"},
        static_cast<int>(OrdinalFrom::kBottom));
    add(PhraseKind::kOrdinalFrom, {"from the left", "from left"},
        static_cast<int>(OrdinalFrom::kLeft));
    add(PhraseKind::kOrdinalFrom, {"from the right", "from right"},
        static_cast<int>(OrdinalFrom::kRight));
    add(PhraseKind::kAll, {"both", "all", "every", "each", "all of the", "both of the"}, 0);
    add(PhraseKind::kOneOf, {"one of", "any of", "either", "one of the", "a single"}, 0);
    add(PhraseKind::kOnTop, {"on top", "on it", "on its top", "on top of it"}, 0);
    return p;
  }();
  return kPhrases;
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

// Objects that are tools when introduced by "with": "Turn on the TV with the remote".
bool IsInstrument(const std::string& concept_name) {
  return concept_name == "remote" || concept_name == "keyboard" || concept_name == "phone";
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

std::vector<AffordanceWeight> PartAffordances(const std::string& part) {
  using A = Affordance;
  if (part == "drawer") return {{A::kHookPull, 1}, {A::kPinchPull, 1}, {A::kHookTurn, 0.2}};
  if (part == "door")
    return {{A::kHookPull, 1},
            {A::kPinchPull, 1},
            {A::kHookTurn, 1},
            {A::kTipPush, 0.5},
            {A::kKeyPress, 0.3}};
  if (part == "lid") return {{A::kHookPull, 1}, {A::kPinchPull, 1}, {A::kFootPush, 0.6}};
  return {};
}

// Combines the verb's affordances with what the element (or part) noun and the object imply.
std::vector<AffordanceWeight> ExpectedAffordances(const ParsedTask& t,
                                                  const std::vector<AffordanceWeight>& verb) {
  std::map<Affordance, double> weights;
  std::vector<AffordanceWeight> hints;
  if (t.element) hints = ElementAffordances(t.element->concept_name);
  if (hints.empty() && t.part) hints = PartAffordances(t.part->concept_name);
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

ParsedTask ParseTask(const std::string& text) {
  ParsedTask t;
  t.text = text;
  const std::vector<std::string> tokens = Tokenize(text);
  std::vector<bool> used(tokens.size(), false);

  // 1. The verb: the first content word (SceneFun3D descriptions are imperatives), with its
  //    particle right after it or at the end ("turn the light on").
  size_t start = 0;
  while (start < tokens.size() &&
         (tokens[start] == "please" || tokens[start] == "now" || tokens[start] == "can" ||
          tokens[start] == "you" || tokens[start] == "go" || tokens[start] == "and"))
    used[start++] = true;
  std::vector<AffordanceWeight> verb_weights;
  if (start < tokens.size()) {
    const std::string& w = tokens[start];
    const lexicon::Verb* chosen = nullptr;
    size_t particle_idx = tokens.size();
    for (const auto& v : lexicon::Verbs()) {
      if (std::find(v.first.begin(), v.first.end(), w) == v.first.end()) continue;
      if (!v.particle.empty()) {
        size_t p = tokens.size();
        if (start + 1 < tokens.size() && tokens[start + 1] == v.particle)
          p = start + 1;
        else if (start + 2 < tokens.size() && tokens.back() == v.particle)
          p = tokens.size() - 1;
        if (p == tokens.size()) continue;
        chosen = &v;
        particle_idx = p;
        break;
      }
      chosen = &v;
      break;
    }
    if (chosen) {
      t.verb = chosen->name;
      verb_weights = chosen->affordances;
      used[start] = true;
      if (particle_idx < tokens.size()) used[particle_idx] = true;
      // "step on the pedal": the preposition belongs to the verb.
      if (chosen->name == "step on" && start + 1 < tokens.size() && tokens[start + 1] == "on")
        used[start + 1] = true;
    }
  }

  // 2. Left to right: nouns, qualifiers, relations. Nouns before any relation describe the
  //    target; after a relation they are its references; after "using" they are the instrument.
  enum class State { kMain, kReference, kInstrument } state = State::kMain;
  bool reference_has_noun = false;
  bool one_of = false;
  bool with_relation = false;  // the current reference came from "with"
  size_t last_target_end = std::string::npos;
  bool after_of = false;  // an "of" followed the part/element noun: "drawer of the ..."
  for (size_t i = 0; i < tokens.size();) {
    if (used[i]) {
      ++i;
      continue;
    }
    if (tokens[i] == "of" && state == State::kMain && (t.part || t.element) && !t.target) {
      after_of = true;
      ++i;
      continue;
    }
    // Longest phrase or noun at i; nouns win ties (so "top" in "on top of" stays a relation).
    const Phrase* best_phrase = nullptr;
    size_t best_len = 0;
    for (const auto& p : Phrases()) {
      bool plural = false;
      const size_t n = MatchAt(tokens, i, p.words, plural);
      if (n > best_len && !plural) {
        best_len = n;
        best_phrase = &p;
      }
    }
    const ConceptMatch cm = LongestConceptAt(tokens, i);
    if (cm.length > 0 && cm.length >= best_len) {
      const auto kind = cm.concept_ptr->kind;
      NounRef noun = MakeNoun(tokens, i, cm);
      if (kind == ConceptKind::kRoom || kind == ConceptKind::kFiller) {
        // carries no grounding information
      } else if (state == State::kReference && kind == ConceptKind::kElement && !t.element &&
                 noun.concept_name != "socket") {
        // "the number pad of the keyboard": an element noun names what to act on.
        t.element = noun;
      } else if (state == State::kReference) {
        auto& ref = t.references.back();
        const size_t max_nouns = ref.relation == Relation::kBetween ? 2 : (with_relation ? 4 : 1);
        if (ref.nouns.size() < max_nouns) ref.nouns.push_back(noun);
        reference_has_noun = true;
      } else {
        if (kind == ConceptKind::kObject) {
          if (state == State::kInstrument) {
            if (t.target && !t.goal) t.goal = t.target;
            t.target = noun;
          } else if (!t.target) {
            t.target = noun;
          } else if (last_target_end == i) {
            // Compound "toilet paper holder"-like: the first noun becomes a modifier.
            t.attributes.push_back(t.target->phrase);
            t.target = noun;
          }
          last_target_end = i + cm.length;
        } else if (kind == ConceptKind::kPart) {
          if (!t.part || state == State::kInstrument) t.part = noun;
        } else if (kind == ConceptKind::kElement) {
          const bool socket_for_plug = t.verb == "plug in" && noun.concept_name == "socket";
          if (!t.element || state == State::kInstrument || socket_for_plug) t.element = noun;
          // "Plug the phone charger into the socket": the phone is what is plugged, not the
          // object acted on.
          if (socket_for_plug && t.target && !t.goal) {
            t.goal = t.target;
            t.target.reset();
          }
        }
        if (noun.plural && kind != ConceptKind::kObject) t.want_all = true;
        if (noun.plural && kind == ConceptKind::kObject && !t.part && !t.element) t.want_all = true;
      }
      i += cm.length;
      continue;
    }
    if (best_phrase) {
      switch (best_phrase->kind) {
        case PhraseKind::kRelation: {
          with_relation = best_phrase->words.front() == "with" ||
                          best_phrase->words.back() == "has" || best_phrase->words[0] == "having";
          // "with the foot pedal", "with the remote": a tool, not a neighbour.
          if (with_relation && best_phrase->words.size() == 1) {
            const lexicon::Concept* next = NextConcept(tokens, i + best_len);
            if (next && (next->kind == ConceptKind::kElement || IsInstrument(next->name))) {
              state = State::kInstrument;
              after_of = false;
              break;
            }
          }
          t.references.push_back({static_cast<Relation>(best_phrase->value), {}});
          state = State::kReference;
          reference_has_noun = false;
          break;
        }
        case PhraseKind::kInstrument:
          state = State::kInstrument;
          after_of = false;
          break;
        case PhraseKind::kOnTop:
          if (state == State::kReference && with_relation) {
            t.references.back().relation = Relation::kSupports;
          } else if (t.vertical == Vertical::kNone) {
            t.vertical = Vertical::kTop;
          }
          break;
        case PhraseKind::kVertical:
        case PhraseKind::kHorizontal:
        case PhraseKind::kOrdinal:
        case PhraseKind::kOrdinalFrom:
          // Inside a reference, before its noun, a qualifier describes the reference: ignore.
          if (state == State::kReference && !reference_has_noun) break;
          // "the top drawer of the left nightstand": "left" names the nightstand; keep it as a
          // word to find in labels.
          if (after_of && state == State::kMain && best_phrase->kind != PhraseKind::kOrdinalFrom) {
            t.attributes.push_back(Join(tokens, i, i + best_len));
            break;
          }
          if (best_phrase->kind == PhraseKind::kVertical) {
            const auto v = static_cast<Vertical>(best_phrase->value);
            if (v == Vertical::kMiddle && t.vertical != Vertical::kNone)
              t.horizontal = Horizontal::kMiddle;  // "top middle drawer"
            else if (t.vertical == Vertical::kNone)
              t.vertical = v;
          } else if (best_phrase->kind == PhraseKind::kHorizontal) {
            if (t.horizontal == Horizontal::kNone)
              t.horizontal = static_cast<Horizontal>(best_phrase->value);
          } else if (best_phrase->kind == PhraseKind::kOrdinal) {
            t.ordinal = best_phrase->value;
          } else {
            t.ordinal_from = static_cast<OrdinalFrom>(best_phrase->value);
          }
          break;
        case PhraseKind::kAll:
          if (state != State::kReference) t.want_all = true;
          break;
        case PhraseKind::kOneOf:
          one_of = true;
          break;
      }
      i += best_len;
      continue;
    }
    const std::string& w = tokens[i];
    if (lexicon::IsAttribute(w)) {
      if (state != State::kReference) t.attributes.push_back(w);
    } else if (!lexicon::IsStopWord(w)) {
      t.unknown_words.push_back(w);
    }
    ++i;
  }
  // Drop references whose noun the lexicon did not know.
  std::erase_if(t.references, [](const SpatialReference& r) { return r.nouns.empty(); });
  if (one_of) t.want_all = false;
  // "Open the door": the part is what is acted on.
  if (!t.target && t.part && t.part->concept_name != "part") {
    t.target = t.part;
    t.target_from_part = true;
  }
  t.affordances = ExpectedAffordances(t, verb_weights);
  return t;
}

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
