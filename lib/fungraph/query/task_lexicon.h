#pragma once
// The fixed vocabulary behind ParseTask and LabelMatch: verbs with the affordances they imply,
// noun concepts (objects, parts, functional elements) with synonyms and broader concepts,
// object-specific affordance priors ("open the bin" is a foot pedal), spatial and qualifier
// phrases.
// Internal to the query module; tests use it through task_parser.h.

#include <string>
#include <vector>

#include "fungraph/query/task_parser.h"

namespace fungraph::query::lexicon {

enum class ConceptKind { kObject, kPart, kElement, kRoom, kFiller };

struct Concept {
  std::string name;
  ConceptKind kind = ConceptKind::kObject;
  std::vector<std::string> phrases;  // singular; each may have several words
  std::vector<std::string> broader;  // concept names: dresser -> cabinet
};

struct Verb {
  std::string name;                // canonical: "open", "turn on"
  std::vector<std::string> first;  // first words: "open", "close", "shut"
  std::string particle;            // "on"/"off"/"in" for phrasal verbs, else ""
  std::vector<AffordanceWeight> affordances;
};

// Affordances a (verb, object concept) pair implies more strongly than the verb alone.
struct ObjectPrior {
  std::vector<std::string> verbs;     // canonical verb names; empty = any verb
  std::vector<std::string> concepts;  // target concepts (a broader concept also matches)
  std::vector<AffordanceWeight> affordances;
};

const std::vector<Concept>& Concepts();
const std::vector<Verb>& Verbs();
const std::vector<ObjectPrior>& ObjectPriors();
const Concept* FindConcept(const std::string& name);
// True when `name` is `ancestor` or reaches it through `broader` links.
bool IsA(const std::string& name, const std::string& ancestor);

// Words that carry no content for grounding (articles, "please", "device").
bool IsStopWord(const std::string& word);
bool IsAttribute(const std::string& word);  // colours, materials, sizes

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

const std::vector<Phrase>& Phrases();

// Affordances a part noun implies ("drawer": pulled); empty for other nouns.
std::vector<AffordanceWeight> PartAffordances(const std::string& part);
// Objects that are tools when introduced by "with": "Turn on the TV with the remote".
bool IsInstrument(const std::string& concept_name);
// A phrase's words, split at white space.
std::vector<std::string> SplitWords(const std::string& phrase);

}  // namespace fungraph::query::lexicon
